//! Shared pieces: the Evans-Fung reference, running a scene, tables, a seeded generator.

use anyhow::{Context, Result};
use erythro::Scene;
use erythro::form::{Prepared, Relaxed, prepare, relax};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The workspace root (the folder above `xtask/`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// A measured mean and its standard deviation (m).
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    /// Mean (m).
    pub mean: f64,
    /// Standard deviation (m).
    pub sd: f64,
}

/// Evans & Fung 1972: the measured means and SDs and h_max/D of the integrated formula.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Diameter D.
    pub diameter: Measured,
    /// Largest thickness h_max.
    pub h_max: Measured,
    /// Centre thickness.
    pub centre: Measured,
    /// h_max / D of the integrated Evans-Fung surface.
    pub aspect: f64,
    /// Where the numbers came from.
    pub source: String,
}

impl Reference {
    /// The published values (Evans & Fung 1972, as in `rbc_reference_geometry.json`).
    pub fn compiled_in() -> Self {
        Self {
            diameter: Measured {
                mean: 7.82e-6,
                sd: 0.62e-6,
            },
            h_max: Measured {
                mean: 2.58e-6,
                sd: 0.27e-6,
            },
            centre: Measured {
                mean: 0.81e-6,
                sd: 0.35e-6,
            },
            aspect: 0.328,
            source: "published values compiled into xtask (../shared/reference absent)".into(),
        }
    }

    /// Reads `../shared/reference/rbc_reference_geometry.json` beside the workspace, or falls
    /// back to [`Reference::compiled_in`] (the same published numbers) when it is absent.
    pub fn load() -> Result<Self> {
        let path = workspace_root().join("../shared/reference/rbc_reference_geometry.json");
        if !path.exists() {
            return Ok(Self::compiled_in());
        }
        let text = std::fs::read_to_string(&path).with_context(|| format!("{}", path.display()))?;
        let json: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
        let ef = &json["evans_fung_1972"];
        let measured = |key: &str| -> Result<Measured> {
            let s = ef["measured"][key]
                .as_str()
                .with_context(|| format!("{}: evans_fung_1972.measured.{key}", path.display()))?;
            let (m, sd) = s.split_once("+-").with_context(|| {
                format!("{}: {key} = {s:?} is not 'mean +- sd'", path.display())
            })?;
            let parse = |v: &str| -> Result<f64> {
                v.trim()
                    .parse::<f64>()
                    .with_context(|| format!("{}: {key} = {s:?}", path.display()))
            };
            Ok(Measured {
                mean: parse(m)? * 1e-6,
                sd: parse(sd)? * 1e-6,
            })
        };
        let aspect = ef["computed_from_formula"]["hmax_over_D"]
            .as_f64()
            .with_context(|| {
                format!(
                    "{}: evans_fung_1972.computed_from_formula.hmax_over_D",
                    path.display()
                )
            })?;
        Ok(Self {
            diameter: measured("diameter_um")?,
            h_max: measured("hmax_um")?,
            centre: measured("hmin_center_um")?,
            aspect,
            source: "../shared/reference/rbc_reference_geometry.json".into(),
        })
    }
}

/// Overrides that switch off the outputs a chore does not need (histories cost energy
/// evaluations).
pub fn quiet_overrides(extra: &[&str]) -> Vec<String> {
    let mut o: Vec<String> = vec!["output.history=false".into(), "output.plots=false".into()];
    o.extend(extra.iter().map(|s| s.to_string()));
    o
}

/// Loads a scene with overrides, prepares and relaxes it.
pub fn run_scene(name: &str, overrides: &[String]) -> Result<(Prepared, Relaxed)> {
    run_scene_with_method(name, overrides, None)
}

/// As [`run_scene`], with the method replaced by `method` (a name `Method` parses, also
/// one that scene files do not offer, such as `plbfgs`).
pub fn run_scene_with_method(
    name: &str,
    overrides: &[String],
    method: Option<&str>,
) -> Result<(Prepared, Relaxed)> {
    let scene = Scene::load(name, overrides).with_context(|| format!("scene {name}"))?;
    let mut prepared = prepare(&scene).with_context(|| format!("scene {name}"))?;
    if let Some(m) = method {
        prepared.method = m.parse().with_context(|| format!("method {m}"))?;
    }
    let relaxed = relax(&prepared, None).with_context(|| format!("scene {name}"))?;
    Ok((prepared, relaxed))
}

/// A text table, printed as Markdown with padded columns.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column titles.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column titles.
    pub fn new(header: &[&str]) -> Self {
        Self {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// The table as Markdown.
    pub fn markdown(&self) -> String {
        let n = self.header.len();
        let mut w: Vec<usize> = self
            .header
            .iter()
            .map(|h| escape(h).chars().count())
            .collect();
        for r in &self.rows {
            for (i, c) in r.iter().enumerate().take(n) {
                w[i] = w[i].max(escape(c).chars().count());
            }
        }
        let line = |cells: &[String]| {
            let mut s = String::from("|");
            for (i, wi) in w.iter().enumerate() {
                let c = cells.get(i).map(|c| escape(c)).unwrap_or_default();
                let _ = write!(s, " {c:<wi$} |");
            }
            s.push('\n');
            s
        };
        let mut s = line(&self.header);
        s.push('|');
        for wi in &w {
            let _ = write!(s, "{}|", "-".repeat(wi + 2));
        }
        s.push('\n');
        for r in &self.rows {
            s.push_str(&line(r));
        }
        s
    }
}

/// A table cell with `|` escaped, so that it does not split the Markdown cell.
fn escape(cell: &str) -> String {
    cell.replace('|', "\\|")
}

/// SplitMix64, the same generator the test suites use.
pub use erythro_testkit::SplitMix64;

/// `x` formatted with `digits` decimals after scaling to micrometres.
pub fn um(x: f64, digits: usize) -> String {
    format!("{:.digits$}", x * 1e6)
}

/// Writes text to `path` through a temporary file and a rename, so no half-written file is
/// ever left behind.
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, text).with_context(|| format!("{}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("{}", path.display()))?;
    Ok(())
}

/// CPU time (s) the calling thread has used, from `/proc/thread-self/stat` (user plus system,
/// in clock ticks of 1/100 s, the Linux USER_HZ); `None` where that file does not exist.
///
/// On a shared machine this is a steadier measure of a serial run's cost than wall time.
pub fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces; count after it.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}
