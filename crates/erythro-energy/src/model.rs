//! The membrane model: the enabled terms, evaluated together.

use crate::error::EnergyError;
use crate::kernel::{self, GradMode, Prepared, Workspace};
use crate::moduli::Moduli;
use crate::reference::ReferenceState;
use crate::status::{Evaluation, Status};
use crate::terms::{Bending, Energy, GlobalArea, LocalArea, Stretching, TermCore, Volume};
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::sync::Arc;

/// Meshes with at least this many vertices use the rayon path under [`Parallelism::Auto`].
///
/// Measured on the 2-core development machine: two threads win reliably from about 20,000
/// nodes, and at 10,242 they win or lose depending on the machine's other load (see
/// `docs/model.md`).
pub const PARALLEL_THRESHOLD: usize = 20_000;

/// Which evaluation path a [`Model`] uses.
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

/// The paper's membrane energy: the sum of the enabled terms (modulus > 0).
///
/// Holds the topology in flat arrays and the reference state, both computed once; it is
/// `Send + Sync`, so one model can serve several threads, each with its own [`Workspace`].
///
/// ```
/// use erythro_energy::{Model, Moduli};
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
/// // The mesh is its own reference: no stretching, to round-off.
/// assert!(ev.energies.e_s < 1e-20 * ev.energies.e_b);
/// assert!(ev.energies.e_b > 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Model {
    prep: Arc<Prepared>,
    moduli: Moduli,
    parallelism: Parallelism,
    parallel: bool,
    stretching: Option<Stretching>,
    bending: Option<Bending>,
    global_area: Option<GlobalArea>,
    local_area: Option<LocalArea>,
    volume: Option<Volume>,
}

impl Model {
    /// A model whose reference state is `mesh` itself (the initial sphere).
    pub fn new(mesh: &TriMesh, moduli: Moduli) -> Result<Self, EnergyError> {
        Self::with_reference(mesh, mesh, moduli)
    }

    /// Topology from `mesh`, reference state (L0, A_n0, A0) from `reference`, which must
    /// have the same vertices count and the same faces.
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
        if let Some(face) = (0..mf.len().max(rf.len())).find(|&f| mf.get(f) != rf.get(f)) {
            return Err(EnergyError::Connectivity {
                face,
                mesh: mf.get(face).copied().unwrap_or_default(),
                reference: rf.get(face).copied().unwrap_or_default(),
                n_faces_mesh: mf.len(),
                n_faces_reference: rf.len(),
            });
        }
        let state = ReferenceState::from_mesh(reference);
        if moduli.k_local > 0.0
            && let Some((face, &area)) = state
                .face_areas()
                .iter()
                .enumerate()
                .find(|&(_, &a)| !(a > 0.0 && a.is_finite()))
        {
            return Err(EnergyError::DegenerateReferenceFace { face, area });
        }
        let prep = Arc::new(Prepared::new(mesh, state));
        Ok(Self::build(prep, moduli, Parallelism::Auto))
    }

    fn build(prep: Arc<Prepared>, moduli: Moduli, parallelism: Parallelism) -> Self {
        let parallel = match parallelism {
            Parallelism::Serial => false,
            Parallelism::Parallel => true,
            Parallelism::Auto => prep.n_vertices >= PARALLEL_THRESHOLD,
        };
        // Each term runs the kernel with only its own modulus on.
        let core = |m: Moduli| TermCore {
            prep: prep.clone(),
            moduli: m,
            parallel,
        };
        let m = moduli;
        let [s, b, a, l, v] = m.each_term_alone();
        let stretching = (m.k_s > 0.0).then(|| Stretching { core: core(s) });
        let bending = (m.k_b > 0.0).then(|| Bending { core: core(b) });
        let global_area = (m.k_area > 0.0).then(|| GlobalArea { core: core(a) });
        let local_area = (m.k_local > 0.0).then(|| LocalArea { core: core(l) });
        let volume = (m.k_v > 0.0).then(|| Volume { core: core(v) });
        Self {
            prep,
            moduli,
            parallelism,
            parallel,
            stretching,
            bending,
            global_area,
            local_area,
            volume,
        }
    }

    /// The same model on another evaluation path.
    pub fn with_parallelism(self, parallelism: Parallelism) -> Self {
        Self::build(self.prep, self.moduli, parallelism)
    }

    /// The requested evaluation path.
    pub fn parallelism(&self) -> Parallelism {
        self.parallelism
    }

    /// `true` when evaluations take the rayon path.
    pub fn is_parallel(&self) -> bool {
        self.parallel
    }

    /// The mesh edges `[a, b]` (a < b, topology order): the graph that the stretching and
    /// bending terms couple, for example to build a preconditioner.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = [u32; 2]> + '_ {
        self.prep.edges().iter().copied()
    }

    /// Number of vertices the model expects.
    pub fn n_vertices(&self) -> usize {
        self.prep.n_vertices
    }

    /// The moduli the model was built with.
    pub fn moduli(&self) -> &Moduli {
        &self.moduli
    }

    /// The reference state (L0, A_n0, A0).
    pub fn reference(&self) -> &ReferenceState {
        &self.prep.reference
    }

    /// The enabled terms, in the order S, B, A, a, V.
    pub fn terms(&self) -> impl Iterator<Item = &dyn Energy> {
        [
            self.stretching.as_ref().map(|t| t as &dyn Energy),
            self.bending.as_ref().map(|t| t as &dyn Energy),
            self.global_area.as_ref().map(|t| t as &dyn Energy),
            self.local_area.as_ref().map(|t| t as &dyn Energy),
            self.volume.as_ref().map(|t| t as &dyn Energy),
        ]
        .into_iter()
        .flatten()
    }

    /// The enabled term called `name` (`E_S`, `E_B`, `E_A`, `E_a`, `E_V`), if any.
    pub fn term(&self, name: &str) -> Option<&dyn Energy> {
        self.terms().find(|t| t.name() == name)
    }

    /// Scratch memory sized for this model; reuse it across calls (no allocation per call).
    pub fn workspace(&self) -> Workspace {
        Workspace::new(&self.prep)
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
        let g = Some((grad, GradMode::Overwrite));
        kernel::evaluate(&self.prep, &self.moduli, x, g, ws, self.parallel)
    }

    /// Energies, with the gradient dE/dx (J/m) added to `grad`.
    pub fn energy_and_accumulate_gradient(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> Evaluation {
        let g = Some((grad, GradMode::Accumulate));
        kernel::evaluate(&self.prep, &self.moduli, x, g, ws, self.parallel)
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
        kernel::evaluate(&self.prep, &self.moduli, x, None, ws, self.parallel)
    }
}
