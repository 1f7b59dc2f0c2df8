//! STL (`.stl`) through stl_io: binary or ASCII, single precision (f32) by the format.
//!
//! STL stores a soup of triangles, each with its own three corners, so reading welds
//! coincident corners back into shared vertices: exactly equal ones always, and ones closer
//! than a tolerance relative to the bounding-box diagonal.

use crate::text::error;
use crate::{Encoding, IoError, RawMesh, Surface};
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::io::Write;
use std::path::Path;

pub(crate) fn write(w: &mut dyn Write, s: &Surface, encoding: Encoding) -> std::io::Result<()> {
    let triangles: Vec<stl_io::Triangle> = s
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| s.positions[i as usize]);
            let n = (b - a).cross(&(c - a));
            let n = n / n.norm();
            let v = |p: Point3<f64>| stl_io::Vector::new([p.x as f32, p.y as f32, p.z as f32]);
            stl_io::Triangle {
                normal: stl_io::Vector::new([n.x as f32, n.y as f32, n.z as f32]),
                vertices: [v(a), v(b), v(c)],
            }
        })
        .collect();
    match encoding {
        Encoding::Binary => stl_io::write_stl(&mut &mut *w, triangles.iter()),
        Encoding::Ascii => {
            // stl_io writes binary only; ASCII STL is a few lines per facet. f32 Display is
            // the shortest text that reads back to the same f32.
            writeln!(w, "solid erythro")?;
            for t in &triangles {
                let [nx, ny, nz] = t.normal.0;
                writeln!(w, "  facet normal {nx:e} {ny:e} {nz:e}")?;
                writeln!(w, "    outer loop")?;
                for v in &t.vertices {
                    let [x, y, z] = v.0;
                    writeln!(w, "      vertex {x:e} {y:e} {z:e}")?;
                }
                writeln!(w, "    endloop")?;
                writeln!(w, "  endfacet")?;
            }
            writeln!(w, "endsolid erythro")
        }
    }
}

pub(crate) fn read(path: &Path, bytes: &[u8], weld_tolerance: f64) -> Result<RawMesh, IoError> {
    let mut cursor = std::io::Cursor::new(bytes);
    let reader = stl_io::create_stl_reader(&mut cursor)
        .map_err(|e| error(path, 0, format!("malformed STL: {e}")))?;
    let mut corners: Vec<Point3<f64>> = Vec::new();
    for (i, t) in reader.enumerate() {
        let t = t.map_err(|e| error(path, 0, format!("malformed STL at triangle {i}: {e}")))?;
        for v in t.vertices {
            corners.push(Point3::new(v[0].into(), v[1].into(), v[2].into()));
        }
    }
    if corners.is_empty() {
        return Err(error(path, 0, "STL file holds no triangles"));
    }
    let (positions, index) = weld(&corners, weld_tolerance);
    let faces = index.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok((positions, faces))
}

/// Merges points closer than `tolerance` times the bounding-box diagonal (exact duplicates
/// always). Returns the merged points, in order of first appearance, and each input point's
/// index into them.
pub(crate) fn weld(points: &[Point3<f64>], tolerance: f64) -> (Vec<Point3<f64>>, Vec<u32>) {
    let (mut lo, mut hi) = (points[0].coords, points[0].coords);
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let tol = tolerance.max(0.0) * (hi - lo).norm();
    // Sort by x, then sweep: only points within tol in x can merge. Each point joins the
    // representative (earliest point of its cluster) of the first earlier point in reach.
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x).then(a.cmp(&b)));
    let mut rep: Vec<usize> = (0..points.len()).collect();
    for (s, &a) in order.iter().enumerate() {
        for &b in order[..s].iter().rev() {
            if points[a].x - points[b].x > tol {
                break;
            }
            let d: Vector3<f64> = points[a] - points[b];
            if d.norm() <= tol || points[a] == points[b] {
                let r = rep[b];
                if r < rep[a] {
                    rep[a] = r;
                }
            }
        }
    }
    let mut new_index = vec![u32::MAX; points.len()];
    let mut merged = Vec::new();
    let mut index = Vec::with_capacity(points.len());
    for &r in &rep {
        if new_index[r] == u32::MAX {
            new_index[r] = merged.len() as u32;
            merged.push(points[r]);
        }
        index.push(new_index[r]);
    }
    (merged, index)
}
