//! Legacy VTK (`.vtk`): ASCII `UNSTRUCTURED_GRID` of triangles (cell type 5) with
//! `POINT_DATA` vectors and scalars, for ParaView. (An unstructured grid rather than
//! polydata, so that meshio reads it too.)
//!
//! Numbers are written with round-trip precision. Write only.

use crate::text::float;
use crate::{PointData, Surface};
use std::io::Write;

pub(crate) fn write(w: &mut dyn Write, s: &Surface, pd: &PointData) -> std::io::Result<()> {
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "erythro membrane mesh (SI units)")?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET UNSTRUCTURED_GRID")?;
    writeln!(w, "POINTS {} double", s.positions.len())?;
    for p in s.positions {
        writeln!(w, "{} {} {}", float(p.x), float(p.y), float(p.z))?;
    }
    writeln!(w, "CELLS {} {}", s.faces.len(), 4 * s.faces.len())?;
    for f in s.faces {
        writeln!(w, "3 {} {} {}", f[0], f[1], f[2])?;
    }
    writeln!(w, "CELL_TYPES {}", s.faces.len())?;
    for _ in s.faces {
        writeln!(w, "5")?;
    }
    if pd.is_empty() {
        return Ok(());
    }
    writeln!(w, "POINT_DATA {}", s.positions.len())?;
    for (name, values) in &pd.vectors {
        writeln!(w, "VECTORS {name} double")?;
        for v in values {
            writeln!(w, "{} {} {}", float(v.x), float(v.y), float(v.z))?;
        }
    }
    for (name, values) in &pd.scalars {
        writeln!(w, "SCALARS {name} double 1")?;
        writeln!(w, "LOOKUP_TABLE default")?;
        for v in values {
            writeln!(w, "{}", float(*v))?;
        }
    }
    Ok(())
}
