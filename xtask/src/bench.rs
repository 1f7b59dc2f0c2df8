//! `cargo xtask bench-accuracy`: wall time against error for each method and tolerance.

use crate::common::{
    Table, quiet_overrides, run_scene, run_scene_with_method, thread_cpu_s, workspace_root,
    write_atomic,
};
use anyhow::{Context, Result};
use erythro::integrate::ModelProblem;
use erythro::integrate::stability::auto_dt;
use erythro::io::plot::{Plot, Series, write_png};
use erythro::mesh::nalgebra::{Matrix3, Point3, Vector3};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `bench-accuracy`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Output folder for the CSV and the plots.
    #[arg(long, default_value = "target/bench-accuracy")]
    pub out: PathBuf,
    /// Mesh sizes (uniform spheres).
    #[arg(long, value_delimiter = ',', default_values_t = [774usize, 2562])]
    pub nodes: Vec<usize>,
    /// Where to write the Markdown report; default `docs/benchmarks.md` in the workspace.
    #[arg(long)]
    pub docs: Option<PathBuf>,
    /// A reduced grid (two tolerances, two steps) for a quick look.
    #[arg(long)]
    pub quick: bool,
}

/// Relative force tolerance of the reference runs.
pub const REFERENCE_TOLERANCE: f64 = 1e-10;
/// Longest model time (s) of a Verlet run.
pub const MAX_MODEL_TIME: f64 = 400.0;

/// RMS distance (m) between two point sets with the same order after the optimal rigid
/// alignment (Kabsch: translation to the centroids, rotation from the SVD of the
/// cross-covariance, reflections excluded).
pub fn aligned_rms(a: &[Point3<f64>], b: &[Point3<f64>]) -> f64 {
    let n = a.len().max(1) as f64;
    let ca = a.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let cb = b.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (p, q) in a.iter().zip(b) {
        h += (p.coords - ca) * (q.coords - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return f64::NAN;
    };
    let d = (vt.transpose() * u.transpose()).determinant().signum();
    let r = vt.transpose() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (r * (p.coords - ca) - (q.coords - cb)).norm_squared())
        .sum();
    (s / n).sqrt()
}

struct Row {
    nodes: usize,
    method: String,
    dt: Option<f64>,
    tol: f64,
    wall_s: f64,
    cpu_s: f64,
    steps: u64,
    evals: u64,
    stopped_by: String,
    energy_err: f64,
    rms_m: f64,
    aspect_err: f64,
}

fn machine() -> String {
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    let cpu = read("/proc/cpuinfo")
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_owned())
        .unwrap_or_else(|| "unknown".into());
    let mem = read("/proc/meminfo")
        .lines()
        .find(|l| l.starts_with("MemTotal"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map(|kb| format!("{:.1} GiB", kb / 1024.0 / 1024.0))
        .unwrap_or_else(|| "unknown".into());
    let threads = std::thread::available_parallelism()
        .map(|n| n.get().to_string())
        .unwrap_or_else(|_| "unknown".into());
    let load = read("/proc/loadavg")
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ");
    let rustc = std::process::Command::new("rustc")
        .arg("-V")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_default();
    format!(
        "- CPU: {cpu}\n- hardware threads (nproc): {threads}\n- memory: {mem}\n\
         - load average at the start (1, 5, 15 min): {load}\n- compiler: {rustc}, release profile\n"
    )
}

/// Runs the benchmark and writes the CSV, plots and the Markdown report.
pub fn run(args: &BenchArgs) -> Result<()> {
    let t0 = Instant::now();
    let machine = machine();
    print!("{machine}");
    let tols: Vec<f64> = if args.quick {
        vec![1e-3, 1e-5]
    } else {
        vec![1e-3, 1e-4, 1e-5, 1e-6, 1e-7]
    };
    let dyn_tols: Vec<f64> = if args.quick {
        vec![1e-3]
    } else {
        vec![1e-3, 1e-4]
    };
    let fractions: Vec<f64> = if args.quick {
        vec![0.5]
    } else {
        vec![0.25, 0.5]
    };
    let damping = erythro::Scene::load("paper-dynamics", &[])?
        .method
        .damping
        .unwrap_or(erythro::integrate::PAPER_DAMPING);
    let mut rows: Vec<Row> = Vec::new();
    let mut notes = Vec::new();
    for &n in &args.nodes {
        let nodes = format!("mesh.nodes={n}");
        let reference = run_scene(
            "paper",
            &quiet_overrides(&[
                &nodes,
                &format!("stop.relative_force={REFERENCE_TOLERANCE:e}"),
                "stop.max_steps=200000",
            ]),
        )?;
        let (prep, refr) = &reference;
        let e_ref = refr.outcome.energy.total;
        let a_ref = refr.shape.aspect_ratio;
        let x_ref = refr.mesh.positions().to_vec();
        let note = format!(
            "{n} nodes: reference L-BFGS to max|F| < {REFERENCE_TOLERANCE:e} x start: {} iterations, \
             stopped by {}, max|F| {:.2e} N, E {:.6e} J, h_max/D {:.4}, {:.1} s",
            refr.outcome.state.iter,
            erythro::form::stop_name(refr.outcome.stop),
            refr.outcome.max_force,
            e_ref,
            a_ref,
            refr.wall_s
        );
        println!("{note}");
        notes.push(note);
        let mut problem = ModelProblem::new(&prep.model);
        let (limit, lambda) = auto_dt(&mut problem, prep.mesh.positions(), 5e-9, 1.0)
            .context("stability estimate")?;
        let note = format!(
            "{n} nodes: lambda_max {lambda:.3e} N/m at the sphere, Verlet limit 2/sqrt(lambda_max/m) = {limit:.3e} s (m = 5e-9 kg)"
        );
        println!("{note}");
        notes.push(note);
        let mut cases: Vec<(String, Vec<String>, Option<f64>, f64)> = Vec::new();
        for &tol in &tols {
            for m in ["lbfgs", "plbfgs", "fire"] {
                // plbfgs (preconditioned L-BFGS) is not a scene method: the scene runs
                // lbfgs's settings and the method is swapped after `prepare`.
                let scene_name = if m == "plbfgs" { "lbfgs" } else { m };
                cases.push((
                    m.into(),
                    vec![format!("method.name=\"{scene_name}\"")],
                    None,
                    tol,
                ));
            }
        }
        for &f in &fractions {
            let dt = f * limit;
            for &tol in &dyn_tols {
                cases.push((
                    "verlet".into(),
                    vec![
                        "method.name=\"verlet\"".into(),
                        format!("method.dt={dt:e}"),
                        format!("method.damping={damping:e}"),
                        format!("stop.max_time={MAX_MODEL_TIME:e}"),
                    ],
                    Some(dt),
                    tol,
                ));
            }
        }
        for (method, mut over, dt, tol) in cases {
            over.push(nodes.clone());
            over.push(format!("stop.relative_force={tol:e}"));
            let steps = dt.map_or(200_000, |dt| (MAX_MODEL_TIME / dt) as u64 + 10);
            over.push(format!("stop.max_steps={steps}"));
            let over: Vec<&str> = over.iter().map(String::as_str).collect();
            let cpu0 = thread_cpu_s();
            let swap = (method == "plbfgs").then_some("plbfgs");
            let result = run_scene_with_method("paper", &quiet_overrides(&over), swap);
            let cpu_s = match (cpu0, thread_cpu_s()) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            };
            let row = match result {
                Ok((_, r)) => Row {
                    cpu_s,
                    nodes: n,
                    method: method.clone(),
                    dt,
                    tol,
                    wall_s: r.wall_s,
                    steps: r.outcome.state.iter,
                    evals: r.outcome.n_gradient_evals,
                    stopped_by: erythro::form::stop_name(r.outcome.stop).into(),
                    energy_err: ((r.outcome.energy.total - e_ref) / e_ref).abs(),
                    rms_m: aligned_rms(r.mesh.positions(), &x_ref),
                    aspect_err: ((r.shape.aspect_ratio - a_ref) / a_ref).abs(),
                },
                Err(e) => Row {
                    nodes: n,
                    method: method.clone(),
                    dt,
                    tol,
                    wall_s: f64::NAN,
                    cpu_s,
                    steps: 0,
                    evals: 0,
                    stopped_by: format!("error: {e:#}").replace(',', ";"),
                    energy_err: f64::NAN,
                    rms_m: f64::NAN,
                    aspect_err: f64::NAN,
                },
            };
            println!(
                "  {n} {method:<6} dt {:<9} tol {tol:.0e}: {:.2} s ({:.2} s CPU), {} evals, {}, dE {:.2e}, rms {:.2e} m, aspect {:.2e}",
                dt.map(|d| format!("{d:.2e}")).unwrap_or_else(|| "-".into()),
                row.wall_s,
                row.cpu_s,
                row.evals,
                row.stopped_by,
                row.energy_err,
                row.rms_m,
                row.aspect_err
            );
            rows.push(row);
        }
    }

    std::fs::create_dir_all(&args.out).with_context(|| format!("{}", args.out.display()))?;
    let mut csv = String::from(
        "nodes,method,dt_s,relative_force_tolerance,wall_s,cpu_s,steps,force_evaluations,stopped_by,energy_rel_error,rms_node_distance_m,aspect_rel_error\n",
    );
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:e},{:e},{:e},{},{},{},{:e},{:e},{:e}",
            r.nodes,
            r.method,
            r.dt.map(|d| format!("{d:e}")).unwrap_or_default(),
            r.tol,
            r.wall_s,
            r.cpu_s,
            r.steps,
            r.evals,
            r.stopped_by,
            r.energy_err,
            r.rms_m,
            r.aspect_err
        );
    }
    write_atomic(&args.out.join("bench_accuracy.csv"), &csv)?;

    let mut md = String::from(
        "# Run time against error\n\nGenerated by `cargo xtask bench-accuracy` (see the README's section for \
         developers). Each method (`lbfgs`, `plbfgs` = L-BFGS preconditioned by 0.1 L^2 + L + 0.1 I of the mesh's graph Laplacian L with the global-area mode, `fire`, `verlet`) relaxes the `paper` scene (Table 1 moduli, V0 = 94 um^3, the \
         same seeded start) on a uniform sphere to a relative force tolerance (max|F| below \
         the tolerance times max|F| at the start); errors are against a tightly converged \
         L-BFGS reference on the same mesh: the relative energy error, the RMS node distance \
         after the optimal rigid alignment (Kabsch) and the relative error of h_max/D. Verlet \
         runs use m = 5 ug, the damping of `paper-dynamics` and a step that is a fraction of \
         the stability limit estimated at the sphere; they stop at 400 s of model time at the \
         latest. Wall times include the saddle probe of the minimisers and the stability \
         estimate; criterion benches (`cargo bench`) remain the source of per-kernel numbers.\n\n\
         ## Machine\n\n",
    );
    md.push_str(&machine);
    let _ = writeln!(
        md,
        "- Verlet damping: {damping} /s (the `paper-dynamics` scene's)"
    );
    md.push_str(
        "\nThe machine was shared with other jobs while this ran (see the load average), so wall \
         times carry noise; the CPU time of the running thread (from /proc/thread-self/stat, \
         10 ms resolution; every run here is serial) is the steadier measure and the one \
         the Pareto front and the plots use.\n\n## References\n\n",
    );
    for n in &notes {
        let _ = writeln!(md, "- {n}");
    }
    for &n in &args.nodes {
        let mut t = Table::new(&[
            "method",
            "dt (s)",
            "tolerance",
            "wall (s)",
            "CPU (s)",
            "force evals",
            "stopped by",
            "energy error",
            "RMS distance (um)",
            "h_max/D error",
            "Pareto",
        ]);
        let mine: Vec<&Row> = rows.iter().filter(|r| r.nodes == n).collect();
        let front = pareto(&mine);
        for (i, r) in mine.iter().enumerate() {
            t.row(vec![
                r.method.clone(),
                r.dt.map(|d| format!("{d:.2e}"))
                    .unwrap_or_else(|| "-".into()),
                format!("{:.0e}", r.tol),
                format!("{:.2}", r.wall_s),
                format!("{:.2}", r.cpu_s),
                r.evals.to_string(),
                r.stopped_by.clone(),
                format!("{:.1e}", r.energy_err),
                format!("{:.1e}", r.rms_m * 1e6),
                format!("{:.1e}", r.aspect_err),
                if front.contains(&i) { "yes" } else { "" }.into(),
            ]);
        }
        let mut on_front: Vec<&str> = front.iter().map(|&i| mine[i].method.as_str()).collect();
        on_front.sort_unstable();
        on_front.dedup();
        let fastest = |m: &str, limit: f64| {
            mine.iter()
                .filter(|r| r.method == m && r.rms_m <= limit)
                .map(|r| r.cpu_s)
                .fold(f64::INFINITY, f64::min)
        };
        let _ = writeln!(
            md,
            "\n## {n} nodes\n\nOn the Pareto front (CPU time against RMS distance): {}. \
             Least CPU time to an RMS distance below 1 nm: L-BFGS {:.2} s, preconditioned \
             L-BFGS {:.2} s, FIRE {:.2} s, Verlet {:.2} s (inf: not reached).\n\n{}",
            on_front.join(", "),
            fastest("lbfgs", 1e-9),
            fastest("plbfgs", 1e-9),
            fastest("fire", 1e-9),
            fastest("verlet", 1e-9),
            t.markdown()
        );
        println!("\n{n} nodes:\n{}", t.markdown());
        // The plot: log10 of the wall time against the RMS distance on a log axis.
        let point = |r: &Row| (r.cpu_s.max(0.01).log10(), r.rms_m * 1e6);
        let mut series = Vec::new();
        for m in ["lbfgs", "fire", "fire2", "verlet"] {
            let pts: Vec<(f64, f64)> = mine
                .iter()
                .filter(|r| r.method == m && r.rms_m > 0.0)
                .map(|r| point(r))
                .collect();
            if !pts.is_empty() {
                series.push(Series::markers(m, pts));
            }
        }
        let mut fp: Vec<(f64, f64)> = front.iter().map(|&i| point(mine[i])).collect();
        fp.sort_by(|a, b| a.0.total_cmp(&b.0));
        series.push(Series::line("Pareto front", fp));
        let file = format!("pareto_{n}.png");
        write_png(
            &args.out.join(&file),
            &Plot {
                title: format!("Run time against error, paper model, {n} nodes"),
                x_label: "log10(CPU time / s)".into(),
                y_label: "RMS node distance to the reference (um)".into(),
                log_y: true,
                equal_aspect: false,
                series,
            },
        )?;
    }
    let _ = writeln!(
        md,
        "\nThe CSV and the log-log plots of CPU time against RMS distance (`pareto_N.png`, \
         the Pareto front drawn as a line) are written to the output folder \
         (default `target/bench-accuracy`). Whole run: {:.0} s.",
        t0.elapsed().as_secs_f64()
    );
    let docs = args
        .docs
        .clone()
        .unwrap_or_else(|| workspace_root().join("docs/benchmarks.md"));
    write_atomic(&docs, &md)?;
    println!(
        "wrote {}, {} and {}",
        args.out.join("bench_accuracy.csv").display(),
        args.out.join("pareto_N.png").display(),
        docs.display()
    );
    Ok(())
}

/// Indices of the rows no other row beats in both wall time and RMS distance.
fn pareto(rows: &[&Row]) -> Vec<usize> {
    (0..rows.len())
        .filter(|&i| {
            let a = rows[i];
            a.rms_m.is_finite()
                && !rows.iter().any(|b| {
                    b.rms_m.is_finite()
                        && b.cpu_s <= a.cpu_s
                        && b.rms_m <= a.rms_m
                        && (b.cpu_s < a.cpu_s || b.rms_m < a.rms_m)
                })
        })
        .collect()
}
