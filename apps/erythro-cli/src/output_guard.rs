//! Checks on a file a command is about to write, made before any work: it must not be one
//! of the command's inputs, a symbolic link, a folder or a read-only file.
//!
//! Every writer of erythro replaces its target by renaming a finished temporary file over
//! it. That is what makes a write atomic, and also what would make these cases go wrong
//! silently: the rename would replace an input that is still needed (or that the user
//! meant to keep), replace a link by a plain file instead of writing where it points, and
//! replace a read-only file even though its mode says "do not change".

use anyhow::bail;
use std::path::Path;

/// Refuses to write `path` when it is the same file as one of `inputs` (unless `in_place`,
/// for a command that offers to replace its input on purpose), a symbolic link, a folder,
/// or an existing read-only file. A `path` that does not exist yet passes (its folder is
/// the writer's concern).
///
/// "The same file" compares what the paths lead to, not their text: `./m.off`, `m.off`
/// and a hard link to it are all the same file.
pub fn check_output(path: &Path, inputs: &[&Path], in_place: bool) -> anyhow::Result<()> {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(()); // nothing there yet
    };
    if meta.file_type().is_symlink() {
        bail!(
            "{}: refusing to write over a symbolic link (the write would replace the link, not the file it points to); give the file's own path",
            path.display()
        );
    }
    if meta.is_dir() {
        bail!("{}: is a folder, not a file to write", path.display());
    }
    if !in_place && let Some(input) = inputs.iter().find(|input| same_file(path, input)) {
        bail!(
            "{}: refusing to write over an input of this command ({}): its data would be lost; choose another output file",
            path.display(),
            input.display()
        );
    }
    if meta.permissions().readonly() {
        bail!(
            "{}: refusing to replace a read-only file; make it writable or choose another output file",
            path.display()
        );
    }
    Ok(())
}

/// `true` when `a` and `b` both exist and are the same file.
fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(ca), Ok(cb)) => ca == cb,
            _ => false,
        }
    }
}
