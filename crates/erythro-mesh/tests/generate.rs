//! Generators: counts, Euler characteristic, quality, determinism and bad parameters.

use erythro_mesh::{
    EvansFung, EvansFungMapping, MeshError, TriMesh, evans_fung, geodesic, map_to_evans_fung,
    uniform_sphere,
};

fn bits(m: &TriMesh) -> (Vec<[u64; 3]>, Vec<[u32; 3]>) {
    (
        m.positions()
            .iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect(),
        m.faces().to_vec(),
    )
}

fn edge_ratio(m: &TriMesh) -> f64 {
    let e = m.edge_lengths();
    let lo = e.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = e.iter().copied().fold(0.0, f64::max);
    hi / lo
}

fn assert_on_sphere(m: &TriMesh, radius: f64) {
    for (v, p) in m.positions().iter().enumerate() {
        let r = p.coords.norm();
        assert!((r - radius).abs() <= 1e-12 * radius, "vertex {v} at {r}");
    }
}

#[test]
fn geodesic_counts_for_classes_one_two_three() {
    let r = 3.27e-6;
    for (m, n, nodes) in [
        (1, 0, 12),
        (8, 0, 642),
        (9, 0, 812),
        (5, 5, 752),
        (1, 1, 32),
        (4, 6, 762),
        (6, 4, 762),
        (2, 1, 72),
    ] {
        let t = m * m + m * n + n * n;
        let mesh = geodesic(m, n, r).unwrap();
        assert_eq!(mesh.n_vertices(), nodes, "({m}, {n})");
        assert_eq!(mesh.n_vertices() as u32, 10 * t + 2, "({m}, {n})");
        assert_eq!(mesh.n_faces() as u32, 20 * t, "({m}, {n})");
        assert_eq!(mesh.topology().n_edges() as u32, 30 * t, "({m}, {n})");
        assert_eq!(mesh.topology().euler_characteristic(mesh.n_faces()), 2);
        assert!(mesh.volume() > 0.0);
        assert_on_sphere(&mesh, r);
    }
}

#[test]
fn geodesic_class_one_keeps_the_icosahedral_lattice() {
    // Class I lattices have every node of degree 6 but the twelve corners (degree 5).
    let mesh = geodesic(4, 0, 1.0).unwrap();
    let nb = mesh.topology().vertex_neighbours();
    let deg5 = (0..mesh.n_vertices())
        .filter(|&v| nb.get(v).len() == 5)
        .count();
    assert_eq!(deg5, 12);
    assert!((0..mesh.n_vertices()).all(|v| (5..=6).contains(&nb.get(v).len())));
    assert!(edge_ratio(&mesh) < 1.3);
}

#[test]
fn geodesic_is_deterministic_and_rejects_bad_input() {
    assert_eq!(
        bits(&geodesic(4, 6, 2.0).unwrap()),
        bits(&geodesic(4, 6, 2.0).unwrap())
    );
    assert!(matches!(
        geodesic(0, 0, 1.0),
        Err(MeshError::InvalidParameter { .. })
    ));
    assert!(matches!(
        geodesic(2, 0, -1.0),
        Err(MeshError::InvalidParameter { name: "radius", .. })
    ));
    assert!(matches!(
        geodesic(2, 0, f64::NAN),
        Err(MeshError::InvalidParameter { name: "radius", .. })
    ));
}

#[test]
fn uniform_sphere_exact_counts() {
    for n in [4usize, 5, 12, 13, 101, 774, 775, 10_000] {
        let m = uniform_sphere(n, 1.0).unwrap();
        assert_eq!(m.n_vertices(), n);
        assert_eq!(m.n_faces(), 2 * n - 4);
        assert_eq!(m.topology().n_edges(), 3 * n - 6);
        assert_on_sphere(&m, 1.0);
    }
}

#[test]
fn uniform_sphere_paper_mesh_quality() {
    let m = uniform_sphere(774, 3.27e-6).unwrap();
    assert_eq!((m.n_vertices(), m.n_faces()), (774, 1544));
    let ratio = edge_ratio(&m);
    let (lo, hi) = m.angle_range_deg();
    assert!(ratio <= 1.5, "edge ratio {ratio}");
    assert!(lo >= 35.0, "smallest angle {lo}");
    assert!(hi <= 100.0, "largest angle {hi}");
    // The mean edge is the equilateral edge of the mean triangle (0.448 um for this mesh).
    let mean = m.edge_lengths().iter().sum::<f64>() / m.topology().n_edges() as f64;
    assert!((mean - 0.448e-6).abs() < 0.02e-6, "mean edge {mean}");
    assert_on_sphere(&m, 3.27e-6);
}

#[test]
fn uniform_sphere_small_n_is_near_regular() {
    // 12 nodes relax into (nearly) the icosahedron.
    let m = uniform_sphere(12, 1.0).unwrap();
    let nb = m.topology().vertex_neighbours();
    assert!((0..12).all(|v| nb.get(v).len() == 5));
    assert!(edge_ratio(&m) < 1.1);
}

#[test]
fn uniform_sphere_is_deterministic() {
    assert_eq!(
        bits(&uniform_sphere(775, 3.27e-6).unwrap()),
        bits(&uniform_sphere(775, 3.27e-6).unwrap())
    );
}

#[test]
fn uniform_sphere_rejects_bad_input() {
    for n in [0usize, 1, 3] {
        match uniform_sphere(n, 1.0) {
            Err(MeshError::InvalidParameter { name, .. }) => assert_eq!(name, "n_nodes"),
            other => panic!("n = {n}: expected InvalidParameter, got {other:?}"),
        }
    }
    assert!(matches!(
        uniform_sphere(100, 0.0),
        Err(MeshError::InvalidParameter { name: "radius", .. })
    ));
}

#[test]
fn evans_fung_nodes_lie_on_the_surface() {
    let ef = EvansFung::evans_fung_1972();
    for mapping in [EvansFungMapping::EqualArea, EvansFungMapping::PolarAngle] {
        let sphere = uniform_sphere(500, 1.0).unwrap();
        let m = map_to_evans_fung(&sphere, &ef, mapping).unwrap();
        assert_eq!((m.n_vertices(), m.n_faces()), (500, 996));
        assert!(m.volume() > 0.0);
        for p in m.positions() {
            let r = (p.x * p.x + p.y * p.y).sqrt();
            assert!(r <= ef.r0 * (1.0 + 1e-12));
            assert!(
                (p.z.abs() - ef.half_thickness(r)).abs() < 1e-12,
                "{mapping:?}: z {} at r {r}",
                p.z
            );
        }
    }
}

#[test]
fn evans_fung_equal_area_spreads_triangles_more_evenly() {
    let ef = EvansFung::evans_fung_1972();
    let sphere = uniform_sphere(774, 1.0).unwrap();
    let spread = |m: &TriMesh| {
        let a: Vec<f64> = (0..m.n_faces())
            .map(|f| {
                let [p, q, r] = m.triangle(f);
                0.5 * (q - p).cross(&(r - p)).norm()
            })
            .collect();
        a.iter().copied().fold(0.0, f64::max) / a.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let equal = map_to_evans_fung(&sphere, &ef, EvansFungMapping::EqualArea).unwrap();
    let polar = map_to_evans_fung(&sphere, &ef, EvansFungMapping::PolarAngle).unwrap();
    assert!(
        spread(&equal) < spread(&polar),
        "{} {}",
        spread(&equal),
        spread(&polar)
    );
}

#[test]
fn evans_fung_profile_and_bad_shape() {
    let ef = EvansFung::evans_fung_1972();
    assert!((ef.thickness(0.0) - 0.81e-6).abs() < 1e-18);
    assert_eq!(ef.thickness(ef.r0), 0.0);
    assert_eq!(ef.thickness(2.0 * ef.r0), 0.0);
    // The published maximum, 2.566 um at r = 2.738 um.
    assert!((ef.thickness(2.738e-6) - 2.566e-6).abs() < 0.002e-6);
    let m = evans_fung(774, &ef).unwrap();
    assert_eq!((m.n_vertices(), m.n_faces()), (774, 1544));
    let bad = EvansFung { c0: -1e-7, ..ef };
    assert!(matches!(
        evans_fung(774, &bad),
        Err(MeshError::InvalidParameter { name: "c0", .. })
    ));
    assert!(matches!(
        evans_fung(3, &ef),
        Err(MeshError::InvalidParameter {
            name: "n_nodes",
            ..
        })
    ));
}
