//! `erythro scene`: list the built-in scenes and print one.

use erythro::Scene;
use erythro::scene::BUILTIN_SCENES;

use std::io::Write;

/// Arguments of `erythro scene`.
#[derive(Debug, clap::Args)]
pub struct SceneArgs {
    /// What to do with scenes.
    #[command(subcommand)]
    pub action: SceneAction,
}

/// The `scene` actions.
#[derive(Debug, clap::Subcommand)]
pub enum SceneAction {
    /// List the built-in scenes.
    List,
    /// Print a scene (built-in name or file) as TOML, with overrides applied.
    Show {
        /// Scene name or file.
        name: String,
        /// Override a key, e.g. `--set model.K_B=2e-11`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// Runs `erythro scene`.
pub fn run(args: SceneArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    match args.action {
        SceneAction::List => {
            for (name, text) in BUILTIN_SCENES {
                let scene = Scene::from_toml(name, text, &[])?;
                writeln!(stdout, "{name:16} {}", scene.description)?;
            }
        }
        SceneAction::Show { name, set } => {
            let (_, text) = Scene::load_with_text(&name, &set)?;
            write!(stdout, "{text}")?;
        }
    }
    Ok(())
}
