//! VTK XML unstructured grid (`.vtu`): ASCII `DataArray`s of triangles (cell type 5) with
//! point data, for ParaView.
//!
//! Numbers are written with round-trip precision. Write only.

use crate::text::float;
use crate::{PointData, Surface};
use std::io::Write;

pub(crate) fn write(w: &mut dyn Write, s: &Surface, pd: &PointData) -> std::io::Result<()> {
    let (n_points, n_cells) = (s.positions.len(), s.faces.len());
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{n_points}" NumberOfCells="{n_cells}">"#
    )?;
    if !pd.is_empty() {
        let first_vector = pd.vectors.first().map(|(n, _)| n.as_str());
        let first_scalar = pd.scalars.first().map(|(n, _)| n.as_str());
        write!(w, "      <PointData")?;
        if let Some(n) = first_vector {
            write!(w, r#" Vectors="{n}""#)?;
        }
        if let Some(n) = first_scalar {
            write!(w, r#" Scalars="{n}""#)?;
        }
        writeln!(w, ">")?;
        for (name, values) in &pd.vectors {
            writeln!(
                w,
                r#"        <DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#
            )?;
            for v in values {
                writeln!(w, "          {} {} {}", float(v.x), float(v.y), float(v.z))?;
            }
            writeln!(w, "        </DataArray>")?;
        }
        for (name, values) in &pd.scalars {
            writeln!(
                w,
                r#"        <DataArray type="Float64" Name="{name}" format="ascii">"#
            )?;
            for v in values {
                writeln!(w, "          {}", float(*v))?;
            }
            writeln!(w, "        </DataArray>")?;
        }
        writeln!(w, "      </PointData>")?;
    }
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        r#"        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">"#
    )?;
    for p in s.positions {
        writeln!(w, "          {} {} {}", float(p.x), float(p.y), float(p.z))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int64" Name="connectivity" format="ascii">"#
    )?;
    for f in s.faces {
        writeln!(w, "          {} {} {}", f[0], f[1], f[2])?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int64" Name="offsets" format="ascii">"#
    )?;
    for c in 1..=n_cells {
        writeln!(w, "          {}", 3 * c)?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        r#"        <DataArray type="UInt8" Name="types" format="ascii">"#
    )?;
    for _ in 0..n_cells {
        writeln!(w, "          5")?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}
