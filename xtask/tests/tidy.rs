//! The workspace's invariants, checked on every `cargo test`.

#[test]
fn workspace_is_tidy() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let v = xtask::check_workspace(&root).expect("workspace readable");
    assert!(v.is_empty(), "tidy found problems:\n{}", xtask::report(&v));
}
