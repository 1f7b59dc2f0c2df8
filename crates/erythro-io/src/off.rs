//! Object File Format (`.off`): the `OFF` keyword, counts, vertices, then `3 a b c` faces
//! (0-based), written with round-trip precision.
//!
//! Reading accepts `#` comments, the counts on the keyword's line or the next, and tokens
//! spread over lines in any way; faces must be triangles (per-face colours are ignored).

use crate::text::{error, float, number, utf8};
use crate::{IoError, RawMesh, Surface};
use erythro_mesh::nalgebra::Point3;
use std::io::Write;
use std::path::Path;

pub(crate) fn write(w: &mut dyn Write, s: &Surface) -> std::io::Result<()> {
    writeln!(w, "OFF")?;
    writeln!(w, "# written by erythro")?;
    writeln!(w, "{} {} 0", s.positions.len(), s.faces.len())?;
    for p in s.positions {
        writeln!(w, "{} {} {}", float(p.x), float(p.y), float(p.z))?;
    }
    for f in s.faces {
        writeln!(w, "3 {} {} {}", f[0], f[1], f[2])?;
    }
    Ok(())
}

pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<RawMesh, IoError> {
    let text = utf8(path, bytes)?;
    // Tokens with their 1-based line, comments removed.
    let lines: Vec<(usize, Vec<&str>)> = text
        .lines()
        .enumerate()
        .map(|(l, raw)| {
            let content = raw.split('#').next().unwrap_or("");
            (l + 1, content.split_whitespace().collect::<Vec<_>>())
        })
        .filter(|(_, t)| !t.is_empty())
        .collect();
    let last_line = text.lines().count();
    let mut tokens = lines
        .iter()
        .flat_map(|(l, t)| t.iter().map(move |t| (*l, *t)));
    let mut next = |what: &str| {
        tokens
            .next()
            .ok_or_else(|| error(path, last_line, format!("file ends early: expected {what}")))
    };
    let (line, keyword) = next("the OFF keyword")?;
    if keyword != "OFF" {
        return Err(error(
            path,
            line,
            format!(
                "expected the keyword OFF, found {keyword:?} (COFF, NOFF and 4OFF are not supported)"
            ),
        ));
    }
    let (l, t) = next("the number of vertices")?;
    let n_vertices: usize = number(path, l, t, "the number of vertices")?;
    let (l, t) = next("the number of faces")?;
    let n_faces: usize = number(path, l, t, "the number of faces")?;
    let (l, t) = next("the number of edges")?;
    let _n_edges: usize = number(path, l, t, "the number of edges")?;
    let mut positions = Vec::with_capacity(n_vertices.min(1 << 24));
    for v in 0..n_vertices {
        let mut c = [0.0f64; 3];
        for x in &mut c {
            let (l, t) = next(&format!("a coordinate of vertex {v}"))?;
            *x = number(path, l, t, "a coordinate")?;
        }
        positions.push(Point3::from(c));
    }
    // Faces are line-based (a line may carry a colour after the indices).
    let face_lines = lines
        .iter()
        .skip_while(|(l, _)| *l <= face_start_line(&lines, n_vertices))
        .take(n_faces)
        .collect::<Vec<_>>();
    if face_lines.len() < n_faces {
        return Err(error(
            path,
            last_line,
            format!(
                "file ends early: the header announces {n_faces} faces, found {}",
                face_lines.len()
            ),
        ));
    }
    let mut faces = Vec::with_capacity(n_faces);
    for (l, t) in face_lines {
        let k: usize = number(path, *l, t[0], "the number of face vertices")?;
        if k != 3 {
            return Err(error(
                path,
                *l,
                format!("face has {k} vertices; only triangles are supported"),
            ));
        }
        if t.len() < 4 {
            return Err(error(path, *l, "face line has fewer than 3 indices"));
        }
        let mut tri = [0u32; 3];
        for (o, s) in tri.iter_mut().zip(&t[1..4]) {
            let i: u32 = number(path, *l, s, "a vertex index")?;
            if i as usize >= n_vertices {
                return Err(error(
                    path,
                    *l,
                    format!("face refers to vertex {i}, but there are {n_vertices} vertices"),
                ));
            }
            *o = i;
        }
        faces.push(tri);
    }
    Ok((positions, faces))
}

/// The line holding the last vertex coordinate (faces start after it).
fn face_start_line(lines: &[(usize, Vec<&str>)], n_vertices: usize) -> usize {
    // 1 keyword + 3 counts + 3 per vertex tokens precede the faces.
    let mut remaining = 4 + 3 * n_vertices;
    for (l, t) in lines {
        if t.len() >= remaining {
            return *l;
        }
        remaining -= t.len();
    }
    usize::MAX
}
