//! Finite-difference gradient checks, invariants and failure reporting of every term.

mod common;

use common::{R, icosphere, max_diff, max_norm, open_cap, perturbed};
use erythro_energy::{
    Energy, ExternalLoad, Helfrich, Load, Model, Moduli, Parallelism, Status, Workspace,
};
use erythro_mesh::TriMesh;
use erythro_mesh::generate::uniform_sphere;
use erythro_mesh::nalgebra::{Point3, Rotation3, Vector3};

/// The paper's model with every term of erythro-energy besides: Helfrich bending
/// (kappa 2e-19 J, C0 = 1/R, so that the spontaneous curvature's part is tested too).
fn every_term(mesh: &TriMesh) -> Model {
    Model::new(mesh, Moduli::paper())
        .unwrap()
        .with_term(Helfrich::new(mesh, 2e-19, 1.0 / R).unwrap())
        .unwrap()
}

/// A model of every term on a subdivided icosahedron, and a perturbed state of it.
fn setup(subdivisions: usize, seed: u64) -> (TriMesh, Model, Vec<Point3<f64>>) {
    let mesh = icosphere(subdivisions, R);
    let model = every_term(&mesh);
    // 3 % of R per coordinate: every term is well away from its minimum.
    let x = perturbed(&mesh, 0.03 * R, seed);
    (mesh, model, x)
}

fn gradient(term: &dyn Energy, x: &[Point3<f64>], ws: &mut Workspace) -> Vec<Vector3<f64>> {
    let mut g = vec![Vector3::zeros(); x.len()];
    let (_, status) = term.energy_and_accumulate_gradient(x, &mut g, ws);
    assert_eq!(status, Status::Ok);
    g
}

/// Central differences with step eps^(1/3) times the edge length, every coordinate.
fn check_fd(name: &str, subdivisions: usize, seed: u64) {
    let (mesh, model, x) = setup(subdivisions, seed);
    check_fd_on(name, &mesh, &model, &x);
}

/// Every term's name in [`every_term`].
const EVERY_TERM: [&str; 6] = ["E_S", "E_B", "E_A", "E_a", "E_V", "E_H"];

fn check_fd_on(name: &str, mesh: &TriMesh, model: &Model, x: &[Point3<f64>]) {
    let x = x.to_vec();
    let term = model.term(name).unwrap();
    let mut ws = model.workspace();
    let g = gradient(term, &x, &mut ws);
    let g_max = max_norm(&g);
    assert!(g_max > 0.0, "{name}: zero gradient on a perturbed mesh");
    let edge = mesh.edge_lengths().iter().sum::<f64>() / mesh.topology().n_edges() as f64;
    let h = f64::EPSILON.cbrt() * edge;
    let mut worst = 0.0f64;
    let mut xp = x.clone();
    for v in 0..x.len() {
        for c in 0..3 {
            xp[v][c] = x[v][c] + h;
            let (ep, _) = term.energy(&xp, &mut ws);
            xp[v][c] = x[v][c] - h;
            let (em, _) = term.energy(&xp, &mut ws);
            xp[v][c] = x[v][c];
            let fd = (ep - em) / (2.0 * h);
            worst = worst.max((fd - g[v][c]).abs());
        }
    }
    eprintln!(
        "{name}: worst finite-difference error / largest entry = {:.2e}",
        worst / g_max
    );
    assert!(
        worst <= 1e-7 * g_max,
        "{name}: finite-difference error {worst:e} vs largest entry {g_max:e}"
    );
}

/// One finite-difference test per term (by its name in [`every_term`]), on two meshes and
/// seeds.
macro_rules! fd_tests {
    ($($test:ident => $name:literal),* $(,)?) => {$(
        #[test]
        fn $test() {
            check_fd($name, 1, 7);
            check_fd($name, 2, 11);
        }
    )*};
}

fd_tests! {
    fd_stretching => "E_S",
    fd_bending => "E_B",
    fd_global_area => "E_A",
    fd_local_area => "E_a",
    fd_volume => "E_V",
    fd_helfrich => "E_H",
}

/// The paper's model with a balanced pair of constant forces and a harmonic trap: external
/// loads, so not in [`every_term`] (they are not invariant under rigid motions).
fn loaded(mesh: &TriMesh) -> Model {
    let n = mesh.n_vertices();
    let f = Vector3::new(3e-12, -1e-12, 2e-12);
    let load = |name: &str, nodes: Vec<u32>, load| ExternalLoad::new(name, nodes, n, load).unwrap();
    Model::new(mesh, Moduli::paper())
        .unwrap()
        .with_term(load("E_push", vec![0, 1, 2], Load::Force(f)))
        .unwrap()
        .with_term(load("E_pull", vec![5, 7], Load::Force(-f)))
        .unwrap()
        .with_term(load(
            "E_trap",
            vec![9, 11],
            Load::Trap {
                k: 1e-6,
                p: Point3::new(R, 0.0, 0.0),
            },
        ))
        .unwrap()
}

#[test]
fn fd_external_loads() {
    let mesh = icosphere(2, R);
    let x = perturbed(&mesh, 0.03 * R, 13);
    let model = loaded(&mesh);
    for name in ["E_push", "E_pull", "E_trap"] {
        check_fd_on(name, &mesh, &model, &x);
    }
    // A balanced pair of forces exerts no net force.
    let mut ws = model.workspace();
    let mut g = vec![Vector3::zeros(); x.len()];
    for name in ["E_push", "E_pull"] {
        model
            .term(name)
            .unwrap()
            .accumulate_gradient(&x, &mut g, &mut ws);
    }
    let net: Vector3<f64> = g.iter().sum();
    assert!(net.norm() < 1e-24, "{net:?}");
}

#[test]
fn impossible_loads_are_named_errors() {
    let e = |nodes: Vec<u32>, load| {
        ExternalLoad::new("E_x", nodes, 10, load)
            .unwrap_err()
            .to_string()
    };
    let f = Load::Force(Vector3::new(1e-12, 0.0, 0.0));
    assert!(e(vec![], f).contains("empty"));
    assert!(e(vec![10], f).contains("node 10 is out of range"));
    assert!(e(vec![1], Load::Force(Vector3::new(f64::NAN, 0.0, 0.0))).contains("not finite"));
    let trap = Load::Trap {
        k: -1.0,
        p: Point3::origin(),
    };
    assert!(e(vec![1], trap).contains("\"E_x\""));
}

#[test]
fn fd_on_an_open_cap() {
    let cap = open_cap(&icosphere(2, R));
    assert!(!cap.topology().boundary_edges().is_empty());
    let model = every_term(&cap);
    let x = perturbed(&cap, 0.03 * R, 5);
    for name in EVERY_TERM {
        check_fd_on(name, &cap, &model, &x);
    }
}

/// A tetrahedron: too small for a strip of four faces, so every face goes through the
/// kernel's per-face passes.
#[test]
fn fd_on_a_tetrahedron() {
    let r = R;
    let tet = TriMesh::new(
        vec![
            Point3::new(r, r, r),
            Point3::new(r, -r, -r),
            Point3::new(-r, r, -r),
            Point3::new(-r, -r, r),
        ],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
    .unwrap();
    let model = every_term(&tet);
    let x = perturbed(&tet, 0.05 * R, 9);
    for name in EVERY_TERM {
        check_fd_on(name, &tet, &model, &x);
    }
}

#[test]
fn fused_model_equals_sum_of_terms() {
    let (_, model, x) = setup(2, 3);
    check_fused_equals_sum(&model, &x);
}

/// With K_S at 1e-300 the other moduli over it would overflow the kernel's gradient unit
/// (K_S), so the kernel falls back to the unit 1 and its general pass: the fused model
/// must still equal its terms, each of which runs with its own unit.
#[test]
fn fused_model_equals_sum_of_terms_when_k_s_cannot_be_the_unit() {
    let (mesh, _, x) = setup(2, 3);
    let moduli = Moduli {
        k_s: 1e-300,
        ..Moduli::paper()
    };
    check_fused_equals_sum(&Model::new(&mesh, moduli).unwrap(), &x);
}

fn check_fused_equals_sum(model: &Model, x: &[Point3<f64>]) {
    let mut ws = model.workspace();
    let mut g = vec![Vector3::zeros(); x.len()];
    let ev = model.energy_and_gradient_into(x, &mut g, &mut ws);
    assert_eq!(ev.status, Status::Ok);
    let mut sum = vec![Vector3::zeros(); x.len()];
    let mut e_sum = 0.0;
    // The terms are the reference implementations, the model runs the fused kernel: they
    // agree to the parity tolerance (`tests/parity.rs`).
    for ((name, e), term) in model.named(&ev.energies).zip(model.terms()) {
        assert_eq!(term.name(), name);
        let (te, st) = term.energy_and_accumulate_gradient(x, &mut sum, &mut ws);
        assert_eq!(st, Status::Ok);
        assert!((te - e).abs() <= 1e-11 * e.abs(), "{name}");
        e_sum += te;
    }
    assert!((e_sum - ev.energies.total()).abs() <= 1e-11 * e_sum);
    let err = g
        .iter()
        .zip(&sum)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(err <= 1e-11 * max_norm(&g));
    // Energy-only and gradient-only agree with the combined call.
    let e_only = model.energy(x, &mut ws);
    assert_eq!(e_only.status, Status::Ok);
    for (a, b) in model.named(&e_only.energies).zip(model.named(&ev.energies)) {
        assert!((a.1 - b.1).abs() <= 1e-14 * b.1.abs(), "{}", a.0);
    }
    let mut g2 = vec![Vector3::new(1.0, 1.0, 1.0); x.len()];
    assert_eq!(model.gradient_into(x, &mut g2, &mut ws), Status::Ok);
    assert_eq!(g, g2, "gradient_into overwrites");
}

#[test]
fn disabled_terms_are_not_built() {
    let mesh = icosphere(1, R);
    let moduli = Moduli {
        k_b: 0.0,
        k_v: 0.0,
        ..Moduli::paper()
    };
    let model = Model::new(&mesh, moduli).unwrap();
    let names: Vec<_> = model.terms().map(|t| t.name()).collect();
    assert_eq!(names, ["E_S", "E_A", "E_a"]);
    let x = perturbed(&mesh, 0.03 * R, 5);
    let ev = model.energy(&x, &mut model.workspace());
    assert_eq!(ev.energies.len(), 3);
    assert!(ev.energies.as_slice().iter().all(|&e| e > 0.0));
}

#[test]
fn energies_are_invariant_under_rigid_motion() {
    let (_, model, x) = setup(2, 21);
    let mut ws = model.workspace();
    let rot = Rotation3::from_euler_angles(0.3, -1.1, 2.0);
    let shift = Vector3::new(4.0e-6, -2.5e-6, 7.0e-6);
    let moved: Vec<_> = x.iter().map(|p| rot * p + shift).collect();
    let a = model.energy(&x, &mut ws).energies;
    let b = model.energy(&moved, &mut ws).energies;
    for (ea, eb) in model.named(&a).zip(model.named(&b)) {
        assert!(
            (ea.1 - eb.1).abs() <= 1e-9 * ea.1.abs(),
            "{}: {:e} vs {:e}",
            ea.0,
            ea.1,
            eb.1
        );
    }
}

#[test]
fn forces_sum_to_zero_and_exert_no_torque() {
    let (_, model, x) = setup(2, 33);
    let mut ws = model.workspace();
    // Off-centre, so the torque check is not helped by symmetry about the origin.
    let x: Vec<_> = x
        .iter()
        .map(|p| p + Vector3::new(1e-6, 2e-6, -3e-6))
        .collect();
    for term in model.terms() {
        let g = gradient(term, &x, &mut ws);
        let g_max = max_norm(&g);
        let net: Vector3<f64> = g.iter().sum();
        let torque: Vector3<f64> = x.iter().zip(&g).map(|(p, f)| p.coords.cross(f)).sum();
        let arm = x.iter().map(|p| p.coords.norm()).fold(0.0, f64::max);
        assert!(
            net.norm() <= 1e-11 * g_max * x.len() as f64,
            "{}: net {net:?}",
            term.name()
        );
        assert!(
            torque.norm() <= 1e-11 * g_max * arm * x.len() as f64,
            "{}: torque {torque:?}",
            term.name()
        );
    }
}

#[test]
fn reference_mesh_has_no_stretching_or_area_energy() {
    let mesh = icosphere(2, R);
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    let mut ws = model.workspace();
    let x = mesh.positions();
    let mut g_b = vec![Vector3::zeros(); x.len()];
    model
        .term("E_B")
        .unwrap()
        .accumulate_gradient(x, &mut g_b, &mut ws);
    let scale = max_norm(&g_b);
    for name in ["E_S", "E_A", "E_a"] {
        let term = model.term(name).unwrap();
        let (e, st) = term.energy(x, &mut ws);
        assert_eq!(st, Status::Ok);
        // Round-off only: an energy of a force eps * scale over the radius.
        assert!(
            e.abs() <= 1e-14 * scale * R,
            "{name} = {e:e} J on the reference mesh"
        );
        let g = gradient(term, x, &mut ws);
        // A - A0 is round-off of a sum of n_faces areas (~n eps relative), so E_A's force is
        // about K_A n eps times an edge length: still 1e-10 of the bending force.
        assert!(
            max_norm(&g) <= 1e-10 * scale,
            "{name}: force {:e} N",
            max_norm(&g)
        );
    }
}

#[test]
fn prism_volume_equals_divergence_theorem_volume() {
    for (n, seed) in [(1, 1), (2, 2), (3, 3)] {
        let mesh = icosphere(n, R);
        let model = Model::new(&mesh, Moduli::paper()).unwrap();
        let mut ws = model.workspace();
        let x: Vec<_> = perturbed(&mesh, 0.05 * R, seed)
            .into_iter()
            .map(|p| p + Vector3::new(3e-6, -5e-6, 8e-6))
            .collect();
        model.energy(&x, &mut ws);
        let div = mesh.with_positions(x).unwrap().volume();
        assert!(
            (ws.last_volume() - div).abs() <= 1e-12 * div,
            "prism {:e} vs divergence {div:e}",
            ws.last_volume()
        );
    }
}

#[test]
fn serial_and_parallel_agree() {
    let (_, model, x) = setup(3, 44);
    let serial = model.clone().with_parallelism(Parallelism::Serial);
    let parallel = model.with_parallelism(Parallelism::Parallel);
    assert!(!serial.is_parallel() && parallel.is_parallel());
    let (mut ws_s, mut ws_p) = (serial.workspace(), parallel.workspace());
    let mut g_s = vec![Vector3::zeros(); x.len()];
    let mut g_p = vec![Vector3::zeros(); x.len()];
    let a = serial.energy_and_gradient_into(&x, &mut g_s, &mut ws_s);
    let b = parallel.energy_and_gradient_into(&x, &mut g_p, &mut ws_p);
    assert_eq!((a.status, b.status), (Status::Ok, Status::Ok));
    for (ea, eb) in serial.named(&a.energies).zip(serial.named(&b.energies)) {
        assert!((ea.1 - eb.1).abs() <= 1e-12 * ea.1.abs(), "{}", ea.0);
    }
    let err = max_diff(&g_s, &g_p);
    assert!(
        err <= 1e-12 * max_norm(&g_s),
        "serial/parallel gradient differ by {err:e}"
    );
    let e = parallel.energy(&x, &mut ws_p);
    assert!((e.energies.total() - a.energies.total()).abs() <= 1e-12 * a.energies.total());
}

fn octahedron() -> TriMesh {
    erythro_testkit::octahedron(R)
}

#[test]
fn folded_hinge_is_reported_with_finite_numbers() {
    let mesh = octahedron();
    let topo = mesh.topology();
    // Moving the pole 5 onto the pole 4 folds the four equatorial hinges flat: n2 = -n1.
    let mut x = mesh.positions().to_vec();
    x[5] = x[4];
    for par in [Parallelism::Serial, Parallelism::Parallel] {
        let model = Model::new(&mesh, Moduli::paper())
            .unwrap()
            .with_parallelism(par);
        let mut ws = model.workspace();
        let mut g = vec![Vector3::zeros(); 6];
        let ev = model.energy_and_gradient_into(&x, &mut g, &mut ws);
        match ev.status {
            Status::FoldedHinge { hinge, cos } => {
                let fold = topo.hinges()[hinge];
                assert!([fold.k, fold.l].contains(&4) && [fold.k, fold.l].contains(&5));
                assert!(cos <= -1.0 + 1e-12);
            }
            other => panic!("expected a folded hinge, got {other:?}"),
        }
        assert!(ev.energies.total().is_finite());
        assert!(g.iter().all(|v| v.iter().all(|c| c.is_finite())));
    }
}

/// The smallest n1.n2 over the hinges of `mesh` at `x`, computed here from the positions.
fn smallest_hinge_cos(mesh: &TriMesh, x: &[Point3<f64>]) -> f64 {
    let p = |v: u32| x[v as usize];
    mesh.topology()
        .hinges()
        .iter()
        .map(|h| {
            let n1 = (p(h.j) - p(h.i)).cross(&(p(h.k) - p(h.i))).normalize();
            let n2 = (p(h.i) - p(h.j)).cross(&(p(h.l) - p(h.j))).normalize();
            n1.dot(&n2)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The kernel finds folds from its bending sum, not hinge by hinge (`folded` in the
/// kernel): a hinge brought ever closer to a fold is reported folded exactly when its
/// 1 + n1.n2 falls to FOLD_TOLERANCE, on a small and a larger mesh, serial and parallel,
/// with every term on (the kernel's specialised pass) and with bending alone (its general
/// pass, K_S = 0).
#[test]
fn a_hinge_is_reported_folded_exactly_past_the_tolerance() {
    let sphere = uniform_sphere(642, R).unwrap();
    let h = sphere.topology().hinges()[40];
    let oct = octahedron();
    let paper = Moduli::paper();
    let bending_alone = paper.each_term_alone()[1];
    assert!(bending_alone.k_b > 0.0 && bending_alone.k_s == 0.0);
    // (mesh, the vertex that moves, the vertex it moves onto)
    for (mesh, from, onto) in [
        (&oct, 5usize, 4usize),
        (&sphere, h.l as usize, h.k as usize),
    ] {
        let (mut folds, mut clear) = (0, 0);
        for (moduli, par) in [
            (paper, Parallelism::Serial),
            (paper, Parallelism::Parallel),
            (bending_alone, Parallelism::Serial),
        ] {
            let model = Model::new(mesh, moduli).unwrap().with_parallelism(par);
            let mut ws = model.workspace();
            let mut g = vec![Vector3::zeros(); mesh.n_vertices()];
            for step in 0..60 {
                // The moving vertex a fraction t of the way back from its target, t from
                // 1 down to 1e-9.
                let t = 10f64.powf(-9.0 * step as f64 / 59.0);
                let mut x = mesh.positions().to_vec();
                x[from] = x[onto] + (mesh.positions()[from] - x[onto]) * t;
                let cos = smallest_hinge_cos(mesh, &x);
                let margin = 1.0 + cos - erythro_energy::FOLD_TOLERANCE;
                if margin.abs() < 1e-9 {
                    continue; // round-off decides
                }
                let ev = model.energy_and_gradient_into(&x, &mut g, &mut ws);
                match ev.status {
                    Status::FoldedHinge { cos: c, .. } => {
                        assert!(
                            margin < 0.0,
                            "t = {t:e}: reported folded at 1 + c = {}",
                            1.0 + cos
                        );
                        assert!((c - cos).abs() < 1e-9, "t = {t:e}: cos {c} against {cos}");
                        folds += 1;
                    }
                    Status::Ok => {
                        assert!(
                            margin > 0.0,
                            "t = {t:e}: fold at 1 + c = {} missed",
                            1.0 + cos
                        );
                        clear += 1;
                    }
                    other => panic!("t = {t:e}: {other:?}"),
                }
            }
        }
        assert!(folds > 10 && clear > 10, "{folds} folded, {clear} clear");
    }
}

#[test]
fn degenerate_face_and_nan_are_reported() {
    let mesh = octahedron();
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    let mut ws = model.workspace();
    let mut g = vec![Vector3::zeros(); 6];
    // Vertex 4 onto the midpoint of edge (0, 2): face (0, 2, 4) has zero area.
    let mut x = mesh.positions().to_vec();
    x[4] = Point3::from((x[0].coords + x[2].coords) * 0.5);
    let ev = model.energy_and_gradient_into(&x, &mut g, &mut ws);
    assert_eq!(ev.status, Status::DegenerateFace { face: 0 });
    assert!(ev.energies.total().is_finite());
    assert!(g.iter().all(|v| v.iter().all(|c| c.is_finite())));

    let mut x = mesh.positions().to_vec();
    x[3].y = f64::NAN;
    let ev = model.energy_and_gradient_into(&x, &mut g, &mut ws);
    assert_eq!(ev.status, Status::NonFinite);
    assert_eq!(model.energy(&x, &mut ws).status, Status::NonFinite);
}

#[test]
fn reference_must_share_connectivity() {
    let a = icosphere(1, R);
    let b = icosphere(2, R);
    assert!(matches!(
        Model::with_reference(&a, &b, Moduli::paper()),
        Err(erythro_energy::EnergyError::VertexCount { .. })
    ));
    let scaled = a
        .with_positions(a.positions().iter().map(|p| p * 1.1).collect())
        .unwrap();
    let model = Model::with_reference(&a, &scaled, Moduli::paper()).unwrap();
    let ev = model.energy(a.positions(), &mut model.workspace());
    assert!(
        ev.energies.get(0) > 0.0,
        "a smaller mesh than its reference is stretched"
    );
}

/// A reference whose faces list the same corners in a rotated order (as another tool may
/// write them) is the same connectivity: it is accepted and gives the same model; a face
/// with its orientation flipped is not.
#[test]
fn a_reference_with_rotated_faces_is_the_same_connectivity() {
    let mesh = icosphere(2, R);
    let rotated: Vec<[u32; 3]> = (mesh.faces().iter().enumerate())
        .map(|(i, &[a, b, c])| match i % 3 {
            0 => [a, b, c],
            1 => [b, c, a],
            _ => [c, a, b],
        })
        .collect();
    let scaled: Vec<_> = mesh.positions().iter().map(|p| p * 1.1).collect();
    let reference = TriMesh::new(scaled.clone(), rotated).unwrap();
    let plain = TriMesh::new(scaled, mesh.faces().to_vec()).unwrap();
    let a = Model::with_reference(&mesh, &reference, Moduli::paper()).unwrap();
    let b = Model::with_reference(&mesh, &plain, Moduli::paper()).unwrap();
    assert_eq!(a.reference(), b.reference());
    let mut flipped = mesh.faces().to_vec();
    flipped[5] = [flipped[5][1], flipped[5][0], flipped[5][2]];
    let parts = (mesh.positions().to_vec(), flipped);
    if let Ok(bad) = TriMesh::new(parts.0, parts.1) {
        assert!(Model::with_reference(&mesh, &bad, Moduli::paper()).is_err());
    }
}

#[test]
fn model_and_terms_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Model>();
    check::<erythro_energy::Bending>();
    check::<Workspace>();
}

/// Many chunks of the vertex pass (256 vertices each): the serial path walks the
/// chunks in turn, the parallel one hands them to tasks; both must give the same gradient,
/// written or added to what the buffer held.
#[test]
fn serial_and_parallel_agree_across_vertex_chunks() {
    let mesh = uniform_sphere(5003, R).unwrap();
    let x = perturbed(&mesh, 0.02 * R, 11);
    let start = vec![Vector3::new(1e-10, -2e-10, 3e-10); x.len()];
    let run = |par: Parallelism| {
        let model = Model::new(&mesh, Moduli::paper())
            .unwrap()
            .with_parallelism(par);
        let mut ws = model.workspace();
        let mut g = start.clone();
        let ev = model.energy_and_gradient_into(&x, &mut g, &mut ws);
        assert_eq!(ev.status, Status::Ok, "{par:?}");
        let mut acc = start.clone();
        let ev2 = model.energy_and_accumulate_gradient(&x, &mut acc, &mut ws);
        assert_eq!(ev2.status, Status::Ok, "{par:?}");
        for ((a, g), s) in acc.iter().zip(&g).zip(&start) {
            assert!((a - (g + s)).norm() <= 1e-15 * (g.norm() + s.norm()));
        }
        (ev.energies.total(), g)
    };
    let (es, gs) = run(Parallelism::Serial);
    let (ep, gp) = run(Parallelism::Parallel);
    assert!((es - ep).abs() <= 1e-12 * es.abs(), "{es:e} vs {ep:e}");
    let scale = gs.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let err = gs
        .iter()
        .zip(&gp)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(
        err <= 1e-13 * scale,
        "gradients differ by {err:e} of {scale:e}"
    );
}
