//! Wavefront OBJ (`.obj`): `v x y z` and `f a b c` lines (1-based), written with round-trip
//! precision.
//!
//! Reading takes `v` and `f` lines; face corners may be `i`, `i/t`, `i//n` or `i/t/n`, and
//! negative (relative) indices are resolved. Texture, normal, group and material lines are
//! ignored. Faces must be triangles.

use crate::text::{error, float, number, utf8};
use crate::{IoError, RawMesh, Surface};
use erythro_mesh::nalgebra::Point3;
use std::io::Write;
use std::path::Path;

pub(crate) fn write(w: &mut dyn Write, s: &Surface) -> std::io::Result<()> {
    writeln!(w, "# written by erythro")?;
    writeln!(
        w,
        "# {} vertices, {} faces",
        s.positions.len(),
        s.faces.len()
    )?;
    for p in s.positions {
        writeln!(w, "v {} {} {}", float(p.x), float(p.y), float(p.z))?;
    }
    for f in s.faces {
        writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1)?;
    }
    Ok(())
}

pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<RawMesh, IoError> {
    let text = utf8(path, bytes)?;
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for (l, raw) in text.lines().enumerate() {
        let line = l + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut tokens = content.split_whitespace();
        match tokens.next() {
            Some("v") => {
                let mut c = [0.0f64; 3];
                for x in &mut c {
                    let t = tokens.next().ok_or_else(|| {
                        error(path, line, "vertex line has fewer than 3 coordinates")
                    })?;
                    *x = number(path, line, t, "a coordinate")?;
                }
                positions.push(Point3::from(c));
            }
            Some("f") => {
                let corners: Vec<&str> = tokens.collect();
                if corners.len() != 3 {
                    return Err(error(
                        path,
                        line,
                        format!(
                            "face has {} vertices; only triangles are supported",
                            corners.len()
                        ),
                    ));
                }
                let mut tri = [0u32; 3];
                for (t, c) in tri.iter_mut().zip(corners) {
                    let index_token = c.split('/').next().unwrap_or("");
                    let i: i64 = number(path, line, index_token, "a vertex index")?;
                    let n = positions.len() as i64;
                    let resolved = if i > 0 { i - 1 } else { n + i };
                    if i == 0 || resolved < 0 || resolved >= n {
                        return Err(error(
                            path,
                            line,
                            format!(
                                "face refers to vertex {i}, but {n} vertices are defined so far"
                            ),
                        ));
                    }
                    *t = resolved as u32;
                }
                faces.push(tri);
            }
            _ => {}
        }
    }
    if faces.is_empty() {
        return Err(error(path, text.lines().count(), "OBJ file has no faces"));
    }
    Ok((positions, faces))
}
