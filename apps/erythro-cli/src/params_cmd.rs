//! `erythro params`: a scene's membrane in both forms, physical (mu, kappa, C0) and the
//! discrete constants of its terms on the scene's mesh.

use erythro::Scene;
use erythro::physics::Membrane;
use std::io::Write;

/// Arguments of `erythro params`.
#[derive(Debug, clap::Args)]
pub struct ParamsArgs {
    /// A built-in scene (`erythro scene list`) or a scene TOML file.
    #[arg(long, default_value = "paper")]
    pub scene: String,
    /// Override a scene key, e.g. `--set model.kappa=2e-19` or `--set mesh.nodes=2562`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print `{"physical": {...}, "discrete": {...}}` as JSON (SI units).
    #[arg(long)]
    pub json: bool,
}

/// Runs `erythro params`.
pub fn run(args: ParamsArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let scene = Scene::load(&args.scene, &args.set)?;
    let mesh = erythro::form::initial_mesh(&scene)?;
    let m = Membrane::new(&scene, &mesh)?;
    if args.json {
        serde_json::to_writer_pretty(&mut *stdout, &m)?;
        writeln!(stdout)?;
        return Ok(());
    }
    let (p, d) = (&m.physical, &m.discrete);
    writeln!(
        stdout,
        "scene {} on {} nodes (mean edge {:.4} um), bending {}",
        scene.name,
        d.nodes,
        d.mean_edge_m * 1e6,
        m.bending
    )?;
    writeln!(
        stdout,
        "physical: kappa {:.4e} J, mu {:.4e} N/m, C0 {:.4e} 1/m, V0 {:.4e} m^3",
        p.kappa_j, p.mu_n_per_m, p.c0_per_m, p.v0_m3
    )?;
    writeln!(
        stdout,
        "discrete: K_S {:.4e} N/m, K_B {:.4e} N, K_A {:.4e} N/m, K_a {:.4e} N/m, K_V {:.4e} N/m^2",
        d.k_s, d.k_b, d.k_area, d.k_local, d.k_v
    )?;
    Ok(())
}
