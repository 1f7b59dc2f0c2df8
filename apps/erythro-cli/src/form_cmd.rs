//! `erythro form`: relax a scene's sphere into the cell and write the paper's outputs.

use crate::{NotConverged, RunFailed, check_output};
use anyhow::Context;
use erythro::Scene;
use erythro::energy::TermEnergies;
use erythro::integrate::{Observer, Sample};
use erythro::io::LengthUnit;
use erythro::scene::MeshKind;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Arguments of `erythro form`.
#[derive(Debug, clap::Args)]
pub struct FormArgs {
    /// A built-in scene (`erythro scene list`) or a scene TOML file.
    #[arg(long, default_value = "paper")]
    pub scene: String,
    /// Override a scene key, e.g. `--set model.K_B=2e-11` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Shortcut for `--set method.name=NAME` (lbfgs, plbfgs, fire, fire2, verlet, euler).
    #[arg(long)]
    pub method: Option<String>,
    /// Shortcut for the initial (and reference) mesh: a mesh file.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Unit of the `--mesh` file's coordinates: m, mm or um. Without it they are read as
    /// metres and a mesh that is not 100 nm to 1 mm across is refused (a file in
    /// micrometres read as metres); `--unit m` accepts any size on purpose.
    #[arg(long, requires = "mesh", value_name = "UNIT")]
    pub unit: Option<LengthUnit>,
    /// Shortcut for `--set model.backend=NAME`: `auto` (the fused kernel for the paper's
    /// terms), `reference` (every term by its reference implementation) or `fused`.
    #[arg(long, value_name = "NAME")]
    pub backend: Option<String>,
    /// Output folder, created when missing. Checked before the run: it must be a folder
    /// (or creatable) and writable, and none of the files written into it may be an input.
    #[arg(long, default_value = "erythro-out")]
    pub out: PathBuf,
    /// No progress bar and no summary for a person (summary.json is still written).
    #[arg(long, short)]
    pub quiet: bool,
    /// Print summary.json to stdout instead of the summary for a person.
    #[arg(long)]
    pub json: bool,
}

/// The scene `args` describe: the named scene with every override applied.
pub fn scene_of(args: &FormArgs) -> anyhow::Result<Scene> {
    let mut set = args.set.clone();
    if let Some(m) = &args.method {
        set.push(format!("method.name={m}"));
    }
    if let Some(b) = &args.backend {
        set.push(format!("model.backend={b}"));
    }
    if let Some(mesh) = &args.mesh {
        set.push("mesh.kind=file".into());
        set.push(format!("mesh.path={:?}", mesh.display().to_string()));
        if let Some(unit) = args.unit {
            set.push(format!("mesh.unit={unit}"));
        }
    }
    Ok(Scene::load(&args.scene, &set)?)
}

/// A progress bar that shows itself once a run has lasted a second.
struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: bool,
    max_time: Option<f64>,
}

impl Progress {
    fn new(scene: &Scene) -> Self {
        let max_time = scene.stop.max_time;
        let bar = match max_time {
            Some(t) => {
                let bar = ProgressBar::with_draw_target(
                    Some((t * 1000.0) as u64),
                    ProgressDrawTarget::hidden(),
                );
                bar.set_style(
                    ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] {bar:40} model time {msg} (eta {eta})",
                    )
                    .expect("a valid template"),
                );
                bar
            }
            None => {
                let bar = ProgressBar::with_draw_target(
                    Some(scene.stop.max_steps),
                    ProgressDrawTarget::hidden(),
                );
                bar.set_style(
                    ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] iteration {pos} {msg}",
                    )
                    .expect("a valid template"),
                );
                bar
            }
        };
        Self {
            bar,
            start: Instant::now(),
            shown: false,
            max_time,
        }
    }
}

impl Observer<TermEnergies> for Progress {
    fn observe(&mut self, s: &Sample<TermEnergies>) {
        if !self.shown && self.start.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        if !self.shown {
            return; // nothing is drawn yet: skip formatting the message every iteration
        }
        if self.max_time.is_some() {
            self.bar.set_position((s.time * 1000.0) as u64);
            self.bar
                .set_message(format!("{:.1} s, max |F| {:.2e} N", s.time, s.max_force));
        } else {
            self.bar.set_position(s.iter);
            self.bar.set_message(format!(
                "E {:.6e} J, max |F| {:.2e} N",
                s.energy.total, s.max_force
            ));
        }
    }
}

/// Runs `erythro form`: loads the scene and its mesh, checks the outputs, relaxes and
/// writes. Errors before the relaxation are refused input (exit code 2), during it or
/// while writing a failed run (1); a run cut off by `stop.max_steps` writes its outputs and
/// then returns [`NotConverged`] (3).
pub fn run(args: FormArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let scene = scene_of(&args)?;
    // Named as the user did: a built-in name or the scene file's path.
    let context = || format!("scene {}", args.scene);
    let prepared = erythro::form::prepare(&scene).with_context(context)?;
    check_outputs(&scene, &args)?;
    erythro::form::prepare_out_dir(&args.out).with_context(context)?;
    let mut progress = (!args.quiet).then(|| Progress::new(&scene));
    let stride = if scene.stop.max_time.is_some() {
        1000
    } else {
        1
    };
    let observer = progress
        .as_mut()
        .map(|p| (p as &mut dyn Observer<TermEnergies>, stride));
    let result = erythro::form::relax(&prepared, observer);
    if let Some(p) = &progress {
        p.bar.finish_and_clear();
    }
    let relaxed = result.with_context(|| RunFailed(context()))?;
    let (summary, written) = erythro::form::write_outputs(&prepared, &relaxed, &args.out)
        .with_context(|| RunFailed(format!("{}: writing the outputs", context())))?;
    if args.json {
        writeln!(stdout, "{}", serde_json::to_string_pretty(&summary)?)?;
    } else if !args.quiet {
        writeln!(stdout, "{}", summary.human())?;
        writeln!(
            stdout,
            "wrote {} files into {}",
            written.files.len(),
            args.out.display()
        )?;
    }
    if !summary.converged {
        return Err(NotConverged(format!(
            "scene {}: not converged: stopped by {} after {} steps with max |F| {:.3e} N; \
             the outputs in {} are of that state (summary.json: \"converged\": false); \
             raise stop.max_steps or loosen the stop criterion",
            args.scene,
            summary.stopped_by,
            summary.steps,
            summary.max_force_n,
            args.out.display()
        ))
        .into());
    }
    Ok(())
}

/// Refuses, before the run, an output file that is one of the run's inputs (the scene
/// file, the mesh file), a link, a folder or read-only ([`check_output`]).
fn check_outputs(scene: &Scene, args: &FormArgs) -> anyhow::Result<()> {
    let scene_file = Path::new(&args.scene);
    let mut inputs: Vec<&Path> = Vec::new();
    if scene_file.is_file() {
        inputs.push(scene_file);
    }
    if scene.mesh.kind == MeshKind::File
        && let Some(mesh) = &scene.mesh.path
    {
        inputs.push(mesh);
    }
    for file in erythro::form::output_files(scene, &args.out) {
        check_output(&file, &inputs, false)
            .with_context(|| format!("--out {}", args.out.display()))?;
    }
    Ok(())
}
