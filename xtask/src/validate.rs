//! `cargo xtask validate`: the built-in scenes against Evans & Fung, the agreement of the
//! paper's minimiser and dynamics, a finite-difference gradient check and mesh convergence.

use crate::common::{
    Reference, SplitMix64, Table, quiet_overrides, run_scene, run_scene_with_method, um,
    write_atomic,
};
use anyhow::{Context, Result, bail};
use erythro::energy::{Model, Moduli};
use erythro::form::{Relaxed, cross_section, evans_fung_section};
use erythro::io::plot::{Plot, Series, write_png};
use erythro::mesh::generate::geodesic;
use erythro::mesh::nalgebra::{Point3, Vector3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Output folder for validation.md and the cross-section plots.
    #[arg(long, default_value = "target/validation")]
    pub out: PathBuf,
    /// Run paper-dynamics with the paper's dt = 1e-5 s (25 million steps, about 30 min)
    /// instead of dt = 4e-3 s.
    #[arg(long)]
    pub faithful: bool,
    /// Finest geodesic frequency of the convergence study: the meshes are (f/4, 0), (f/2, 0)
    /// and (f, 0); 32 gives 642, 2562 and 10242 nodes.
    #[arg(long, default_value_t = 32)]
    pub finest: u32,
}

/// Relative tolerance on D, h_max and the centre thickness between `paper` and
/// `paper-dynamics`.
pub const SAME_SHAPE_TOLERANCE: f64 = 0.01;
/// Largest relative distance of the `paper` aspect ratio from Evans & Fung's.
pub const ASPECT_TOLERANCE: f64 = 0.10;
/// Largest finite-difference gradient error, relative to the largest gradient entry.
pub const GRADIENT_TOLERANCE: f64 = 1e-6;
/// Relative force tolerance of the convergence runs (the scene's 1e-7 takes L-BFGS more
/// than 20,000 iterations at 10,242 nodes; at 1e-5 the measures are within 0.2 % of the
/// state after 20,000 iterations, far below the differences between meshes).
pub const CONVERGENCE_TOLERANCE: f64 = 1e-5;
/// Method of the convergence runs: the preconditioned `plbfgs`. It reaches the shapes of
/// the `paper` scene's own plain L-BFGS within 0.2 % (h_centre at 10,242 nodes 1.3775
/// against 1.3753 um) in less than half the time (12,853 iterations and 24 s against
/// 31,361 and 44 s at 10,242 nodes).
pub const CONVERGENCE_METHOD: &str = "plbfgs";
/// dt (s) of the shortened paper-dynamics run.
pub const SHORT_DT: f64 = 4e-3;

struct SceneRun {
    name: String,
    relaxed: Relaxed,
    note: String,
}

fn rel(a: f64, b: f64) -> f64 {
    a / b - 1.0
}

fn err_cell(value: f64, m: crate::common::Measured) -> String {
    format!(
        "{:+.1} % ({:+.2} SD)",
        100.0 * rel(value, m.mean),
        (value - m.mean) / m.sd
    )
}

/// Central finite-difference check of the full model's gradient at a perturbed, squashed
/// sphere: the largest difference relative to the largest gradient entry.
pub fn gradient_check(freq: u32, moduli: Moduli, seed: u64) -> Result<(usize, f64)> {
    let radius = 3.27e-6;
    let mesh = geodesic(freq, 0, radius)?;
    let model = Model::new(&mesh, moduli)?;
    let mut rng = SplitMix64::new(seed);
    let x: Vec<Point3<f64>> = mesh
        .positions()
        .iter()
        .map(|p| {
            let noise = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
            Point3::new(p.x * 1.1, p.y * 0.95, p.z * 0.7) + noise * (0.02 * radius)
        })
        .collect();
    let mut ws = model.workspace();
    let mut g = vec![Vector3::zeros(); x.len()];
    let status = model.gradient_into(&x, &mut g, &mut ws);
    if !status.is_ok() {
        bail!("gradient check: the perturbed sphere cannot be evaluated: {status:?}");
    }
    let edges = mesh.edge_lengths();
    let h = 1e-5 * edges.iter().sum::<f64>() / edges.len() as f64;
    let gmax = g
        .iter()
        .flat_map(|v| v.iter())
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let mut worst = 0.0f64;
    let mut xp = x.clone();
    for i in 0..x.len() {
        for k in 0..3 {
            let mut e = |d: f64, xp: &mut Vec<Point3<f64>>| {
                xp[i][k] = x[i][k] + d;
                let ev = model.energy(xp, &mut ws);
                xp[i][k] = x[i][k];
                ev.energies.total()
            };
            let fd = (e(h, &mut xp) - e(-h, &mut xp)) / (2.0 * h);
            worst = worst.max((fd - g[i][k]).abs());
        }
    }
    Ok((x.len(), worst / gmax))
}

fn section_plot(path: &Path, title: &str, series: Vec<Series>) -> Result<()> {
    let mut all = series;
    let ef = evans_fung_section(400)
        .iter()
        .map(|&(x, z)| (x * 1e6, z * 1e6))
        .collect();
    all.push(Series::line("Evans & Fung 1972", ef));
    let plot = Plot {
        title: title.into(),
        x_label: "x (um)".into(),
        y_label: "z (um)".into(),
        log_y: false,
        equal_aspect: true,
        series: all,
    };
    write_png(path, &plot)?;
    Ok(())
}

fn section_um(r: &Relaxed) -> Vec<(f64, f64)> {
    cross_section(&r.mesh, &r.shape)
        .iter()
        .map(|&(x, z)| (x * 1e6, z * 1e6))
        .collect()
}

/// Runs the validation; prints the tables and writes `validation.md` into `args.out`.
pub fn run(args: &ValidateArgs) -> Result<()> {
    let t0 = Instant::now();
    let reference = Reference::load()?;
    println!("Evans & Fung 1972 from {}", reference.source);
    let dt = if args.faithful { 1e-5 } else { SHORT_DT };
    let mut runs = Vec::new();
    for name in ["paper", "paper-dynamics", "physiological"] {
        let mut extra = Vec::new();
        let mut note = String::new();
        if name == "paper-dynamics" {
            let scene = erythro::Scene::load(name, &[])?;
            let t_end = scene.stop.max_time.unwrap_or(250.0);
            let steps = (t_end / dt).ceil() as u64 + 10;
            extra.push(format!("method.dt={dt:e}"));
            extra.push(format!("stop.max_steps={steps}"));
            note = format!(
                "paper-dynamics: dt = {dt:e} s over {t_end} s ({steps} steps at most){}",
                if args.faithful {
                    " (the paper's step)"
                } else {
                    "; the paper's dt = 1e-5 s with --faithful (about 30 min)"
                }
            );
            println!("{note}");
        }
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        let (prepared, relaxed) = run_scene(name, &quiet_overrides(&extra))?;
        if name == "physiological" {
            let m = prepared.membrane.moduli();
            note = format!(
                "physiological: K_B = {:e} N, K_V = {:e} N/m^2 (read from the scene)",
                m.k_b, m.k_v
            );
            println!("{note}");
        }
        println!("  {name}: {}", run_line(&relaxed, "steps"));
        runs.push(SceneRun {
            name: name.into(),
            relaxed,
            note,
        });
    }

    let mut table = Table::new(&[
        "scene",
        "nodes",
        "D (um)",
        "D err",
        "h_max (um)",
        "h_max err",
        "h_centre (um)",
        "h_centre err",
        "h_max/D",
        "h_max/D err",
        "reduced volume",
        "biconcave",
        "E_total (J)",
        "time (s)",
    ]);
    for r in &runs {
        let s = &r.relaxed.shape;
        table.row(vec![
            r.name.clone(),
            r.relaxed.mesh.n_vertices().to_string(),
            um(s.diameter, 3),
            err_cell(s.diameter, reference.diameter),
            um(s.thickness_max, 3),
            err_cell(s.thickness_max, reference.h_max),
            um(s.thickness_centre, 3),
            err_cell(s.thickness_centre, reference.centre),
            format!("{:.4}", s.aspect_ratio),
            format!("{:+.1} %", 100.0 * rel(s.aspect_ratio, reference.aspect)),
            format!("{:.4}", s.reduced_volume),
            if s.biconcave { "yes" } else { "no" }.into(),
            format!("{:.5e}", r.relaxed.outcome.energy.total),
            format!("{:.2}", r.relaxed.wall_s),
        ]);
    }
    let (d, h, c) = (reference.diameter, reference.h_max, reference.centre);
    table.row(vec![
        "Evans & Fung 1972".into(),
        "".into(),
        format!("{} +- {}", um(d.mean, 2), um(d.sd, 2)),
        "".into(),
        format!("{} +- {}", um(h.mean, 2), um(h.sd, 2)),
        "".into(),
        format!("{} +- {}", um(c.mean, 2), um(c.sd, 2)),
        "".into(),
        format!("{:.3}", reference.aspect),
        "".into(),
        "0.644".into(),
        "yes".into(),
        "".into(),
        "".into(),
    ]);
    println!("\n{}", table.markdown());

    // Checks.
    let mut checks: Vec<(String, bool)> = Vec::new();
    let paper = &runs[0].relaxed.shape;
    checks.push(("paper is biconcave".into(), paper.biconcave));
    let aspect_err = rel(paper.aspect_ratio, reference.aspect);
    checks.push((
        format!(
            "paper h_max/D {:.4} within {:.0} % of {:.3} ({:+.1} %)",
            paper.aspect_ratio,
            100.0 * ASPECT_TOLERANCE,
            reference.aspect,
            100.0 * aspect_err
        ),
        aspect_err.abs() <= ASPECT_TOLERANCE,
    ));
    let phys = &runs[2].relaxed.shape;
    for (what, v, m) in [
        ("D", phys.diameter, d),
        ("h_max", phys.thickness_max, h),
        ("centre thickness", phys.thickness_centre, c),
    ] {
        checks.push((
            format!(
                "physiological {what} {} um within one SD of {} +- {} um",
                um(v, 3),
                um(m.mean, 2),
                um(m.sd, 2)
            ),
            (v - m.mean).abs() <= m.sd,
        ));
    }
    let dynamics = &runs[1].relaxed.shape;
    for (what, a, b) in [
        ("D", paper.diameter, dynamics.diameter),
        ("h_max", paper.thickness_max, dynamics.thickness_max),
        ("centre", paper.thickness_centre, dynamics.thickness_centre),
    ] {
        let e = rel(b, a);
        checks.push((
            format!(
                "paper-dynamics {what} within {:.0} % of paper ({} against {} um, {:+.2} %)",
                100.0 * SAME_SHAPE_TOLERANCE,
                um(b, 3),
                um(a, 3),
                100.0 * e
            ),
            e.abs() <= SAME_SHAPE_TOLERANCE,
        ));
    }
    checks.push(("paper-dynamics is biconcave".into(), dynamics.biconcave));
    let mut gradient_rows =
        Table::new(&["model", "nodes", "max abs(FD - analytic) / max abs(grad)"]);
    let physiological = erythro::Scene::load("physiological", &[])?;
    let physiological_moduli = erythro::physics::Membrane::new(
        &physiological,
        &erythro::form::initial_mesh(&physiological)?,
    )?
    .moduli();
    for (label, m) in [
        ("paper (Table 1)", Moduli::paper()),
        ("physiological", physiological_moduli),
    ] {
        let (n, e) = gradient_check(4, m, 11)?;
        gradient_rows.row(vec![label.into(), n.to_string(), format!("{e:.2e}")]);
        checks.push((
            format!(
                "gradient of the full {label} model, central differences on a perturbed {n}-node sphere: {e:.2e} <= {GRADIENT_TOLERANCE:e}"
            ),
            e <= GRADIENT_TOLERANCE,
        ));
    }
    println!("{}", gradient_rows.markdown());

    // Mesh convergence.
    let freqs = [args.finest / 4, args.finest / 2, args.finest];
    if freqs[0] == 0 {
        bail!("--finest {} must be at least 4", args.finest);
    }
    let (conv, ctable) = convergence_study(freqs, "paper", &[])?;
    println!(
        "Mesh convergence (paper model, geodesic meshes, {CONVERGENCE_METHOD} to {CONVERGENCE_TOLERANCE:e}; p = log2(|m1 - m2| / |m2 - m3|)):\n\n{}",
        ctable.markdown()
    );
    // The same with kappa held (K_B = 8 sqrt(3) kappa / a on each mesh), kappa that of the
    // paper's constants on its 774-node sphere: the cell converges with the mesh.
    let paper_scene = erythro::Scene::load("paper", &[])?;
    let kappa =
        erythro::physics::Membrane::new(&paper_scene, &erythro::form::initial_mesh(&paper_scene)?)?
            .physical
            .kappa_j;
    let held = [format!("model.kappa={kappa:e}")];
    let (kconv, ktable) = convergence_study(freqs, "paper, kappa held", &held)?;
    println!(
        "Mesh convergence with kappa held at {kappa:.4e} J (K_B from kappa on each mesh):\n\n{}",
        ktable.markdown()
    );
    type Measure = fn(&Relaxed) -> f64;
    let shape: [(&str, Measure); 3] = [
        ("D", |r| r.shape.diameter),
        ("h_max", |r| r.shape.thickness_max),
        ("h_centre", |r| r.shape.thickness_centre),
    ];
    // The criterion is between 2,562 and 10,242 nodes: coarser meshes (--finest 16) are not
    // in the converged range yet.
    for (name, get) in shape
        .into_iter()
        .filter(|_| kconv[1].mesh.n_vertices() >= 2562)
    {
        let (a, b) = (get(&kconv[1]), get(&kconv[2]));
        let change = (b / a - 1.0).abs();
        checks.push((
            format!(
                "kappa held: {name} changes by {:.2} % from {} to {} nodes (at most 1 %)",
                100.0 * change,
                kconv[1].mesh.n_vertices(),
                kconv[2].mesh.n_vertices()
            ),
            change <= 0.01,
        ));
    }

    // Outputs.
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}", args.out.display()))?;
    let mut pngs = Vec::new();
    for r in &runs {
        let file = format!("cross_section_{}.png", r.name);
        section_plot(
            &args.out.join(&file),
            &format!("Cross-section through the short axis ({})", r.name),
            vec![Series::markers(r.name.clone(), section_um(&r.relaxed))],
        )?;
        pngs.push((r.name.clone(), file));
    }
    let file = "cross_section_convergence.png".to_string();
    section_plot(
        &args.out.join(&file),
        "Cross-section of the paper model on geodesic meshes",
        conv.iter()
            .map(|r| Series::line(format!("{} nodes", r.mesh.n_vertices()), section_um(r)))
            .collect(),
    )?;
    pngs.push(("mesh convergence".into(), file));

    let passed = checks.iter().all(|c| c.1);
    let mut md = String::from("# erythro validation\n\n");
    let _ = writeln!(
        md,
        "Generated by `cargo xtask validate{}` in {:.0} s. Evans & Fung 1972 from {}.\n",
        if args.faithful { " --faithful" } else { "" },
        t0.elapsed().as_secs_f64(),
        reference.source
    );
    for r in &runs {
        if !r.note.is_empty() {
            let _ = writeln!(md, "- {}", r.note);
        }
    }
    let _ = writeln!(
        md,
        "\nErrors are relative to the Evans-Fung mean and in units of its SD; h_max/D against \
         {:.3} (integrated formula).\n\n{}",
        reference.aspect,
        table.markdown()
    );
    let _ = writeln!(md, "## Checks\n");
    for (what, ok) in &checks {
        let _ = writeln!(md, "- {} {}", if *ok { "PASS" } else { "FAIL" }, what);
    }
    let _ = writeln!(
        md,
        "\n## Gradient check\n\nCentral differences (h = 1e-5 x the mean edge) of the total \
         energy on a geodesic sphere squashed to (1.1, 0.95, 0.7) and perturbed by 2 % of R at \
         every node, against the analytic gradient.\n\n{}",
        gradient_rows.markdown()
    );
    let _ = writeln!(
        md,
        "## Mesh convergence\n\nThe paper scene on geodesic meshes ({}, 0), ({}, 0), ({}, 0), \
         relaxed by {CONVERGENCE_METHOD} to max|F| < {CONVERGENCE_TOLERANCE:e} x its start; observed order \
         p = log2(|m1 - m2| / |m2 - m3|) (the edge halves at each refinement).\n\n{}",
        freqs[0],
        freqs[1],
        freqs[2],
        ctable.markdown()
    );
    let _ = writeln!(
        md,
        "With kappa held at {kappa:.4e} J (K_B = 8 sqrt(3) kappa / a on each mesh, `docs/model.md`, \
         \"Physical moduli\"):\n\n{}",
        ktable.markdown()
    );
    let _ = writeln!(md, "## Cross-sections\n");
    for (name, file) in &pngs {
        let _ = writeln!(md, "![{name}]({file})\n");
    }
    write_atomic(&args.out.join("validation.md"), &md)?;

    println!("Checks:");
    for (what, ok) in &checks {
        println!("  {} {what}", if *ok { "PASS" } else { "FAIL" });
    }
    println!(
        "wrote {} ({:.0} s in all)",
        args.out.join("validation.md").display(),
        t0.elapsed().as_secs_f64()
    );
    if !passed {
        let n = checks.iter().filter(|c| !c.1).count();
        bail!("validation failed: {n} check(s) failed (see above)");
    }
    Ok(())
}

/// `N nodes, K <steps>, T s, stopped by X`: the progress line of one relaxation.
/// The paper scene relaxed on the geodesic meshes `(f, 0)` of `freqs`, with the `model`
/// overrides, and the table of its measures with their observed order.
fn convergence_study(
    freqs: [u32; 3],
    label: &str,
    model: &[String],
) -> Result<(Vec<Relaxed>, Table)> {
    let mut conv = Vec::new();
    for f in freqs {
        let mut extra = vec![
            "mesh.kind=\"geodesic\"".to_string(),
            format!("mesh.geodesic=[{f},0]"),
            format!("stop.relative_force={CONVERGENCE_TOLERANCE:e}"),
            "stop.max_steps=100000".to_string(),
        ];
        extra.extend(model.iter().cloned());
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        let (_, relaxed) =
            run_scene_with_method("paper", &quiet_overrides(&extra), Some(CONVERGENCE_METHOD))
                .with_context(|| format!("convergence run on geodesic ({f}, 0)"))?;
        println!(
            "  {label} on geodesic ({f},0): {}",
            run_line(&relaxed, "iterations")
        );
        conv.push(relaxed);
    }
    let mut ctable = Table::new(&["measure"]);
    for r in &conv {
        ctable.header.push(format!("{} nodes", r.mesh.n_vertices()));
    }
    ctable.header.push("order p".into());
    type Get = fn(&Relaxed) -> f64;
    let measures: [(&str, Get, f64); 8] = [
        ("D (um)", |r| r.shape.diameter, 1e6),
        ("h_max (um)", |r| r.shape.thickness_max, 1e6),
        ("h_centre (um)", |r| r.shape.thickness_centre, 1e6),
        ("h_max/D", |r| r.shape.aspect_ratio, 1.0),
        ("reduced volume", |r| r.shape.reduced_volume, 1.0),
        ("E_total (1e-18 J)", |r| r.outcome.energy.total, 1e18),
        ("iterations", |r| r.outcome.state.iter as f64, 1.0),
        ("time (s)", |r| r.wall_s, 1.0),
    ];
    for (label, get, scale) in measures {
        let v: Vec<f64> = conv.iter().map(get).collect();
        let mut row = vec![label.to_string()];
        row.extend(v.iter().map(|x| match label {
            "iterations" => format!("{x:.0}"),
            "time (s)" => format!("{x:.2}"),
            _ => format!("{:.5}", x * scale),
        }));
        if matches!(label, "time (s)" | "iterations") {
            row.push(String::new());
        } else {
            let p = ((v[0] - v[1]).abs() / (v[1] - v[2]).abs()).log2();
            row.push(if p.is_finite() {
                format!("{p:.2}")
            } else {
                "n/a".into()
            });
        }
        ctable.row(row);
    }
    Ok((conv, ctable))
}

fn run_line(r: &Relaxed, steps: &str) -> String {
    format!(
        "{} nodes, {} {steps}, {:.2} s, stopped by {}",
        r.mesh.n_vertices(),
        r.outcome.state.iter,
        r.wall_s,
        erythro::form::stop_name(r.outcome.stop)
    )
}
