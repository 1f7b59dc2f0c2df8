//! `erythro energy`: not implemented yet; lands with its issue.

use std::io::Write;

/// Arguments of `erythro energy`.
#[derive(Debug, clap::Args)]
pub struct EnergyArgs {}

/// Runs `erythro energy`.
pub fn run(_args: EnergyArgs, _stdout: &mut dyn Write) -> anyhow::Result<()> {
    anyhow::bail!("erythro energy is not implemented yet")
}
