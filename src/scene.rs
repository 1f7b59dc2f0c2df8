//! Scenes: a TOML description of one run (mesh, model, method, stop criteria, outputs).
//!
//! Every key is documented in `docs/scenes.md`. Unknown keys and missing keys are errors
//! that name the key and the line. Three scenes are built in: [`BUILTIN_SCENES`].

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// The built-in scenes: name and TOML text.
pub const BUILTIN_SCENES: &[(&str, &str)] = &[
    ("paper", include_str!("scenes/paper.toml")),
    ("paper-dynamics", include_str!("scenes/paper-dynamics.toml")),
    ("physiological", include_str!("scenes/physiological.toml")),
];

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene name is not built in and no such file exists.
    #[error("no scene named {0:?}: not a built-in scene ({builtins}) and no such file", builtins = builtin_names())]
    NotFound(String),
    /// The file could not be read.
    #[error("{path}: {cause}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// The TOML is malformed, a key is unknown or missing, or a value has the wrong type.
    #[error("{origin}: {message}")]
    Parse {
        /// Where the scene came from (file path or built-in name).
        origin: String,
        /// The parser's message, with the line and the key.
        message: String,
    },
    /// An override given with `--set` is malformed.
    #[error("--set {assignment:?}: {reason}")]
    Override {
        /// The assignment as given.
        assignment: String,
        /// What is wrong.
        reason: String,
    },
    /// A value is out of its physical or numerical range.
    #[error("{origin}: {key} = {value}: {reason}")]
    Invalid {
        /// Where the scene came from.
        origin: String,
        /// The dotted key.
        key: String,
        /// The value.
        value: String,
        /// What is wrong.
        reason: String,
    },
}

fn builtin_names() -> String {
    BUILTIN_SCENES
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// One run of `erythro form`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name, used in outputs.
    pub name: String,
    /// One sentence on what the scene is for.
    pub description: String,
    /// The initial (and reference) mesh.
    pub mesh: MeshSource,
    /// The membrane model.
    pub model: ModelSpec,
    /// The integrator or minimiser.
    pub method: MethodSpec,
    /// When to stop.
    pub stop: StopSpec,
    /// What to write.
    pub output: OutputSpec,
}

/// Where the initial mesh comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSource {
    /// `uniform` (exactly `nodes` near-uniform nodes), `geodesic` (icosahedral `(m, n)`) or
    /// `file` (`path`, in `unit`).
    pub kind: MeshKind,
    /// Number of nodes for `uniform`; the paper: 774.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<usize>,
    /// Goldberg-Coxeter pair `[m, n]` for `geodesic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geodesic: Option<[u32; 2]>,
    /// Sphere radius R (m) for generated meshes; the paper: 3.27e-6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Mesh file for `file` (PLY, STL, OBJ, OFF or COMSOL `.mphtxt`). A relative path in a
    /// scene file is relative to that file's folder; in a built-in scene, in
    /// [`Scene::from_toml`] text and in a `--set mesh.path=...` override it is relative to
    /// the working directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    /// Length unit of the file's coordinates: `m`, `mm` or `um`. When it is not given the
    /// coordinates are read as metres and a mesh whose size is not a cell's (100 nm to 1 mm
    /// across) is refused; a unit given is taken as meant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

/// The kinds of mesh source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeshKind {
    /// `erythro_mesh::generate::uniform_sphere(nodes, radius)`.
    Uniform,
    /// `erythro_mesh::generate::geodesic(m, n, radius)`.
    Geodesic,
    /// A mesh file.
    File,
}

/// The membrane model: Table 1 moduli and the target volume.
///
/// A modulus of 0 switches its term off (it is then not built and costs nothing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// K_S, stretching (N/m); the paper: 1e-6.
    #[serde(rename = "K_S")]
    pub k_s: f64,
    /// K_B, bending (N); the paper: 1e-11.
    #[serde(rename = "K_B")]
    pub k_b: f64,
    /// K_A, global area (N/m); the paper: 5e-3.
    #[serde(rename = "K_A")]
    pub k_area: f64,
    /// K_a, local area (N/m); the paper: 5e-5.
    #[serde(rename = "K_a")]
    pub k_local: f64,
    /// K_V, volume penalty (N/m^2); the paper: 2.
    #[serde(rename = "K_V")]
    pub k_v: f64,
    /// V0, target volume (m^3); a healthy RBC (Evans & Fung): 94e-18.
    #[serde(rename = "V0")]
    pub v0: f64,
    /// How the terms are evaluated: `auto` (the default: the fused kernel for the paper's
    /// terms), `reference` (every term by its reference implementation) or `fused`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backend: Option<String>,
    /// The bending model: `paper` (the default: the dihedral term of Eq 5, constant K_B) or
    /// `helfrich` (Helfrich bending with rigidity `kappa` and spontaneous curvature `C0`;
    /// K_B is then not used).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bending: Option<String>,
    /// Bending rigidity kappa (J), e.g. 2e-19 for a red cell (Evans 1983). With
    /// `bending = "paper"` it sets K_B = 8 sqrt(3) kappa / a for the mesh's mean edge a
    /// (`docs/model.md`, "Physical moduli"); `helfrich` needs it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
    /// Shear modulus mu (N/m) of the spring network, e.g. 5.3e-6 (Mills et al. 2004): sets
    /// K_S = 4 mu / sqrt(3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// Spontaneous curvature C0 (1/m) of Helfrich bending; default 0.
    #[serde(rename = "C0", default, skip_serializing_if = "Option::is_none")]
    pub c0: Option<f64>,
}

/// The relative size of the start's symmetry-breaking perturbation when a scene gives
/// none (of the mesh radius).
pub const DEFAULT_PERTURBATION: f64 = 1e-3;

/// The seed of that perturbation when a scene gives none.
pub const DEFAULT_SEED: u64 = 1;

impl ModelSpec {
    /// The backend, `auto` when the scene names none.
    pub fn backend(&self) -> erythro_energy::Backend {
        self.backend
            .as_deref()
            .and_then(|b| b.parse().ok())
            .unwrap_or_default()
    }
}

impl MethodSpec {
    /// The relative size of the start's perturbation ([`DEFAULT_PERTURBATION`] unless
    /// given).
    pub fn perturbation(&self) -> f64 {
        self.perturbation.unwrap_or(DEFAULT_PERTURBATION)
    }

    /// The perturbation's seed ([`DEFAULT_SEED`] unless given).
    pub fn seed(&self) -> u64 {
        self.seed.unwrap_or(DEFAULT_SEED)
    }
}

/// The integrator or minimiser and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodSpec {
    /// `lbfgs`, `fire`, `fire2`, `verlet` or `euler`.
    pub name: String,
    /// Particle mass m (kg) for the dynamic methods and FIRE; the paper: 5e-9.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Time step dt (s) for `verlet`, `euler` and FIRE's initial step; the paper: 1e-5.
    /// Omit for the automatic stability estimate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Linear damping rate gamma (1/s) for `verlet` and `euler` (force F - gamma m v).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// Number of correction pairs kept by `lbfgs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub memory: Option<usize>,
    /// Relative size of the seeded symmetry-breaking perturbation of the start (of the
    /// mesh radius); default 1e-3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<f64>,
    /// Seed of that perturbation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// Stop criteria; the run stops at the first one met.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopSpec {
    /// Stop when max |F| (N) falls below this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_force: Option<f64>,
    /// Stop when max |F| falls below this fraction of the initial max |F|.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_force: Option<f64>,
    /// Stop when the relative energy change per step falls below this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_change: Option<f64>,
    /// Stop after this many steps (iterations).
    pub max_steps: u64,
    /// Stop at this model time (s), for the dynamic methods.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_time: Option<f64>,
}

/// What `erythro form` writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Formats of the final mesh, by extension: `ply`, `vtu`, `vtk`, `stl`, `obj`, `off`,
    /// `dat`, `mphtxt`.
    pub mesh_formats: Vec<String>,
    /// Write `history.csv` (and the history plots).
    pub history: bool,
    /// Record the history every this many steps.
    pub history_stride: u64,
    /// Write `cross_section.csv`.
    pub cross_section: bool,
    /// Write the PNG plots.
    pub plots: bool,
}

impl Scene {
    /// Loads a built-in scene by name or a TOML file by path, then applies `overrides`
    /// (`key=value` with a dotted key such as `model.K_B=2e-11`; the value is TOML,
    /// strings need no quotes) and validates it.
    pub fn load(name_or_path: &str, overrides: &[String]) -> Result<Self, SceneError> {
        Self::load_with_text(name_or_path, overrides).map(|(scene, _)| scene)
    }

    /// As [`Scene::load`], also returning the scene's TOML text with the overrides applied
    /// (comments and layout kept).
    pub fn load_with_text(
        name_or_path: &str,
        overrides: &[String],
    ) -> Result<(Self, String), SceneError> {
        let mut folder = None;
        let (origin, text) = match BUILTIN_SCENES.iter().find(|(n, _)| *n == name_or_path) {
            Some((n, t)) => (format!("built-in scene {n}"), (*t).to_owned()),
            None => {
                let path = Path::new(name_or_path);
                if !path.exists() {
                    return Err(SceneError::NotFound(name_or_path.to_owned()));
                }
                let text = std::fs::read_to_string(path).map_err(|cause| SceneError::Read {
                    path: path.to_owned(),
                    cause,
                })?;
                folder = path.parent().map(Path::to_path_buf);
                (path.display().to_string(), text)
            }
        };
        let text = if overrides.is_empty() {
            text
        } else {
            apply_overrides(&origin, &text, overrides)?
        };
        let mut scene = Self::from_toml(&origin, &text, &[])?;
        // A path written in a scene file is relative to that file; one typed in an override
        // is relative to where it was typed.
        let overridden = overrides.iter().any(|o| {
            o.split_once('=')
                .is_some_and(|(k, _)| k.trim() == "mesh.path")
        });
        if let (Some(folder), Some(path), false) = (folder, &scene.mesh.path, overridden)
            && path.is_relative()
        {
            scene.mesh.path = Some(folder.join(path));
        }
        Ok((scene, text))
    }

    /// Parses scene text (see [`Scene::load`]); `origin` names it in errors.
    pub fn from_toml(origin: &str, text: &str, overrides: &[String]) -> Result<Self, SceneError> {
        let text = if overrides.is_empty() {
            text.to_owned()
        } else {
            apply_overrides(origin, text, overrides)?
        };
        let scene: Scene = toml::from_str(&text).map_err(|e| SceneError::Parse {
            origin: origin.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        scene.validate(origin)?;
        Ok(scene)
    }

    /// The scene as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scene always serialises")
    }

    /// Checks every value's range.
    pub fn validate(&self, origin: &str) -> Result<(), SceneError> {
        let bad = |key: &str, value: &dyn fmt::Display, reason: &str| SceneError::Invalid {
            origin: origin.to_owned(),
            key: key.to_owned(),
            value: value.to_string(),
            reason: reason.to_owned(),
        };
        let m = &self.model;
        for (key, v) in [
            ("model.K_S", m.k_s),
            ("model.K_B", m.k_b),
            ("model.K_A", m.k_area),
            ("model.K_a", m.k_local),
            ("model.K_V", m.k_v),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(bad(
                    key,
                    &v,
                    "a modulus must be finite and >= 0 (0 switches the term off)",
                ));
            }
        }
        if [m.k_s, m.k_b, m.k_area, m.k_local, m.k_v]
            .iter()
            .all(|&k| k == 0.0)
            && m.kappa.is_none()
            && m.mu.is_none()
        {
            return Err(bad(
                "model.K_S, model.K_B, model.K_A, model.K_a and model.K_V",
                &0,
                "every modulus is 0, so there is no energy to relax: give at least one a value > 0",
            ));
        }
        crate::physics::validate(self, origin)?;
        if let Some(b) = &m.backend
            && let Err(reason) = b.parse::<erythro_energy::Backend>()
        {
            return Err(bad("model.backend", b, &reason));
        }
        if !m.v0.is_finite() || m.v0 <= 0.0 {
            return Err(bad(
                "model.V0",
                &m.v0,
                "the target volume must be finite and > 0 (m^3)",
            ));
        }
        match self.mesh.kind {
            MeshKind::Uniform => {
                let n = self.mesh.nodes.ok_or_else(|| {
                    bad(
                        "mesh.nodes",
                        &"(missing)",
                        "mesh.kind = \"uniform\" needs mesh.nodes",
                    )
                })?;
                if n < 4 {
                    return Err(bad(
                        "mesh.nodes",
                        &n,
                        "a closed mesh needs at least 4 nodes",
                    ));
                }
            }
            MeshKind::Geodesic => {
                let [a, b] = self.mesh.geodesic.ok_or_else(|| {
                    bad(
                        "mesh.geodesic",
                        &"(missing)",
                        "mesh.kind = \"geodesic\" needs mesh.geodesic = [m, n]",
                    )
                })?;
                if a == 0 && b == 0 {
                    return Err(bad("mesh.geodesic", &"[0, 0]", "m and n cannot both be 0"));
                }
            }
            MeshKind::File => {
                if self.mesh.path.is_none() {
                    return Err(bad(
                        "mesh.path",
                        &"(missing)",
                        "mesh.kind = \"file\" needs mesh.path",
                    ));
                }
            }
        }
        if self.mesh.kind != MeshKind::File {
            let r = self.mesh.radius.ok_or_else(|| {
                bad(
                    "mesh.radius",
                    &"(missing)",
                    "a generated mesh needs mesh.radius (m)",
                )
            })?;
            if !r.is_finite() || r <= 0.0 {
                return Err(bad(
                    "mesh.radius",
                    &r,
                    "the radius must be finite and > 0 (m)",
                ));
            }
        }
        if let Some(u) = &self.mesh.unit
            && !matches!(u.as_str(), "m" | "mm" | "um")
        {
            return Err(bad("mesh.unit", u, "the unit must be m, mm or um"));
        }
        let me = &self.method;
        if me.name.parse::<erythro_integrate::Method>().is_err() {
            let names: Vec<&str> = erythro_integrate::Method::ALL
                .iter()
                .map(|m| m.name())
                .collect();
            return Err(bad(
                "method.name",
                &me.name,
                &format!("unknown method; one of {}", names.join(", ")),
            ));
        }
        for (key, v) in [("method.mass", me.mass), ("method.dt", me.dt)] {
            if let Some(v) = v
                && (!v.is_finite() || v <= 0.0)
            {
                return Err(bad(key, &v, "must be finite and > 0"));
            }
        }
        for (key, v) in [
            ("method.damping", me.damping),
            ("method.perturbation", me.perturbation),
        ] {
            if let Some(v) = v
                && (!v.is_finite() || v < 0.0)
            {
                return Err(bad(key, &v, "must be finite and >= 0"));
            }
        }
        if me.memory == Some(0) {
            return Err(bad(
                "method.memory",
                &0,
                "L-BFGS needs at least one correction pair",
            ));
        }
        let s = &self.stop;
        for (key, v) in [
            ("stop.max_force", s.max_force),
            ("stop.relative_force", s.relative_force),
            ("stop.energy_change", s.energy_change),
            ("stop.max_time", s.max_time),
        ] {
            if let Some(v) = v
                && (!v.is_finite() || v <= 0.0)
            {
                return Err(bad(key, &v, "must be finite and > 0"));
            }
        }
        if let Some(r) = s.relative_force
            && r >= 1.0
        {
            return Err(bad(
                "stop.relative_force",
                &r,
                "must be < 1: it is the fraction of the initial max |F| to fall below, and a fraction of 1 or more is met before the first step",
            ));
        }
        if s.max_steps == 0 {
            return Err(bad("stop.max_steps", &0, "must be at least 1"));
        }
        if self.output.history_stride == 0 {
            return Err(bad("output.history_stride", &0, "must be at least 1"));
        }
        for f in &self.output.mesh_formats {
            if !MESH_FORMATS.contains(&f.as_str()) {
                return Err(bad(
                    "output.mesh_formats",
                    f,
                    &format!("unknown format; one of {}", MESH_FORMATS.join(", ")),
                ));
            }
        }
        Ok(())
    }
}

/// Mesh formats `output.mesh_formats` accepts (file extensions).
pub const MESH_FORMATS: &[&str] = &["ply", "vtu", "vtk", "stl", "obj", "off", "dat", "mphtxt"];

fn apply_overrides(origin: &str, text: &str, overrides: &[String]) -> Result<String, SceneError> {
    let mut doc: toml_edit::DocumentMut =
        text.parse()
            .map_err(|e: toml_edit::TomlError| SceneError::Parse {
                origin: origin.to_owned(),
                message: e.to_string().trim_end().to_owned(),
            })?;
    for assignment in overrides {
        let fail = |reason: String| SceneError::Override {
            assignment: assignment.clone(),
            reason,
        };
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| fail("expected key=value, e.g. model.K_B=2e-11".into()))?;
        let key = key.trim();
        let raw = raw.trim();
        let value: toml_edit::Value = raw
            .parse()
            .or_else(|_| format!("{raw:?}").parse())
            .map_err(|e: toml_edit::TomlError| fail(format!("not a TOML value: {e}")))?;
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(fail(format!("bad key {key:?}")));
        }
        let mut item = doc.as_item_mut();
        for p in &parts[..parts.len() - 1] {
            item = item
                .get_mut(p)
                .filter(|i| i.is_table_like())
                .ok_or_else(|| fail(format!("the scene has no table [{p}]")))?;
        }
        let last = parts[parts.len() - 1];
        let table = item
            .as_table_like_mut()
            .ok_or_else(|| fail(format!("{key} is not inside a table")))?;
        table.insert(last, toml_edit::Item::Value(value));
    }
    Ok(doc.to_string())
}
