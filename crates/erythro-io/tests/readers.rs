//! Readers on files written by other programs: the variants each format allows, STL
//! welding, and errors that name file, line and what is wrong.

mod common;

use erythro_io::{IoError, ReadOptions, read_mesh, read_mesh_with};
use std::path::PathBuf;

/// Writes `text` to a file named `name` in a fresh directory; returns both.
fn file(name: &str, bytes: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    (dir, path)
}

/// The unit octahedron (erythro-testkit's) as plain arrays, to write in other tools' forms.
fn octa() -> ([[f64; 3]; 6], [[u32; 3]; 8]) {
    let (p, f) = erythro_testkit::octahedron_parts(1.0);
    let v = p.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>();
    (v.try_into().unwrap(), f.try_into().unwrap())
}

fn is_octahedron(mesh: &erythro_mesh::TriMesh) {
    assert_eq!((mesh.n_vertices(), mesh.n_faces()), (6, 8));
    assert!(
        (mesh.volume() - 4.0 / 3.0).abs() < 1e-6,
        "{}",
        mesh.volume()
    );
}

#[test]
fn obj_corner_forms_negative_indices_and_inward_faces() {
    let (octa_v, octa_f) = octa();
    let mut text = String::from("# a comment\nmtllib x.mtl\no octa\n");
    for v in octa_v {
        text += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    text += "vn 0 0 1\nvt 0 0\ng all\nusemtl red\n";
    // Faces given inward (reversed), in every corner form, some with negative indices.
    for (k, f) in octa_f.iter().enumerate() {
        let [a, b, c] = [f[0] + 1, f[2] + 1, f[1] + 1];
        text += &match k % 4 {
            0 => format!("f {a} {b} {c}\n"),
            1 => format!("f {a}/1 {b}/1 {c}/1\n"),
            2 => format!("f {a}//1 {b}//1 {c}//1\n"),
            _ => format!("f {} {} {}\n", a as i64 - 7, b as i64 - 7, c as i64 - 7),
        };
    }
    let (_d, path) = file("o.obj", text.as_bytes());
    let mesh = read_mesh(&path).unwrap();
    is_octahedron(&mesh); // re-oriented outward
    assert_eq!(mesh.faces()[0], octa_f[0]);
}

#[test]
fn off_counts_on_the_keyword_line_and_colours() {
    let (octa_v, octa_f) = octa();
    let mut text = String::from("OFF 6 8 12 # counts here\n");
    for v in octa_v {
        text += &format!("{} {} {}\n", v[0], v[1], v[2]);
    }
    for f in octa_f {
        text += &format!("3 {} {} {} 255 0 0\n", f[0], f[1], f[2]);
    }
    let (_d, path) = file("o.off", text.as_bytes());
    is_octahedron(&read_mesh(&path).unwrap());
}

#[test]
fn ply_float_coordinates_uint_lists_and_big_endian() {
    let (octa_v, octa_f) = octa();
    let mut text = String::from(
        "ply\nformat ascii 1.0\ncomment other tool\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 8\nproperty list uchar uint vertex_index\nend_header\n",
    );
    for v in octa_v {
        text += &format!("{} {} {} 7\n", v[0], v[1], v[2]);
    }
    for f in octa_f {
        text += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    let (_d, path) = file("a.ply", text.as_bytes());
    is_octahedron(&read_mesh(&path).unwrap());

    let mut bin = b"ply\nformat binary_big_endian 1.0\nelement vertex 6\nproperty double x\nproperty double y\nproperty double z\nelement face 8\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    for v in octa_v {
        for c in v {
            bin.extend_from_slice(&c.to_be_bytes());
        }
    }
    for f in octa_f {
        bin.push(3);
        for i in f {
            bin.extend_from_slice(&(i as i32).to_be_bytes());
        }
    }
    let (_d, path) = file("b.ply", &bin);
    is_octahedron(&read_mesh(&path).unwrap());
}

fn ascii_stl(corners: &[[f64; 3]]) -> String {
    let mut s = String::from("solid some tool\n");
    for t in corners.chunks(3) {
        s += "facet normal 0 0 0\nouter loop\n";
        for c in t {
            s += &format!("vertex {} {} {}\n", c[0], c[1], c[2]);
        }
        s += "endloop\nendfacet\n";
    }
    s + "endsolid some tool\n"
}

#[test]
fn stl_welds_exact_and_nearly_equal_corners() {
    let (octa_v, octa_f) = octa();
    let mut corners: Vec<[f64; 3]> = octa_f
        .iter()
        .flat_map(|f| f.map(|i| octa_v[i as usize]))
        .collect();
    let (_d, path) = file("exact.stl", ascii_stl(&corners).as_bytes());
    is_octahedron(&read_mesh(&path).unwrap());
    // Nudge one copy of vertex 0 by 1e-7 (relative to a diagonal of 2*sqrt(3)).
    corners[0][1] += 1e-7;
    let (_d, path) = file("near.stl", ascii_stl(&corners).as_bytes());
    let strict = ReadOptions::default().with_weld_tolerance(0.0);
    let err = read_mesh_with(&path, &strict).unwrap_err();
    assert!(matches!(err, IoError::Mesh { .. }), "{err}");
    let loose = ReadOptions::default().with_weld_tolerance(1e-6);
    is_octahedron(&read_mesh_with(&path, &loose).unwrap());
}

#[test]
fn errors_name_file_line_and_problem() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "q.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
            "q.obj:5: face has 4 vertices",
        ),
        (
            "z.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            "z.obj:4: face refers to vertex 0",
        ),
        (
            "n.obj",
            "v 0 0\n",
            "n.obj:1: vertex line has fewer than 3 coordinates",
        ),
        ("e.obj", "# nothing\n", "e.obj:1: OBJ file has no faces"),
        ("k.off", "COFF\n", "k.off:1: expected the keyword OFF"),
        (
            "i.off",
            "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n",
            "i.off:6: face refers to vertex 9",
        ),
        (
            "q.off",
            "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 2 3\n",
            "q.off:7: face has 4 vertices",
        ),
        (
            "x.off",
            "OFF\n3 1 0\n0 0 0\n1 x 0\n",
            "x.off:4: expected a coordinate, found \"x\"",
        ),
        (
            "q.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
            "q.ply: PLY face 0 has 4 vertices",
        ),
        ("u.stl", "", "u.stl: malformed STL"),
    ];
    for &(name, text, expected) in cases {
        let (_d, path) = file(name, text.as_bytes());
        let err = read_mesh(&path).unwrap_err().to_string();
        assert!(
            err.contains(expected),
            "{name}: expected {expected:?} in {err:?}"
        );
    }
    // Not UTF-8: the line of the first bad byte.
    let (_d, path) = file("bad.obj", b"v 0 0 0\nv \xff 0 0\n");
    let err = read_mesh(&path).unwrap_err().to_string();
    assert!(
        err.contains("bad.obj:2: the file is not valid UTF-8"),
        "{err}"
    );
    // A valid file whose mesh is not closed is reported as such.
    let (_d, path) = file("open.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let err = read_mesh(&path).unwrap_err();
    assert!(matches!(err, IoError::Mesh { .. }), "{err}");
    let open = read_mesh_with(&path, &ReadOptions::default().with_allow_open(true)).unwrap();
    assert_eq!(open.n_faces(), 1);
}
