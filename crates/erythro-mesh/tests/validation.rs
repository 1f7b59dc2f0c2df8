//! Every validation error of `TriMesh`, each on a hand-made bad mesh.

use erythro_mesh::nalgebra::Point3;
use erythro_mesh::{MeshError, MeshOptions, TriMesh};

/// Octahedron of radius 1 m, outward.
fn octahedron() -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    erythro_testkit::octahedron_parts(1.0)
}

fn tetrahedron(offset: f64, base: u32) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let p = vec![
        Point3::new(offset, 0.0, 0.0),
        Point3::new(offset + 1.0, 0.0, 0.0),
        Point3::new(offset, 1.0, 0.0),
        Point3::new(offset, 0.0, 1.0),
    ];
    let f = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
        .map(|t| t.map(|i| i + base))
        .to_vec();
    (p, f)
}

#[test]
fn valid_octahedron_passes() {
    let (p, f) = octahedron();
    let m = TriMesh::new(p, f).unwrap();
    assert!((m.volume() - 4.0 / 3.0).abs() < 1e-12);
    assert_eq!(m.topology().euler_characteristic(m.n_faces()), 2);
}

#[test]
fn index_out_of_range() {
    let (p, mut f) = octahedron();
    f[3] = [3, 0, 6];
    let e = TriMesh::new(p, f).unwrap_err();
    assert_eq!(
        e,
        MeshError::IndexOutOfRange {
            face: 3,
            index: 6,
            n_vertices: 6
        }
    );
    assert!(e.to_string().contains("face 3"));
}

#[test]
fn repeated_index() {
    let (p, mut f) = octahedron();
    f[5] = [1, 1, 5];
    assert_eq!(
        TriMesh::new(p, f).unwrap_err(),
        MeshError::RepeatedIndex {
            face: 5,
            vertices: [1, 1, 5]
        }
    );
}

#[test]
fn zero_area_face() {
    let (mut p, f) = octahedron();
    // Vertex 4 on the segment from vertex 0 to vertex 2: face 0 (0, 2, 4) is flat.
    p[4] = Point3::new(0.5, 0.5, 0.0);
    match TriMesh::new(p, f).unwrap_err() {
        MeshError::DegenerateFace { face, vertices, .. } => {
            assert_eq!(face, 0);
            assert_eq!(vertices, [0, 2, 4]);
        }
        e => panic!("expected DegenerateFace, got {e}"),
    }
}

#[test]
fn non_manifold_edge() {
    let (mut p, mut f) = octahedron();
    p.push(Point3::new(1.0, 1.0, 1.0));
    f.push([2, 0, 6]); // a third face on edge (0, 2)
    match TriMesh::new(p, f).unwrap_err() {
        MeshError::NonManifoldEdge {
            a,
            b,
            n_faces,
            faces,
        } => {
            assert_eq!((a, b, n_faces), (0, 2, 3));
            assert!(faces.contains(&0) && faces.contains(&4) && faces.contains(&8));
        }
        e => panic!("expected NonManifoldEdge, got {e}"),
    }
}

#[test]
fn open_surface_rejected_then_reported_when_allowed() {
    let (p, mut f) = octahedron();
    f.remove(7); // face (0, 3, 5)
    match TriMesh::new(p.clone(), f.clone()).unwrap_err() {
        MeshError::OpenSurface {
            n_boundary_edges, ..
        } => assert_eq!(n_boundary_edges, 3),
        e => panic!("expected OpenSurface, got {e}"),
    }
    let m = TriMesh::with_options(p, f, &MeshOptions::default().with_allow_open(true)).unwrap();
    assert!(!m.is_closed());
    let mut boundary: Vec<[u32; 2]> = m
        .topology()
        .boundary_edges()
        .iter()
        .map(|&e| m.topology().edges()[e as usize])
        .collect();
    boundary.sort_unstable();
    assert_eq!(boundary, vec![[0, 3], [0, 5], [3, 5]]);
}

#[test]
fn inconsistent_orientation_and_repair() {
    let (p, mut f) = octahedron();
    f[2].swap(1, 2);
    match TriMesh::new(p.clone(), f.clone()).unwrap_err() {
        MeshError::InconsistentOrientation { face_a, face_b, .. } => {
            assert!(face_a == 2 || face_b == 2, "{face_a} {face_b}")
        }
        e => panic!("expected InconsistentOrientation, got {e}"),
    }
    let m = TriMesh::new_oriented(p, f).unwrap();
    assert!((m.volume() - 4.0 / 3.0).abs() < 1e-12);
    // Every face now matches the outward octahedron up to rotation of its corners.
    let (_, good) = octahedron();
    for (a, b) in m.faces().iter().zip(&good) {
        assert!((0..3).any(|r| [a[r], a[(r + 1) % 3], a[(r + 2) % 3]] == *b));
    }
}

#[test]
fn inward_orientation_and_repair() {
    let (p, mut f) = octahedron();
    for t in &mut f {
        t.swap(1, 2);
    }
    match TriMesh::new(p.clone(), f.clone()).unwrap_err() {
        MeshError::InwardOrientation { volume } => assert!((volume + 4.0 / 3.0).abs() < 1e-12),
        e => panic!("expected InwardOrientation, got {e}"),
    }
    let mut m = TriMesh::new_oriented(p, f).unwrap();
    assert!(m.volume() > 0.0);
    // Already outward: orient_outward changes nothing.
    let before = m.clone();
    assert!(!m.orient_outward());
    assert_eq!(m, before);
}

#[test]
fn non_orientable_moebius_band() {
    let n = 8u32;
    let mut p = Vec::new();
    for i in 0..n {
        let u = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        for s in [-0.5, 0.5] {
            let r = 2.0 + s * (u / 2.0).cos();
            p.push(Point3::new(r * u.cos(), r * u.sin(), s * (u / 2.0).sin()));
        }
    }
    let mut f = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        // The last quad joins the start with its sides swapped: the half twist.
        let (c, d) = if i + 1 < n {
            (2 * i + 2, 2 * i + 3)
        } else {
            (1, 0)
        };
        f.push([a, c, b]);
        f.push([b, c, d]);
    }
    let open = MeshOptions::default().with_allow_open(true);
    assert!(matches!(
        TriMesh::with_options(p.clone(), f.clone(), &open).unwrap_err(),
        MeshError::InconsistentOrientation { .. }
    ));
    assert!(matches!(
        TriMesh::with_options(p, f, &open.with_repair_orientation(true)).unwrap_err(),
        MeshError::NonOrientable { .. }
    ));
}

#[test]
fn duplicate_vertices() {
    let (mut p, mut f) = octahedron();
    // Vertex 6 repeats vertex 0 (within 1e-12 m): a seam.
    p.push(Point3::new(1.0 + 1e-12, 0.0, 0.0));
    f[0] = [6, 2, 4];
    match TriMesh::new(p.clone(), f.clone()).unwrap_err() {
        MeshError::DuplicateVertices { a, b, distance, .. } => {
            assert_eq!((a, b), (0, 6));
            assert!(distance < 2e-12);
        }
        e => panic!("expected DuplicateVertices, got {e}"),
    }
    // With the check off the seam shows as an open surface.
    let off = MeshOptions::default().with_duplicate_tolerance(0.0);
    assert!(matches!(
        TriMesh::with_options(p, f, &off).unwrap_err(),
        MeshError::OpenSurface { .. }
    ));
}

#[test]
fn disconnected_two_tetrahedra() {
    let (mut p, mut f) = tetrahedron(0.0, 0);
    let (p2, f2) = tetrahedron(5.0, 4);
    p.extend(p2);
    f.extend(f2);
    assert_eq!(
        TriMesh::new(p, f).unwrap_err(),
        MeshError::Disconnected {
            n_components: 2,
            vertex: 4
        }
    );
}

#[test]
fn unreferenced_vertex() {
    let (mut p, f) = octahedron();
    p.push(Point3::new(3.0, 3.0, 3.0));
    assert_eq!(
        TriMesh::new(p, f).unwrap_err(),
        MeshError::UnreferencedVertex { vertex: 6 }
    );
}

#[test]
fn torus_has_euler_characteristic_zero() {
    let (nu, nv) = (6u32, 4u32);
    let mut p = Vec::new();
    for i in 0..nu {
        let u = 2.0 * std::f64::consts::PI * i as f64 / nu as f64;
        for j in 0..nv {
            let v = 2.0 * std::f64::consts::PI * j as f64 / nv as f64;
            let r = 2.0 + v.cos();
            p.push(Point3::new(r * u.cos(), r * u.sin(), v.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut f = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    assert_eq!(
        TriMesh::new(p, f).unwrap_err(),
        MeshError::EulerCharacteristic {
            chi: 0,
            n_vertices: 24,
            n_edges: 72,
            n_faces: 48
        }
    );
}

#[test]
fn nan_coordinate() {
    let (mut p, f) = octahedron();
    p[3].y = f64::NAN;
    match TriMesh::new(p, f).unwrap_err() {
        MeshError::NonFiniteVertex { vertex, y, .. } => {
            assert_eq!(vertex, 3);
            assert!(y.is_nan());
        }
        e => panic!("expected NonFiniteVertex, got {e}"),
    }
}

#[test]
fn too_small() {
    let p = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
    ];
    assert_eq!(
        TriMesh::new(p.clone(), vec![[0, 1, 2]]).unwrap_err(),
        MeshError::TooSmall {
            n_vertices: 3,
            n_faces: 1
        }
    );
    // A single triangle is a valid open surface.
    let open = MeshOptions::default().with_allow_open(true);
    let m = TriMesh::with_options(p, vec![[0, 1, 2]], &open).unwrap();
    assert_eq!(m.topology().boundary_edges().len(), 3);
    assert!(matches!(
        TriMesh::new(Vec::new(), Vec::new()).unwrap_err(),
        MeshError::TooSmall { .. }
    ));
}

#[test]
fn with_positions_rejects_wrong_count_and_inversion() {
    let (p, f) = octahedron();
    let m = TriMesh::new(p.clone(), f).unwrap();
    assert_eq!(
        m.with_positions(p[..5].to_vec()).unwrap_err(),
        MeshError::PositionCount {
            expected: 6,
            got: 5
        }
    );
    let mirrored: Vec<_> = p.iter().map(|q| Point3::new(-q.x, q.y, q.z)).collect();
    assert!(matches!(
        m.with_positions(mirrored).unwrap_err(),
        MeshError::InwardOrientation { .. }
    ));
    let scaled: Vec<_> = p.iter().map(|q| q * 2.0).collect();
    assert!((m.with_positions(scaled).unwrap().volume() - 32.0 / 3.0).abs() < 1e-12);
}
