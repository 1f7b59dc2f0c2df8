//! Mesh and result file formats for erythro (skeleton: the formats land with their issue).

use erythro_mesh::TriMesh;
use std::path::{Path, PathBuf};

/// Why reading or writing a file failed.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file extension names no format erythro handles.
    #[error("{path}: unsupported format (extension {extension:?})")]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// Its extension.
        extension: String,
    },
}

/// Writes `mesh` to `path`, the format chosen by the extension.
pub fn write_mesh(path: &Path, _mesh: &TriMesh) -> Result<(), IoError> {
    Err(IoError::UnsupportedFormat {
        path: path.to_owned(),
        extension: path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default(),
    })
}
