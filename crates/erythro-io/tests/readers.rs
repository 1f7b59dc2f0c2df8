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

    let bin = octa_ply_binary(true);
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
            "q.ply:14: PLY face 0 has 4 vertices",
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

/// The octahedron as an ASCII PLY header (x, y, z as `float`) and body.
fn octa_ply_ascii() -> (String, String) {
    octa_ply_ascii_scaled(1.0)
}

/// [`octa_ply_ascii`] with the coordinates times `scale`.
fn octa_ply_ascii_scaled(scale: f64) -> (String, String) {
    let (octa_v, octa_f) = octa();
    let header = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\nelement face 8\nproperty list uchar int vertex_indices\nend_header\n";
    let mut body = String::new();
    for v in octa_v {
        body += &format!("{} {} {}\n", v[0] * scale, v[1] * scale, v[2] * scale);
    }
    for f in octa_f {
        body += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    (header.to_owned(), body)
}

/// The octahedron as a binary PLY (doubles, `uchar int` lists), big- or little-endian.
fn octa_ply_binary(big_endian: bool) -> Vec<u8> {
    let (octa_v, octa_f) = octa();
    let order = if big_endian { "big" } else { "little" };
    let mut bin = format!("ply\nformat binary_{order}_endian 1.0\nelement vertex 6\nproperty double x\nproperty double y\nproperty double z\nelement face 8\nproperty list uchar int vertex_indices\nend_header\n").into_bytes();
    let bytes8 = |c: f64| {
        if big_endian {
            c.to_be_bytes()
        } else {
            c.to_le_bytes()
        }
    };
    let bytes4 = |i: i32| {
        if big_endian {
            i.to_be_bytes()
        } else {
            i.to_le_bytes()
        }
    };
    for v in octa_v {
        for c in v {
            bin.extend_from_slice(&bytes8(c));
        }
    }
    for f in octa_f {
        bin.push(3);
        for i in f {
            bin.extend_from_slice(&bytes4(i as i32));
        }
    }
    bin
}

/// Asserts that `message` contains every one of `words`.
fn assert_has(message: &str, words: &[&str]) {
    for w in words {
        assert!(message.contains(w), "{w:?} not in {message:?}");
    }
}

/// The parser's internals a message must not show: Debug structs, "Error:" tabs, typos.
fn assert_clean(name: &str, message: &str) {
    for leak in [
        "Custom {",
        "kind:",
        "ParseError",
        "LineCol",
        "\tError",
        "\\t",
        "Couln't",
        "Error:",
        "InvalidInput",
    ] {
        assert!(!message.contains(leak), "{name}: {leak:?} in {message:?}");
    }
}

#[test]
fn ply_errors_are_clear_messages_with_the_file_line_and_element() {
    let (header, body) = octa_ply_ascii();
    let lines: Vec<&str> = body.lines().collect();
    let with_line = |k: usize, line: &str| {
        let mut b: Vec<&str> = lines.clone();
        b[k] = line;
        format!("{header}{}\n", b.join("\n"))
    };
    // (name, text, words the message must contain)
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "word.ply",
            with_line(2, "0 one 0"),
            vec![
                "word.ply:12:",
                "vertex 2",
                "property \"y\"",
                "\"one\"",
                "float",
            ],
        ),
        (
            "short.ply",
            with_line(1, "0 0"),
            vec!["short.ply:11:", "vertex 1", "ends before property \"z\""],
        ),
        (
            "long.ply",
            with_line(7, "3 0 1 2 9"),
            vec!["long.ply:17:", "face 1", "5 values on the line", "take 4"],
        ),
        (
            "index.ply",
            with_line(6, "3 0 1 200"),
            vec!["index.ply:16:", "face 0", "200", "6 vertices"],
        ),
        (
            "count.ply",
            with_line(6, "300 0 1 2"),
            vec![
                "count.ply:16:",
                "face 0",
                "count of list",
                "\"300\"",
                "uchar",
            ],
        ),
        (
            "early.ply",
            format!("{header}{}\n", lines[..10].join("\n")),
            vec!["early.ply:", "ends early", "face 4", "8"],
        ),
        (
            "extra.ply",
            format!("{header}{body}3 0 1 2\n"),
            vec![
                "extra.ply:24:",
                "more data than the header announces",
                "6 vertex, 8 face",
            ],
        ),
        (
            "magic.ply",
            format!("plx\n{}{body}", &header[4..]),
            vec!["magic.ply:1:", "not a PLY file", "\"plx\""],
        ),
        (
            "format.ply",
            header.replace("ascii 1.0", "binary_middle_endian 1.0") + &body,
            vec!["format.ply:2:", "binary_middle_endian"],
        ),
        (
            "type.ply",
            header.replace("property float y", "property real y") + &body,
            vec!["type.ply:5:", "unknown property type \"real\""],
        ),
        (
            "element.ply",
            header.replace("element face 8", "element face eight") + &body,
            vec!["element.ply:7:", "\"eight\"", "whole number"],
        ),
        (
            "noend.ply",
            header.replace("end_header\n", ""),
            vec!["noend.ply:", "no end_header"],
        ),
        (
            "orphan.ply",
            header.replace("element vertex 6\n", "") + &body,
            vec!["orphan.ply:3:", "before any element"],
        ),
        (
            "quad.ply",
            with_line(6, "4 0 1 2 3"),
            vec!["quad.ply:16:", "PLY face 0 has 4 vertices"],
        ),
    ];
    for (name, text, words) in &cases {
        let (_d, path) = file(name, text.as_bytes());
        let message = read_mesh(&path).unwrap_err().to_string();
        assert_has(&message, words);
        assert_clean(name, &message);
    }
    // Binary: the element and the byte where the file ends.
    let bin = octa_ply_binary(false);
    let header_len = bin.len() - 6 * 24 - 8 * 13;
    let cut = &bin[..header_len + 6 * 24 + 2 * 13 + 5];
    let (_d, path) = file("cut.ply", cut);
    let message = read_mesh(&path).unwrap_err().to_string();
    assert_has(
        &message,
        &[
            "cut.ply: malformed PLY",
            "ends early",
            "face 2 of 8",
            "item",
        ],
    );
    assert_clean("cut.ply", &message);
    let mut long = bin.clone();
    long.extend_from_slice(&[1, 2, 3]);
    let (_d, path) = file("long.ply", &long);
    let message = read_mesh(&path).unwrap_err().to_string();
    assert!(
        message.contains("3 bytes after the last element"),
        "{message}"
    );
    let mut negative = bin.clone();
    negative[header_len + 6 * 24] = 0xff;
    let negative = String::from_utf8_lossy(&negative)
        .replace("list uchar int", "list char int")
        .into_bytes();
    let (_d, path) = file("negative.ply", &negative);
    let message = read_mesh(&path).unwrap_err().to_string();
    assert_clean("negative.ply", &message);
    // Binary data that is not PLY at all.
    let (_d, path) = file("noise.ply", &[0x89, b'P', b'N', b'G', 0, 1, 2, 3]);
    let message = read_mesh(&path).unwrap_err().to_string();
    assert!(
        message.contains("noise.ply:1: malformed PLY: not a PLY file"),
        "{message}"
    );
    // And the well-formed files still read.
    is_octahedron(&read_mesh(&file("good.ply", &bin).1).unwrap());
    let (header, body) = octa_ply_ascii();
    is_octahedron(&read_mesh(&file("good.ply", (header + &body).as_bytes()).1).unwrap());
}

#[test]
fn the_list_of_readable_formats_names_no_write_only_format() {
    for name in ["cell.xyz", "cell"] {
        let (_d, path) = file(name, b"anything");
        let message = read_mesh(&path).unwrap_err().to_string();
        assert!(
            message.contains("ply, stl, obj, off or mphtxt"),
            "{message}"
        );
        for write_only in ["vtk", "vtu", "dat"] {
            assert!(!message.contains(write_only), "{write_only} in {message}");
        }
    }
    for (name, format) in [("c.vtk", "VTK"), ("c.vtu", "VTU"), ("c.dat", "Tecplot")] {
        let (_d, path) = file(name, b"anything");
        let message = read_mesh(&path).unwrap_err().to_string();
        assert!(
            message.contains(&format!("writes {format} files but does not read them"))
                && message.contains("it reads PLY, STL, OBJ, OFF and COMSOL .mphtxt"),
            "{message}"
        );
    }
    // Writing still knows every format.
    let err = erythro_io::Format::from_path(std::path::Path::new("c.xyz")).unwrap_err();
    assert!(err.to_string().contains("vtk, vtu, dat or mphtxt"), "{err}");
}

#[test]
fn a_mesh_in_micrometres_read_as_metres_is_refused() {
    use erythro_io::LengthUnit;
    // The octahedron is 2 units across: 2 m read as metres, 2 um read as micrometres.
    let (header, body) = octa_ply_ascii();
    let (_d, path) = file("cell_um.ply", (header + &body).as_bytes());
    let err = read_mesh_with(&path, &ReadOptions::for_cell(None)).unwrap_err();
    assert!(matches!(err, IoError::ImplausibleSize { .. }), "{err}");
    let message = err.to_string();
    assert_has(
        &message,
        &[
            "cell_um.ply",
            "2.000e0 m across",
            "read it with --unit um",
            "--unit m",
        ],
    );
    let um = read_mesh_with(&path, &ReadOptions::for_cell(Some(LengthUnit::Micrometre))).unwrap();
    assert!((erythro_io::largest_extent(um.positions()) - 2e-6).abs() < 1e-18);
    // An explicit unit m accepts the size on purpose; the library default checks nothing.
    read_mesh_with(&path, &ReadOptions::for_cell(Some(LengthUnit::Metre))).unwrap();
    read_mesh(&path).unwrap();
    // Too small: nanometre coordinates read as metres (no unit of erythro's fits).
    let (header, tiny) = octa_ply_ascii_scaled(1e-9);
    let (_d, path) = file("tiny.ply", (header + &tiny).as_bytes());
    let message = read_mesh_with(&path, &ReadOptions::for_cell(None))
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("2.000e-9 m across") && !message.contains("--unit um"),
        "{message}"
    );
    // The unit suggested is one that brings the size into range, micrometres first.
    for (scale, suggested) in [(4e-3, "--unit mm"), (0.25, "--unit um")] {
        let (header, body) = octa_ply_ascii_scaled(scale);
        let (_d, path) = file("scaled.ply", (header + &body).as_bytes());
        let message = read_mesh_with(&path, &ReadOptions::for_cell(None))
            .unwrap_err()
            .to_string();
        assert!(message.contains(suggested), "{scale}: {message}");
    }
}

#[test]
fn stl_errors_name_the_line_or_triangle_in_words() {
    let (octa_v, octa_f) = octa();
    let corners: Vec<[f64; 3]> = octa_f
        .iter()
        .flat_map(|f| f.map(|i| octa_v[i as usize]))
        .collect();
    let text = ascii_stl(&corners);
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "cut.stl",
            text.as_bytes()[..text.find("endfacet").unwrap()].to_vec(),
            vec![
                "cut.stl:7:",
                "malformed STL: facet 0",
                "the file ends early: expected \"endfacet\"",
            ],
        ),
        (
            "word.stl",
            text.replacen("vertex 1 0 0", "vertex 1 zero 0", 1)
                .into_bytes(),
            vec![
                "word.stl:4:",
                "facet 0",
                "corner 0's y is \"zero\", not a number",
            ],
        ),
        (
            "keyword.stl",
            text.replacen("endloop", "end loop", 1).into_bytes(),
            vec!["keyword.stl:7:", "expected \"endloop\", found \"end\""],
        ),
        (
            "empty.stl",
            Vec::new(),
            vec!["malformed STL: the file is empty"],
        ),
        (
            "short.stl",
            b"\x00\x01\x02".to_vec(),
            vec!["3 bytes, too short for a binary STL"],
        ),
    ];
    let mut binary = vec![0u8; 80];
    binary.extend_from_slice(&9u32.to_le_bytes());
    binary.extend_from_slice(&[0u8; 50 * 8]);
    let mut cases = cases;
    cases.push((
        "count.stl",
        binary,
        vec![
            "announces 9 triangles (534 bytes)",
            "484 bytes",
            "ends in triangle 8",
        ],
    ));
    for (name, bytes, words) in &cases {
        let (_d, path) = file(name, bytes);
        let message = read_mesh(&path).unwrap_err().to_string();
        assert_has(&message, words);
        assert_clean(name, &message);
        for internal in ["f32", "failed to fill whole buffer", "[\""] {
            assert!(
                !message.contains(internal),
                "{name}: {internal:?} in {message}"
            );
        }
    }
    is_octahedron(&read_mesh(&file("good.stl", text.as_bytes()).1).unwrap());
}
