//! `erythro energy`: the membrane energies and forces of a mesh under the paper's model, and
//! with `--repeat` the wall time of one evaluation.

use anyhow::{Context, bail};
use erythro_energy::{Backend, Model, Moduli, Status};
use erythro_mesh::nalgebra::Vector3;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `erythro energy`.
#[derive(Debug, clap::Args)]
pub struct EnergyArgs {
    /// The mesh file (format by extension: .ply, .stl, .obj, .off, COMSOL .mphtxt, ...).
    pub mesh: PathBuf,
    /// Reference (rest) mesh for L0, A_n0 and A0, with the same connectivity. Default: the
    /// mesh itself.
    #[arg(long, value_name = "REF")]
    pub reference: Option<PathBuf>,
    /// Override moduli of the paper's Table 1: `K_S`, `K_B`, `K_A`, `K_a`, `K_V` (SI) or the
    /// target volume `V0` (m^3), e.g. `--set K_B=2e-11 K_V=0`. A modulus of 0 removes its term.
    #[arg(long = "set", value_name = "KEY=VALUE", num_args = 1.., action = clap::ArgAction::Append)]
    pub set: Vec<String>,
    /// How the terms are evaluated: `auto` (the fused kernel for the paper's terms),
    /// `reference` (every term by its reference implementation) or `fused`.
    #[arg(long, value_name = "NAME", default_value = "auto")]
    pub backend: Backend,
    /// Length unit of the mesh files' coordinates: m, mm or um. Without it they are read as
    /// metres and a mesh that is not 100 nm to 1 mm across is refused (a file in
    /// micrometres read as metres); `--unit m` accepts any size on purpose.
    #[arg(long, value_name = "UNIT")]
    pub unit: Option<erythro_io::LengthUnit>,
    /// Print the numbers as one JSON object (SI units).
    #[arg(long)]
    pub json: bool,
    /// Write per-node forces (N) to this CSV file: fx,fy,fz then |F| of each enabled term.
    #[arg(long, value_name = "FILE.csv")]
    pub forces: Option<PathBuf>,
    /// Evaluate energy and forces N times (N >= 1) and report the fastest evaluation's wall
    /// time as `seconds_per_evaluation`.
    #[arg(long, value_name = "N")]
    pub repeat: Option<u64>,
}

/// The numbers of `erythro energy --json`, SI units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EnergyReport {
    /// Per-term and total energies, flattened into the JSON as `E_S` ... `E_total`.
    #[serde(flatten)]
    pub energy: erythro::form::EnergyTerms,
    /// The backend that evaluated the terms.
    pub backend: String,
    /// Surface area (m^2).
    pub area_m2: f64,
    /// Enclosed volume (m^3).
    pub volume_m3: f64,
    /// Largest total force on a node (N).
    pub max_force_n: f64,
    /// Wall time of one evaluation of energy and forces (s), the fastest of `--repeat N`;
    /// absent without `--repeat`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seconds_per_evaluation: Option<f64>,
}

/// Applies `KEY=VALUE` overrides to `moduli`.
pub fn apply_overrides(mut moduli: Moduli, items: &[String]) -> anyhow::Result<Moduli> {
    for item in items {
        let Some((key, value)) = item.split_once('=') else {
            bail!("--set {item:?}: expected KEY=VALUE, e.g. K_B=2e-11");
        };
        let v: f64 = value
            .trim()
            .parse()
            .with_context(|| format!("--set {item:?}: {value:?} is not a number"))?;
        let slot = match key.trim() {
            "K_S" => &mut moduli.k_s,
            "K_B" => &mut moduli.k_b,
            "K_A" => &mut moduli.k_area,
            "K_a" => &mut moduli.k_local,
            "K_V" => &mut moduli.k_v,
            "V0" => &mut moduli.v0,
            other => {
                bail!("--set {item:?}: unknown key {other:?} (keys: K_S, K_B, K_A, K_a, K_V, V0)")
            }
        };
        *slot = v;
    }
    moduli.validate().context("invalid moduli after --set")?;
    Ok(moduli)
}

/// Runs `erythro energy`.
pub fn run(args: EnergyArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    if args.repeat == Some(0) {
        bail!("--repeat 0: the energy must be evaluated at least once (N >= 1)");
    }
    let moduli = apply_overrides(Moduli::paper(), &args.set)?;
    if let Some(path) = &args.forces {
        let mut inputs = vec![args.mesh.as_path()];
        inputs.extend(args.reference.as_deref());
        crate::check_output(path, &inputs, false)?;
    }
    let options = erythro_io::ReadOptions::for_cell(args.unit);
    let mesh = erythro_io::read_mesh_with(&args.mesh, &options)
        .with_context(|| format!("cannot read the mesh {}", args.mesh.display()))?;
    let model = match &args.reference {
        None => Model::new(&mesh, moduli),
        Some(path) => {
            let reference = erythro_io::read_mesh_with(path, &options)
                .with_context(|| format!("cannot read the reference mesh {}", path.display()))?;
            Model::with_reference(&mesh, &reference, moduli)
        }
    }
    .and_then(|m| m.with_backend(args.backend))
    .with_context(|| format!("cannot build the energy model of {}", args.mesh.display()))?;

    let x = mesh.positions();
    let n = x.len();
    let mut ws = model.workspace();
    let mut grad = vec![Vector3::zeros(); n];
    let mut timed = || {
        let start = Instant::now();
        let ev = model.energy_and_gradient_into(x, &mut grad, &mut ws);
        (ev, start.elapsed().as_secs_f64())
    };
    let (ev, mut best) = timed();
    check_status(ev.status, &args.mesh)?;
    // The same positions give the same evaluation, so the repeats only time it.
    for _ in 1..args.repeat.unwrap_or(1) {
        best = best.min(timed().1);
    }
    let max_force = grad.iter().map(|g| g.norm()).fold(0.0, f64::max);
    let e = ev.energies;
    let report = EnergyReport {
        energy: erythro::form::EnergyTerms::new(&model, &e),
        backend: args.backend.name().to_owned(),
        area_m2: mesh.area(),
        volume_m3: mesh.volume(),
        max_force_n: max_force,
        seconds_per_evaluation: args.repeat.map(|_| best),
    };

    if let Some(path) = &args.forces {
        let mut columns: Vec<(String, Vec<f64>)> = Vec::new();
        let mut g = vec![Vector3::zeros(); n];
        for term in model.terms() {
            g.fill(Vector3::zeros());
            check_status(term.accumulate_gradient(x, &mut g, &mut ws), &args.mesh)?;
            let name = match term.name().strip_prefix("E_") {
                Some(rest) => format!("F_{rest}"),
                None => format!("F_{}", term.name()),
            };
            columns.push((name, g.iter().map(|v| v.norm()).collect()));
        }
        write_forces(path, &grad, &columns).with_context(|| {
            crate::RunFailed(format!("cannot write the forces {}", path.display()))
        })?;
    }

    if args.json {
        serde_json::to_writer_pretty(&mut *stdout, &report)?;
        writeln!(stdout)?;
    } else {
        writeln!(
            stdout,
            "mesh      {} ({} vertices, {} faces)",
            args.mesh.display(),
            n,
            mesh.n_faces()
        )?;
        for (name, value) in model.named(&e) {
            writeln!(stdout, "{name:<9} {value:.9e} J")?;
        }
        writeln!(stdout, "E_total   {:.9e} J", report.energy.e_total)?;
        writeln!(stdout, "area      {:.9e} m^2", report.area_m2)?;
        writeln!(stdout, "volume    {:.9e} m^3", report.volume_m3)?;
        writeln!(stdout, "max |F|   {:.9e} N", report.max_force_n)?;
        if let (Some(t), Some(n)) = (report.seconds_per_evaluation, args.repeat) {
            writeln!(
                stdout,
                "time      {t:.3e} s per evaluation (fastest of {n})"
            )?;
        }
        if let Some(path) = &args.forces {
            writeln!(stdout, "forces    {}", path.display())?;
        }
    }
    Ok(())
}

fn check_status(status: Status, mesh: &Path) -> anyhow::Result<()> {
    match status {
        Status::Ok => Ok(()),
        Status::FoldedHinge { hinge, cos } => bail!(
            "{}: hinge {hinge} is folded (n1.n2 = {cos}): the bending energy diverges",
            mesh.display()
        ),
        Status::DegenerateFace { face } => {
            bail!("{}: face {face} has (near) zero area", mesh.display())
        }
        Status::NonFinite => bail!("{}: the energy or a force is not finite", mesh.display()),
    }
}

/// Writes the CSV next to `path` under a temporary name, then renames it over `path`, so a
/// failed run never leaves a half-written file.
fn write_forces(
    path: &Path,
    total: &[Vector3<f64>],
    terms: &[(String, Vec<f64>)],
) -> anyhow::Result<()> {
    let file_name = path
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        write!(w, "fx,fy,fz")?;
        for (name, _) in terms {
            write!(w, ",{name}")?;
        }
        writeln!(w)?;
        for (i, g) in total.iter().enumerate() {
            let f = -g;
            write!(w, "{:e},{:e},{:e}", f.x, f.y, f.z)?;
            for (_, column) in terms {
                write!(w, ",{:e}", column[i])?;
            }
            writeln!(w)?;
        }
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    Ok(result?)
}
