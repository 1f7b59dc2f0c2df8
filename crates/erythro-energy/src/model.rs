//! The membrane model: an open list of energy terms, evaluated by their reference
//! implementations or, for the terms it knows, by the fused kernel.

use crate::error::EnergyError;
use crate::kernel::isa::Isa;
use crate::kernel::{self, FusedWorkspace, GradMode, Prepared, has_isa};
use crate::moduli::Moduli;
use crate::reference::ReferenceState;
use crate::status::{Evaluation, MAX_TERMS, Status, TermEnergies};
use crate::terms::{Bending, Energy, GlobalArea, LocalArea, Stretching, Volume};
use crate::workspace::Workspace;
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::sync::Arc;

/// Meshes with at least this many vertices use the rayon path of the fused kernel under
/// [`Parallelism::Auto`]: below it, two threads do not pay for themselves
/// (`docs/performance.md`).
pub const PARALLEL_THRESHOLD: usize = 20_000;

/// Which evaluation path the fused kernel of a [`Model`] uses. The reference terms are
/// serial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// One thread.
    Serial,
    /// Rayon, on the current thread pool.
    Parallel,
    /// Rayon when the mesh has at least [`PARALLEL_THRESHOLD`] vertices. The default.
    #[default]
    Auto,
}

/// Which implementation evaluates a [`Model`]'s terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// The fused kernel for the paper's terms that the model built from its [`Moduli`],
    /// the reference implementation for every other term. The default.
    #[default]
    Auto,
    /// Every term by its reference implementation ([`crate::terms`]).
    Reference,
    /// Like `Auto`, but a model with a term that has no fused twin is an error.
    Fused,
}

impl Backend {
    /// Every backend, with its name.
    pub const ALL: [(Backend, &'static str); 3] = [
        (Backend::Auto, "auto"),
        (Backend::Reference, "reference"),
        (Backend::Fused, "fused"),
    ];

    /// Its name: `auto`, `reference` or `fused`.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(b, _)| *b == self)
            .map_or("auto", |(_, n)| n)
    }
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .find(|(_, n)| *n == s)
            .map(|(b, _)| *b)
            .ok_or_else(|| format!("unknown backend {s:?} (auto, reference or fused)"))
    }
}

/// A term of the model and, for the paper's terms that the model built itself, its slot in
/// the fused kernel's energies.
#[derive(Debug, Clone)]
struct Term {
    energy: Arc<dyn Energy>,
    fused: Option<usize>,
}

/// The fused kernel's part of a model: its prepared layout and the moduli of the terms it
/// evaluates.
#[derive(Debug, Clone)]
struct Fused {
    prep: Arc<Prepared>,
    isa: Isa,
}

/// The membrane energy: the sum of a list of [`Energy`] terms over one mesh.
///
/// [`Model::new`] and [`Model::with_reference`] start it with the paper's terms whose
/// modulus is positive (in the order E_S, E_B, E_A, E_a, E_V); [`Model::with_term`] adds
/// any other term. The [`Backend`] decides how the paper's terms are evaluated: the fused
/// kernel, their fast twin (the default), or their reference implementations. The two
/// agree to round-off (tested). A model is `Send + Sync`: one model can serve several
/// threads, each with its own [`Workspace`].
///
/// ```
/// use erythro_energy::{Backend, Model, Moduli};
/// use erythro_mesh::{TriMesh, nalgebra::{Point3, Vector3}};
/// let r = 3.27e-6; // m
/// let p = vec![
///     Point3::new(r, 0.0, 0.0), Point3::new(-r, 0.0, 0.0),
///     Point3::new(0.0, r, 0.0), Point3::new(0.0, -r, 0.0),
///     Point3::new(0.0, 0.0, r), Point3::new(0.0, 0.0, -r),
/// ];
/// let f = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
///              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
/// let mesh = TriMesh::new(p, f)?;
/// let model = Model::new(&mesh, Moduli::paper())?;
/// let mut ws = model.workspace();
/// let mut grad = vec![Vector3::zeros(); model.n_vertices()];
/// let ev = model.energy_and_gradient_into(mesh.positions(), &mut grad, &mut ws);
/// assert!(ev.status.is_ok());
/// let e: Vec<(&str, f64)> = model.named(&ev.energies).collect();
/// // The mesh is its own reference: no stretching, to round-off.
/// assert_eq!(e[0].0, "E_S");
/// assert!(e[0].1 < 1e-20 * e[1].1);
/// // The reference implementations give the same numbers.
/// let slow = model.clone().with_backend(Backend::Reference)?;
/// let ev2 = slow.energy(mesh.positions(), &mut slow.workspace());
/// assert!((ev2.energies.total() - ev.energies.total()).abs() < 1e-12 * ev.energies.total());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Model {
    mesh: Arc<TriMesh>,
    reference: Arc<ReferenceState>,
    moduli: Moduli,
    terms: Vec<Term>,
    backend: Backend,
    isa: Isa,
    parallelism: Parallelism,
    fused: Option<Fused>,
}

impl Model {
    /// The paper's terms (those with a positive modulus) whose reference state is `mesh`
    /// itself (the initial sphere).
    pub fn new(mesh: &TriMesh, moduli: Moduli) -> Result<Self, EnergyError> {
        Self::with_reference(mesh, mesh, moduli)
    }

    /// Topology from `mesh`, reference state (L0, A_n0, A0) from `reference`, which must
    /// have the same number of vertices and the same faces, each up to a cyclic rotation of
    /// its corners.
    pub fn with_reference(
        mesh: &TriMesh,
        reference: &TriMesh,
        moduli: Moduli,
    ) -> Result<Self, EnergyError> {
        moduli.validate()?;
        if reference.n_vertices() != mesh.n_vertices() {
            return Err(EnergyError::VertexCount {
                expected: mesh.n_vertices(),
                got: reference.n_vertices(),
            });
        }
        let (mf, rf) = (mesh.faces(), reference.faces());
        // The same face up to a cyclic rotation of its corners (orientation kept).
        let same = |a: &[u32; 3], b: &[u32; 3]| {
            (0..3).any(|r| [b[r], b[(r + 1) % 3], b[(r + 2) % 3]] == *a)
        };
        let differs = |f: usize| match (mf.get(f), rf.get(f)) {
            (Some(a), Some(b)) => !same(a, b),
            _ => true,
        };
        if let Some(face) = (0..mf.len().max(rf.len())).find(|&f| differs(f)) {
            return Err(EnergyError::Connectivity {
                face,
                mesh: mf.get(face).copied().unwrap_or_default(),
                reference: rf.get(face).copied().unwrap_or_default(),
                n_faces_mesh: mf.len(),
                n_faces_reference: rf.len(),
            });
        }
        // The mesh's edge and face order, at the reference's positions.
        let state = ReferenceState::from_positions(mesh, reference.positions());
        let m = moduli;
        let mut terms = Vec::new();
        let mut paper =
            |slot: usize, on: bool, make: &dyn Fn() -> Result<Arc<dyn Energy>, EnergyError>| {
                if on {
                    terms.push(Term {
                        energy: make()?,
                        fused: Some(slot),
                    });
                }
                Ok::<(), EnergyError>(())
            };
        paper(kernel::E_S, m.k_s > 0.0, &|| {
            Ok(Arc::new(Stretching::new(mesh, &state, m.k_s)?))
        })?;
        paper(kernel::E_B, m.k_b > 0.0, &|| {
            Ok(Arc::new(Bending::new(mesh, m.k_b)?))
        })?;
        paper(kernel::E_A, m.k_area > 0.0, &|| {
            Ok(Arc::new(GlobalArea::new(mesh, &state, m.k_area)?))
        })?;
        paper(kernel::E_LOCAL, m.k_local > 0.0, &|| {
            Ok(Arc::new(LocalArea::new(mesh, &state, m.k_local)?))
        })?;
        paper(kernel::E_V, m.k_v > 0.0, &|| {
            Ok(Arc::new(Volume::new(mesh, m.k_v, m.v0)?))
        })?;
        Self {
            mesh: Arc::new(mesh.clone()),
            reference: Arc::new(state),
            moduli,
            terms,
            backend: Backend::Auto,
            isa: Isa::Auto,
            parallelism: Parallelism::Auto,
            fused: None,
        }
        .rebuild()
    }

    /// Lays out the fused kernel when the backend and the terms call for it.
    fn rebuild(mut self) -> Result<Self, EnergyError> {
        if self.backend == Backend::Fused
            && let Some(t) = self.terms.iter().find(|t| t.fused.is_none())
        {
            return Err(EnergyError::NotFused {
                name: t.energy.name().to_owned(),
            });
        }
        let wants_fused =
            self.backend != Backend::Reference && self.terms.iter().any(|t| t.fused.is_some());
        self.fused = if wants_fused {
            let prep = match self.fused.take() {
                Some(f) => f.prep,
                None => Arc::new(Prepared::new(&self.mesh, (*self.reference).clone())),
            };
            Some(Fused {
                prep,
                isa: self.isa.resolve(),
            })
        } else {
            None
        };
        Ok(self)
    }

    /// The model with `term` added after the others. Its name must be new; a model holds at
    /// most [`MAX_TERMS`] terms. The term is evaluated by its own implementation on every
    /// backend (so [`Backend::Fused`] refuses it).
    pub fn with_term(mut self, term: impl Energy + 'static) -> Result<Self, EnergyError> {
        self.push_term(Arc::new(term))?;
        self.rebuild()
    }

    fn push_term(&mut self, term: Arc<dyn Energy>) -> Result<(), EnergyError> {
        if self.terms.len() >= MAX_TERMS {
            return Err(EnergyError::TooManyTerms { max: MAX_TERMS });
        }
        if self.term(term.name()).is_some() {
            return Err(EnergyError::DuplicateTerm {
                name: term.name().to_owned(),
            });
        }
        self.terms.push(Term {
            energy: term,
            fused: None,
        });
        Ok(())
    }

    /// The same model on another backend.
    pub fn with_backend(mut self, backend: Backend) -> Result<Self, EnergyError> {
        self.backend = backend;
        self.rebuild()
    }

    /// The same model with the fused kernel on instruction set `isa`; an error when this
    /// CPU does not have it ([`Isa::available`]).
    pub fn with_isa(mut self, isa: Isa) -> Result<Self, EnergyError> {
        if isa != Isa::Auto && !has_isa(isa) {
            let available: Vec<&str> = Isa::available().iter().map(|i| i.name()).collect();
            return Err(EnergyError::IsaUnavailable {
                name: isa.name(),
                available: available.join(", "),
            });
        }
        self.isa = isa;
        self.rebuild()
    }

    /// The same model on another evaluation path of the fused kernel.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// The requested backend.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// `true` when the fused kernel evaluates some of the terms.
    pub fn uses_fused(&self) -> bool {
        self.fused.is_some()
    }

    /// The instruction set of the fused kernel, resolved (`Portable` when no term is fused).
    pub fn isa(&self) -> Isa {
        self.fused.as_ref().map_or(Isa::Portable, |f| f.isa)
    }

    /// The requested evaluation path.
    pub fn parallelism(&self) -> Parallelism {
        self.parallelism
    }

    /// `true` when the fused kernel takes the rayon path.
    pub fn is_parallel(&self) -> bool {
        match self.parallelism {
            Parallelism::Serial => false,
            Parallelism::Parallel => true,
            Parallelism::Auto => self.n_vertices() >= PARALLEL_THRESHOLD,
        }
    }

    /// The mesh edges `[a, b]` (a < b, topology order): the graph that the stretching and
    /// bending terms couple, for example to build a preconditioner.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = [u32; 2]> + '_ {
        self.mesh.topology().edges().iter().copied()
    }

    /// Number of vertices the model expects.
    pub fn n_vertices(&self) -> usize {
        self.mesh.n_vertices()
    }

    /// The mesh the model was built on (its topology; positions are the initial ones).
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The moduli of the paper's terms the model was built with.
    pub fn moduli(&self) -> &Moduli {
        &self.moduli
    }

    /// The reference state (L0, A_n0, A0).
    pub fn reference(&self) -> &ReferenceState {
        &self.reference
    }

    /// The terms, in order: the paper's (S, B, A, a, V, those enabled) then the added ones.
    /// Each evaluates by its reference implementation.
    pub fn terms(&self) -> impl ExactSizeIterator<Item = &dyn Energy> {
        self.terms.iter().map(|t| &*t.energy)
    }

    /// The terms' names, in order.
    pub fn term_names(&self) -> impl ExactSizeIterator<Item = &str> {
        self.terms().map(|t| t.name())
    }

    /// The term called `name`, if any.
    pub fn term(&self, name: &str) -> Option<&dyn Energy> {
        self.terms().find(|t| t.name() == name)
    }

    /// The energies of one evaluation with their terms' names.
    pub fn named<'a>(
        &'a self,
        energies: &'a TermEnergies,
    ) -> impl Iterator<Item = (&'a str, f64)> + 'a {
        self.term_names().zip(energies.as_slice().iter().copied())
    }

    /// Scratch memory sized for this model; reuse it across calls (no allocation per call).
    pub fn workspace(&self) -> Workspace {
        match &self.fused {
            Some(f) => Workspace::with_fused(FusedWorkspace::new(&f.prep)),
            None => Workspace::default(),
        }
    }

    /// Energies and the gradient dE/dx (J/m) at positions `x` (m); `grad` is overwritten.
    ///
    /// Forces are `-grad`. Panics when `x` or `grad` does not have [`Model::n_vertices`]
    /// entries (a programming error, not a geometry problem).
    pub fn energy_and_gradient_into(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> Evaluation {
        self.evaluate(x, Some((grad, GradMode::Overwrite)), ws)
    }

    /// Energies, with the gradient dE/dx (J/m) added to `grad`.
    pub fn energy_and_accumulate_gradient(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> Evaluation {
        self.evaluate(x, Some((grad, GradMode::Accumulate)), ws)
    }

    /// The gradient dE/dx (J/m) only; `grad` is overwritten.
    pub fn gradient_into(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> Status {
        self.energy_and_gradient_into(x, grad, ws).status
    }

    /// Energies only.
    pub fn energy(&self, x: &[Point3<f64>], ws: &mut Workspace) -> Evaluation {
        self.evaluate(x, None, ws)
    }

    /// A global stiff mode of the energy at `x`, from the first term that is a global
    /// penalty ([`Energy::is_global_penalty`], the paper's E_A): writes its unit direction
    /// u = g / |g| (g that term's gradient) into `mode` and returns its stiffness
    /// |g|^2 / (2 E) (N/m), the rank-one part u^T H u of that term's Hessian. `None` without
    /// such a term, or where it vanishes.
    pub fn global_mode_into(
        &self,
        x: &[Point3<f64>],
        mode: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> Option<f64> {
        let term = self.terms().find(|t| t.is_global_penalty())?;
        mode.fill(Vector3::zeros());
        let (e, status) = term.energy_and_accumulate_gradient(x, mode, ws);
        if !(status.is_ok() && e > 0.0 && e.is_finite()) {
            return None;
        }
        let gg: f64 = mode.iter().map(|v| v.norm_squared()).sum();
        if !(gg > 0.0 && gg.is_finite()) {
            return None;
        }
        let inv = 1.0 / gg.sqrt();
        for v in mode.iter_mut() {
            *v *= inv;
        }
        Some(gg / (2.0 * e))
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        mut grad: Option<(&mut [Vector3<f64>], GradMode)>,
        ws: &mut Workspace,
    ) -> Evaluation {
        let n = self.n_vertices();
        assert_eq!(
            x.len(),
            n,
            "erythro-energy: {} positions given for a model of {n} vertices",
            x.len()
        );
        if let Some((g, _)) = &grad {
            assert_eq!(
                g.len(),
                n,
                "erythro-energy: gradient buffer of {} for a model of {n} vertices",
                g.len()
            );
        }
        let mut energies = TermEnergies::zeros(self.terms.len());
        let mut status = Status::Ok;
        if let Some(f) = &self.fused {
            let g = grad.as_mut().map(|(g, mode)| (&mut **g, *mode));
            let (e, s) = kernel::evaluate(
                &f.prep,
                &self.moduli,
                x,
                g,
                &mut ws.fused,
                self.is_parallel(),
                f.isa,
            );
            status = s;
            for (slot, t) in energies.as_mut_slice().iter_mut().zip(&self.terms) {
                if let Some(k) = t.fused {
                    *slot = e[k];
                }
            }
        } else if let Some((g, GradMode::Overwrite)) = &mut grad {
            g.fill(Vector3::zeros());
        }
        let fused = self.fused.is_some();
        let mut any_reference = false;
        for (slot, t) in energies.as_mut_slice().iter_mut().zip(&self.terms) {
            if fused && t.fused.is_some() {
                continue;
            }
            any_reference = true;
            let (e, s) = match &mut grad {
                Some((g, _)) => t.energy.energy_and_accumulate_gradient(x, g, ws),
                None => t.energy.energy(x, ws),
            };
            *slot = e;
            status = status.and(s);
        }
        if any_reference && status.is_ok() {
            let finite = energies.total().is_finite()
                && grad.as_ref().is_none_or(|(g, _)| {
                    let flat: &[f64] = bytemuck::cast_slice(g);
                    flat.iter().fold(true, |ok, v| ok & v.is_finite())
                });
            if !finite {
                status = Status::NonFinite;
            }
        }
        Evaluation { energies, status }
    }
}
