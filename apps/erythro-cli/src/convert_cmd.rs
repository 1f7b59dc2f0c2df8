//! `erythro convert`: not implemented yet; lands with its issue.

use std::io::Write;

/// Arguments of `erythro convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {}

/// Runs `erythro convert`.
pub fn run(_args: ConvertArgs, _stdout: &mut dyn Write) -> anyhow::Result<()> {
    anyhow::bail!("erythro convert is not implemented yet")
}
