//! Project chores: `cargo xtask validate`, `cargo xtask bench-accuracy` and
//! `cargo xtask stability`.
//!
//! `cargo xtask` builds in the dev profile; a debug build re-runs itself with
//! `cargo run --release` (set `ERYTHRO_XTASK_DEBUG=1` to stay in the dev build), since the
//! relaxations are some twenty times slower unoptimised.

mod bench;
mod common;
mod stability;
mod validate;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

/// erythro's project chores.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Built-in scenes against Evans & Fung 1972, gradient check, mesh convergence.
    Validate(validate::ValidateArgs),
    /// Wall time against error for each method and tolerance; writes docs/benchmarks.md.
    BenchAccuracy(bench::BenchArgs),
    /// Stress test: dt past the limit, moduli, mesh sizes, bad starts; no panic, hang or NaN.
    Stability(stability::StabilityArgs),
}

fn reexec_release() -> Result<Option<i32>> {
    if !cfg!(debug_assertions) || std::env::var_os("ERYTHRO_XTASK_DEBUG").is_some() {
        return Ok(None);
    }
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("xtask: re-running in release (ERYTHRO_XTASK_DEBUG=1 to stay in this build)");
    let status = std::process::Command::new(cargo)
        .args(["run", "--release", "--quiet", "--package", "xtask", "--"])
        .args(std::env::args_os().skip(1))
        .current_dir(std::env::current_dir()?)
        .status()
        .context("cargo run --release --package xtask")?;
    Ok(Some(status.code().unwrap_or(1)))
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = reexec_release().and_then(|code| match code {
        Some(code) => std::process::exit(code),
        None => match &cli.command {
            Command::Validate(a) => validate::run(a),
            Command::BenchAccuracy(a) => bench::run(a),
            Command::Stability(a) => stability::run(a),
        },
    });
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
