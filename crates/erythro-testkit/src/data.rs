//! Where test data live, and what a test does when they are missing: it skips loudly, or
//! fails under CI.

use std::fmt::Display;
use std::path::{Path, PathBuf};

/// The workspace root: the first directory at or above this crate whose `Cargo.toml` has a
/// `[workspace]` table.
pub fn workspace_root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .find(|d| {
            std::fs::read_to_string(d.join("Cargo.toml"))
                .is_ok_and(|t| t.lines().any(|l| l.trim() == "[workspace]"))
        })
        .unwrap_or(here)
        .to_path_buf()
}

/// `rel` inside the `shared` directory beside the checkout (`<workspace root>/../shared`),
/// whether or not it exists.
pub fn shared_path(rel: impl AsRef<Path>) -> PathBuf {
    let root = workspace_root();
    root.parent()
        .unwrap_or(&root)
        .join("shared")
        .join(rel.as_ref())
}

/// `<workspace root>/../shared` when it is a directory.
pub fn shared_dir() -> Option<PathBuf> {
    let d = shared_path("");
    d.is_dir().then_some(d)
}

/// `true` when the environment variable `CI` is set to anything but empty, `0` or `false`
/// (`CI=true` on the usual CI services).
pub fn on_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| {
        let v = v.trim();
        !(v.is_empty() || v == "0" || v.eq_ignore_ascii_case("false"))
    })
}

/// Reports that a test cannot run: prints `SKIPPED: reason` to stderr, or panics under CI
/// ([`on_ci`]) so that missing data cannot pass unnoticed there.
pub fn skip_or_fail(reason: impl Display) {
    if on_ci() {
        panic!("required under CI but {reason}");
    }
    eprintln!("SKIPPED: {reason} (under CI=true this test fails)");
}

/// `Some(path)` when `path` exists; otherwise [`skip_or_fail`] says that it is missing, and
/// `None` (outside CI) lets the test return early.
pub fn require_data(path: impl AsRef<Path>) -> Option<PathBuf> {
    let path = path.as_ref();
    if path.exists() {
        return Some(path.to_path_buf());
    }
    skip_or_fail(format_args!("test data {} missing", path.display()));
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_holds_the_workspace_manifest() {
        let root = workspace_root();
        assert!(root.join("Cargo.toml").is_file());
        assert!(root.join("crates/erythro-testkit").is_dir());
        assert_eq!(
            shared_path("x").parent().unwrap().file_name().unwrap(),
            "shared"
        );
    }

    #[test]
    fn present_data_are_returned() {
        let manifest = workspace_root().join("Cargo.toml");
        assert_eq!(require_data(&manifest), Some(manifest));
    }
}
