//! `erythro mesh`: not implemented yet; lands with its issue.

use std::io::Write;

/// Arguments of `erythro mesh`.
#[derive(Debug, clap::Args)]
pub struct MeshArgs {}

/// Runs `erythro mesh`.
pub fn run(_args: MeshArgs, _stdout: &mut dyn Write) -> anyhow::Result<()> {
    anyhow::bail!("erythro mesh is not implemented yet")
}
