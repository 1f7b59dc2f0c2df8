//! Atomic file writes: a temporary file in the target's directory, then a rename.

use crate::IoError;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Runs `body` on a buffered temporary file next to `path` and renames it over `path` when
/// everything succeeded. On any failure the temporary file is removed and `path` untouched.
pub(crate) fn write<F>(path: &Path, body: F) -> Result<(), IoError>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let io_err = |error| IoError::Io {
        path: path.to_owned(),
        error,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".erythro-").suffix(".tmp");
    // A temporary file is private (0600) by default; the result should get the usual mode
    // of a new file (0666 less the umask, which the OS applies).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir).map_err(io_err)?;
    {
        let mut w = BufWriter::new(tmp.as_file());
        body(&mut w).map_err(io_err)?;
        w.flush().map_err(io_err)?;
    }
    tmp.as_file().sync_all().map_err(io_err)?;
    tmp.persist(path).map_err(|e| io_err(e.error))?;
    Ok(())
}
