//! COMSOL `.mphtxt` reader and writer: every real fixture, hand-written files for the
//! other layouts (versions 1, 2, 8, CRLF, selections) and every error.

use erythro_mesh::comsol::{
    ComsolError, LengthUnit, SurfaceOptions, parse, read_surface, write_surface,
};
use erythro_mesh::{MeshError, MeshOptions, TriMesh};

/// A fixture of `../shared/fixtures/comsol`; `None` (skipped, or a failure under CI) when
/// that directory is absent.
fn fixture(name: &str) -> Option<String> {
    let dir = erythro_testkit::require_data(erythro_testkit::shared_path("fixtures/comsol"))?;
    Some(std::fs::read_to_string(dir.join(name)).expect("fixture is readable"))
}

/// (type name, vertices per element, elements) of each block of the only Mesh object.
fn blocks(text: &str) -> Vec<(String, usize, usize)> {
    let file = parse(text).unwrap();
    assert_eq!(file.meshes.len(), 1);
    file.meshes[0]
        .blocks
        .iter()
        .map(|b| {
            (
                b.type_name.clone(),
                b.n_vertices_per_element,
                b.n_elements(),
            )
        })
        .collect()
}

fn owned(v: &[(&str, usize, usize)]) -> Vec<(String, usize, usize)> {
    v.iter().map(|&(t, n, e)| (t.to_owned(), n, e)).collect()
}

fn open() -> SurfaceOptions {
    SurfaceOptions {
        mesh: MeshOptions::default()
            .with_repair_orientation(true)
            .with_allow_open(true),
        ..SurfaceOptions::default()
    }
}

#[test]
fn intro_example_every_element_type() {
    let Some(text) = fixture("dealii_mesh_example_intro.mphtxt") else {
        return;
    };
    let file = parse(&text).unwrap();
    assert_eq!(file.meshes[0].n_vertices(), 12);
    assert_eq!(
        blocks(&text),
        owned(&[
            ("tet", 4, 5),
            ("prism", 6, 2),
            ("vtx", 1, 10),
            ("edg", 2, 19),
            ("tri", 3, 13),
            ("quad", 4, 5)
        ])
    );
    // The tri block mixes outer and interior boundaries: three faces share edge (4, 5).
    let err = file.surface(&open()).unwrap_err();
    assert!(
        matches!(
            err,
            ComsolError::Mesh {
                error: MeshError::NonManifoldEdge { n_faces: 3, .. },
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn complete_geom_info_example() {
    let Some(text) = fixture("mesh_example_with_complete_geom_info.mphtxt") else {
        return;
    };
    assert_eq!(
        blocks(&text),
        owned(&[
            ("tet", 4, 5),
            ("prism", 6, 2),
            ("vtx", 1, 12),
            ("edg", 2, 20),
            ("tri", 3, 14),
            ("quad", 4, 4)
        ])
    );
    // Its triangles are two separate patches (the prisms' ends are tri, their sides quad).
    let err = read_surface(&text, &open()).unwrap_err();
    assert!(
        matches!(
            err,
            ComsolError::Mesh {
                error: MeshError::Disconnected {
                    n_components: 2,
                    ..
                },
                ..
            }
        ),
        "{err}"
    );
    // Boundaries 0-5 are the closed surface of the tetrahedral block (a unit cube).
    let cube = read_surface(
        &text,
        &SurfaceOptions {
            entities: Some(vec![0, 1, 2, 3, 4, 5]),
            ..SurfaceOptions::default()
        },
    )
    .unwrap();
    assert_eq!((cube.n_vertices(), cube.n_faces()), (8, 12));
    assert!((cube.volume() - 1.0).abs() < 1e-12);
    assert!((cube.area() - 6.0).abs() < 1e-12);
}

#[test]
fn busbar_with_selections() {
    let Some(text) = fixture("dealii_busbar_with_selections.mphtxt") else {
        return;
    };
    let file = parse(&text).unwrap();
    assert_eq!(file.meshes[0].n_vertices(), 232);
    assert_eq!(
        blocks(&text),
        owned(&[
            ("vtx", 1, 52),
            ("edg", 2, 177),
            ("tri", 3, 510),
            ("tet", 4, 638)
        ])
    );
    let sel: Vec<(&str, i64, &[i64])> = file
        .selections
        .iter()
        .map(|s| (s.label.as_str(), s.dimension, s.entities.as_slice()))
        .collect();
    assert_eq!(
        sel,
        vec![
            ("Ti Bolts", 3, &[2, 3, 4, 5, 6, 7][..]),
            ("Copper Piece", 3, &[1][..]),
            ("Single Bolt", 3, &[2, 3][..]),
        ]
    );
    assert!(file.unread.is_empty());
    // All 510 triangles include the bolt/copper interfaces: non-manifold.
    assert!(matches!(
        file.surface(&SurfaceOptions::default()),
        Err(ComsolError::Mesh {
            error: MeshError::NonManifoldEdge { .. },
            ..
        })
    ));
    let exterior = file.meshes[0].exterior_tri_entities().unwrap();
    let outer = file
        .surface(&SurfaceOptions {
            entities: Some(exterior),
            ..SurfaceOptions::default()
        })
        .unwrap();
    assert_eq!((outer.n_vertices(), outer.n_faces()), (221, 438));
    assert!(outer.volume() > 0.0);
}

#[test]
fn triangles_3d_is_open() {
    let Some(text) = fixture("dealii_triangles_3d.mphtxt") else {
        return;
    };
    let file = parse(&text).unwrap();
    assert_eq!(file.meshes[0].n_vertices(), 8277);
    assert_eq!(blocks(&text), owned(&[("tri", 3, 16308)]));
    assert!(file.meshes[0].blocks[0].entities.is_empty());
    let err = file.surface(&SurfaceOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            ComsolError::Mesh {
                error: MeshError::OpenSurface {
                    n_boundary_edges: 244,
                    ..
                },
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("open"), "{err}");
    let surface = file.surface(&open()).unwrap();
    assert_eq!((surface.n_vertices(), surface.n_faces()), (8277, 16308));
    assert_eq!(surface.topology().boundary_edges().len(), 244);
}

#[test]
fn mesh_1_volume_mesh_outer_surface() {
    let Some(text) = fixture("mesh_1.mphtxt") else {
        return;
    };
    let file = parse(&text).unwrap();
    let mesh = &file.meshes[0];
    assert_eq!(mesh.n_vertices(), 1204);
    assert_eq!(
        blocks(&text),
        owned(&[
            ("vtx", 1, 18),
            ("edg", 2, 149),
            ("tri", 3, 1123),
            ("tet", 4, 5484)
        ])
    );
    // The tri block holds interior boundaries too, so as a whole it is non-manifold.
    let err = file.surface(&SurfaceOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            ComsolError::Mesh {
                error: MeshError::NonManifoldEdge { n_faces: 4, .. },
                ..
            }
        ),
        "{err}"
    );
    // Boundaries 5, 6, 7 and 11 lie between two tetrahedra; the rest is the outer surface.
    let exterior = mesh.exterior_tri_entities().unwrap();
    assert_eq!(
        exterior,
        vec![1, 2, 3, 4, 8, 9, 10, 12, 13, 14, 15, 16, 100]
    );
    let outer = file
        .surface(&SurfaceOptions {
            entities: Some(exterior),
            ..SurfaceOptions::default()
        })
        .unwrap();
    assert_eq!((outer.n_vertices(), outer.n_faces()), (521, 1038));
    assert!(outer.is_closed() && outer.volume() > 0.0);
    // The outer surface encloses the tetrahedra: their volumes add up to its volume.
    let c = &mesh.coordinates;
    let p = |i: u32| {
        let i = 3 * i as usize;
        erythro_mesh::nalgebra::Vector3::new(c[i], c[i + 1], c[i + 2])
    };
    let tets = mesh.blocks.iter().find(|b| b.type_name == "tet").unwrap();
    let v_tets: f64 = tets
        .elements
        .chunks_exact(4)
        .map(|t| {
            ((p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0]))))
                .dot(&(p(t[3]) - p(t[0])))
                .abs()
                / 6.0
        })
        .sum();
    assert!(
        (outer.volume() - v_tets).abs() < 1e-9 * v_tets,
        "{} {v_tets}",
        outer.volume()
    );
}

#[test]
fn volume_only_files_have_no_surface() {
    for name in [
        "mesh_example_with_domain_geom_info_1_7.mphtxt",
        "mesh_example_without_domain_geom_info.mphtxt",
    ] {
        let Some(text) = fixture(name) else {
            return;
        };
        assert_eq!(
            blocks(&text),
            owned(&[("tet", 4, 5), ("prism", 6, 2)]),
            "{name}"
        );
        let err = read_surface(&text, &SurfaceOptions::default()).unwrap_err();
        assert!(
            matches!(err, ComsolError::NoTriangles { .. }),
            "{name}: {err}"
        );
        assert!(err.to_string().contains("5 tet, 2 prism"), "{err}");
    }
}

// ---------------------------------------------------------------------------------------
// Hand-written files
// ---------------------------------------------------------------------------------------

const TET_COORDS: &str = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
/// The four faces of the unit tetrahedron, 1-based, deliberately mixed orientation.
const TET_TRIS: &str = "1 2 3\n1 2 4\n2 3 4\n1 4 3\n";

fn header(n_objects: usize) -> String {
    let mut s = String::from("# Created by hand\n0 1\n");
    s += &format!("{n_objects} # number of tags\n");
    for i in 0..n_objects {
        s += &format!("4 tag{i}\n");
    }
    s += &format!("{n_objects} # number of types\n");
    for _ in 0..n_objects {
        s += "3 obj\n";
    }
    s
}

fn version_4(body_after_coords: &str) -> String {
    format!(
        "{}0 0 1\n4 Mesh # class\n4 # version\n3 # sdim\n4 # number of mesh vertices\n1 # lowest mesh vertex index\n{TET_COORDS}{body_after_coords}",
        header(1)
    )
}

fn check_unit_tet(mesh: &TriMesh, scale: f64) {
    assert_eq!((mesh.n_vertices(), mesh.n_faces()), (4, 4));
    assert!((mesh.volume() - scale.powi(3) / 6.0).abs() < 1e-12 * scale.powi(3));
}

#[test]
fn version_4_lowest_index_and_orientation_repair() {
    let text = version_4(&format!(
        "2 # types\n3 vtx\n1\n2\n1\n4\n2\n0 0\n3 tri\n3\n4\n{TET_TRIS}4\n0 1 2 3\n"
    ));
    let mesh = read_surface(&text, &SurfaceOptions::default()).unwrap();
    check_unit_tet(&mesh, 1.0);
    // Without repair the mixed orientation is refused.
    let strict = SurfaceOptions {
        mesh: MeshOptions::default(),
        ..SurfaceOptions::default()
    };
    assert!(matches!(
        read_surface(&text, &strict),
        Err(ComsolError::Mesh {
            error: MeshError::InconsistentOrientation { .. },
            ..
        })
    ));
}

#[test]
fn version_2_and_1_with_parameter_and_up_down_blocks() {
    for version in [2, 1] {
        let text = format!(
            "{}0 0 1\n4 Mesh\n{version}\n3\n5 # number of mesh points\n0 # lowest\n{TET_COORDS}9 9 9\n\
             2 # number of element types\n\
             3 edg\n2\n1\n0 4\n1 # parameter values per element\n2 # number of parameters\n0.25 0.75\n1\n7\n0 # up/down\n\
             3 tri\n3\n4\n0 1 2\n0 1 3\n1 2 3\n0 3 2\n\
             3 # parameter values per element\n3 # number of parameters\n0.1 0.2 0.3\n\
             4 # domains\n0\n1\n2\n3\n\
             2 # up/down pairs\n0 1\n1 0\n",
            header(1)
        );
        let file = parse(&text).unwrap();
        assert_eq!(file.meshes[0].version, version);
        assert_eq!(file.meshes[0].blocks[1].entities, vec![0, 1, 2, 3]);
        // Vertex 4 is used only by the edge: dropped from the surface.
        check_unit_tet(&file.surface(&SurfaceOptions::default()).unwrap(), 1.0);
    }
}

#[test]
fn version_8_without_geometric_model() {
    let text = format!(
        "{}0 0 1\n4 Mesh # class\n8 # version\n3 # sdim\n\n# Include geometric model\n0\n\n# Mesh data\n\
         4 # number of mesh vertices\n{TET_COORDS}1 # number of element types\n3 tri\n3\n4\n0 1 2\n0 1 3\n1 2 3\n0 3 2\n0\n",
        header(1)
    );
    let mesh = read_surface(
        &text,
        &SurfaceOptions {
            unit: LengthUnit::Micrometre,
            ..SurfaceOptions::default()
        },
    )
    .unwrap();
    check_unit_tet(&mesh, 1e-6);
    let with_model = text.replace(
        "# Include geometric model\n0",
        "# Include geometric model\n1",
    );
    let err = parse(&with_model).unwrap_err();
    assert!(
        matches!(err, ComsolError::Unsupported { line: 13, .. }),
        "{err}"
    );
}

#[test]
fn crlf_trailing_spaces_and_comments() {
    let text = version_4(&format!(
        "1 # types\n3 tri # type name\n3 # nep\n4 # ne\n# Elements\n{TET_TRIS}4\n5\n5\n5\n5\n"
    ))
    .replace('\n', " \r\n");
    let mesh = read_surface(&text, &SurfaceOptions::default()).unwrap();
    check_unit_tet(&mesh, 1.0);
    // Units: millimetres.
    let mm = read_surface(
        &text,
        &SurfaceOptions {
            unit: LengthUnit::Millimetre,
            ..SurfaceOptions::default()
        },
    )
    .unwrap();
    check_unit_tet(&mm, 1e-3);
}

#[test]
fn selections_are_skipped_and_entities_selected() {
    // Two disjoint tetrahedra on boundaries 3 and 8, then a Selection with a spaced label.
    let mut text = format!(
        "{}0 0 1\n4 Mesh\n4\n3\n8\n0\n{TET_COORDS}5 5 5\n6 5 5\n5 6 5\n5 5 6\n1\n3 tri\n3\n8\n",
        header(2)
    );
    for (o, e) in [(0, 3), (4, 8)] {
        for t in [[0, 1, 2], [0, 1, 3], [1, 2, 3], [0, 3, 2]] {
            text += &format!("{} {} {}\n", t[0] + o, t[1] + o, t[2] + o);
        }
        let _ = e;
    }
    text += "8\n3\n3\n3\n3\n8\n8\n8\n8\n";
    text += "0 0 1\n9 Selection\n0\n13 Two # words #\n4 tag0\n2\n1\n8\n";
    let file = parse(&text).unwrap();
    assert_eq!(file.selections[0].label, "Two # words #");
    assert_eq!(file.selections[0].entities, vec![8]);
    assert!(matches!(
        file.surface(&SurfaceOptions::default()),
        Err(ComsolError::Mesh {
            error: MeshError::Disconnected { .. },
            ..
        })
    ));
    let second = file
        .surface(&SurfaceOptions {
            entities: Some(vec![8]),
            ..SurfaceOptions::default()
        })
        .unwrap();
    check_unit_tet(&second, 1.0);
    assert_eq!(second.positions()[0].x, 5.0);
    let none = file
        .surface(&SurfaceOptions {
            entities: Some(vec![42]),
            ..SurfaceOptions::default()
        })
        .unwrap_err();
    assert!(none.to_string().contains("[3, 8]"), "{none}");
}

#[test]
fn quadratic_and_unknown_types_are_skipped_by_their_vertex_count() {
    let text = version_4(
        "4\n4 tet2\n10\n1\n1 2 3 4 1 2 3 4 1 2\n1\n1\n\
         5 prism\n6\n0\n0\n\
         7 newtype\n5\n2\n1 2 3 4 1 2 3 4 1 2\n0\n\
         3 tri\n3\n4\n1 2 3\n1 2 4\n2 3 4\n1 4 3\n0\n",
    );
    let b = blocks(&text);
    assert_eq!(
        b,
        owned(&[
            ("tet2", 10, 1),
            ("prism", 6, 0),
            ("newtype", 5, 2),
            ("tri", 3, 4)
        ])
    );
    check_unit_tet(
        &read_surface(&text, &SurfaceOptions::default()).unwrap(),
        1.0,
    );
}

#[test]
fn writer_round_trips_bit_exactly() {
    let text = version_4(&format!("1\n3 tri\n3\n4\n{TET_TRIS}0\n"));
    let scale = 3.27e-6 / 3.0; // not a power of two: every digit matters
    let mesh = read_surface(&text, &SurfaceOptions::default()).unwrap();
    let mesh = mesh
        .with_positions(mesh.positions().iter().map(|p| p * scale).collect())
        .unwrap();
    let mut out = Vec::new();
    write_surface(&mut out, &mesh, LengthUnit::Metre).unwrap();
    let back = read_surface(
        std::str::from_utf8(&out).unwrap(),
        &SurfaceOptions::default(),
    )
    .unwrap();
    assert_eq!(back, mesh);
    // In micrometres the coordinates are about 1.09 and read back to within rounding.
    let mut out = Vec::new();
    write_surface(&mut out, &mesh, LengthUnit::Micrometre).unwrap();
    let s = std::str::from_utf8(&out).unwrap();
    assert!(s.contains("\n1.0") && !s.contains("e-7"), "{s}");
    let opts = SurfaceOptions {
        unit: LengthUnit::Micrometre,
        ..SurfaceOptions::default()
    };
    let back = read_surface(s, &opts).unwrap();
    for (a, b) in mesh.positions().iter().zip(back.positions()) {
        assert!((a - b).norm() < 1e-15 * scale);
    }
}

// ---------------------------------------------------------------------------------------
// Errors: each names the line (and token)
// ---------------------------------------------------------------------------------------

fn err(text: &str) -> ComsolError {
    read_surface(text, &SurfaceOptions::default()).unwrap_err()
}

#[test]
fn error_truncated() {
    let full = version_4(&format!("1\n3 tri\n3\n4\n{TET_TRIS}0\n"));
    let cut = &full[..full.len() - 8];
    let e = err(cut);
    assert!(matches!(e, ComsolError::Truncated { .. }), "{e}");
    assert_eq!(e.line(), cut.lines().count());
    assert!(e.to_string().contains("ends early"), "{e}");
}

#[test]
fn error_unknown_versions() {
    let e = err("0 2\n");
    assert!(
        matches!(
            e,
            ComsolError::UnknownFileVersion {
                line: 1,
                major: 0,
                minor: 2
            }
        ),
        "{e}"
    );
    let text = version_4("").replace("4 # version", "5 # version");
    let e = err(&text);
    assert!(
        matches!(
            e,
            ComsolError::UnknownMeshVersion {
                version: 5,
                line: 9
            }
        ),
        "{e}"
    );
}

#[test]
fn error_count_mismatch() {
    let e = err(&version_4(&format!(
        "1\n3 tri\n3\n4\n{TET_TRIS}3\n0\n0\n0\n"
    )));
    assert!(
        matches!(e, ComsolError::CountMismatch { found: 3, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("geometric entity indices"), "{e}");
    let e = err(&version_4(&format!("1\n3 tri\n-3\n4\n{TET_TRIS}0\n")));
    assert!(
        matches!(e, ComsolError::CountMismatch { found: -3, .. }),
        "{e}"
    );
    let e = err(&version_4("1\n3 tri\n4\n1\n1 2 3 4\n0\n"));
    assert!(e.to_string().contains("vertices per tri element"), "{e}");
}

#[test]
fn error_index_out_of_range() {
    // Lowest index 1, so 0 is out of range; the third triangle is on line 23.
    let e = err(&version_4(
        "1\n3 tri\n3\n4\n1 2 3\n1 2 4\n2 3 0\n1 4 3\n0\n",
    ));
    assert!(
        matches!(
            e,
            ComsolError::IndexOutOfRange {
                index: 0,
                lowest: 1,
                n_vertices: 4,
                line: 23,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn error_non_numeric_token() {
    let text = version_4("").replace("1 0 0\n0 1 0", "1 zero 0\n0 1 0");
    let e = err(&text);
    match &e {
        ComsolError::NotANumber { line, token, .. } => {
            assert_eq!((*line, token.as_str()), (14, "zero"));
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("\"zero\""), "{e}");
}

#[test]
fn error_no_tri_block() {
    let e = err(&version_4("1\n3 tet\n4\n1\n1 2 3 4\n0\n"));
    assert!(matches!(e, ComsolError::NoTriangles { .. }), "{e}");
    assert!(e.to_string().contains("1 tet"), "{e}");
    let e = err(&format!("{}0 0 1\n8 Geometry\n", header(1)));
    assert!(matches!(e, ComsolError::NoMesh { .. }), "{e}");
}

#[test]
fn error_record_header_selection_version_and_two_meshes() {
    let text = version_4(&format!("1\n3 tri\n3\n4\n{TET_TRIS}0\n"))
        .replace("0 0 1\n4 Mesh", "0 1 1\n4 Mesh");
    let e = err(&text);
    assert!(
        matches!(
            e,
            ComsolError::BadRecordHeader {
                line: 7,
                record: 0,
                ..
            }
        ),
        "{e}"
    );
    let one = format!("0 0 1\n4 Mesh\n4\n3\n4\n1\n{TET_COORDS}1\n3 tri\n3\n4\n{TET_TRIS}0\n");
    let two = format!("{}{one}{one}", header(2));
    let e = err(&two);
    assert!(matches!(e, ComsolError::Unsupported { .. }), "{e}");
    assert!(e.to_string().contains("2 Mesh objects"), "{e}");
    let sel = format!("{}{one}0 0 1\n9 Selection\n3\n1 a\n", header(2));
    let e = err(&sel);
    assert!(e.to_string().contains("Selection object version 3"), "{e}");
}

// ---------------------------------------------------------------------------------------
// Regression: a version 1/2 parameter count read as rows or as values
// ---------------------------------------------------------------------------------------

/// A Mesh version 2 file of `mesh`'s triangles whose `tri` block has a parameter block of
/// 3 values per element: `count` as written, then `values` parameter values (non-integers,
/// so a misread block cannot pass for the entity count), one entity index per element.
fn version_2_with_parameters(mesh: &TriMesh, count: usize, values: usize) -> String {
    let mut s = format!(
        "{}0 0 1\n4 Mesh # class\n2 # version\n3 # sdim\n{} # number of mesh points\n0 # lowest mesh point index\n",
        header(1),
        mesh.n_vertices()
    );
    for p in mesh.positions() {
        s += &format!("{:e} {:e} {:e}\n", p.x, p.y, p.z);
    }
    s += "1 # number of element types\n3 tri # type name\n3 # number of nodes per element\n";
    s += &format!("{} # number of elements\n", mesh.n_faces());
    for f in mesh.faces() {
        s += &format!("{} {} {}\n", f[0], f[1], f[2]);
    }
    s += &format!("3 # number of parameter values per element\n{count} # number of parameters\n");
    for k in 0..values {
        s += &format!("{}.5{}", k % 7, if k % 3 == 2 { "\n" } else { " " });
    }
    s += &format!("\n{} # number of domains\n", mesh.n_faces());
    for _ in 0..mesh.n_faces() {
        s += "1\n";
    }
    s + "0 # number of up/down pairs\n"
}

#[test]
fn comsol_version_2_parameter_count_is_read_as_rows_or_as_values() {
    // 500 nodes make 996 triangles: the issue's `3` values per element, `996` parameters,
    // then 996 rows of 3 values, which the old reader took for 996 values in all.
    let sphere = erythro_mesh::generate::uniform_sphere(500, 1.0).unwrap();
    assert_eq!(sphere.n_faces(), 996);
    let as_rows = version_2_with_parameters(&sphere, 996, 3 * 996);
    let mesh = read_surface(&as_rows, &SurfaceOptions::default()).unwrap();
    assert_eq!((mesh.n_vertices(), mesh.n_faces()), (500, 996));
    let file = parse(&as_rows).unwrap();
    assert_eq!(file.meshes[0].blocks[0].entities, vec![1; 996]);
    // The same block with the count as the number of values in all.
    let as_values = version_2_with_parameters(&sphere, 3 * 996, 3 * 996);
    assert_eq!(
        read_surface(&as_values, &SurfaceOptions::default()).unwrap(),
        mesh
    );
    // A count as values that is not a multiple of the rows.
    let tet = read_surface(
        &version_4(&format!("1\n3 tri\n3\n4\n{TET_TRIS}0\n")),
        &SurfaceOptions::default(),
    )
    .unwrap();
    let short = version_2_with_parameters(&tet, 5, 5);
    assert_eq!(
        read_surface(&short, &SurfaceOptions::default())
            .unwrap()
            .n_faces(),
        4
    );
    // Neither reading fits: both outcomes are named, with the line of the count.
    let neither = version_2_with_parameters(&tet, 4, 7);
    let e = err(&neither);
    assert!(
        matches!(e, ComsolError::ParameterBlock { count: 4, .. }),
        "{e}"
    );
    let count_line = neither
        .lines()
        .position(|l| l.ends_with("# number of parameters"))
        .unwrap()
        + 1;
    assert_eq!(e.line(), count_line, "{e}");
    let text = e.to_string();
    assert!(
        text.contains("read as 4 rows of 3 values") && text.contains("read as 4 values in all"),
        "{text}"
    );
}
