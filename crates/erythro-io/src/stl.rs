//! STL (`.stl`): binary or ASCII, single precision (f32) by the format. stl_io writes the
//! binary form; reading is erythro's own, so that errors name the line or triangle.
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
    let corners = if is_ascii(bytes) {
        read_ascii(path, bytes)?
    } else {
        read_binary(path, bytes)?
    };
    if corners.is_empty() {
        return Err(error(path, 0, "STL file holds no triangles"));
    }
    let (positions, index) = weld(&corners, weld_tolerance);
    let faces = index.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok((positions, faces))
}

/// Bytes of a binary STL's header and triangle count, and of each triangle.
const BINARY_HEADER: usize = 84;
const BINARY_TRIANGLE: usize = 50;

/// `true` for ASCII STL: the text starts with `solid`, and the bytes are not exactly a
/// binary STL of the size its count announces (some binary files start with `solid` too).
fn is_ascii(bytes: &[u8]) -> bool {
    let starts_solid = bytes.trim_ascii_start().starts_with(b"solid");
    starts_solid && binary_size(bytes) != Some(bytes.len())
}

/// The size a binary STL announces: header, count and 50 bytes per triangle.
fn binary_size(bytes: &[u8]) -> Option<usize> {
    let count = bytes.get(80..BINARY_HEADER)?;
    let n = u32::from_le_bytes(count.try_into().ok()?) as usize;
    n.checked_mul(BINARY_TRIANGLE)?.checked_add(BINARY_HEADER)
}

/// The corners of a binary STL: an 80-byte header, a little-endian `u32` count, then per
/// triangle a normal and three corners (12 `f32`) and a 2-byte attribute.
fn read_binary(path: &Path, bytes: &[u8]) -> Result<Vec<Point3<f64>>, IoError> {
    let bad = |message: String| error(path, 0, format!("malformed STL: {message}"));
    if bytes.is_empty() {
        return Err(bad("the file is empty".into()));
    }
    let Some(size) = binary_size(bytes) else {
        return Err(bad(format!(
            "{} bytes, too short for a binary STL (an 80-byte header and a 4-byte triangle count) and not ASCII STL (which starts with \"solid\")",
            bytes.len()
        )));
    };
    let n = (size - BINARY_HEADER) / BINARY_TRIANGLE;
    if bytes.len() < size {
        return Err(bad(format!(
            "the header announces {n} triangles ({size} bytes), but the file has {} bytes: the file ends in triangle {}",
            bytes.len(),
            (bytes.len() - BINARY_HEADER) / BINARY_TRIANGLE
        )));
    }
    let mut corners = Vec::with_capacity(3 * n);
    for t in bytes[BINARY_HEADER..size].chunks_exact(BINARY_TRIANGLE) {
        // Skip the normal (12 bytes); the corners follow.
        for c in t[12..48].chunks_exact(12) {
            let f = |k: usize| {
                let b: [u8; 4] = c[4 * k..4 * k + 4].try_into().unwrap_or_default();
                f64::from(f32::from_le_bytes(b))
            };
            corners.push(Point3::new(f(0), f(1), f(2)));
        }
    }
    Ok(corners)
}

/// The corners of an ASCII STL: `solid NAME`, then per triangle `facet normal NX NY NZ`,
/// `outer loop`, three `vertex X Y Z`, `endloop`, `endfacet`, and `endsolid` at the end.
/// Keywords in any case; numbers are read as the `f32` the format stores.
fn read_ascii(path: &Path, bytes: &[u8]) -> Result<Vec<Point3<f64>>, IoError> {
    let text = crate::text::utf8(path, bytes)?;
    // The first line that is not blank is `solid NAME` (checked by `is_ascii`); the name
    // is the rest of it.
    let tokens = text
        .lines()
        .enumerate()
        .skip_while(|(_, l)| l.trim().is_empty())
        .skip(1)
        .flat_map(|(l, line)| line.split_whitespace().map(move |t| (l + 1, t)));
    let mut t = AsciiTokens {
        tokens: Box::new(tokens),
        path,
        last_line: text.lines().count().max(1),
        facet: 0,
    };
    let mut corners = Vec::new();
    loop {
        match t.tokens.next() {
            Some((_, w)) if w.eq_ignore_ascii_case("endsolid") => break,
            Some((_, w)) if w.eq_ignore_ascii_case("facet") => {}
            Some((line, w)) => {
                return Err(t.error(
                    line,
                    format!("expected \"facet\" or \"endsolid\", found {w:?}"),
                ));
            }
            None => return Err(t.ends_early("\"facet\" or \"endsolid\"")),
        }
        t.word("normal")?;
        for c in ["x", "y", "z"] {
            t.number(&format!("the normal's {c}"))?;
        }
        t.word("outer")?;
        t.word("loop")?;
        for k in 0..3 {
            t.word("vertex")?;
            let mut p = [0.0; 3];
            for (c, name) in p.iter_mut().zip(["x", "y", "z"]) {
                *c = t.number(&format!("corner {k}'s {name}"))?;
            }
            corners.push(Point3::from(p));
        }
        t.word("endloop")?;
        t.word("endfacet")?;
        t.facet += 1;
    }
    Ok(corners)
}

/// The tokens of an ASCII STL with their lines, and the facet being read, for messages.
struct AsciiTokens<'a> {
    tokens: Box<dyn Iterator<Item = (usize, &'a str)> + 'a>,
    path: &'a Path,
    last_line: usize,
    facet: usize,
}

impl AsciiTokens<'_> {
    fn error(&self, line: usize, message: String) -> IoError {
        error(
            self.path,
            line,
            format!("malformed STL: facet {}: {message}", self.facet),
        )
    }

    fn ends_early(&self, wanted: &str) -> IoError {
        self.error(
            self.last_line,
            format!("the file ends early: expected {wanted}"),
        )
    }

    /// The keyword `want` (any case).
    fn word(&mut self, want: &str) -> Result<(), IoError> {
        match self.tokens.next() {
            Some((_, w)) if w.eq_ignore_ascii_case(want) => Ok(()),
            Some((line, w)) => Err(self.error(line, format!("expected {want:?}, found {w:?}"))),
            None => Err(self.ends_early(&format!("{want:?}"))),
        }
    }

    /// A number, `what` naming it.
    fn number(&mut self, what: &str) -> Result<f64, IoError> {
        let (line, w) = self.tokens.next().ok_or_else(|| self.ends_early(what))?;
        w.parse::<f32>()
            .map(f64::from)
            .map_err(|_| self.error(line, format!("{what} is {w:?}, not a number")))
    }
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
