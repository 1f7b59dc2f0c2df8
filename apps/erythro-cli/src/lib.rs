//! erythro command-line logic: argument parsing and one module per subcommand.
//!
//! `main.rs` only calls [`main_entry`]; tests drive [`run_from`] with their own arguments
//! and output buffer.

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::io::Write;

pub mod convert_cmd;
pub mod energy_cmd;
pub mod form_cmd;
pub mod measure_cmd;
pub mod mesh_cmd;
pub mod output_guard;
pub mod params_cmd;
pub mod scene_cmd;

pub use output_guard::check_output;

/// Exit code of a run that failed after its inputs were accepted: the method broke down,
/// or an output could not be written ([`RunFailed`]).
pub const EXIT_RUN_FAILED: u8 = 1;

/// Exit code of refused input, as clap uses for a usage error: the command line, a scene,
/// an input file, or an output path found unusable before any work.
pub const EXIT_FAILURE: u8 = 2;

/// Exit code of `erythro form` when the run ended without converging (cut off by
/// `stop.max_steps`); its outputs are written, and summary.json says `"converged": false`.
pub const EXIT_NOT_CONVERGED: u8 = 3;

/// Context that marks an error as a failure of the work itself, after the inputs were
/// accepted: exit code [`EXIT_RUN_FAILED`]. Its text says what was being done.
#[derive(Debug)]
pub struct RunFailed(pub String);

impl std::fmt::Display for RunFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The error of a run that ended without converging: exit code [`EXIT_NOT_CONVERGED`].
#[derive(Debug)]
pub struct NotConverged(pub String);

impl std::fmt::Display for NotConverged {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NotConverged {}

/// The exit code for `err`: [`EXIT_NOT_CONVERGED`], [`EXIT_RUN_FAILED`] when marked so,
/// [`EXIT_FAILURE`] (refused input) otherwise.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    if err.downcast_ref::<NotConverged>().is_some() {
        EXIT_NOT_CONVERGED
    } else if err.downcast_ref::<RunFailed>().is_some() {
        EXIT_RUN_FAILED
    } else {
        EXIT_FAILURE
    }
}

/// The erythro command line.
#[derive(Debug, Parser)]
#[command(
    name = "erythro",
    version,
    about = "Forms the 3-D biconcave geometry of the red blood cell membrane",
    long_about = None
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Generate a sphere (or Evans-Fung) mesh, write it and print its statistics.
    Mesh(mesh_cmd::MeshArgs),
    /// Measure the shape of a mesh: area, volume, diameter, thicknesses, biconcavity.
    Measure(measure_cmd::MeasureArgs),
    /// Convert a mesh between file formats (chosen by extension).
    Convert(convert_cmd::ConvertArgs),
    /// Evaluate the membrane energies and forces of a mesh.
    Energy(energy_cmd::EnergyArgs),
    /// Relax a scene's sphere into the cell and write the results (the main job).
    Form(form_cmd::FormArgs),
    /// A scene's membrane in physical (mu, kappa, C0) and discrete (K_S, K_B, ...) terms.
    Params(params_cmd::ParamsArgs),
    /// List the built-in scenes or print one.
    Scene(scene_cmd::SceneArgs),
}

/// Parses `args` (the first item is the program name) and runs the command, writing its
/// report to `stdout`.
pub fn run_from<I, T>(args: I, stdout: &mut dyn Write) -> anyhow::Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = Cli::try_parse_from(args)?;
    run(cli, stdout)
}

/// Runs a parsed command line.
pub fn run(cli: Cli, stdout: &mut dyn Write) -> anyhow::Result<()> {
    match cli.command {
        Command::Mesh(a) => mesh_cmd::run(a, stdout),
        Command::Measure(a) => measure_cmd::run(a, stdout),
        Command::Convert(a) => convert_cmd::run(a, stdout),
        Command::Energy(a) => energy_cmd::run(a, stdout),
        Command::Form(a) => form_cmd::run(a, stdout),
        Command::Params(a) => params_cmd::run(a, stdout),
        Command::Scene(a) => scene_cmd::run(a, stdout),
    }
}

/// Runs the process's command line and returns its exit code (README.md, "Exit codes"):
/// 0 on success; otherwise a message on stderr naming what is wrong and [`exit_code`]'s 1
/// (the run failed), 2 (refused input; clap's usage errors too) or 3 (not converged).
pub fn main_entry() -> std::process::ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_FAILURE } else { 0 };
            let _ = e.print();
            return std::process::ExitCode::from(code);
        }
    };
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    match run(cli, &mut lock) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            let _ = lock.flush();
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(exit_code(&e))
        }
    }
}
