//! `erythro measure`: not implemented yet; lands with its issue.

use std::io::Write;

/// Arguments of `erythro measure`.
#[derive(Debug, clap::Args)]
pub struct MeasureArgs {}

/// Runs `erythro measure`.
pub fn run(_args: MeasureArgs, _stdout: &mut dyn Write) -> anyhow::Result<()> {
    anyhow::bail!("erythro measure is not implemented yet")
}
