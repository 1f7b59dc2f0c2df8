//! COMSOL Multiphysics text meshes (`.mphtxt`): a token reader, surface import and a writer.
//!
//! The reader follows COMSOL's text serialization: whitespace-separated tokens, `#` starts a
//! comment to the end of the line (the `# ...` labels are never read: they differ between
//! versions), strings are length-prefixed and may hold spaces (`8 Ti Bolts`), LF or CRLF
//! line endings. It reads file format `0 1`, then the tags, types and objects; a `Mesh`
//! object in version 4 (COMSOL 5.x-6.3), the older 2 and 1 (COMSOL 3.x/4.x, with a
//! parameter block before and up/down pairs after each type's entity indices) and 8
//! (COMSOL 6.4, "include geometric model" flag after sdim, no lowest-index line), and
//! `Selection` objects. Every element type (`vtx`, `edg`, `tri`, `quad`, `tet`, `pyr`,
//! `prism`, `hex`, quadratic variants, anything else) is read with the vertex count per
//! element that the file gives, so unknown types are skipped correctly.
//!
//! Layout notes: in versions 1 and 2 each type's block reads `parameter values per element`,
//! `number of parameters` and then the parameter values, the geometric entity indices, then
//! `number of up/down pairs` and two integers per pair. Files exist where the parameter
//! count is the number of rows (`3` values per element, `996` parameters, 996 rows of 3
//! values: SfePy reads it so) and where it is the number of values in all; the reader tries
//! both and takes the one after which the entity indices number as many as the elements
//! (or 0), the rows reading when both fit. A version 8 Mesh whose "include geometric model" flag is 1 is
//! refused with a clear error: the layout of that block is not public in enough detail.
//! Reading stops at the first object whose class is neither `Mesh` nor `Selection`, since its
//! length cannot be known.
//!
//! ```
//! use erythro_mesh::comsol::{LengthUnit, SurfaceOptions, read_surface, write_surface};
//! use erythro_mesh::{TriMesh, nalgebra::Point3};
//! let p = vec![
//!     Point3::new(0.0, 0.0, 0.0),
//!     Point3::new(1e-6, 0.0, 0.0),
//!     Point3::new(0.0, 1e-6, 0.0),
//!     Point3::new(0.0, 0.0, 1e-6),
//! ];
//! let tet = TriMesh::new(p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])?;
//! let mut text = Vec::new();
//! write_surface(&mut text, &tet, LengthUnit::Metre)?;
//! let back = read_surface(std::str::from_utf8(&text)?, &SurfaceOptions::default())?;
//! assert_eq!(back, tet);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::{MeshError, MeshOptions, TriMesh};
use nalgebra::Point3;
use std::fmt;
use std::str::FromStr;

/// The length unit of coordinates in a file (COMSOL writes model units, often micrometres).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// Metres (SI; the default).
    #[default]
    Metre,
    /// Millimetres (1e-3 m).
    Millimetre,
    /// Micrometres (1e-6 m).
    Micrometre,
}

impl LengthUnit {
    /// One unit in metres: 1, 1e-3 or 1e-6.
    pub fn in_metres(self) -> f64 {
        match self {
            Self::Metre => 1.0,
            Self::Millimetre => 1e-3,
            Self::Micrometre => 1e-6,
        }
    }

    /// Converts a coordinate in this unit to metres. Exact (no rounding) for metres.
    pub fn to_metres(self, value: f64) -> f64 {
        match self {
            Self::Metre => value,
            // Dividing by the exact integer 1e3 / 1e6 rounds once, where multiplying by the
            // inexact 1e-3 / 1e-6 would round twice.
            Self::Millimetre => value / 1e3,
            Self::Micrometre => value / 1e6,
        }
    }

    /// Converts a length in metres to this unit. Exact (no rounding) for metres.
    pub fn from_metres(self, value: f64) -> f64 {
        match self {
            Self::Metre => value,
            Self::Millimetre => value * 1e3,
            Self::Micrometre => value * 1e6,
        }
    }

    /// The unit's symbol: `m`, `mm` or `um`.
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Metre => "m",
            Self::Millimetre => "mm",
            Self::Micrometre => "um",
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// The text given for a [`LengthUnit`] is none of `m`, `mm`, `um` (or `µm`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown length unit {0:?} (expected m, mm or um)")]
pub struct UnknownUnit(pub String);

impl FromStr for LengthUnit {
    type Err = UnknownUnit;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "m" => Ok(Self::Metre),
            "mm" => Ok(Self::Millimetre),
            "um" | "µm" | "micron" => Ok(Self::Micrometre),
            other => Err(UnknownUnit(other.to_owned())),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------

/// Why a `.mphtxt` file could not be read, or holds no usable surface.
///
/// Variants that come from the text name the 1-based line and, where there is one, the
/// token at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComsolError {
    /// The file ends before the data it announces.
    #[error("line {line}: the file ends early: expected {expected}")]
    Truncated {
        /// The last line of the file.
        line: usize,
        /// What was still to come.
        expected: String,
    },
    /// A token is not the number (or string length) the layout needs.
    #[error("line {line}: token {token:?} is not {expected}")]
    NotANumber {
        /// Line of the token.
        line: usize,
        /// The token.
        token: String,
        /// What was expected, e.g. "an integer (number of mesh vertices)".
        expected: String,
    },
    /// The file format version is not `0 1`.
    #[error("line {line}: unknown file format version {major} {minor} (erythro reads 0 1)")]
    UnknownFileVersion {
        /// Line of the version.
        line: usize,
        /// Major version read.
        major: i64,
        /// Minor version read.
        minor: i64,
    },
    /// A record header is not `0 0 1`.
    #[error("line {line}: record {record} starts with {found:?}, expected the header 0 0 1")]
    BadRecordHeader {
        /// Line of the header.
        line: usize,
        /// 0-based record (object) index.
        record: usize,
        /// The three tokens read.
        found: String,
    },
    /// The Mesh object version is not 1, 2, 4 or 8.
    #[error("line {line}: unknown Mesh object version {version} (erythro reads 1, 2, 4 and 8)")]
    UnknownMeshVersion {
        /// Line of the version token.
        line: usize,
        /// The version read.
        version: i64,
    },
    /// A part of the format erythro recognises but cannot read.
    #[error("line {line}: {what} is not supported")]
    Unsupported {
        /// Line where it starts.
        line: usize,
        /// What it is.
        what: String,
    },
    /// A count is negative, impossible, or does not match another count.
    #[error("line {line}: {what}: expected {expected}, found {found}")]
    CountMismatch {
        /// Line of the count.
        line: usize,
        /// Which count.
        what: String,
        /// What it should be.
        expected: String,
        /// What the file says.
        found: i64,
    },
    /// An element refers to a vertex that does not exist.
    #[error(
        "line {line}: vertex index {index} of a {type_name} element is out of range (the mesh has {n_vertices} vertices numbered from {lowest})"
    )]
    IndexOutOfRange {
        /// Line of the index.
        line: usize,
        /// Element type name.
        type_name: String,
        /// The index read.
        index: i64,
        /// The lowest vertex index of the mesh.
        lowest: i64,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// A version 1 or 2 parameter block fits neither reading of its count: as that many
    /// rows of `per_element` values, or as that many values in all.
    #[error(
        "line {line}: the {type_name} parameter block ({per_element} values per element, count {count}) fits neither reading of the count: \
         read as {count} rows of {per_element} values, {as_rows}; read as {count} values in all, {as_values} \
         (expected {n_elements}, the number of {type_name} elements, or 0)"
    )]
    ParameterBlock {
        /// Line of the count.
        line: usize,
        /// Element type name.
        type_name: String,
        /// Parameter values per element, as the file says.
        per_element: usize,
        /// The count, as the file says.
        count: usize,
        /// Number of elements of the type.
        n_elements: usize,
        /// What follows the block read as rows.
        as_rows: Box<str>,
        /// What follows the block read as values.
        as_values: Box<str>,
    },
    /// The file holds no `Mesh` object.
    #[error("line {line}: the file holds no Mesh object")]
    NoMesh {
        /// The last line of the file.
        line: usize,
    },
    /// The Mesh holds no `tri` elements (or none of the selected entities).
    #[error("line {line}: no surface triangles: {detail}")]
    NoTriangles {
        /// Line of the Mesh object's class string.
        line: usize,
        /// What the mesh holds instead.
        detail: String,
    },
    /// The surface is not in three dimensions.
    #[error("line {line}: space dimension {sdim}: a membrane surface needs sdim 3")]
    NotThreeDimensional {
        /// Line of the sdim token.
        line: usize,
        /// The space dimension read.
        sdim: usize,
    },
    /// The triangles were read, but they are not a valid membrane mesh.
    #[error("the tri elements of the Mesh at line {line} are not a valid mesh: {error}")]
    Mesh {
        /// Line of the Mesh object's class string.
        line: usize,
        /// What the validation found (part of the message).
        error: MeshError,
    },
}

impl ComsolError {
    /// The 1-based line the error refers to.
    pub fn line(&self) -> usize {
        match *self {
            Self::Truncated { line, .. }
            | Self::NotANumber { line, .. }
            | Self::UnknownFileVersion { line, .. }
            | Self::BadRecordHeader { line, .. }
            | Self::UnknownMeshVersion { line, .. }
            | Self::Unsupported { line, .. }
            | Self::CountMismatch { line, .. }
            | Self::IndexOutOfRange { line, .. }
            | Self::ParameterBlock { line, .. }
            | Self::NoMesh { line }
            | Self::NoTriangles { line, .. }
            | Self::NotThreeDimensional { line, .. }
            | Self::Mesh { line, .. } => line,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Tokens
// ---------------------------------------------------------------------------------------

/// Whitespace-separated tokens of COMSOL's text serialization, with `#` comments removed
/// and line numbers kept. Labels after `#` are never parsed: they differ between versions.
/// Cloning one gives a look-ahead that leaves the original where it is.
#[derive(Clone)]
struct Tokens<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            text: text.as_bytes(),
            pos: 0,
            line: 1,
        }
    }

    fn last_line(&self) -> usize {
        self.line
            + self.text[self.pos..]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
    }

    fn skip_space(&mut self) {
        while self.pos < self.text.len() {
            match self.text[self.pos] {
                b'\n' => {
                    self.line += 1;
                    self.pos += 1;
                }
                b'#' => {
                    while self.pos < self.text.len() && self.text[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                }
                b if b.is_ascii_whitespace() => self.pos += 1,
                _ => break,
            }
        }
    }

    /// The next token and its line, or `None` at the end.
    fn next(&mut self) -> Option<(usize, &'a str)> {
        self.skip_space();
        if self.pos >= self.text.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < self.text.len()
            && !self.text[self.pos].is_ascii_whitespace()
            && self.text[self.pos] != b'#'
        {
            self.pos += 1;
        }
        // Token boundaries are ASCII, so the slice is valid UTF-8.
        let token = std::str::from_utf8(&self.text[start..self.pos]).unwrap_or("");
        Some((self.line, token))
    }

    fn token(&mut self, expected: &str) -> Result<(usize, &'a str), ComsolError> {
        match self.next() {
            Some(t) => Ok(t),
            // At the end every newline has been counted; a final newline ends the last
            // line rather than starting a new one.
            None => Err(ComsolError::Truncated {
                line: if self.text.last() == Some(&b'\n') {
                    (self.line - 1).max(1)
                } else {
                    self.line
                },
                expected: expected.to_owned(),
            }),
        }
    }

    fn int(&mut self, expected: &str) -> Result<(usize, i64), ComsolError> {
        let (line, t) = self.token(expected)?;
        t.parse::<i64>()
            .map(|v| (line, v))
            .map_err(|_| ComsolError::NotANumber {
                line,
                token: t.to_owned(),
                expected: format!("an integer ({expected})"),
            })
    }

    /// A non-negative count.
    fn count(&mut self, what: &str) -> Result<(usize, usize), ComsolError> {
        let (line, v) = self.int(what)?;
        usize::try_from(v)
            .map(|c| (line, c))
            .map_err(|_| ComsolError::CountMismatch {
                line,
                what: what.to_owned(),
                expected: "a count >= 0".into(),
                found: v,
            })
    }

    fn float(&mut self, expected: &str) -> Result<f64, ComsolError> {
        let (line, t) = self.token(expected)?;
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| ComsolError::NotANumber {
                line,
                token: t.to_owned(),
                expected: format!("a finite number ({expected})"),
            })
    }

    /// A length-prefixed string: `n` then the `n` characters after one separator (spaces
    /// allowed inside, e.g. `8 Ti Bolts`). Returns the string's line and text.
    fn string(&mut self, expected: &str) -> Result<(usize, String), ComsolError> {
        let (line, n) = self.count(&format!("the length of {expected}"))?;
        // One separator, then exactly n bytes.
        if self.pos < self.text.len() && self.text[self.pos].is_ascii_whitespace() {
            if self.text[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let end = self.pos + n;
        if end > self.text.len() {
            return Err(ComsolError::Truncated {
                line: self.last_line(),
                expected: format!("{expected} ({n} characters)"),
            });
        }
        let bytes = &self.text[self.pos..end];
        let s = String::from_utf8_lossy(bytes).into_owned();
        self.line += bytes.iter().filter(|&&b| b == b'\n').count();
        self.pos = end;
        Ok((line, s.trim_end_matches('\r').to_owned()))
    }
}

// ---------------------------------------------------------------------------------------
// The parsed file
// ---------------------------------------------------------------------------------------

/// One block of elements of a single type in a Mesh object.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementBlock {
    /// The type name as written: `vtx`, `edg`, `tri`, `quad`, `tet`, `pyr`, `prism`, `hex`,
    /// their quadratic variants (`tri2`, ...), or any other name.
    pub type_name: String,
    /// Vertices per element, as the file says.
    pub n_vertices_per_element: usize,
    /// Vertex indices, `n_vertices_per_element` per element, already made 0-based (the
    /// mesh's lowest vertex index subtracted) and checked against the vertex count.
    pub elements: Vec<u32>,
    /// Geometric entity index of each element (boundary number for `tri` in 3-D, domain for
    /// `tet`), or empty when the file gives none.
    pub entities: Vec<i64>,
    /// Line of the type name.
    pub line: usize,
}

impl ElementBlock {
    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.elements
            .len()
            .checked_div(self.n_vertices_per_element)
            .unwrap_or(0)
    }
}

/// A `Mesh` object of a `.mphtxt` file, in the file's units.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshObject {
    /// Mesh object version (1, 2, 4 or 8).
    pub version: u32,
    /// Space dimension.
    pub sdim: usize,
    /// The lowest vertex index used by the elements (0 when the version has no such line).
    pub lowest_index: i64,
    /// Vertex coordinates in the file's unit, `sdim` per vertex.
    pub coordinates: Vec<f64>,
    /// The element blocks, in file order.
    pub blocks: Vec<ElementBlock>,
    /// Line of the object's class string.
    pub line: usize,
}

impl MeshObject {
    /// Number of mesh vertices.
    pub fn n_vertices(&self) -> usize {
        self.coordinates.len().checked_div(self.sdim).unwrap_or(0)
    }
}

/// A `Selection` object: a named set of geometric entities of one dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// The label, e.g. `Ti Bolts`.
    pub label: String,
    /// The tag of the geometry or mesh it refers to.
    pub tag: String,
    /// Entity dimension (0 points, 1 edges, 2 boundaries, 3 domains).
    pub dimension: i64,
    /// The entity indices.
    pub entities: Vec<i64>,
}

/// What a `.mphtxt` file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ComsolFile {
    /// The record tags (one per object).
    pub tags: Vec<String>,
    /// The Mesh objects, in file order.
    pub meshes: Vec<MeshObject>,
    /// The Selection objects, in file order.
    pub selections: Vec<Selection>,
    /// Classes of objects that were not read (reading stops at the first unknown class,
    /// since its layout, and so its end, is unknown).
    pub unread: Vec<String>,
}

/// Parses the text of a `.mphtxt` file: file version `0 1`, tags, types, then the
/// objects. `Mesh` (versions 1, 2, 4, 8) and `Selection` objects are read; at the first
/// object of another class reading stops and the class is listed in
/// [`ComsolFile::unread`].
pub fn parse(text: &str) -> Result<ComsolFile, ComsolError> {
    let mut t = Tokens::new(text);
    let (line, major) = t.int("the major file version")?;
    let (_, minor) = t.int("the minor file version")?;
    if (major, minor) != (0, 1) {
        return Err(ComsolError::UnknownFileVersion { line, major, minor });
    }
    let (_, n_tags) = t.count("number of tags")?;
    let mut tags = Vec::with_capacity(n_tags.min(1024));
    for i in 0..n_tags {
        tags.push(t.string(&format!("tag {i}"))?.1);
    }
    let (line, n_types) = t.count("number of types")?;
    if n_types != n_tags {
        return Err(ComsolError::CountMismatch {
            line,
            what: "number of types".into(),
            expected: format!("the number of tags, {n_tags}"),
            found: n_types as i64,
        });
    }
    for i in 0..n_types {
        t.string(&format!("type {i}"))?;
    }
    let mut file = ComsolFile {
        tags,
        meshes: Vec::new(),
        selections: Vec::new(),
        unread: Vec::new(),
    };
    for record in 0..n_tags {
        let mut header = [0i64; 3];
        let mut line = 0;
        for h in &mut header {
            let (l, v) = t.int(&format!("the header 0 0 1 of record {record}"))?;
            line = l;
            *h = v;
        }
        if header != [0, 0, 1] {
            return Err(ComsolError::BadRecordHeader {
                line,
                record,
                found: format!("{} {} {}", header[0], header[1], header[2]),
            });
        }
        let (class_line, class) = t.string(&format!("the class of record {record}"))?;
        match class.as_str() {
            "Mesh" => file.meshes.push(read_mesh_object(&mut t, class_line)?),
            "Selection" => file.selections.push(read_selection(&mut t)?),
            _ => {
                file.unread.push(class);
                break;
            }
        }
    }
    Ok(file)
}

fn read_selection(t: &mut Tokens) -> Result<Selection, ComsolError> {
    let (line, version) = t.int("the Selection version")?;
    if version != 0 {
        return Err(ComsolError::Unsupported {
            line,
            what: format!("Selection object version {version}"),
        });
    }
    let (_, label) = t.string("the selection label")?;
    let (_, tag) = t.string("the selection's geometry or mesh tag")?;
    let (_, dimension) = t.int("the selection dimension")?;
    let (_, n) = t.count("number of entities")?;
    let mut entities = Vec::with_capacity(n.min(1 << 20));
    for _ in 0..n {
        entities.push(t.int("a selected entity")?.1);
    }
    Ok(Selection {
        label,
        tag,
        dimension,
        entities,
    })
}

fn read_mesh_object(t: &mut Tokens, class_line: usize) -> Result<MeshObject, ComsolError> {
    let (line, version) = t.int("the Mesh version")?;
    if !matches!(version, 1 | 2 | 4 | 8) {
        return Err(ComsolError::UnknownMeshVersion { line, version });
    }
    let (_, sdim) = t.count("the space dimension sdim")?;
    let mut mesh = MeshObject {
        version: version as u32,
        sdim,
        lowest_index: 0,
        coordinates: Vec::new(),
        blocks: Vec::new(),
        line: class_line,
    };
    if sdim == 0 {
        return Ok(mesh); // "if equal to 0 no more fields"
    }
    if version == 8 {
        let (line, include) = t.int("include geometric model (0 or 1)")?;
        match include {
            0 => {}
            1 => {
                return Err(ComsolError::Unsupported {
                    line,
                    what: "a Mesh version 8 with an included geometric model (export the mesh without it)".into(),
                });
            }
            other => {
                return Err(ComsolError::CountMismatch {
                    line,
                    what: "include geometric model".into(),
                    expected: "0 or 1".into(),
                    found: other,
                });
            }
        }
    }
    let (_, n_vertices) = t.count("number of mesh vertices")?;
    if version != 8 {
        mesh.lowest_index = t.int("the lowest mesh vertex index")?.1;
    }
    mesh.coordinates
        .reserve(n_vertices.saturating_mul(sdim).min(1 << 26));
    for v in 0..n_vertices {
        for c in 0..sdim {
            mesh.coordinates
                .push(t.float(&format!("coordinate {c} of mesh vertex {v}"))?);
        }
    }
    let (_, n_types) = t.count("number of element types")?;
    for k in 0..n_types {
        let (line, type_name) = t.string(&format!("the name of element type {k}"))?;
        let (nep_line, nep) = t.count(&format!("vertices per {type_name} element"))?;
        let (_, ne) = t.count(&format!("number of {type_name} elements"))?;
        if nep == 0 && ne > 0 {
            return Err(ComsolError::CountMismatch {
                line: nep_line,
                what: format!("vertices per {type_name} element"),
                expected: "at least 1".into(),
                found: 0,
            });
        }
        let mut elements = Vec::with_capacity(ne.saturating_mul(nep).min(1 << 26));
        for _ in 0..ne * nep {
            let (l, index) = t.int(&format!("a vertex index of a {type_name} element"))?;
            let local = index - mesh.lowest_index;
            if local < 0 || local as u64 >= n_vertices as u64 {
                return Err(ComsolError::IndexOutOfRange {
                    line: l,
                    type_name,
                    index,
                    lowest: mesh.lowest_index,
                    n_vertices,
                });
            }
            elements.push(local as u32);
        }
        let entities = if version <= 2 {
            // COMSOL 3.x/4.x layout: parameters before the entities, up/down pairs after.
            read_legacy_tail(t, &type_name, ne)?
        } else {
            read_entities(t, &type_name, ne)?
        };
        mesh.blocks.push(ElementBlock {
            type_name,
            n_vertices_per_element: nep,
            elements,
            entities,
            line,
        });
    }
    Ok(mesh)
}

/// The geometric entity indices of a block of `n_elements` elements: a count (0 or
/// `n_elements`), then the indices.
fn read_entities(
    t: &mut Tokens,
    type_name: &str,
    n_elements: usize,
) -> Result<Vec<i64>, ComsolError> {
    let what = format!("number of {type_name} geometric entity indices");
    let (line, n) = t.count(&what)?;
    if n != 0 && n != n_elements {
        return Err(ComsolError::CountMismatch {
            line,
            what,
            expected: format!("0 or the number of elements, {n_elements}"),
            found: n as i64,
        });
    }
    let mut entities = Vec::with_capacity(n.min(1 << 26));
    for _ in 0..n {
        entities.push(t.int(&format!("a {type_name} geometric entity index"))?.1);
    }
    Ok(entities)
}

/// How the count of a version 1 or 2 parameter block is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ParameterCount {
    /// The count is the number of rows, each of `values per element` values (SfePy's
    /// reading; what a file with `3` values per element, `996` parameters and 996 rows of 3
    /// values says).
    Rows,
    /// The count is the number of values in all.
    Values,
}

/// What follows the elements of a version 1 or 2 type: `parameter values per element`,
/// `number of parameters` and the values, then the geometric entity indices, then
/// `number of up/down pairs` and two integers per pair. Returns the entity indices.
///
/// Files exist in both readings of the parameter count ([`ParameterCount`]). When the two
/// give different numbers of values, the rest of the block is read after each, and the
/// reading after which the entity indices number as many as the elements is taken (failing
/// that, one after which they number 0, "none given"); when both fit, the rows reading.
fn read_legacy_tail(
    t: &mut Tokens,
    type_name: &str,
    n_elements: usize,
) -> Result<Vec<i64>, ComsolError> {
    let (_, per_element) = t.count(&format!("parameter values per {type_name} element"))?;
    let (line, count) = t.count(&format!("number of {type_name} parameters"))?;
    let rest = |t: &mut Tokens, n_values: usize| -> Result<Vec<i64>, ComsolError> {
        for _ in 0..n_values {
            t.float(&format!("a {type_name} parameter value"))?;
        }
        let entities = read_entities(t, type_name, n_elements)?;
        let (_, n_pairs) = t.count(&format!("number of {type_name} up/down pairs"))?;
        for _ in 0..2 * n_pairs {
            t.int(&format!("a {type_name} up/down domain"))?;
        }
        Ok(entities)
    };
    let rows = count.checked_mul(per_element);
    if rows == Some(count) {
        return rest(t, count); // one value per row, or none: the readings agree
    }
    let trial = |reading: ParameterCount| {
        let mut after = t.clone();
        let n_values = match reading {
            ParameterCount::Rows => rows.ok_or_else(|| ComsolError::CountMismatch {
                line,
                what: format!("number of {type_name} parameters"),
                expected: format!("a count of rows of {per_element} values that fits in memory"),
                found: count as i64,
            }),
            ParameterCount::Values => Ok(count),
        };
        let entities = n_values.and_then(|n| rest(&mut after, n));
        (after, entities)
    };
    let readings = [trial(ParameterCount::Rows), trial(ParameterCount::Values)];
    for wanted in [n_elements, 0] {
        if let Some((after, Ok(entities))) = readings
            .iter()
            .find(|(_, e)| e.as_ref().is_ok_and(|e| e.len() == wanted))
        {
            *t = after.clone();
            return Ok(entities.clone());
        }
    }
    let describe = |r: &Result<Vec<i64>, ComsolError>| -> Box<str> {
        match r {
            Ok(e) => format!("{} geometric entity indices follow", e.len()).into(),
            Err(e) => e.to_string().into(),
        }
    };
    Err(ComsolError::ParameterBlock {
        line,
        type_name: type_name.to_owned(),
        per_element,
        count,
        n_elements,
        as_rows: describe(&readings[0].1),
        as_values: describe(&readings[1].1),
    })
}

// ---------------------------------------------------------------------------------------
// Surface import
// ---------------------------------------------------------------------------------------

/// How [`ComsolFile::surface`] turns `tri` elements into a [`TriMesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceOptions {
    /// Unit of the file's coordinates (COMSOL writes model units). Default metres.
    pub unit: LengthUnit,
    /// Take only the `tri` elements of these geometric entity (boundary) indices, as written
    /// in the file. Default `None`: all of them.
    pub entities: Option<Vec<i64>>,
    /// Validation. Default [`MeshOptions::default`] with `repair_orientation = true`, so
    /// triangles are re-oriented consistently and outward; set `allow_open` for an open
    /// surface.
    pub mesh: MeshOptions,
}

impl Default for SurfaceOptions {
    fn default() -> Self {
        Self {
            unit: LengthUnit::Metre,
            entities: None,
            mesh: MeshOptions::default().with_repair_orientation(true),
        }
    }
}

impl ComsolFile {
    /// The surface made of the `tri` elements of the file's only Mesh object: indices made
    /// 0-based, unreferenced vertices dropped, coordinates converted to metres, triangles
    /// re-oriented consistently and outward, then validated as `options.mesh` says.
    pub fn surface(&self, options: &SurfaceOptions) -> Result<TriMesh, ComsolError> {
        let mesh = match self.meshes.as_slice() {
            [m] => m,
            [] => return Err(ComsolError::NoMesh { line: 0 }),
            [_, second, ..] => {
                return Err(ComsolError::Unsupported {
                    line: second.line,
                    what: format!("a file with {} Mesh objects", self.meshes.len()),
                });
            }
        };
        mesh.surface(options)
    }
}

impl MeshObject {
    /// The surface of this Mesh's `tri` elements; see [`ComsolFile::surface`].
    pub fn surface(&self, options: &SurfaceOptions) -> Result<TriMesh, ComsolError> {
        if self.sdim != 3 {
            return Err(ComsolError::NotThreeDimensional {
                line: self.line,
                sdim: self.sdim,
            });
        }
        let tri_blocks: Vec<&ElementBlock> = self
            .blocks
            .iter()
            .filter(|b| b.type_name == "tri")
            .collect();
        if tri_blocks.iter().all(|b| b.n_elements() == 0) {
            let held: Vec<String> = self
                .blocks
                .iter()
                .map(|b| format!("{} {}", b.n_elements(), b.type_name))
                .collect();
            return Err(ComsolError::NoTriangles {
                line: self.line,
                detail: if held.is_empty() {
                    "the mesh holds no elements".into()
                } else {
                    format!("the mesh holds only {}", held.join(", "))
                },
            });
        }
        let mut faces: Vec<[u32; 3]> = Vec::new();
        for b in &tri_blocks {
            if b.n_vertices_per_element != 3 {
                return Err(ComsolError::CountMismatch {
                    line: b.line,
                    what: "vertices per tri element".into(),
                    expected: "3".into(),
                    found: b.n_vertices_per_element as i64,
                });
            }
            if let Some(wanted) = &options.entities
                && b.entities.is_empty()
            {
                return Err(ComsolError::NoTriangles {
                    line: b.line,
                    detail: format!(
                        "entities {wanted:?} were selected, but the tri block has no geometric entity indices"
                    ),
                });
            }
            for (e, tri) in b.elements.chunks_exact(3).enumerate() {
                let keep = match &options.entities {
                    None => true,
                    Some(wanted) => wanted.contains(&b.entities[e]),
                };
                if keep {
                    faces.push([tri[0], tri[1], tri[2]]);
                }
            }
        }
        if faces.is_empty() {
            let mut present: Vec<i64> = tri_blocks
                .iter()
                .flat_map(|b| b.entities.iter().copied())
                .collect();
            present.sort_unstable();
            present.dedup();
            return Err(ComsolError::NoTriangles {
                line: self.line,
                detail: format!(
                    "no tri element belongs to the selected entities {:?} (the file has {present:?})",
                    options.entities.as_deref().unwrap_or(&[])
                ),
            });
        }
        // Keep only the vertices the triangles use, in their original order.
        let n = self.n_vertices();
        let mut new_index = vec![u32::MAX; n];
        for f in &faces {
            for &v in f {
                new_index[v as usize] = 0;
            }
        }
        let mut positions = Vec::new();
        for (v, slot) in new_index.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = positions.len() as u32;
                let c = &self.coordinates[3 * v..3 * v + 3];
                positions.push(Point3::new(
                    options.unit.to_metres(c[0]),
                    options.unit.to_metres(c[1]),
                    options.unit.to_metres(c[2]),
                ));
            }
        }
        for f in &mut faces {
            for v in f.iter_mut() {
                *v = new_index[*v as usize];
            }
        }
        TriMesh::with_options(positions, faces, &options.mesh).map_err(|error| ComsolError::Mesh {
            line: self.line,
            error,
        })
    }
}

impl MeshObject {
    /// The geometric entities whose `tri` elements all lie on the outside of the volume
    /// mesh, i.e. on faces used by exactly one `tet`. A volume mesh's `tri` block also holds
    /// interior boundaries between domains (which make it non-manifold); selecting these
    /// entities gives the outer surface. `None` when the mesh has no `tet` elements, or has
    /// other volume elements (whose quad faces this test cannot see).
    pub fn exterior_tri_entities(&self) -> Option<Vec<i64>> {
        let volume_types = [
            "tet", "pyr", "prism", "hex", "tet2", "pyr2", "prism2", "hex2",
        ];
        let tets: Vec<&ElementBlock> = self
            .blocks
            .iter()
            .filter(|b| b.type_name == "tet")
            .collect();
        let others = self.blocks.iter().any(|b| {
            b.type_name != "tet"
                && volume_types.contains(&b.type_name.as_str())
                && b.n_elements() > 0
        });
        if tets.is_empty() || others {
            return None;
        }
        let mut faces: Vec<[u32; 3]> = Vec::new();
        for b in &tets {
            for t in b.elements.chunks_exact(b.n_vertices_per_element.max(1)) {
                for skip in 0..4 {
                    let mut f = [0u32; 3];
                    let mut k = 0;
                    for (c, &v) in t.iter().take(4).enumerate() {
                        if c != skip {
                            f[k] = v;
                            k += 1;
                        }
                    }
                    f.sort_unstable();
                    faces.push(f);
                }
            }
        }
        faces.sort_unstable();
        let uses = |f: &[u32; 3]| {
            let start = faces.partition_point(|g| g < f);
            faces[start..].iter().take_while(|g| *g == f).count()
        };
        let mut exterior = std::collections::BTreeMap::<i64, bool>::new();
        for b in self.blocks.iter().filter(|b| b.type_name == "tri") {
            for (e, t) in b.elements.chunks_exact(3).enumerate() {
                let Some(&entity) = b.entities.get(e) else {
                    continue;
                };
                let mut f = [t[0], t[1], t[2]];
                f.sort_unstable();
                let outside = uses(&f) == 1;
                *exterior.entry(entity).or_insert(true) &= outside;
            }
        }
        Some(
            exterior
                .into_iter()
                .filter(|&(_, out)| out)
                .map(|(e, _)| e)
                .collect(),
        )
    }
}

/// Parses `text` and imports its surface; see [`ComsolFile::surface`].
pub fn read_surface(text: &str, options: &SurfaceOptions) -> Result<TriMesh, ComsolError> {
    let file = parse(text)?;
    if file.meshes.is_empty() {
        return Err(ComsolError::NoMesh {
            line: text.lines().count(),
        });
    }
    file.surface(options)
}

// ---------------------------------------------------------------------------------------
// Writer
// ---------------------------------------------------------------------------------------

/// Writes `mesh` as a Mesh version 4 `.mphtxt` (COMSOL 5.x-6.3 layout) with one `tri`
/// block, coordinates in `unit`, with round-trip precision: reading it back in the same
/// unit gives the same mesh bit for bit when the unit is metres.
pub fn write_surface<W: std::io::Write + ?Sized>(
    w: &mut W,
    mesh: &TriMesh,
    unit: LengthUnit,
) -> std::io::Result<()> {
    let scaled: Vec<Point3<f64>>;
    let positions = if unit == LengthUnit::Metre {
        mesh.positions()
    } else {
        scaled = mesh
            .positions()
            .iter()
            .map(|p| p.map(|c| unit.from_metres(c)))
            .collect();
        &scaled
    };
    write_triangles(w, positions, mesh.faces())
}

/// Writes triangles as a Mesh version 4 `.mphtxt`, coordinates as given. Geometric entity
/// indices are omitted (count 0), as COMSOL does for an imported triangle surface.
pub fn write_triangles<W: std::io::Write + ?Sized>(
    w: &mut W,
    positions: &[Point3<f64>],
    faces: &[[u32; 3]],
) -> std::io::Result<()> {
    writeln!(w, "# Created by erythro")?;
    writeln!(w)?;
    writeln!(w, "# Major & minor version")?;
    writeln!(w, "0 1")?;
    writeln!(w, "1 # number of tags")?;
    writeln!(w, "# Tags")?;
    writeln!(w, "5 mesh1")?;
    writeln!(w, "1 # number of types")?;
    writeln!(w, "# Types")?;
    writeln!(w, "3 obj")?;
    writeln!(w)?;
    writeln!(w, "# --------- Object 0 ----------")?;
    writeln!(w)?;
    writeln!(w, "0 0 1")?;
    writeln!(w, "4 Mesh # class")?;
    writeln!(w, "4 # version")?;
    writeln!(w, "3 # sdim")?;
    writeln!(w, "{} # number of mesh vertices", positions.len())?;
    writeln!(w, "0 # lowest mesh vertex index")?;
    writeln!(w)?;
    writeln!(w, "# Mesh vertex coordinates")?;
    for p in positions {
        // `{:e}` of an f64 is the shortest text that parses back to the same bits.
        writeln!(w, "{:e} {:e} {:e}", p.x, p.y, p.z)?;
    }
    writeln!(w)?;
    writeln!(w, "1 # number of element types")?;
    writeln!(w)?;
    writeln!(w, "# Type #0")?;
    writeln!(w)?;
    writeln!(w, "3 tri # type name")?;
    writeln!(w)?;
    writeln!(w)?;
    writeln!(w, "3 # number of vertices per element")?;
    writeln!(w, "{} # number of elements", faces.len())?;
    writeln!(w, "# Elements")?;
    for f in faces {
        writeln!(w, "{} {} {}", f[0], f[1], f[2])?;
    }
    writeln!(w)?;
    writeln!(w, "0 # number of geometric entity indices")?;
    Ok(())
}
