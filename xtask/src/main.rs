//! `cargo xtask tidy`: runs the workspace's tidy checks (see the library docs).
#![allow(clippy::print_stderr)] // xtask is a command-line tool: printing is its job.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("tidy") => {
            let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
            match xtask::check_workspace(&root) {
                Ok(v) if v.is_empty() => {
                    eprintln!("tidy: ok");
                    ExitCode::SUCCESS
                }
                Ok(v) => {
                    eprint!("{}", xtask::report(&v));
                    eprintln!("tidy: {} problem(s)", v.len());
                    ExitCode::FAILURE
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        _ => {
            eprintln!("usage: cargo xtask tidy");
            ExitCode::from(2)
        }
    }
}
