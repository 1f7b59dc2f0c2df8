//! The `form` pipeline: a scene's sphere relaxed into the cell, with the paper's outputs.
//!
//! [`prepare`] builds the mesh and the model a [`Scene`] asks for, [`relax`] runs its method
//! to a stop criterion, and [`write_outputs`] writes what `[output]` asks for: the final
//! mesh, `history.csv`, `cross_section.csv`, `summary.json` and the plots. [`form`] does
//! all three.

use crate::physics::Membrane;
use crate::scene::{MeshKind, Scene, SceneError};
use erythro_energy::{EnergyError, Model, TermEnergies};
use erythro_integrate::{
    Executor, ForceTolerance, History, IntegrateError, Method, MethodSettings, Observer, Outcome,
    Perturbation, SaddleCheck, Sample, StopCriteria, TimeStep,
};
use erythro_io::plot::{Plot, PlotError, Series, write_mesh_png, write_png};
use erythro_io::{IoError, LengthUnit, PointData, ReadOptions, WriteOptions};
use erythro_mesh::generate::{EvansFung, geodesic, uniform_sphere};
use erythro_mesh::measure::{Shape, measure};
use erythro_mesh::nalgebra::{Point3, Vector3};
use erythro_mesh::{MeshError, TriMesh};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a run of `form` failed.
#[derive(Debug, thiserror::Error)]
pub enum FormError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The mesh could not be generated or is invalid.
    #[error("mesh: {0}")]
    Mesh(#[from] MeshError),
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The model could not be built.
    #[error("model: {0}")]
    Energy(#[from] EnergyError),
    /// The method failed (an instability, with the step, time and a suggested dt).
    #[error("{cause}")]
    Integrate {
        /// The method's name.
        method: String,
        /// The cause.
        cause: IntegrateError,
    },
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The output folder cannot be used (found before the run).
    #[error("output folder {path}: {reason}")]
    OutputFolder {
        /// The folder.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// The output folder or a text output could not be written.
    #[error("{path}: {cause}")]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
}

/// A scene made ready to run: its mesh (the initial and reference state) and its model.
pub struct Prepared {
    /// The scene.
    pub scene: Scene,
    /// The initial mesh, also the model's reference.
    pub mesh: TriMesh,
    /// The model with the scene's enabled terms.
    pub model: Model,
    /// The membrane's parameters, physical and discrete.
    pub membrane: Membrane,
    /// The method.
    pub method: Method,
}

/// The initial mesh of a scene. The scene must be valid ([`Scene::validate`], which
/// [`Scene::load`] runs): a generated mesh has its radius and size, a file its path.
pub fn initial_mesh(scene: &Scene) -> Result<TriMesh, FormError> {
    let s = &scene.mesh;
    let missing = |key: &str| {
        FormError::Scene(SceneError::Invalid {
            origin: scene.name.clone(),
            key: key.to_owned(),
            value: "(missing)".into(),
            reason: "the scene was not validated".into(),
        })
    };
    let radius = || s.radius.ok_or_else(|| missing("mesh.radius"));
    Ok(match s.kind {
        MeshKind::Uniform => {
            uniform_sphere(s.nodes.ok_or_else(|| missing("mesh.nodes"))?, radius()?)?
        }
        MeshKind::Geodesic => {
            let [m, n] = s.geodesic.ok_or_else(|| missing("mesh.geodesic"))?;
            geodesic(m, n, radius()?)?
        }
        MeshKind::File => {
            let unit = match s.unit.as_deref() {
                None => None,
                Some(u) => Some(u.parse::<LengthUnit>().map_err(|e| {
                    FormError::Scene(SceneError::Invalid {
                        origin: scene.name.clone(),
                        key: "mesh.unit".into(),
                        value: u.to_owned(),
                        reason: e.to_string(),
                    })
                })?),
            };
            let path = s.path.as_deref().ok_or_else(|| missing("mesh.path"))?;
            erythro_io::read_mesh_with(path, &ReadOptions::for_cell(unit))?
        }
    })
}

/// Builds the mesh, the model and the method of `scene`.
pub fn prepare(scene: &Scene) -> Result<Prepared, FormError> {
    let mesh = initial_mesh(scene)?;
    let membrane = Membrane::new(scene, &mesh)?;
    let model = membrane.model(&mesh)?.with_backend(scene.model.backend())?;
    let method: Method = scene
        .method
        .name
        .parse()
        .map_err(|cause| FormError::Integrate {
            method: scene.method.name.clone(),
            cause,
        })?;
    Ok(Prepared {
        scene: scene.clone(),
        mesh,
        model,
        membrane,
        method,
    })
}

/// The method settings of a scene.
pub fn method_settings(scene: &Scene) -> MethodSettings {
    let m = &scene.method;
    let mut settings = MethodSettings::paper();
    if let Some(mass) = m.mass {
        settings.mass = mass;
    }
    if let Some(damping) = m.damping {
        settings.damping = damping;
    }
    if let Some(dt) = m.dt {
        settings.dt = TimeStep::Fixed(dt);
        settings.fire_dt = TimeStep::Fixed(dt);
    }
    if let Some(memory) = m.memory {
        settings.lbfgs.memory = memory;
    }
    settings
}

/// The stop criteria of a scene.
pub fn stop_criteria(scene: &Scene) -> StopCriteria {
    let s = &scene.stop;
    let mut c = StopCriteria::default()
        .without_max_force()
        .with_max_steps(s.max_steps);
    if let Some(f) = s.max_force {
        c = c.with_max_force(ForceTolerance::Absolute(f));
    } else if let Some(f) = s.relative_force {
        c = c.with_max_force(ForceTolerance::Relative(f));
    }
    if let Some(e) = s.energy_change {
        c = c.with_energy_change(e, 100);
    }
    if let Some(t) = s.max_time {
        c = c.with_max_time(t);
    }
    c
}

/// The result of [`relax`].
pub struct Relaxed {
    /// The method's outcome (final state, energies, stop reason, counts).
    pub outcome: Outcome<TermEnergies>,
    /// The sampled history, when the scene asked for one.
    pub history: Option<History<TermEnergies>>,
    /// The final mesh.
    pub mesh: TriMesh,
    /// Its shape measures.
    pub shape: Shape,
    /// Wall time of the run (s).
    pub wall_s: f64,
}

/// Runs the scene's method from its initial mesh. `progress`, when given, observes every
/// `progress_stride` iterations (for a progress bar).
pub fn relax(
    prepared: &Prepared,
    progress: Option<(&mut dyn Observer<TermEnergies>, u64)>,
) -> Result<Relaxed, FormError> {
    let scene = &prepared.scene;
    let settings = method_settings(scene);
    let method = prepared.method;
    let mut history = scene.output.history.then(History::default);
    let radius_perturbation = scene.method.perturbation();
    let perturbation = (radius_perturbation > 0.0).then(|| Perturbation {
        relative_amplitude: radius_perturbation,
        seed: scene.method.seed(),
    });
    let start = Instant::now();
    let problem = erythro_integrate::ModelProblem::new(&prepared.model);
    let mut exec = Executor::new(problem, method.solver(&settings))
        .with_criteria(stop_criteria(scene))
        .with_perturbation(perturbation)
        .with_saddle_check((!method.is_dynamics()).then(SaddleCheck::default));
    if let Some(h) = history.as_mut() {
        exec = exec.with_observer(h, scene.output.history_stride);
    }
    if let Some((obs, stride)) = progress {
        exec = exec.with_observer(obs, stride);
    }
    let outcome = exec
        .run(prepared.mesh.positions())
        .map_err(|cause| FormError::Integrate {
            method: method.name().to_owned(),
            cause,
        })?;
    let wall_s = start.elapsed().as_secs_f64();
    let mesh = prepared.mesh.with_positions(outcome.state.x.clone())?;
    let shape = measure(&mesh)?;
    Ok(Relaxed {
        outcome,
        history,
        mesh,
        shape,
        wall_s,
    })
}

/// Each term's energy under its name and their sum `E_total` (J), for JSON output
/// (`summary.json`, `erythro energy --json`): one key per term of the model, in its order.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyTerms {
    /// The terms' names and energies (J), in the model's order.
    pub terms: Vec<(String, f64)>,
    /// Total energy (J).
    pub e_total: f64,
}

impl EnergyTerms {
    /// The energies of one evaluation of `model`, named.
    pub fn new(model: &Model, energies: &TermEnergies) -> Self {
        Self {
            terms: model
                .named(energies)
                .map(|(n, e)| (n.to_owned(), e))
                .collect(),
            e_total: energies.total(),
        }
    }

    /// The energy of the term called `name` (J), if the model has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.terms.iter().find(|(n, _)| n == name).map(|&(_, e)| e)
    }
}

impl Serialize for EnergyTerms {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.terms.len() + 1))?;
        for (name, e) in &self.terms {
            map.serialize_entry(name, e)?;
        }
        map.serialize_entry("E_total", &self.e_total)?;
        map.end()
    }
}

/// `summary.json`: the run and the shape it ended in. SI units.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of triangles.
    pub faces: usize,
    /// Method name.
    pub method: String,
    /// Iterations (time steps).
    pub steps: u64,
    /// Force (gradient) evaluations, including stability estimates and probes.
    pub force_evaluations: u64,
    /// Wall time of the relaxation (s).
    pub wall_s: f64,
    /// The criterion that stopped the run.
    pub stopped_by: String,
    /// Whether the run reached what the scene asked for ([`converged`]): `false` when it
    /// was cut off by `stop.max_steps` (`erythro form` then exits with code 3).
    pub converged: bool,
    /// Per-term and total energies, flattened into the JSON as `E_S` ... `E_total` (one
    /// key per term of the model).
    #[serde(flatten)]
    pub energy: EnergyTerms,
    /// The backend that evaluated the terms (`auto`, `reference` or `fused`).
    pub backend: String,
    /// The bending model (`paper` or `helfrich`).
    pub bending: String,
    /// Bending rigidity kappa in force (J): given, or derived from K_B on this mesh
    /// (`docs/model.md`, "Physical moduli").
    pub kappa_j: f64,
    /// Shear modulus mu of the spring network in force (N/m): given, or derived from K_S.
    pub mu_n_per_m: f64,
    /// The bending energy (E_B or E_H) over 8 pi kappa.
    pub reduced_bending_energy: f64,
    /// The shape class ([`shape_class`]): `discocyte`, `oblate`, `prolate`, `stomatocyte`
    /// or `other`.
    pub shape_class: String,
    /// The smallest angle of a triangle of the final mesh (degrees).
    pub min_angle_deg: f64,
    /// Largest node force at the end (N).
    pub max_force_n: f64,
    /// Surface area (m^2).
    pub area_m2: f64,
    /// Enclosed volume (m^3).
    pub volume_m3: f64,
    /// Reduced volume V / ((4/3) pi (A / 4 pi)^(3/2)).
    pub reduced_volume: f64,
    /// Diameter (m).
    pub diameter_m: f64,
    /// Maximum thickness (m).
    pub thickness_max_m: f64,
    /// Centre thickness (m).
    pub thickness_centre_m: f64,
    /// h_max / D.
    pub aspect_ratio: f64,
    /// Centre thinner than the rim on both faces.
    pub biconcave: bool,
    /// RMS distance of the thickness profile to Evans & Fung's (m).
    pub evans_fung_rms_m: f64,
}

impl Summary {
    /// The summary of a relaxed scene.
    pub fn new(prepared: &Prepared, relaxed: &Relaxed) -> Self {
        let e = relaxed.outcome.energy.terms;
        let s = &relaxed.shape;
        let model = &prepared.model;
        Self {
            scene: prepared.scene.name.clone(),
            nodes: relaxed.mesh.n_vertices(),
            faces: relaxed.mesh.n_faces(),
            method: prepared.method.name().to_owned(),
            steps: relaxed.outcome.state.iter,
            force_evaluations: relaxed.outcome.n_gradient_evals,
            wall_s: relaxed.wall_s,
            stopped_by: stop_name(relaxed.outcome.stop).to_owned(),
            converged: converged(&prepared.scene, relaxed.outcome.stop),
            energy: EnergyTerms::new(model, &e),
            backend: model.backend().name().to_owned(),
            bending: prepared.membrane.bending.clone(),
            kappa_j: prepared.membrane.physical.kappa_j,
            mu_n_per_m: prepared.membrane.physical.mu_n_per_m,
            reduced_bending_energy: model
                .named(&e)
                .find(|(n, _)| *n == prepared.membrane.bending_term())
                .map_or(0.0, |(_, eb)| {
                    eb / (8.0 * std::f64::consts::PI * prepared.membrane.physical.kappa_j)
                }),
            shape_class: shape_class(&relaxed.mesh, s).to_owned(),
            min_angle_deg: relaxed.mesh.angle_range_deg().0,
            max_force_n: relaxed.outcome.max_force,
            area_m2: s.area,
            volume_m3: s.volume,
            reduced_volume: s.reduced_volume,
            diameter_m: s.diameter,
            thickness_max_m: s.thickness_max,
            thickness_centre_m: s.thickness_centre,
            aspect_ratio: s.aspect_ratio,
            biconcave: s.biconcave,
            evans_fung_rms_m: s.evans_fung_rms,
        }
    }

    /// A few lines for a person: shape class, aspect ratio against Evans & Fung, time.
    pub fn human(&self) -> String {
        let ef = EvansFung::evans_fung_1972();
        let ef_aspect = EVANS_FUNG_ASPECT;
        let class = if self.biconcave {
            "biconcave disc"
        } else if self.reduced_volume > 0.99 {
            "sphere"
        } else {
            "convex (not biconcave)"
        };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}: {} nodes, {} ({} steps, {} force evaluations, {:.3} s), stopped by {}{}",
            self.scene,
            self.nodes,
            self.method,
            self.steps,
            self.force_evaluations,
            self.wall_s,
            self.stopped_by,
            if self.converged {
                ""
            } else {
                " (not converged)"
            }
        );
        let _ = writeln!(
            s,
            "shape: {class}; D {:.3} um, h_max {:.3} um, centre {:.3} um, reduced volume {:.3}",
            self.diameter_m * 1e6,
            self.thickness_max_m * 1e6,
            self.thickness_centre_m * 1e6,
            self.reduced_volume
        );
        let _ = writeln!(
            s,
            "aspect ratio h_max/D {:.3} against Evans & Fung {:.3} ({:+.1} %); D {:.2} um against {:.2} um",
            self.aspect_ratio,
            ef_aspect,
            100.0 * (self.aspect_ratio / ef_aspect - 1.0),
            self.diameter_m * 1e6,
            2.0 * ef.r0 * 1e6
        );
        let _ = write!(
            s,
            "energy {:.6e} J, max |F| {:.3e} N, A {:.2} um^2, V {:.2} um^3",
            self.energy.e_total,
            self.max_force_n,
            self.area_m2 * 1e12,
            self.volume_m3 * 1e18
        );
        s
    }
}

/// h_max / D of the Evans-Fung surface, integrated from its formula
/// (`rbc_reference_geometry.json`: 2.566 um / 7.82 um).
pub const EVANS_FUNG_ASPECT: f64 = 0.328;

/// The name `summary.json` gives a stop criterion.
pub fn stop_name(stop: erythro_integrate::Stop) -> &'static str {
    use erythro_integrate::Stop;
    match stop {
        Stop::ForceTolerance => "force_tolerance",
        Stop::EnergyChange => "energy_change",
        Stop::MaxSteps => "max_steps",
        Stop::ModelTime => "model_time",
        Stop::RoundOff => "round_off",
    }
}

/// The class of a closed cell's shape, from its thickness profile and its extents along its
/// principal axes e1 >= e2 >= e3:
///
/// - `discocyte`: both faces dip towards the centre ([`Shape::biconcave`]);
/// - `stomatocyte`: exactly one face dips towards the centre (a cup), each face's dip by
///   more than 1 % of D;
/// - otherwise convex: `other` when e3 / e1 > 0.98 (a sphere, to 2 %), `oblate` when the
///   two longest extents are the closer pair (e1 - e2 < e2 - e3), `prolate` otherwise.
pub fn shape_class(mesh: &TriMesh, shape: &Shape) -> &'static str {
    if shape.biconcave {
        return "discocyte";
    }
    let p = &shape.profile;
    let tol = 0.01 * shape.diameter;
    if p.radius.first() == Some(&0.0) {
        let top = p.upper.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let bottom = p.lower.iter().copied().fold(f64::INFINITY, f64::min);
        let dips = [top - p.upper[0] > tol, p.lower[0] - bottom > tol];
        if dips[0] != dips[1] {
            return "stomatocyte";
        }
    }
    let extent = |dir: &Vector3<f64>| {
        let (lo, hi) = mesh
            .positions()
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), x| {
                let t = (x - shape.centroid).dot(dir);
                (lo.min(t), hi.max(t))
            });
        hi - lo
    };
    let mut e = [
        extent(&shape.in_plane[0]),
        extent(&shape.in_plane[1]),
        extent(&shape.axis),
    ];
    e.sort_by(|a, b| b.total_cmp(a));
    if e[2] / e[0] > 0.98 {
        "other"
    } else if e[0] - e[1] < e[1] - e[2] {
        "oblate"
    } else {
        "prolate"
    }
}

/// Whether a run of `scene` that stopped by `stop` reached what the scene asked for.
///
/// - `force_tolerance`, `energy_change`: yes, a convergence criterion was met.
/// - `round_off`: yes, the minimiser can resolve no further decrease of the energy (the
///   same as the driver's own saddle check takes it).
/// - `model_time`: yes when the scene sets no force or energy criterion, so that the model
///   time is its end (the paper's 250 s of dynamics); no when it does, since that criterion
///   was then not met in the time given.
/// - `max_steps`: no, the run was cut off.
pub fn converged(scene: &Scene, stop: erythro_integrate::Stop) -> bool {
    use erythro_integrate::Stop;
    let s = &scene.stop;
    match stop {
        Stop::ForceTolerance | Stop::EnergyChange | Stop::RoundOff => true,
        Stop::ModelTime => {
            s.max_force.is_none() && s.relative_force.is_none() && s.energy_change.is_none()
        }
        Stop::MaxSteps => false,
    }
}

/// Per-node force data of the final state: the total force vector and each term's force
/// magnitude (N).
pub fn force_point_data(model: &Model, x: &[Point3<f64>]) -> PointData {
    let n = x.len();
    let mut grad = vec![Vector3::zeros(); n];
    let mut ws = model.workspace();
    model.gradient_into(x, &mut grad, &mut ws);
    let total: Vec<Vector3<f64>> = grad.iter().map(|g| -g).collect();
    let mut data = PointData::default()
        .with_scalar("force_magnitude", total.iter().map(|f| f.norm()).collect());
    for term in model.terms() {
        let mut g = vec![Vector3::zeros(); n];
        term.accumulate_gradient(x, &mut g, &mut ws);
        data = data.with_scalar(
            format!("force_{}", term.name()),
            g.iter().map(|g| g.norm()).collect(),
        );
    }
    data.with_vector("force", total)
}

/// The cross-section of `mesh` through its short axis: points `(u, w)` (m) where the surface
/// meets the plane spanned by the short axis and the first in-plane axis through the
/// centroid, ordered by angle around the centroid.
pub fn cross_section(mesh: &TriMesh, shape: &Shape) -> Vec<(f64, f64)> {
    let c = shape.centroid;
    let normal = shape.in_plane[1];
    let (eu, ew) = (shape.in_plane[0], shape.axis);
    let mut pts = Vec::new();
    for f in 0..mesh.n_faces() {
        let p = mesh.triangle(f);
        let d = p.map(|q| (q - c).dot(&normal));
        for k in 0..3 {
            let (a, b) = (k, (k + 1) % 3);
            if (d[a] < 0.0) != (d[b] < 0.0) {
                let t = d[a] / (d[a] - d[b]);
                let q = p[a] + (p[b] - p[a]) * t;
                pts.push(((q - c).dot(&eu), (q - c).dot(&ew)));
            }
        }
    }
    pts.sort_by(|a, b| a.1.atan2(a.0).total_cmp(&b.1.atan2(b.0)));
    pts.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15);
    pts
}

/// The Evans-Fung cross-section, a closed curve of `n` points `(x, z)` (m).
pub fn evans_fung_section(n: usize) -> Vec<(f64, f64)> {
    let ef = EvansFung::evans_fung_1972();
    (0..=n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            // phi runs over the meridian; the four quadrants mirror it.
            let phi = (t % std::f64::consts::FRAC_PI_2).min(std::f64::consts::FRAC_PI_2);
            let q = (t / std::f64::consts::FRAC_PI_2) as usize % 4;
            let (r, z) = match q {
                0 => ef.meridian(std::f64::consts::FRAC_PI_2 - phi),
                1 => {
                    let (r, z) = ef.meridian(phi);
                    (-r, z)
                }
                2 => {
                    let (r, z) = ef.meridian(std::f64::consts::FRAC_PI_2 - phi);
                    (-r, -z)
                }
                _ => {
                    let (r, z) = ef.meridian(phi);
                    (r, -z)
                }
            };
            (r, z)
        })
        .collect()
}

/// The files [`write_outputs`] wrote.
#[derive(Debug, Clone, Default)]
pub struct Written {
    /// Paths, in the order written.
    pub files: Vec<PathBuf>,
}

fn write_text(path: &Path, text: &str, written: &mut Written) -> Result<(), FormError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        path.file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default(),
        std::process::id()
    ));
    let fail = |cause| FormError::Write {
        path: path.to_owned(),
        cause,
    };
    std::fs::write(&tmp, text).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e)
    })?;
    written.files.push(path.to_owned());
    Ok(())
}

/// `history.csv`: energies and forces per sampled step.
pub const HISTORY_CSV: &str = "history.csv";
/// `energy.png`: the energy plot (with the history).
pub const ENERGY_PNG: &str = "energy.png";
/// `forces.png`: the force plot (with the history).
pub const FORCES_PNG: &str = "forces.png";
/// `cross_section.csv`: the section through the short axis and the Evans-Fung curve.
pub const CROSS_SECTION_CSV: &str = "cross_section.csv";
/// `cross_section.png`: its plot.
pub const CROSS_SECTION_PNG: &str = "cross_section.png";
/// `shape.png`: a shaded picture of the final cell.
pub const SHAPE_PNG: &str = "shape.png";
/// `summary.json`: always written.
pub const SUMMARY_JSON: &str = "summary.json";

/// The name of the final mesh in the format of extension `ext`: `cell.<ext>`.
pub fn mesh_file_name(ext: &str) -> String {
    format!("cell.{ext}")
}

/// Every file [`write_outputs`] will write for `scene` into `out_dir`, so that they can be
/// checked before the run (none of them may be an input, for one).
pub fn output_files(scene: &Scene, out_dir: &Path) -> Vec<PathBuf> {
    let out = &scene.output;
    let mut names: Vec<String> = out.mesh_formats.iter().map(|e| mesh_file_name(e)).collect();
    let mut add = |wanted: bool, name: &str| {
        if wanted {
            names.push(name.to_owned());
        }
    };
    add(out.history, HISTORY_CSV);
    add(out.history && out.plots, ENERGY_PNG);
    add(out.history && out.plots, FORCES_PNG);
    add(out.cross_section, CROSS_SECTION_CSV);
    add(out.cross_section && out.plots, CROSS_SECTION_PNG);
    add(out.plots, SHAPE_PNG);
    add(true, SUMMARY_JSON);
    names.into_iter().map(|n| out_dir.join(n)).collect()
}

/// Makes sure the outputs can be written into `out_dir` before a run spends its time:
/// creates the folder (and its parents) when missing, and writes and removes a probe file
/// in it. Refuses an existing file that is not a folder, a parent that is a file, and a
/// folder that cannot be written.
pub fn prepare_out_dir(out_dir: &Path) -> Result<(), FormError> {
    let refuse = |reason: String| FormError::OutputFolder {
        path: out_dir.to_owned(),
        reason,
    };
    if let Ok(meta) = std::fs::metadata(out_dir)
        && !meta.is_dir()
    {
        return Err(refuse(
            "it exists and is a file, not a folder: give another --out, or remove the file".into(),
        ));
    }
    std::fs::create_dir_all(out_dir)
        .map_err(|e| refuse(format!("the folder cannot be created: {e}")))?;
    let probe = out_dir.join(format!(".erythro-probe-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .map_err(|e| refuse(format!("the folder cannot be written: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Writes the outputs the scene asks for into `out_dir` (created if missing).
pub fn write_outputs(
    prepared: &Prepared,
    relaxed: &Relaxed,
    out_dir: &Path,
) -> Result<(Summary, Written), FormError> {
    let out = &prepared.scene.output;
    std::fs::create_dir_all(out_dir).map_err(|cause| FormError::Write {
        path: out_dir.to_owned(),
        cause,
    })?;
    let mut written = Written::default();
    if !out.mesh_formats.is_empty() {
        let data = force_point_data(&prepared.model, relaxed.mesh.positions());
        let options = WriteOptions::default().with_point_data(data);
        for ext in &out.mesh_formats {
            let path = out_dir.join(mesh_file_name(ext));
            erythro_io::write_mesh_with(&path, &relaxed.mesh, &options)?;
            written.files.push(path);
        }
    }
    if let Some(h) = relaxed.history.as_ref().filter(|_| out.history) {
        let csv = history_csv(h, &prepared.model);
        write_text(&out_dir.join(HISTORY_CSV), &csv, &mut written)?;
        if out.plots {
            let t = time_axis(prepared.method, h);
            let series = |name: &str, f: &dyn Fn(&Sample<TermEnergies>) -> f64| {
                Series::line(name, h.samples.iter().map(|s| (t.0(s), f(s))).collect())
            };
            let energy =
                Plot {
                    title: format!("Energy of the membrane ({})", prepared.scene.name),
                    x_label: t.1.to_owned(),
                    y_label: "energy E (J)".into(),
                    log_y: true,
                    equal_aspect: false,
                    series: std::iter::once(series("E_total", &|s| s.energy.total))
                        .chain(
                            prepared.model.term_names().enumerate().map(|(i, name)| {
                                series(&term_label(name), &|s| s.energy.terms.get(i))
                            }),
                        )
                        .collect(),
                };
            let path = out_dir.join(ENERGY_PNG);
            write_png(&path, &energy)?;
            written.files.push(path);
            let forces = Plot {
                title: format!("Forces on the nodes ({})", prepared.scene.name),
                x_label: t.1.to_owned(),
                y_label: "force |F| (N)".into(),
                log_y: true,
                equal_aspect: false,
                series: vec![
                    series("max |F|", &|s| s.max_force),
                    series("mean |F|", &|s| s.mean_force),
                ],
            };
            let path = out_dir.join(FORCES_PNG);
            write_png(&path, &forces)?;
            written.files.push(path);
        }
    }
    if out.cross_section {
        let section = cross_section(&relaxed.mesh, &relaxed.shape);
        let ef = evans_fung_section(400);
        let mut csv = String::from("curve,x_m,z_m\n");
        for (x, z) in &section {
            let _ = writeln!(csv, "erythro,{x:e},{z:e}");
        }
        for (x, z) in &ef {
            let _ = writeln!(csv, "evans_fung_1972,{x:e},{z:e}");
        }
        write_text(&out_dir.join(CROSS_SECTION_CSV), &csv, &mut written)?;
        if out.plots {
            let um = |v: &[(f64, f64)]| v.iter().map(|&(x, z)| (x * 1e6, z * 1e6)).collect();
            let plot = Plot {
                title: format!(
                    "Cross-section through the short axis ({})",
                    prepared.scene.name
                ),
                x_label: "x (um)".into(),
                y_label: "z (um)".into(),
                log_y: false,
                equal_aspect: true,
                series: vec![
                    Series::markers("erythro", um(&section)),
                    Series::line("Evans & Fung 1972", um(&ef)),
                ],
            };
            let path = out_dir.join(CROSS_SECTION_PNG);
            write_png(&path, &plot)?;
            written.files.push(path);
        }
    }
    if out.plots {
        let path = out_dir.join(SHAPE_PNG);
        // Drawn in the principal frame, so the disc's short axis is vertical.
        let sh = &relaxed.shape;
        let framed: Vec<Point3<f64>> = relaxed
            .mesh
            .positions()
            .iter()
            .map(|p| {
                let d = p - sh.centroid;
                Point3::new(
                    d.dot(&sh.in_plane[0]),
                    d.dot(&sh.in_plane[1]),
                    d.dot(&sh.axis),
                )
            })
            .collect();
        write_mesh_png(
            &path,
            &format!("Final shape ({})", prepared.scene.name),
            &framed,
            relaxed.mesh.faces(),
            0.45,
            0.5,
        )?;
        written.files.push(path);
    }
    let summary = Summary::new(prepared, relaxed);
    let json = serde_json::to_string_pretty(&summary).expect("a summary always serialises");
    write_text(&out_dir.join(SUMMARY_JSON), &(json + "\n"), &mut written)?;
    Ok((summary, written))
}

type TimeAxis = (fn(&Sample<TermEnergies>) -> f64, &'static str);

fn time_axis(method: Method, _h: &History<TermEnergies>) -> TimeAxis {
    if method.is_dynamics() {
        (|s| s.time, "model time t (s)")
    } else {
        (|s| s.iter as f64, "iteration")
    }
}

/// A term's name with what it is, for plot legends: `E_B bending` for the paper's terms,
/// the name alone for others.
fn term_label(name: &str) -> String {
    let what = match name {
        "E_S" => " stretching",
        "E_B" => " bending",
        "E_A" => " global area",
        "E_a" => " local area",
        "E_V" => " volume",
        _ => "",
    };
    format!("{name}{what}")
}

/// `history.csv`: one row per sample, a column per term of `model` (named by the term).
pub fn history_csv(h: &History<TermEnergies>, model: &Model) -> String {
    let mut csv = String::from("iteration,time_s,");
    for name in model.term_names() {
        let _ = write!(csv, "{name},");
    }
    csv.push_str("E_total,kinetic_j,max_force_n,mean_force_n\n");
    for s in &h.samples {
        let _ = write!(csv, "{},{:e},", s.iter, s.time);
        for e in s.energy.terms.as_slice() {
            let _ = write!(csv, "{e:e},");
        }
        let _ = writeln!(
            csv,
            "{:e},{:e},{:e},{:e}",
            s.energy.total, s.kinetic, s.max_force, s.mean_force
        );
    }
    csv
}

/// Runs a scene end to end and writes its outputs into `out_dir`, which is checked (and
/// created) before the run ([`prepare_out_dir`]).
pub fn form(
    scene: &Scene,
    out_dir: &Path,
    progress: Option<(&mut dyn Observer<TermEnergies>, u64)>,
) -> Result<(Summary, Written), FormError> {
    let prepared = prepare(scene)?;
    prepare_out_dir(out_dir)?;
    let relaxed = relax(&prepared, progress)?;
    write_outputs(&prepared, &relaxed, out_dir)
}
