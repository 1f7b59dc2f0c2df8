//! Mesh and result file formats for erythro: PLY, STL, OBJ, OFF, VTK, Tecplot and COMSOL.
//!
//! The format follows the file extension (see [`Format`]). Every write is atomic: the file is
//! written to a temporary file in the same directory, then renamed over the target, so an
//! interrupted or failed run never leaves a half-written file. Every read returns a validated
//! [`TriMesh`] whose coordinates are in metres.
//!
//! ```
//! use erythro_io::{read_mesh, write_mesh};
//! use erythro_mesh::{TriMesh, nalgebra::Point3};
//! let r = 3.27e-6; // m
//! let p = vec![
//!     Point3::new(r, 0.0, 0.0), Point3::new(-r, 0.0, 0.0),
//!     Point3::new(0.0, r, 0.0), Point3::new(0.0, -r, 0.0),
//!     Point3::new(0.0, 0.0, r), Point3::new(0.0, 0.0, -r),
//! ];
//! let f = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let mesh = TriMesh::new(p, f)?;
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("octahedron.ply");
//! write_mesh(&path, &mesh)?;
//! assert_eq!(read_mesh(&path)?, mesh); // binary PLY is bit-exact
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod atomic;
pub mod comsol;
mod error;
pub mod obj;
pub mod off;
pub mod plot;
pub mod ply;
pub mod stl;
pub mod tecplot;
mod text;
pub mod vtk;
pub mod vtu;

pub use error::IoError;
pub use erythro_mesh::comsol::LengthUnit;

use erythro_mesh::nalgebra::{Point3, Vector3};
use erythro_mesh::{MeshOptions, TriMesh};
use std::path::Path;

/// A mesh file format, chosen by the file extension (case-insensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Stanford PLY (`.ply`), ASCII or binary little-endian; read and write.
    Ply,
    /// STL (`.stl`), binary or ASCII; read (welding duplicated vertices) and write.
    Stl,
    /// Wavefront OBJ (`.obj`); read and write.
    Obj,
    /// Object File Format (`.off`); read and write.
    Off,
    /// Legacy VTK polydata (`.vtk`, ASCII) with point data; write only.
    Vtk,
    /// VTK XML unstructured grid (`.vtu`, ASCII) with point data; write only.
    Vtu,
    /// Tecplot ASCII (`.dat`, FETRIANGLE zone) with point data; write only.
    Tecplot,
    /// COMSOL text mesh (`.mphtxt`); read and write.
    Comsol,
}

impl Format {
    /// Every format, in a fixed order.
    pub const ALL: [Format; 8] = [
        Format::Ply,
        Format::Stl,
        Format::Obj,
        Format::Off,
        Format::Vtk,
        Format::Vtu,
        Format::Tecplot,
        Format::Comsol,
    ];

    /// The names of the formats erythro reads, for messages.
    pub const READABLE_NAMES: &'static str = "PLY, STL, OBJ, OFF and COMSOL .mphtxt";

    /// The format named by `path`'s extension, to write (or to name).
    pub fn from_path(path: &Path) -> Result<Self, IoError> {
        Self::by_extension(path, "ply, stl, obj, off, vtk, vtu, dat or mphtxt")
    }

    /// The format named by `path`'s extension, to read: an unknown extension's error lists
    /// only the readable formats, and a write-only format (VTK, VTU, Tecplot) is refused.
    pub fn readable_from_path(path: &Path) -> Result<Self, IoError> {
        let format = Self::by_extension(path, "ply, stl, obj, off or mphtxt")?;
        if !format.can_read() {
            return Err(IoError::WriteOnly {
                path: path.to_owned(),
                format,
            });
        }
        Ok(format)
    }

    fn by_extension(path: &Path, expected: &'static str) -> Result<Self, IoError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        Ok(match ext.as_str() {
            "ply" => Self::Ply,
            "stl" => Self::Stl,
            "obj" => Self::Obj,
            "off" => Self::Off,
            "vtk" => Self::Vtk,
            "vtu" => Self::Vtu,
            "dat" | "plt" | "tec" => Self::Tecplot,
            "mphtxt" => Self::Comsol,
            _ => {
                return Err(IoError::UnsupportedFormat {
                    path: path.to_owned(),
                    extension: ext,
                    expected,
                });
            }
        })
    }

    /// The usual file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Ply => "ply",
            Self::Stl => "stl",
            Self::Obj => "obj",
            Self::Off => "off",
            Self::Vtk => "vtk",
            Self::Vtu => "vtu",
            Self::Tecplot => "dat",
            Self::Comsol => "mphtxt",
        }
    }

    /// The format's name for a person: `PLY`, `VTK`, `Tecplot`, `COMSOL`, ...
    pub fn name(self) -> &'static str {
        match self {
            Self::Ply => "PLY",
            Self::Stl => "STL",
            Self::Obj => "OBJ",
            Self::Off => "OFF",
            Self::Vtk => "VTK",
            Self::Vtu => "VTU",
            Self::Tecplot => "Tecplot",
            Self::Comsol => "COMSOL",
        }
    }

    /// `true` when erythro can read this format back into a mesh.
    pub fn can_read(self) -> bool {
        matches!(
            self,
            Self::Ply | Self::Stl | Self::Obj | Self::Off | Self::Comsol
        )
    }
}

/// How numbers are stored, for the formats that have both forms (PLY and STL).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Binary little-endian: compact, and bit-exact for PLY's doubles. The default.
    #[default]
    Binary,
    /// Text, written with round-trip precision (shortest digits that read back exactly).
    Ascii,
}

/// Per-vertex data written alongside the geometry (VTK, VTU, Tecplot, PLY).
///
/// Formats that cannot carry point data (STL, OBJ, OFF, COMSOL) write the geometry only.
/// Names must be non-empty and free of whitespace; each array has one entry per vertex.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointData {
    /// Named scalar fields, e.g. `("force_bending", |f_b|)` (units as the caller documents,
    /// forces in N).
    pub scalars: Vec<(String, Vec<f64>)>,
    /// Named 3-vector fields, e.g. `("force", F)` (forces in N). PLY stores them as
    /// `name_x`, `name_y`, `name_z` properties.
    pub vectors: Vec<(String, Vec<Vector3<f64>>)>,
}

impl PointData {
    /// Adds a scalar field (checked when written).
    pub fn with_scalar(mut self, name: impl Into<String>, values: Vec<f64>) -> Self {
        self.scalars.push((name.into(), values));
        self
    }

    /// Adds a 3-vector field (checked when written).
    pub fn with_vector(mut self, name: impl Into<String>, values: Vec<Vector3<f64>>) -> Self {
        self.vectors.push((name.into(), values));
        self
    }

    /// `true` when there are no fields.
    pub fn is_empty(&self) -> bool {
        self.scalars.is_empty() && self.vectors.is_empty()
    }

    fn check(&self, path: &Path, n_vertices: usize) -> Result<(), IoError> {
        let names = self
            .scalars
            .iter()
            .map(|(n, v)| (n, v.len()))
            .chain(self.vectors.iter().map(|(n, v)| (n, v.len())));
        let mut seen = std::collections::HashSet::new();
        for (name, len) in names {
            if name.is_empty() || name.chars().any(|c| c.is_whitespace() || c == '"') {
                return Err(IoError::PointDataName {
                    path: path.to_owned(),
                    name: name.clone(),
                });
            }
            if !seen.insert(name.as_str()) {
                return Err(IoError::PointDataName {
                    path: path.to_owned(),
                    name: format!("{name} (given twice)"),
                });
            }
            if len != n_vertices {
                return Err(IoError::PointDataLength {
                    path: path.to_owned(),
                    name: name.clone(),
                    len,
                    n_vertices,
                });
            }
        }
        Ok(())
    }
}

/// Options for [`write_mesh_with`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WriteOptions {
    /// Binary or ASCII, for PLY and STL (the other formats are text). Default binary.
    pub encoding: Encoding,
    /// Per-vertex data; default none.
    pub point_data: PointData,
    /// The length unit the coordinates are written in. Default metres (SI); other units
    /// scale the coordinates, which rounds, so only metres round-trip bit-exactly.
    pub unit: LengthUnit,
}

impl WriteOptions {
    /// Sets the encoding.
    pub fn with_encoding(mut self, encoding: Encoding) -> Self {
        self.encoding = encoding;
        self
    }

    /// Sets the point data.
    pub fn with_point_data(mut self, point_data: PointData) -> Self {
        self.point_data = point_data;
        self
    }

    /// Sets the length unit of the written coordinates.
    pub fn with_unit(mut self, unit: LengthUnit) -> Self {
        self.unit = unit;
        self
    }
}

/// Bounds on the size of a mesh: the largest extent of its bounding box (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtentRange {
    /// Smallest accepted extent (m).
    pub min: f64,
    /// Largest accepted extent (m).
    pub max: f64,
}

impl ExtentRange {
    /// A cell, from a 100 nm vesicle to a 1 mm giant cell: 1e-7 m to 1e-3 m (a red blood
    /// cell is about 8e-6 m across). The same mesh in micrometres read as metres is 1e6
    /// times too large, and falls outside.
    pub const CELL: Self = Self {
        min: 1e-7,
        max: 1e-3,
    };

    /// `true` when `extent` (m) lies within the range (bounds included).
    pub fn contains(&self, extent: f64) -> bool {
        (self.min..=self.max).contains(&extent)
    }
}

/// Options for [`read_mesh_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// The length unit of the file's coordinates, converted to metres on reading (COMSOL
    /// writes model units, often micrometres). Default metres.
    pub unit: LengthUnit,
    /// COMSOL only: import only the `tri` elements of these geometric entity (boundary)
    /// indices, as written in the file. Default `None`: every `tri` element.
    pub entities: Option<Vec<i64>>,
    /// COMSOL only: import only the `tri` elements of the geometric entities on the outside
    /// of the volume mesh (see
    /// [`erythro_mesh::comsol::MeshObject::exterior_tri_entities`]), dropping interior
    /// boundaries between domains. Combined with [`ReadOptions::entities`], both must hold.
    /// Default `false`.
    pub exterior: bool,
    /// How the mesh is validated. Default: [`MeshOptions::default`] with
    /// `repair_orientation = true`, so triangles are re-oriented consistently and outward
    /// and the surface must be closed; set `allow_open` to accept an open surface.
    pub mesh: MeshOptions,
    /// STL only: vertices of the triangle soup closer than this fraction of the bounding-box
    /// diagonal are welded into one. Dimensionless, default `1e-9`; `0` welds only exact
    /// duplicates.
    pub weld_tolerance: f64,
    /// Refuse a mesh whose largest bounding-box extent (m, after the unit conversion) lies
    /// outside this range ([`IoError::ImplausibleSize`]). Default `None`: any size; see
    /// [`ReadOptions::for_cell`].
    pub extent: Option<ExtentRange>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            unit: LengthUnit::Metre,
            entities: None,
            exterior: false,
            mesh: MeshOptions::default().with_repair_orientation(true),
            weld_tolerance: 1e-9,
            extent: None,
        }
    }
}

impl ReadOptions {
    /// The options for reading a cell's mesh whose unit a user may or may not have given,
    /// the one rule every command and scene shares: a unit given is taken as meant (so an
    /// explicit `m` accepts any size on purpose); without one the coordinates are read as
    /// metres and a mesh outside [`ExtentRange::CELL`] is refused, which catches a file in
    /// micrometres read as metres.
    pub fn for_cell(unit: Option<LengthUnit>) -> Self {
        let options = Self::default();
        match unit {
            Some(unit) => options.with_unit(unit),
            None => options.with_extent(Some(ExtentRange::CELL)),
        }
    }

    /// Sets the accepted size range (see [`ReadOptions::extent`]).
    pub fn with_extent(mut self, extent: Option<ExtentRange>) -> Self {
        self.extent = extent;
        self
    }

    /// Sets the length unit of the file's coordinates.
    pub fn with_unit(mut self, unit: LengthUnit) -> Self {
        self.unit = unit;
        self
    }

    /// Selects COMSOL geometric entities (see [`ReadOptions::entities`]).
    pub fn with_entities(mut self, entities: Vec<i64>) -> Self {
        self.entities = Some(entities);
        self
    }

    /// Accepts open surfaces (see [`MeshOptions::allow_open`]).
    pub fn with_allow_open(mut self, allow: bool) -> Self {
        self.mesh.allow_open = allow;
        self
    }

    /// Imports only the outer COMSOL boundaries (see [`ReadOptions::exterior`]).
    pub fn with_exterior(mut self, exterior: bool) -> Self {
        self.exterior = exterior;
        self
    }

    /// Sets the mesh validation options.
    pub fn with_mesh_options(mut self, mesh: MeshOptions) -> Self {
        self.mesh = mesh;
        self
    }

    /// Sets the STL weld tolerance (see [`ReadOptions::weld_tolerance`]).
    pub fn with_weld_tolerance(mut self, tolerance: f64) -> Self {
        self.weld_tolerance = tolerance;
        self
    }
}

/// Writes `mesh` to `path` in the format named by the extension, with default
/// [`WriteOptions`] (binary PLY/STL, metres, no point data). Atomic.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<(), IoError> {
    write_mesh_with(path, mesh, &WriteOptions::default())
}

/// Writes `mesh` to `path` in the format named by the extension. Atomic: on any error no
/// file is left at `path` (an existing file there is left untouched).
pub fn write_mesh_with(path: &Path, mesh: &TriMesh, options: &WriteOptions) -> Result<(), IoError> {
    let format = Format::from_path(path)?;
    options.point_data.check(path, mesh.n_vertices())?;
    let scaled: Vec<Point3<f64>>;
    let positions = if options.unit == LengthUnit::Metre {
        mesh.positions()
    } else {
        scaled = mesh
            .positions()
            .iter()
            .map(|p| p.map(|c| options.unit.from_metres(c)))
            .collect();
        &scaled
    };
    let surface = Surface {
        positions,
        faces: mesh.faces(),
    };
    atomic::write(path, |w| match format {
        Format::Ply => ply::write(w, &surface, options),
        Format::Stl => stl::write(w, &surface, options.encoding),
        Format::Obj => obj::write(w, &surface),
        Format::Off => off::write(w, &surface),
        Format::Vtk => vtk::write(w, &surface, &options.point_data),
        Format::Vtu => vtu::write(w, &surface, &options.point_data),
        Format::Tecplot => tecplot::write(w, &surface, &options.point_data),
        Format::Comsol => comsol::write(w, &surface),
    })
}

/// Reads a mesh from `path` in the format named by the extension, with default
/// [`ReadOptions`] (metres, closed surface, orientation repaired).
pub fn read_mesh(path: &Path) -> Result<TriMesh, IoError> {
    read_mesh_with(path, &ReadOptions::default())
}

/// Reads a mesh from `path` in the format named by the extension.
pub fn read_mesh_with(path: &Path, options: &ReadOptions) -> Result<TriMesh, IoError> {
    let mesh = read_unchecked(path, options)?;
    if let Some(range) = options.extent {
        let extent = largest_extent(mesh.positions());
        if !range.contains(extent) {
            return Err(IoError::ImplausibleSize {
                path: path.to_owned(),
                extent,
                unit: options.unit,
                range,
            });
        }
    }
    Ok(mesh)
}

/// The largest extent of the bounding box of `positions` (0 for none).
pub fn largest_extent(positions: &[Point3<f64>]) -> f64 {
    let Some(first) = positions.first() else {
        return 0.0;
    };
    let (lo, hi) = positions
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    (hi - lo).max()
}

/// [`read_mesh_with`] without the size check.
fn read_unchecked(path: &Path, options: &ReadOptions) -> Result<TriMesh, IoError> {
    let format = Format::readable_from_path(path)?;
    if format != Format::Comsol && (options.entities.is_some() || options.exterior) {
        // Ignoring them would silently import something other than what was asked for.
        return Err(IoError::InvalidOption {
            path: path.to_owned(),
            message: "geometric entity selection (entities, exterior) applies to COMSOL .mphtxt files only".into(),
        });
    }
    let bytes = std::fs::read(path).map_err(|error| IoError::Io {
        path: path.to_owned(),
        error,
    })?;
    if format == Format::Comsol {
        return comsol::read(path, &bytes, options);
    }
    let (mut positions, faces) = match format {
        Format::Ply => ply::read(path, &bytes)?,
        Format::Stl => stl::read(path, &bytes, options.weld_tolerance)?,
        Format::Obj => obj::read(path, &bytes)?,
        Format::Off => off::read(path, &bytes)?,
        Format::Vtk | Format::Vtu | Format::Tecplot | Format::Comsol => {
            return Err(IoError::WriteOnly {
                path: path.to_owned(),
                format,
            });
        }
    };
    if options.unit != LengthUnit::Metre {
        for p in &mut positions {
            *p = p.map(|c| options.unit.to_metres(c));
        }
    }
    TriMesh::with_options(positions, faces, &options.mesh).map_err(|error| IoError::Mesh {
        path: path.to_owned(),
        error,
    })
}

/// A borrowed surface in the units it is written in.
pub(crate) struct Surface<'a> {
    pub positions: &'a [Point3<f64>],
    pub faces: &'a [[u32; 3]],
}

/// What a format reader returns before validation: positions in file units and faces.
pub(crate) type RawMesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);
