//! The error type of every reader and writer.

use crate::{ExtentRange, Format, LengthUnit};
use erythro_mesh::MeshError;
use erythro_mesh::comsol::ComsolError;
use std::path::PathBuf;

/// Why reading or writing a file failed. Every variant names the file; parse errors also
/// name the line (1-based) and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file extension names no format erythro handles (for reading, or at all).
    #[error("{path}: unsupported format (extension {extension:?}; expected {expected})")]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// Its extension (lower case).
        extension: String,
        /// The extensions that would do, e.g. `ply, stl, obj, off or mphtxt` for reading.
        expected: &'static str,
    },
    /// erythro writes this format but does not read it.
    #[error(
        "{path}: erythro writes {} files but does not read them (it reads {})",
        format.name(),
        crate::Format::READABLE_NAMES
    )]
    WriteOnly {
        /// The file.
        path: PathBuf,
        /// Its format.
        format: Format,
    },
    /// An option was given that does not apply to this file's format.
    #[error("{path}: {message}")]
    InvalidOption {
        /// The file.
        path: PathBuf,
        /// Which option, and why it does not apply.
        message: String,
    },
    /// The operating system failed to open, read, write or rename a file.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error (part of the message, so not also given as `source()`).
        error: std::io::Error,
    },
    /// The file's content is malformed.
    #[error("{path}{}: {message}", line_suffix(*line))]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 when the format has no lines, e.g. binary data).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A COMSOL file is malformed or holds no usable surface.
    #[error("{path}: {error}")]
    Comsol {
        /// The file.
        path: PathBuf,
        /// What is wrong, with line and token (part of the message).
        error: ComsolError,
    },
    /// The mesh's size is not that of a cell: most likely its unit is not the one it was read
    /// in (a file in micrometres read as metres is a million times too large).
    #[error(
        "{path}: the mesh is {extent:.3e} m across (the largest extent of its bounding box, coordinates read as {unit}), outside the {min:e} m to {max:e} m of a cell{}; to accept this size on purpose, give the unit m explicitly (--unit m, or mesh.unit = \"m\" in a scene)",
        unit_hint(*extent, *unit, range),
        min = range.min,
        max = range.max
    )]
    ImplausibleSize {
        /// The file.
        path: PathBuf,
        /// Largest extent of the bounding box after conversion (m).
        extent: f64,
        /// The unit the coordinates were read in.
        unit: LengthUnit,
        /// The range the extent was checked against.
        range: ExtentRange,
    },
    /// The file parsed, but its triangles are not a valid mesh.
    #[error("{path}: not a valid mesh: {error}")]
    Mesh {
        /// The file.
        path: PathBuf,
        /// What the validation found (part of the message).
        error: MeshError,
    },
    /// A point-data field has the wrong number of entries.
    #[error("{path}: point data {name:?} has {len} entries but the mesh has {n_vertices} vertices")]
    PointDataLength {
        /// The file being written.
        path: PathBuf,
        /// The field.
        name: String,
        /// Its number of entries.
        len: usize,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// A point-data field name is empty, repeated or contains whitespace or quotes.
    #[error(
        "{path}: invalid point data name {name:?} (must be non-empty, unique, without spaces or quotes)"
    )]
    PointDataName {
        /// The file being written.
        path: PathBuf,
        /// The name.
        name: String,
    },
}

/// `:N` for a known line, nothing for 0 (no line, e.g. binary data).
fn line_suffix(line: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(":{line}")
    }
}

/// `: is the file in micrometres? Read it with --unit um ...` when another unit brings
/// `extent` (m, read in `unit`) into `range`, nothing otherwise.
fn unit_hint(extent: f64, unit: LengthUnit, range: &ExtentRange) -> String {
    let in_file_units = unit.from_metres(extent);
    let fits = [
        LengthUnit::Micrometre,
        LengthUnit::Millimetre,
        LengthUnit::Metre,
    ]
    .into_iter()
    .filter(|&u| u != unit)
    .find(|u| range.contains(u.to_metres(in_file_units)));
    match fits {
        Some(u) => format!(
            ": if the file is in {}, read it with --unit {} (mesh.unit = \"{}\" in a scene)",
            unit_name(u),
            u.symbol(),
            u.symbol()
        ),
        None => String::new(),
    }
}

fn unit_name(u: LengthUnit) -> &'static str {
    match u {
        LengthUnit::Metre => "metres",
        LengthUnit::Millimetre => "millimetres",
        LengthUnit::Micrometre => "micrometres",
    }
}
