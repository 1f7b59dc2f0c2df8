//! Small meshes made in code, and meshes read from `nodes.txt` and `faces.txt`.

use erythro_mesh::nalgebra::Point3;
use erythro_mesh::{MeshError, TriMesh};
use std::fmt;
use std::path::{Path, PathBuf};

/// The regular octahedron of radius `r` (m): vertices +-x, +-y, +-z (in that order) and
/// eight faces counter-clockwise seen from outside.
pub fn octahedron_parts(r: f64) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let p = vec![
        Point3::new(r, 0.0, 0.0),
        Point3::new(-r, 0.0, 0.0),
        Point3::new(0.0, r, 0.0),
        Point3::new(0.0, -r, 0.0),
        Point3::new(0.0, 0.0, r),
        Point3::new(0.0, 0.0, -r),
    ];
    let f = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (p, f)
}

/// [`octahedron_parts`] as a validated mesh. Panics when `r` is not positive and finite.
pub fn octahedron(r: f64) -> TriMesh {
    let (p, f) = octahedron_parts(r);
    TriMesh::new(p, f).unwrap_or_else(|e| panic!("octahedron of radius {r} m: {e}"))
}

/// Why a data file could not be read.
#[derive(Debug)]
pub enum DataError {
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A word is not a number of the expected kind.
    Parse {
        /// The file.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// The word.
        word: String,
    },
    /// A row has another number of columns than expected.
    Columns {
        /// The file.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// Columns expected.
        expected: usize,
        /// Columns found.
        got: usize,
    },
    /// The nodes and faces are not a valid closed mesh.
    Mesh {
        /// The directory of `nodes.txt` and `faces.txt`.
        dir: PathBuf,
        /// Why the mesh is invalid.
        source: MeshError,
    },
}

impl fmt::Display for DataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Self::Parse { path, line, word } => {
                write!(f, "{}:{line}: {word:?} is not a number", path.display())
            }
            Self::Columns {
                path,
                line,
                expected,
                got,
            } => write!(
                f,
                "{}:{line}: {got} columns, expected {expected}",
                path.display()
            ),
            Self::Mesh { dir, source } => write!(f, "{}: {source}", dir.display()),
        }
    }
}

impl std::error::Error for DataError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            Self::Mesh { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Rows of whitespace-separated words parsed as `T`, with their line numbers; blank lines
/// and lines starting with `#` are skipped.
fn parse_rows<T: std::str::FromStr>(path: &Path) -> Result<Vec<(usize, Vec<T>)>, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            let row = l
                .split_whitespace()
                .map(|w| {
                    w.parse().map_err(|_| DataError::Parse {
                        path: path.to_path_buf(),
                        line: i + 1,
                        word: w.to_owned(),
                    })
                })
                .collect::<Result<Vec<T>, _>>()?;
            Ok((i + 1, row))
        })
        .collect()
}

/// Rows of whitespace-separated numbers; blank lines and `#` lines are skipped.
pub fn read_rows(path: impl AsRef<Path>) -> Result<Vec<Vec<f64>>, DataError> {
    Ok(parse_rows(path.as_ref())?
        .into_iter()
        .map(|(_, r)| r)
        .collect())
}

/// Exactly three columns per row.
fn triples<T: std::str::FromStr + Copy>(path: &Path) -> Result<Vec<[T; 3]>, DataError> {
    parse_rows::<T>(path)?
        .into_iter()
        .map(|(line, r)| match r[..] {
            [a, b, c] => Ok([a, b, c]),
            _ => Err(DataError::Columns {
                path: path.to_path_buf(),
                line,
                expected: 3,
                got: r.len(),
            }),
        })
        .collect()
}

/// Points from rows of `x y z` (m).
pub fn read_points(path: impl AsRef<Path>) -> Result<Vec<Point3<f64>>, DataError> {
    Ok(triples::<f64>(path.as_ref())?
        .into_iter()
        .map(Point3::from)
        .collect())
}

/// Faces from rows of `i j k` (0-based vertex indices).
pub fn read_faces(path: impl AsRef<Path>) -> Result<Vec<[u32; 3]>, DataError> {
    triples::<u32>(path.as_ref())
}

/// The closed mesh of `dir/nodes.txt` (x y z per line, m) and `dir/faces.txt` (i j k per
/// line, 0-based, counter-clockwise from outside), validated by [`TriMesh::new`].
pub fn read_nodes_faces(dir: impl AsRef<Path>) -> Result<TriMesh, DataError> {
    let dir = dir.as_ref();
    let nodes = read_points(dir.join("nodes.txt"))?;
    let faces = read_faces(dir.join("faces.txt"))?;
    TriMesh::new(nodes, faces).map_err(|source| DataError::Mesh {
        dir: dir.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_octahedron_is_closed_and_outward() {
        let m = octahedron(2.0);
        assert!((m.volume() - 4.0 / 3.0 * 8.0).abs() < 1e-12);
    }

    #[test]
    fn nodes_and_faces_read_back_and_errors_name_the_line() {
        let dir = std::env::temp_dir().join(format!("erythro-testkit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (p, f) = octahedron_parts(1.5);
        let nodes: String = p
            .iter()
            .map(|q| format!("{:?} {:?} {:?}\n", q.x, q.y, q.z))
            .collect();
        let faces: String = f
            .iter()
            .map(|t| format!("{} {} {}\n", t[0], t[1], t[2]))
            .collect();
        std::fs::write(dir.join("nodes.txt"), format!("# header\n{nodes}\n")).unwrap();
        std::fs::write(dir.join("faces.txt"), &faces).unwrap();
        let m = read_nodes_faces(&dir).unwrap();
        assert_eq!((m.positions(), m.faces()), (&p[..], &f[..]));

        std::fs::write(dir.join("faces.txt"), format!("{faces}1 2\n")).unwrap();
        let e = read_nodes_faces(&dir).unwrap_err();
        assert!(
            matches!(
                e,
                DataError::Columns {
                    line: 9,
                    got: 2,
                    ..
                }
            ),
            "{e}"
        );
        std::fs::write(dir.join("faces.txt"), format!("0 1 x\n{faces}")).unwrap();
        let e = read_nodes_faces(&dir).unwrap_err().to_string();
        assert!(e.contains("faces.txt:1") && e.contains("\"x\""), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(matches!(
            read_rows(dir.join("nodes.txt")),
            Err(DataError::Io { .. })
        ));
    }
}
