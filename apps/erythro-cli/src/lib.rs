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
pub mod scene_cmd;

/// Exit code for bad input or a failed run (clap's usage errors also use 2).
pub const EXIT_FAILURE: u8 = 2;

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
        Command::Scene(a) => scene_cmd::run(a, stdout),
    }
}

/// Runs the process's command line and returns its exit code: 0 on success, 2 with a
/// message on stderr naming what is wrong otherwise.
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
            std::process::ExitCode::from(EXIT_FAILURE)
        }
    }
}
