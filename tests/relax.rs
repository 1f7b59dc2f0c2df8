//! End-to-end relaxation of the paper's model: every method from the sphere to equilibrium,
//! the documented minimum of the 774-node oracle mesh, the order of the damped Verlet
//! dynamics at the paper's step, and the stability checks.
//!
//! These runs are heavy: in a debug build they print that they skip; run them with
//! `cargo test --release --test relax`.

use erythro::energy::{Model, Moduli, TermEnergies};
use erythro::integrate::nalgebra::Point3;
use erythro::integrate::stability::{LanczosOptions, curvature, verlet_limit};
use erythro::integrate::{
    Executor, ForceTolerance, History, IntegrateError, Method, MethodSettings, ModelProblem,
    Outcome, PAPER_DT, PAPER_MASS, Perturbation, SaddleCheck, Stop, StopCriteria, TimeStep,
};
use erythro::mesh::{
    TriMesh,
    generate::{geodesic, uniform_sphere},
    measure,
};

use erythro_testkit::R;

fn heavy(name: &str) -> bool {
    if cfg!(debug_assertions) {
        println!("{name}: skipped in a debug build (run cargo test --release --test relax)");
        return false;
    }
    true
}

/// The oracle's 774-node sphere, from its golden copy in erythro-energy's test data (the
/// same numbers as `../shared/reference/oracle/fib774`, which `oracle.rs` checks).
fn fib774() -> Option<TriMesh> {
    let dir =
        erythro_testkit::workspace_root().join("crates/erythro-energy/tests/data/oracle/fib774");
    let dir = erythro_testkit::require_data(dir)?;
    Some(erythro_testkit::read_nodes_faces(dir).expect("the oracle mesh is valid"))
}

fn relax(
    model: &Model,
    mesh: &TriMesh,
    method: Method,
    settings: &MethodSettings,
    tol: f64,
) -> Outcome<TermEnergies> {
    Executor::new(ModelProblem::new(model), method.solver(settings))
        .with_criteria(
            StopCriteria::default()
                .with_max_force(ForceTolerance::Relative(tol))
                .with_max_steps(3_000_000),
        )
        .with_perturbation(Some(Perturbation::default()))
        .with_saddle_check(Some(SaddleCheck::default()))
        .run(mesh.positions())
        .unwrap_or_else(|e| panic!("{method}: {e}"))
}

#[test]
fn every_method_reaches_the_same_equilibrium_on_a_small_sphere() {
    if !heavy("small sphere") {
        return;
    }
    let mesh = geodesic(4, 0, R).unwrap();
    assert_eq!(mesh.n_vertices(), 162);
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    // A stronger damping than the paper's (near critical for the soft shape modes) keeps the
    // dynamics short here; the paper's damping is exercised on the 774-node mesh below.
    let settings = MethodSettings::paper().with_damping(2.0);
    let mut results = Vec::new();
    for method in Method::ALL {
        let out = relax(&model, &mesh, method, &settings, 1e-7);
        assert_eq!(out.stop, Stop::ForceTolerance, "{method}");
        assert!(out.lambda_min.unwrap() > 0.0, "{method} ended at a saddle");
        let shape = measure(&mesh.with_positions(out.state.x.clone()).unwrap()).unwrap();
        results.push((method, out.energy, shape));
    }
    let (_, e_ref, s_ref) = &results[Method::ALL.len() - 1];
    for (method, e, s) in &results {
        let rel = (e.total - e_ref.total).abs() / e_ref.total;
        assert!(
            rel < 1e-8,
            "{method}: E = {:.10e} vs {:.10e} ({rel:.1e})",
            e.total,
            e_ref.total
        );
        assert!((e.terms.total() - e.total).abs() <= 1e-14 * e.total);
        assert!(
            (s.volume - s_ref.volume).abs() < 1e-5 * s_ref.volume,
            "{method}: V"
        );
        assert!(
            (s.area - s_ref.area).abs() < 1e-5 * s_ref.area,
            "{method}: A"
        );
        assert!(
            (s.diameter - s_ref.diameter).abs() < 1e-3 * s_ref.diameter,
            "{method}: D"
        );
        assert!(
            (s.thickness_max - s_ref.thickness_max).abs() < 1e-3 * s_ref.diameter,
            "{method}: h_max"
        );
    }
}

#[test]
fn every_method_reaches_the_documented_minimum_of_fib774() {
    if !heavy("fib774 minimum") {
        return;
    }
    let Some(mesh) = fib774() else { return };
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    let settings = MethodSettings::paper();
    for method in Method::ALL {
        let out = relax(&model, &mesh, method, &settings, 1e-6);
        assert_eq!(out.stop, Stop::ForceTolerance, "{method}");
        let e = out.energy.total;
        // Oracle README: E_total = 2.038888e-17 J (7 digits).
        assert!(
            (e - 2.038888e-17).abs() < 1e-6 * 2.038888e-17,
            "{method}: E = {e:.8e}"
        );
        let s = measure(&mesh.with_positions(out.state.x.clone()).unwrap()).unwrap();
        let um = 1e6;
        assert!(
            (s.volume * 1e18 - 107.11).abs() < 0.01,
            "{method}: V = {}",
            s.volume * 1e18
        );
        assert!(
            (s.area * 1e12 - 133.824).abs() < 0.002,
            "{method}: A = {}",
            s.area * 1e12
        );
        assert!(
            (s.diameter * um - 8.09).abs() < 0.01,
            "{method}: D = {}",
            s.diameter * um
        );
        assert!(
            (s.thickness_centre * um - 2.229).abs() < 0.005,
            "{method}: centre thickness {}",
            s.thickness_centre * um
        );
        // The oracle's 2.556 um comes from its own thickness sampling; erythro's profile
        // (96 radii x 12 azimuths) finds a value within 0.03 um of it.
        assert!(
            (s.thickness_max * um - 2.556).abs() < 0.03,
            "{method}: h_max {}",
            s.thickness_max * um
        );
        assert!(s.biconcave, "{method}: not biconcave");
        assert!(out.lambda_min.unwrap() > 0.0, "{method}: a saddle");
    }
}

#[test]
fn the_stability_estimate_matches_the_documented_stiffness() {
    if !heavy("stiffness") {
        return;
    }
    let Some(mesh) = fib774() else { return };
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    let mut problem = ModelProblem::new(&model);
    let c = curvature(&mut problem, mesh.positions(), &LanczosOptions::default()).unwrap();
    // Oracle README: lambda_max = 3.28e-4 N/m on the sphere, limit 7.8e-3 s.
    assert!(
        (c.lambda_max - 3.28e-4).abs() < 0.01 * 3.28e-4,
        "{}",
        c.lambda_max
    );
    let limit = verlet_limit(c.lambda_max, PAPER_MASS);
    assert!((limit - 7.8e-3).abs() < 0.1e-3, "{limit}");
    let out = relax(&model, &mesh, Method::Lbfgs, &MethodSettings::paper(), 1e-6);
    let c = curvature(&mut problem, &out.state.x, &LanczosOptions::default()).unwrap();
    // 5.44e-4 N/m at equilibrium, limit 6.1e-3 s.
    assert!(
        (c.lambda_max - 5.44e-4).abs() < 0.01 * 5.44e-4,
        "{}",
        c.lambda_max
    );
    assert!(c.lambda_min > 0.0);
}

/// Positions after `t_end` of damped Verlet (or Euler) with step `dt` from the perturbed
/// sphere.
fn trajectory(
    model: &Model,
    mesh: &TriMesh,
    method: Method,
    dt: f64,
    t_end: f64,
) -> Vec<Point3<f64>> {
    let settings = MethodSettings::paper().with_dt(TimeStep::Fixed(dt));
    let out = Executor::new(ModelProblem::new(model), method.solver(&settings))
        .with_criteria(
            StopCriteria::default()
                .without_max_force()
                .with_max_time(t_end),
        )
        .with_perturbation(Some(Perturbation::default()))
        .run(mesh.positions())
        .unwrap();
    assert_eq!(out.stop, Stop::ModelTime);
    assert!((out.state.time - t_end).abs() < 1e-9 * t_end);
    out.state.x
}

fn max_distance(a: &[Point3<f64>], b: &[Point3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max)
}

#[test]
fn paper_step_verlet_matches_larger_steps_to_second_order() {
    if !heavy("convergence order") {
        return;
    }
    let mesh = geodesic(4, 0, R).unwrap();
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    // 0.04 s is a few periods of the stiffest mode (2 pi / sqrt(lambda_max / m) ~ 0.02 s).
    let t_end = 0.04;
    let start = {
        let mut x = mesh.positions().to_vec();
        Perturbation::default().apply(&mut x);
        x
    };
    for (method, order) in [(Method::Verlet, 2.0), (Method::Euler, 1.0)] {
        let reference = trajectory(&model, &mesh, method, PAPER_DT, t_end);
        let moved = max_distance(&reference, &start);
        let e1 = max_distance(&trajectory(&model, &mesh, method, 4e-4, t_end), &reference);
        let e2 = max_distance(&trajectory(&model, &mesh, method, 2e-4, t_end), &reference);
        let p = (e1 / e2).log2();
        assert!(
            (p - order).abs() < 0.2,
            "{method}: order {p} (errors {e1:.3e}, {e2:.3e})"
        );
        assert!(
            e2 < 0.05 * moved,
            "{method}: error {e2:.3e} vs displacement {moved:.3e}"
        );
    }
}

#[test]
fn an_over_large_step_is_caught_and_reported() {
    if !heavy("over-large dt") {
        return;
    }
    let mesh = geodesic(4, 0, R).unwrap();
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    let settings = MethodSettings::paper().with_dt(TimeStep::Fixed(2e-2));
    let err = Executor::new(ModelProblem::new(&model), Method::Verlet.solver(&settings))
        .with_criteria(StopCriteria::default().with_max_time(10.0))
        .with_perturbation(Some(Perturbation::default()))
        .run(mesh.positions())
        .unwrap_err();
    let IntegrateError::Unstable {
        step,
        dt,
        suggested_dt: Some(suggested),
        hint,
        ..
    } = err
    else {
        panic!("unexpected {err}");
    };
    assert!(step >= 1);
    assert_eq!(dt, 2e-2);
    // Beyond the linear limit the move limit is no cure, and the error says so.
    assert!(hint.contains("stability limit"), "{hint}");
    assert!(suggested <= 0.5 * dt, "{suggested:e}");
    let text = err.to_string();
    assert!(
        text.contains("step") && text.contains("t =") && text.contains("suggested dt"),
        "{text}"
    );
    // The suggestion works: the same run at the suggested step goes through.
    let history = verlet_history(&model, &mesh, suggested, 2.0, 50);
    let first = history.samples.first().unwrap();
    let last = history.samples.last().unwrap();
    assert!(last.energy.total + last.kinetic < first.energy.total + first.kinetic);
}

/// Damped Verlet at a fixed `dt` (s) from the perturbed `mesh` to model time `t_end` (s),
/// sampled every `stride` steps; the run must reach `t_end`.
fn verlet_history(
    model: &Model,
    mesh: &TriMesh,
    dt: f64,
    t_end: f64,
    stride: u64,
) -> History<TermEnergies> {
    let settings = MethodSettings::paper().with_dt(TimeStep::Fixed(dt));
    let mut history = History::default();
    let out = Executor::new(ModelProblem::new(model), Method::Verlet.solver(&settings))
        .with_criteria(
            StopCriteria::default()
                .without_max_force()
                .with_max_time(t_end),
        )
        .with_perturbation(Some(Perturbation::default()))
        .with_observer(&mut history, stride)
        .run(mesh.positions())
        .unwrap();
    assert_eq!(out.stop, Stop::ModelTime);
    history
}

/// The physiological scene's moduli: the volume penalty K_V = 2000 N/m^2 pulls the sphere
/// (146 um^3) to V0 = 94 um^3 with forces of about 1e-9 N, 1000 times the paper scene's.
fn physiological() -> Moduli {
    Moduli {
        k_v: 2000.0,
        k_b: 1.5e-12,
        ..Moduli::paper()
    }
}

#[test]
fn an_unstable_run_suggests_a_dt_below_the_one_that_failed() {
    if !heavy("suggested dt") {
        return;
    }
    // Without the move limit, the physiological start blows up in its first steps at any dt
    // (the first steps move nodes by more than an edge). The error used to suggest the very
    // dt that had failed.
    let mesh = uniform_sphere(774, R).unwrap();
    let model = Model::new(&mesh, physiological()).unwrap();
    let settings = MethodSettings::paper().with_max_move(None);
    let err = Executor::new(ModelProblem::new(&model), Method::Verlet.solver(&settings))
        .with_perturbation(Some(Perturbation::default()))
        .run(mesh.positions())
        .unwrap_err();
    let IntegrateError::Unstable {
        dt,
        suggested_dt: Some(suggested),
        hint,
        ..
    } = err.clone()
    else {
        panic!("unexpected {err}");
    };
    assert!(suggested <= 0.5 * dt, "{suggested:e} vs the failed {dt:e}");
    assert!(hint.contains("max_move"), "{err}");
    // The suggestion is stable: at it (with the default move limit) the run dissipates.
    let history = verlet_history(&model, &mesh, suggested, 0.5, 20);
    let mech: Vec<f64> = history
        .samples
        .iter()
        .map(|s| s.energy.total + s.kinetic)
        .collect();
    assert!(
        mech.windows(2).all(|w| w[1] <= w[0]),
        "E + K rose: {mech:?}"
    );
    assert!(mech[mech.len() - 1] < 0.5 * mech[0]);
}

#[test]
fn every_method_relaxes_the_physiological_scene_from_the_sphere() {
    if !heavy("physiological scene") {
        return;
    }
    // Far from equilibrium (the first steps would move nodes by more than an edge without the
    // move limit), every method still ends at a minimum: no blow-up, no error. The energy
    // landscape has several minima this close: the dynamics follow the same path to one of
    // them, the minimisers may find another.
    let mesh = uniform_sphere(774, R).unwrap();
    let model = Model::new(&mesh, physiological()).unwrap();
    let settings = MethodSettings::paper();
    let e0 = model
        .energy(mesh.positions(), &mut model.workspace())
        .energies
        .total();
    let mut energies = Vec::new();
    for method in Method::ALL {
        let out = relax(&model, &mesh, method, &settings, 1e-6);
        let e = out.energy.total;
        let s = measure(&mesh.with_positions(out.state.x.clone()).unwrap()).unwrap();
        println!(
            "{method}: E = {e:.7e} J, V = {:.3} um^3, D = {:.3} um, biconcave {}, {} evaluations",
            s.volume * 1e18,
            s.diameter * 1e6,
            s.biconcave,
            out.n_gradient_evals
        );
        assert_eq!(out.stop, Stop::ForceTolerance, "{method}");
        assert!(out.lambda_min.unwrap() > 0.0, "{method} ended at a saddle");
        assert!(e < 1e-3 * e0, "{method}: E = {e:e}");
        assert!(
            (s.volume - 94e-18).abs() < 0.01e-18,
            "{method}: V = {:e}",
            s.volume
        );
        energies.push(e);
    }
    let lowest = energies.iter().copied().fold(f64::INFINITY, f64::min);
    for (method, e) in Method::ALL.iter().zip(&energies) {
        assert!(
            (e - lowest) < 0.1 * lowest,
            "{method}: E = {e:e} vs {lowest:e}"
        );
    }
    // Verlet and Euler follow the same dynamics to the same minimum.
    let (v, u) = (energies[0], energies[1]);
    assert!((v - u).abs() < 1e-6 * v, "verlet {v:e} vs euler {u:e}");
}

#[test]
fn the_move_limit_never_acts_in_the_paper_dynamics() {
    if !heavy("move limit") {
        return;
    }
    // The paper's dynamics (dt = 1e-5 s, m = 5 ug, K_V = 2 N/m^2) with and without the move
    // limit: bit for bit the same trajectory, so the limit is never triggered there.
    let mesh = geodesic(4, 0, R).unwrap();
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    for method in [Method::Verlet, Method::Euler] {
        let run = |max_move| {
            let settings = MethodSettings::paper()
                .with_dt(TimeStep::Fixed(PAPER_DT))
                .with_max_move(max_move);
            Executor::new(ModelProblem::new(&model), method.solver(&settings))
                .with_criteria(
                    StopCriteria::default()
                        .without_max_force()
                        .with_max_time(0.05),
                )
                .with_perturbation(Some(Perturbation::default()))
                .run(mesh.positions())
                .unwrap()
                .state
        };
        let limited = run(MethodSettings::paper().max_move);
        let free = run(None);
        assert!(limited.iter >= 4999, "{}", limited.iter);
        assert_eq!(limited.x, free.x, "{method}");
        assert_eq!(limited.v, free.v, "{method}");
    }
}
