//! `cargo xtask stability`: time steps up to and past the limit, moduli over orders of
//! magnitude, mesh sizes, perturbed, badly shaped and flattened starts. Every run must
//! converge or stop with a documented error; none may hang, panic or return non-finite
//! numbers.

use crate::common::{SplitMix64, Table};
use anyhow::{Result, bail};
use erythro::energy::{Model, Moduli};
use erythro::form::stop_name;
use erythro::integrate::stability::{LanczosOptions, curvature, verlet_limit};
use erythro::integrate::{
    Counting, Dynamics, Executor, ForceTolerance, IntegrateError, Method, MethodSettings,
    ModelProblem, Perturbation, SaddleCheck, Solver, Stop, StopCriteria, TimeStep,
};
use erythro::mesh::TriMesh;
use erythro::mesh::generate::{geodesic, uniform_sphere};
use erythro::mesh::measure::measure;
use erythro::mesh::nalgebra::{Point3, Vector3};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Options of `stability`.
#[derive(Debug, clap::Args)]
pub struct StabilityArgs {
    /// The reduced set run in CI (162- and 642-node meshes, about a minute).
    #[arg(long)]
    pub ci: bool,
    /// Wall time (s) after which a case counts as hung; default 60 with --ci, 900 without.
    #[arg(long)]
    pub timeout: Option<u64>,
}

const RADIUS: f64 = 3.27e-6;
const MASS: f64 = 5e-9;
const DAMPING: f64 = erythro::integrate::PAPER_DAMPING;

/// What one case ended in.
#[derive(Debug, Clone)]
enum Verdict {
    /// A convergence criterion was met.
    Converged(String),
    /// A step or time bound was met first (a documented stop).
    Bounded(String),
    /// A documented error (`IntegrateError`, or a model/mesh error).
    Error(String),
    /// Finite numbers were expected and are not: a failure.
    NonFinite(String),
    /// The case panicked: a failure.
    Panic(String),
    /// The case did not finish within the time limit: a failure.
    Hang,
}

impl Verdict {
    fn failed(&self) -> bool {
        matches!(self, Self::NonFinite(_) | Self::Panic(_) | Self::Hang)
    }
    fn text(&self) -> String {
        match self {
            Self::Converged(s) => format!("converged: {s}"),
            Self::Bounded(s) => format!("bounded stop: {s}"),
            Self::Error(s) => format!("documented error: {s}"),
            Self::NonFinite(s) => format!("FAIL non-finite: {s}"),
            Self::Panic(s) => format!("FAIL panic: {s}"),
            Self::Hang => "FAIL hang (time limit)".into(),
        }
    }
}

/// The result of a case: the verdict, whether a time stepper stayed stable, and its steps.
#[derive(Debug, Clone)]
struct Report {
    verdict: Verdict,
    /// `Some(false)` when the run stopped with [`IntegrateError::Unstable`].
    stable: Option<bool>,
    steps: u64,
}

/// One relaxation from `x0` with the model's reference `reference`.
struct Relax {
    reference: TriMesh,
    x0: Vec<Point3<f64>>,
    moduli: Moduli,
    method: Method,
    settings: MethodSettings,
    criteria: StopCriteria,
    /// Run `Dynamics` built directly at this fixed step (s), without the move limit that
    /// `MethodSettings` adds, so that an unstable step shows as a blow-up.
    raw_dt: Option<f64>,
}

fn relax(c: Relax) -> Report {
    let model = match Model::new(&c.reference, c.moduli) {
        Ok(m) => m,
        Err(e) => {
            return Report {
                verdict: Verdict::Error(format!("model: {e}")),
                stable: None,
                steps: 0,
            };
        }
    };
    let solver: Box<dyn Solver<Counting<ModelProblem<'_>>>> = match (c.raw_dt, c.method) {
        (Some(dt), Method::Verlet) => Box::new(Dynamics::verlet(
            c.settings.mass,
            c.settings.damping,
            TimeStep::Fixed(dt),
        )),
        (Some(dt), Method::Euler) => Box::new(Dynamics::euler(
            c.settings.mass,
            c.settings.damping,
            TimeStep::Fixed(dt),
        )),
        _ => c.method.solver(&c.settings),
    };
    let exec = Executor::new(ModelProblem::new(&model), solver)
        .with_criteria(c.criteria)
        .with_perturbation(Some(Perturbation {
            relative_amplitude: 1e-3,
            seed: 1,
        }))
        .with_saddle_check((!c.method.is_dynamics()).then(SaddleCheck::default));
    match exec.run(&c.x0) {
        Ok(out) => {
            let finite = out.energy.total.is_finite()
                && out.max_force.is_finite()
                && out.state.x.iter().all(|p| p.iter().all(|v| v.is_finite()));
            let steps = out.state.iter;
            if !finite {
                return Report {
                    verdict: Verdict::NonFinite(format!(
                        "E {:e}, F_max {:e}",
                        out.energy.total, out.max_force
                    )),
                    stable: Some(true),
                    steps,
                };
            }
            let shape = c
                .reference
                .with_positions(out.state.x.clone())
                .map_err(|e| e.to_string())
                .and_then(|m| measure(&m).map_err(|e| e.to_string()));
            let detail = |s: &str| match &shape {
                Ok(sh) => format!(
                    "{s} after {steps} steps, F_max/start {:.1e}, D {:.2} um, h_max/D {:.3}",
                    out.max_force / out.initial_max_force,
                    sh.diameter * 1e6,
                    sh.aspect_ratio
                ),
                Err(e) => format!("{s} after {steps} steps; shape not measurable: {e}"),
            };
            if let Ok(sh) = &shape
                && ![
                    sh.diameter,
                    sh.thickness_max,
                    sh.aspect_ratio,
                    sh.area,
                    sh.volume,
                ]
                .iter()
                .all(|v| v.is_finite())
            {
                return Report {
                    verdict: Verdict::NonFinite(detail("shape")),
                    stable: Some(true),
                    steps,
                };
            }
            let name = stop_name(out.stop);
            let verdict = match out.stop {
                Stop::ForceTolerance | Stop::EnergyChange | Stop::RoundOff => {
                    Verdict::Converged(detail(name))
                }
                Stop::MaxSteps | Stop::ModelTime => Verdict::Bounded(detail(name)),
            };
            Report {
                verdict,
                stable: Some(true),
                steps,
            }
        }
        Err(e) => {
            let stable = !matches!(e, IntegrateError::Unstable { .. });
            let steps = match e {
                IntegrateError::Unstable { step, .. } => step,
                IntegrateError::LineSearch { step, .. } => step,
                _ => 0,
            };
            Report {
                verdict: Verdict::Error(e.to_string()),
                stable: Some(stable),
                steps,
            }
        }
    }
}

type Job = Box<dyn FnOnce() -> Report + Send + 'static>;

struct Case {
    group: &'static str,
    name: String,
    job: Job,
}

/// Runs a job on its own thread with a time limit, catching panics.
fn run_case(job: Job, timeout: Duration) -> (Report, f64) {
    let (tx, rx) = mpsc::channel();
    let t0 = Instant::now();
    std::thread::spawn(move || {
        let r = catch_unwind(AssertUnwindSafe(job));
        let _ = tx.send(r);
    });
    let report = match rx.recv_timeout(timeout) {
        Ok(Ok(r)) => r,
        Ok(Err(p)) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "(no message)".into());
            Report {
                verdict: Verdict::Panic(msg),
                stable: None,
                steps: 0,
            }
        }
        Err(mpsc::RecvTimeoutError::Timeout) => Report {
            verdict: Verdict::Hang,
            stable: None,
            steps: 0,
        },
        Err(mpsc::RecvTimeoutError::Disconnected) => Report {
            verdict: Verdict::Panic("the case's thread ended without a result".into()),
            stable: None,
            steps: 0,
        },
    };
    (report, t0.elapsed().as_secs_f64())
}

fn sphere(nodes: usize) -> TriMesh {
    // geodesic (m, 0) has 10 m^2 + 2 nodes: exact sizes 162, 642, 2562, ...
    let m = (((nodes - 2) as f64 / 10.0).sqrt().round() as u32).max(1);
    if 10 * (m as usize).pow(2) + 2 == nodes {
        geodesic(m, 0, RADIUS).expect("a geodesic sphere")
    } else {
        uniform_sphere(nodes, RADIUS).expect("a uniform sphere")
    }
}

fn settings(dt: TimeStep) -> MethodSettings {
    let mut s = MethodSettings::paper().with_damping(DAMPING).with_dt(dt);
    s.mass = MASS;
    s
}

fn criteria(max_steps: u64) -> StopCriteria {
    StopCriteria::default()
        .with_max_force(ForceTolerance::Relative(1e-6))
        .with_max_steps(max_steps)
}

fn mapped(mesh: &TriMesh, f: impl Fn(&Point3<f64>) -> Point3<f64>) -> TriMesh {
    mesh.with_positions(mesh.positions().iter().map(f).collect())
        .expect("a mapped sphere keeps its topology")
}

/// Runs the stress test and prints the table.
pub fn run(args: &StabilityArgs) -> Result<()> {
    let t_start = Instant::now();
    let ci = args.ci;
    let timeout = Duration::from_secs(args.timeout.unwrap_or(if ci { 60 } else { 900 }));
    let mut cases: Vec<Case> = Vec::new();

    // 1. Time step sweep against the estimate 2 / sqrt(lambda_max / m).
    let n_sweep = if ci { 162 } else { 774 };
    let base = sphere(n_sweep);
    let model = Model::new(&base, Moduli::paper())?;
    let c = curvature(
        &mut ModelProblem::new(&model),
        base.positions(),
        &LanczosOptions::default(),
    )
    .map_err(|e| anyhow::anyhow!("Lanczos estimate: {e}"))?;
    let limit = verlet_limit(c.lambda_max, MASS);
    // The same estimate at the relaxed disc (L-BFGS), where the stiffest mode is stiffer.
    let disc = Executor::new(
        ModelProblem::new(&model),
        Method::Lbfgs.solver(&MethodSettings::paper()),
    )
    .with_criteria(criteria(20_000))
    .with_perturbation(Some(Perturbation {
        relative_amplitude: 1e-3,
        seed: 1,
    }))
    .run(base.positions())?;
    let c_disc = curvature(
        &mut ModelProblem::new(&model),
        &disc.state.x,
        &LanczosOptions::default(),
    )
    .map_err(|e| anyhow::anyhow!("Lanczos estimate at the disc: {e}"))?;
    let limit_disc = verlet_limit(c_disc.lambda_max, MASS);
    println!(
        "  at the relaxed disc: lambda_max {:.4e} N/m, limit {limit_disc:.4e} s ({:.2} x the sphere's)",
        c_disc.lambda_max,
        limit_disc / limit
    );
    println!(
        "dt sweep on {n_sweep} nodes: lambda_max {:.4e} N/m (Lanczos, {} products), estimated limit 2/sqrt(lambda_max/m) = {limit:.4e} s (m = {MASS:e} kg)",
        c.lambda_max, c.n_products
    );
    let factors: &[f64] = if ci {
        &[0.5, 0.7, 0.9, 1.1, 1.5, 3.0]
    } else {
        &[
            0.25, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5, 2.0, 4.0,
        ]
    };
    let sweep_steps = if ci { 2000 } else { 4000 };
    let mut sweep_index = Vec::new();
    for method in [Method::Verlet, Method::Euler, Method::Fire] {
        for &f in factors {
            let reference = base.clone();
            let dt = f * limit;
            sweep_index.push((method, f, cases.len()));
            cases.push(Case {
                group: "dt sweep",
                name: format!("{method} dt = {f:.2} x limit ({dt:.3e} s), {n_sweep} nodes"),
                job: Box::new(move || {
                    let mut s = settings(TimeStep::Fixed(dt));
                    s.fire_dt = TimeStep::Fixed(dt);
                    relax(Relax {
                        x0: reference.positions().to_vec(),
                        reference,
                        moduli: Moduli::paper(),
                        method,
                        settings: s,
                        criteria: criteria(sweep_steps),
                        raw_dt: method.is_dynamics().then_some(dt),
                    })
                }),
            });
        }
    }

    // 2. Moduli over orders of magnitude, with L-BFGS and with Verlet at dt = auto.
    let n_mod = 162;
    let scales: &[f64] = if ci {
        &[1e-3, 1e3]
    } else {
        &[1e-3, 1e-1, 1e1, 1e3]
    };
    let names: &[&str] = if ci {
        &["K_S", "K_B", "K_V"]
    } else {
        &["K_S", "K_B", "K_A", "K_a", "K_V", "all"]
    };
    for &name in names {
        for &s in scales {
            for method in [Method::Lbfgs, Method::Verlet] {
                let mut m = Moduli::paper();
                match name {
                    "K_S" => m.k_s *= s,
                    "K_B" => m.k_b *= s,
                    "K_A" => m.k_area *= s,
                    "K_a" => m.k_local *= s,
                    "K_V" => m.k_v *= s,
                    _ => {
                        m.k_s *= s;
                        m.k_b *= s;
                        m.k_area *= s;
                        m.k_local *= s;
                        m.k_v *= s;
                    }
                }
                let steps = if method.is_dynamics() { 3000 } else { 5000 };
                cases.push(Case {
                    group: "moduli",
                    name: format!(
                        "{name} x {s:.0e}, {method}{}, {n_mod} nodes",
                        if method.is_dynamics() { " dt=auto" } else { "" }
                    ),
                    job: Box::new(move || {
                        let reference = sphere(n_mod);
                        relax(Relax {
                            x0: reference.positions().to_vec(),
                            reference,
                            moduli: m,
                            method,
                            settings: settings(TimeStep::auto()),
                            criteria: criteria(steps),
                            raw_dt: None,
                        })
                    }),
                });
            }
        }
    }

    // 3. Mesh sizes.
    let sizes: &[(usize, u64)] = if ci {
        &[(162, 3000), (642, 1500)]
    } else {
        &[
            (162, 5000),
            (642, 5000),
            (2562, 3000),
            (10242, 1000),
            (40962, 200),
        ]
    };
    for &(n, steps) in sizes {
        for method in [Method::Lbfgs, Method::Verlet] {
            let steps = if method.is_dynamics() {
                steps.min(1000)
            } else {
                steps
            };
            cases.push(Case {
                group: "mesh size",
                name: format!(
                    "{n} nodes, {method}{}, at most {steps} steps",
                    if method.is_dynamics() { " dt=auto" } else { "" }
                ),
                job: Box::new(move || {
                    let reference = sphere(n);
                    relax(Relax {
                        x0: reference.positions().to_vec(),
                        reference,
                        moduli: Moduli::paper(),
                        method,
                        settings: settings(TimeStep::auto()),
                        criteria: criteria(steps),
                        raw_dt: None,
                    })
                }),
            });
        }
    }

    // 4. Perturbed, badly shaped and flattened starts.
    let n_bad = if ci { 162 } else { 642 };
    type Start = fn(&TriMesh) -> (TriMesh, Vec<Point3<f64>>);
    let mut starts: Vec<(&str, Start)> = vec![
        ("random noise 0.3 x edge (reference: the sphere)", |m| {
            (m.clone(), noisy(m, 0.3, 3))
        }),
        (
            "random noise 1.0 x edge (tangled; reference: the sphere)",
            |m| (m.clone(), noisy(m, 1.0, 4)),
        ),
        (
            "prolate: stretched 4x along z, thin triangles (start = reference)",
            |m| {
                let s = mapped(m, |p| Point3::new(p.x, p.y, 4.0 * p.z));
                let x = s.positions().to_vec();
                (s, x)
            },
        ),
        (
            "sheared: nodes moved along x by 1.5 z (start = reference)",
            |m| {
                let s = mapped(m, |p| Point3::new(p.x + 1.5 * p.z, p.y, p.z));
                let x = s.positions().to_vec();
                (s, x)
            },
        ),
        ("flattened start: z x 0.1 (reference: the sphere)", |m| {
            (
                m.clone(),
                m.positions()
                    .iter()
                    .map(|p| Point3::new(p.x, p.y, 0.1 * p.z))
                    .collect(),
            )
        }),
    ];
    if !ci {
        starts.push(("random noise 0.1 x edge (reference: the sphere)", |m| {
            (m.clone(), noisy(m, 0.1, 2))
        }));
        starts.push(("oblate: squashed to z x 0.25 (start = reference)", |m| {
            let s = mapped(m, |p| Point3::new(p.x, p.y, 0.25 * p.z));
            let x = s.positions().to_vec();
            (s, x)
        }));
        starts.push(("flattened start: z x 0.01 (reference: the sphere)", |m| {
            (
                m.clone(),
                m.positions()
                    .iter()
                    .map(|p| Point3::new(p.x, p.y, 0.01 * p.z))
                    .collect(),
            )
        }));
    }
    for (label, start) in starts {
        for method in [Method::Lbfgs, Method::Fire, Method::Verlet] {
            if ci && method == Method::Fire {
                continue;
            }
            let steps = if method.is_dynamics() { 3000 } else { 5000 };
            cases.push(Case {
                group: "bad start",
                name: format!(
                    "{label}, {method}{}, {n_bad} nodes",
                    if method.is_dynamics() { " dt=auto" } else { "" }
                ),
                job: Box::new(move || {
                    let (reference, x0) = start(&sphere(n_bad));
                    relax(Relax {
                        reference,
                        x0,
                        moduli: Moduli::paper(),
                        method,
                        settings: settings(TimeStep::auto()),
                        criteria: criteria(steps),
                        raw_dt: None,
                    })
                }),
            });
        }
    }

    // Run them.
    let mut table = Table::new(&["group", "case", "outcome", "steps", "wall (s)"]);
    let mut reports = Vec::new();
    let mut failures = 0;
    for case in cases {
        let (report, wall) = run_case(case.job, timeout);
        let text = report.verdict.text();
        println!("  [{}] {}: {text} ({wall:.2} s)", case.group, case.name);
        if report.verdict.failed() {
            failures += 1;
        }
        table.row(vec![
            case.group.into(),
            case.name,
            text,
            report.steps.to_string(),
            format!("{wall:.2}"),
        ]);
        reports.push(report);
    }
    println!("\n{}", table.markdown());

    // Observed limits.
    let mut limits = Table::new(&[
        "method",
        "nodes",
        "estimate 2/sqrt(lambda_max/m) at the sphere (s)",
        "at the disc (s)",
        "largest dt / sphere estimate that ran all steps",
        "blow-ups: dt / estimate (at step)",
    ]);
    for method in [Method::Verlet, Method::Euler] {
        let mine: Vec<(f64, &Report)> = sweep_index
            .iter()
            .filter(|(m, _, _)| *m == method)
            .map(|&(_, f, i)| (f, &reports[i]))
            .collect();
        let unstable: Vec<String> = mine
            .iter()
            .filter(|(_, r)| r.stable == Some(false))
            .map(|(f, r)| format!("{f:.2} ({})", r.steps))
            .collect();
        let first_unstable = mine
            .iter()
            .filter(|(_, r)| r.stable == Some(false))
            .map(|(f, _)| *f)
            .fold(f64::INFINITY, f64::min);
        let stable = mine
            .iter()
            .filter(|(f, r)| r.stable == Some(true) && *f < first_unstable)
            .map(|(f, _)| *f)
            .fold(f64::NAN, f64::max);
        limits.row(vec![
            method.name().into(),
            n_sweep.to_string(),
            format!("{limit:.4e}"),
            format!("{limit_disc:.4e} ({:.2} x)", limit_disc / limit),
            format!("{stable:.2}"),
            if unstable.is_empty() {
                "none".into()
            } else {
                unstable.join(", ")
            },
        ]);
    }
    println!(
        "Observed stability limits ({sweep_steps} steps from the sphere, damping {DAMPING}/s, no move limit; a run that blows up late has reached the stiffer shapes on the way to the disc):\n\n{}",
        limits.markdown()
    );
    println!(
        "{} cases, {failures} failed (panic, hang or non-finite), {:.0} s",
        reports.len(),
        t_start.elapsed().as_secs_f64()
    );
    if failures > 0 {
        bail!("stability: {failures} case(s) panicked, hung or returned non-finite numbers");
    }
    Ok(())
}

/// The sphere's nodes moved by uniform random vectors of up to `amplitude` times the mean
/// edge length in each coordinate.
fn noisy(mesh: &TriMesh, amplitude: f64, seed: u64) -> Vec<Point3<f64>> {
    let edges = mesh.edge_lengths();
    let a = amplitude * edges.iter().sum::<f64>() / edges.len() as f64;
    let mut rng = SplitMix64::new(seed);
    mesh.positions()
        .iter()
        .map(|p| p + Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * a)
        .collect()
}
