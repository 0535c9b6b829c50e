//! Locating the shared test data (`../shared/data` next to the workspace), with a clear skip
//! message when it is absent.
//!
//! The data folder is large and lives outside the repository. Tests that need it call
//! [`shared_data`] and return early on `None`, so that a checkout without the data still
//! builds and passes. CI sets [`REQUIRE_SHARED_DATA_ENV`] (`LUXEL_REQUIRE_SHARED_DATA=1`), and
//! then a missing file fails the test instead, so a broken data path cannot pass silently.

use std::path::{Path, PathBuf};

/// Environment variable that, when set, names the shared data folder (the folder that holds
/// `meshes/`, `ref/`, ...), overriding `../shared/data`.
pub const SHARED_DATA_ENV: &str = "LUXEL_SHARED_DATA";

/// Environment variable that, when set to `1` (or any value but empty and `0`), makes a
/// missing shared data file a test failure (a panic in [`shared_data`]) instead of a skip.
pub const REQUIRE_SHARED_DATA_ENV: &str = "LUXEL_REQUIRE_SHARED_DATA";

/// The workspace root: the folder holding the root `Cargo.toml`, found from this crate's
/// manifest directory (`<root>/crates/testkit`) at compile time.
#[must_use]
pub fn workspace_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .and_then(Path::parent)
        .map_or_else(|| manifest.join("../.."), Path::to_path_buf)
}

/// The shared data folder: `$LUXEL_SHARED_DATA` when that variable is set and not empty,
/// otherwise `<workspace root>/../shared/data`. The folder may not exist.
#[must_use]
pub fn shared_data_dir() -> PathBuf {
    data_dir_from(std::env::var_os(SHARED_DATA_ENV))
}

/// The shared data folder given the value of [`SHARED_DATA_ENV`], if set.
fn data_dir_from(env: Option<std::ffi::OsString>) -> PathBuf {
    match env {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => {
            let root = workspace_root();
            root.parent()
                .map_or_else(|| root.join(".."), Path::to_path_buf)
                .join("shared")
                .join("data")
        }
    }
}

/// The path of `rel` (for example `"meshes/stanford-bunny.obj"`) inside the shared data
/// folder ([`shared_data_dir`]) when it exists. Otherwise prints one line to stderr, such as
/// `skipping: <root>/../shared/data/meshes/stanford-bunny.obj not found (set LUXEL_SHARED_DATA ...)`,
/// and returns `None`, so that a test can skip with
/// `let Some(path) = shared_data("meshes/x.obj") else { return };`.
///
/// # Panics
/// When the file is missing and [`REQUIRE_SHARED_DATA_ENV`] is set (CI): the test fails,
/// naming the path.
#[must_use]
#[allow(clippy::print_stderr)] // Telling the developer why a test skipped is this helper's job.
pub fn shared_data(rel: &str) -> Option<PathBuf> {
    locate(rel, required(std::env::var_os(REQUIRE_SHARED_DATA_ENV)))
}

/// Whether the value of [`REQUIRE_SHARED_DATA_ENV`] asks for the data.
fn required(value: Option<std::ffi::OsString>) -> bool {
    value.is_some_and(|v| !v.is_empty() && v != "0")
}

#[allow(clippy::print_stderr)]
fn locate(rel: &str, required: bool) -> Option<PathBuf> {
    let path = shared_data_dir().join(rel);
    if path.exists() {
        return Some(path);
    }
    assert!(
        !required,
        "{} not found, and {REQUIRE_SHARED_DATA_ENV} is set: the shared data must be present \
         (set {SHARED_DATA_ENV} to the folder that holds meshes/ and ref/)",
        path.display()
    );
    eprintln!(
        "skipping: {} not found (set {SHARED_DATA_ENV} to the shared data folder)",
        path.display()
    );
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn workspace_root_holds_the_workspace_manifest() {
        let root = workspace_root();
        assert!(root.join("Cargo.toml").is_file(), "{}", root.display());
        assert!(root.join("crates").join("testkit").is_dir());
    }

    #[test]
    fn environment_variable_overrides_the_default() {
        assert_eq!(
            data_dir_from(Some("/tmp/luxel-data".into())),
            PathBuf::from("/tmp/luxel-data")
        );
        let default = data_dir_from(None);
        assert_eq!(data_dir_from(Some("".into())), default);
        assert!(default.ends_with("shared/data"));
        assert_eq!(
            default.parent().and_then(Path::parent),
            workspace_root().parent()
        );
    }

    #[test]
    fn missing_data_is_none_unless_required() {
        assert!(locate("no-such-folder/no-such-file.obj", false).is_none());
        let required_run = std::panic::catch_unwind(|| locate("no-such-folder/x.obj", true));
        let message = required_run.expect_err("a required missing file must fail");
        let text = message
            .downcast_ref::<String>()
            .cloned()
            .unwrap_or_default();
        assert!(text.contains("no-such-folder/x.obj not found"), "{text}");
        assert!(text.contains(REQUIRE_SHARED_DATA_ENV), "{text}");
    }

    #[test]
    fn require_variable_values() {
        assert!(!required(None));
        assert!(!required(Some("".into())));
        assert!(!required(Some("0".into())));
        assert!(required(Some("1".into())));
        assert!(required(Some("yes".into())));
    }

    #[test]
    fn existing_data_is_found() {
        // The data folder itself is absent in some checkouts; then there is nothing to find.
        if shared_data_dir().is_dir() {
            assert_eq!(shared_data(""), Some(shared_data_dir().join("")));
        }
    }
}
