//! The model handle: a membrane model built from arrays, and its energies and forces
//! written into caller buffers.

use crate::buffers::{self, disjoint, finite, span};
use crate::error::{
    ERYTHRO_ERR_BAD_LENGTH, ERYTHRO_ERR_EVALUATION, ERYTHRO_ERR_INVALID_MESH,
    ERYTHRO_ERR_INVALID_PARAMETER, ERYTHRO_ERR_NULL_POINTER, Failure, catch, guard,
};
use erythro_energy::{EnergyError, Status, Workspace};
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::ffi::{CString, c_char, c_int};

/// The moduli and target volume of the paper's model (Table 1), all SI. A modulus of 0
/// switches its term off.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moduli {
    /// Spring constant K_S for stretching (N/m), paper value 1e-6 (Eq 1).
    pub k_s: f64,
    /// Bending constant K_B (J), paper value 1e-11 (Eq 5).
    pub k_b: f64,
    /// Global area modulus K_A (N/m), paper value 5e-3 (Eq 7).
    pub k_area: f64,
    /// Local (per-triangle) area modulus K_a (N/m), paper value 5e-5 (Eq 8).
    pub k_local: f64,
    /// Volume penalty coefficient K_V (J/m^3), paper value 2 (Eq 10).
    pub k_v: f64,
    /// Target volume V0 (m^3), paper value 94e-18 (94 um^3).
    pub v0: f64,
}

impl From<erythro_energy::Moduli> for Moduli {
    fn from(m: erythro_energy::Moduli) -> Self {
        Self {
            k_s: m.k_s,
            k_b: m.k_b,
            k_area: m.k_area,
            k_local: m.k_local,
            k_v: m.k_v,
            v0: m.v0,
        }
    }
}

impl From<Moduli> for erythro_energy::Moduli {
    fn from(m: Moduli) -> Self {
        Self {
            k_s: m.k_s,
            k_b: m.k_b,
            k_area: m.k_area,
            k_local: m.k_local,
            k_v: m.k_v,
            v0: m.v0,
        }
    }
}

/// A membrane model over one mesh, with its scratch memory.
///
/// A handle is not thread-safe: it holds the scratch memory that every evaluation writes.
/// Use one handle per thread (build each from the same arrays).
pub struct Model {
    pub(crate) model: erythro_energy::Model,
    ws: Workspace,
    names: Vec<CString>,
}

/// The handle behind a non-NULL pointer.
///
/// # Safety
/// When not NULL, `ptr` must come from [`erythro_model_new`], not yet freed, and not be in
/// use by another thread.
pub(crate) unsafe fn model_mut<'a>(ptr: *mut Model) -> Result<&'a mut Model, Failure> {
    // SAFETY: NULL is caught; the caller promises a live handle used by this thread only.
    unsafe { ptr.as_mut() }.ok_or_else(|| Failure::new(ERYTHRO_ERR_NULL_POINTER, "model is NULL"))
}

/// The handle behind a non-NULL pointer, read-only.
///
/// # Safety
/// As [`model_mut`].
unsafe fn model_ref<'a>(ptr: *const Model) -> Result<&'a Model, Failure> {
    // SAFETY: as in `model_mut`.
    unsafe { ptr.as_ref() }.ok_or_else(|| Failure::new(ERYTHRO_ERR_NULL_POINTER, "model is NULL"))
}

/// The paper's Table 1 moduli with V0 = 94 um^3.
#[unsafe(no_mangle)]
pub extern "C" fn erythro_moduli_paper() -> Moduli {
    erythro_energy::Moduli::paper().into()
}

fn energy_failure(e: EnergyError) -> Failure {
    let code = match e {
        EnergyError::InvalidModulus { .. } => ERYTHRO_ERR_INVALID_PARAMETER,
        _ => ERYTHRO_ERR_INVALID_MESH,
    };
    Failure::new(code, e.to_string())
}

fn mesh_failure(what: &str, e: erythro_mesh::MeshError) -> Failure {
    Failure::new(ERYTHRO_ERR_INVALID_MESH, format!("{what}: {e}"))
}

/// Builds a model of the paper's terms over a closed triangle mesh.
///
/// - `vertices`: `n_vertices * 3` doubles x0 y0 z0 x1 ... (m).
/// - `faces`: `n_faces * 3` vertex indices (0-based), counter-clockwise seen from outside.
/// - `moduli`: NULL for the paper's Table 1 ([`erythro_moduli_paper`]).
/// - `reference`: the rest state (L0, A_n0, A0) as `n_vertices * 3` doubles over the same
///   faces; NULL for the mesh itself.
/// - `out`: receives the handle (NULL on failure); free it with [`erythro_model_free`].
///
/// The arrays are copied; the caller keeps them. Returns `ERYTHRO_OK`, or
/// `ERYTHRO_ERR_INVALID_MESH` for a mesh that is not a valid closed membrane (the message
/// names the face or vertex), `ERYTHRO_ERR_INVALID_PARAMETER` for a bad modulus.
///
/// # Safety
/// Each non-NULL pointer must point to as many readable elements as its count says; `out`
/// must be writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_model_new(
    vertices: *const f64,
    n_vertices: usize,
    faces: *const u32,
    n_faces: usize,
    moduli: *const Moduli,
    reference: *const f64,
    out: *mut *mut Model,
) -> c_int {
    guard("erythro_model_new", || {
        if out.is_null() {
            return Err(Failure::new(ERYTHRO_ERR_NULL_POINTER, "out is NULL"));
        }
        // SAFETY: out is non-NULL and the caller promises it is writable. Cleared first so
        // that a failure leaves no stale handle behind.
        unsafe { out.write(std::ptr::null_mut()) };
        // SAFETY: the caller promises the counts of each array.
        let positions = unsafe { buffers::points("vertices", vertices, n_vertices) }?;
        // SAFETY: as above.
        let faces = unsafe { buffers::faces("faces", faces, n_faces) }?;
        let moduli = if moduli.is_null() {
            erythro_energy::Moduli::paper()
        } else {
            // SAFETY: a non-NULL moduli points to one struct (checked for alignment).
            let m = unsafe { buffers::slice("moduli", moduli, 1) }?;
            m[0].into()
        };
        let mesh = TriMesh::new(positions.to_vec(), faces.to_vec())
            .map_err(|e| mesh_failure("vertices and faces", e))?;
        let model = if reference.is_null() {
            erythro_energy::Model::new(&mesh, moduli)
        } else {
            // SAFETY: a reference has as many vertices as the mesh.
            let r = unsafe { buffers::points("reference", reference, n_vertices) }?;
            let rest = TriMesh::new(r.to_vec(), faces.to_vec())
                .map_err(|e| mesh_failure("reference", e))?;
            erythro_energy::Model::with_reference(&mesh, &rest, moduli)
        }
        .map_err(energy_failure)?;
        let names = model
            .term_names()
            .map(|n| CString::new(n).unwrap_or_default())
            .collect();
        let handle = Box::new(Model {
            ws: model.workspace(),
            model,
            names,
        });
        // SAFETY: out is non-NULL and writable (above).
        unsafe { out.write(Box::into_raw(handle)) };
        Ok(())
    })
}

/// Frees a model; NULL is ignored.
///
/// # Safety
/// `model` must be NULL or a handle from [`erythro_model_new`] not yet freed; it is invalid
/// afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_model_free(model: *mut Model) {
    if !model.is_null() {
        // SAFETY: the handle came from Box::into_raw in erythro_model_new and is freed once.
        drop(unsafe { Box::from_raw(model) });
    }
}

/// Number of vertices the model expects in every positions buffer; 0 for a NULL model.
///
/// # Safety
/// `model` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_model_n_vertices(model: *const Model) -> usize {
    // SAFETY: forwarded to the caller.
    catch("erythro_model_n_vertices", || {
        Ok(unsafe { model_ref(model) }?.model.n_vertices())
    })
    .unwrap_or(0)
}

/// Number of energy terms (the length of `energies_out`); 0 for a NULL model.
///
/// # Safety
/// `model` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_model_n_terms(model: *const Model) -> usize {
    // SAFETY: forwarded to the caller.
    catch("erythro_model_n_terms", || {
        Ok(unsafe { model_ref(model) }?.names.len())
    })
    .unwrap_or(0)
}

/// The name of term `i` (`E_S`, `E_B`, `E_A`, `E_a`, `E_V` for the paper's terms whose
/// modulus is positive, in that order); NULL when `model` is NULL or `i` is out of range.
/// The string lives as long as the model.
///
/// # Safety
/// `model` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_model_term_name(model: *const Model, i: usize) -> *const c_char {
    catch("erythro_model_term_name", || {
        // SAFETY: forwarded to the caller.
        let names = &unsafe { model_ref(model) }?.names;
        names.get(i).map(|n| n.as_ptr()).ok_or_else(|| {
            Failure::new(
                ERYTHRO_ERR_BAD_LENGTH,
                format!(
                    "term index {i} is out of range: the model has {} terms",
                    names.len()
                ),
            )
        })
    })
    .unwrap_or(std::ptr::null())
}

/// Evaluates `model` at `n` positions `x`, writing the gradient into `grad` when given, and
/// the energies into the optional outputs. Every check happens before the evaluation.
///
/// # Safety
/// As the entry points that call it.
unsafe fn evaluate(
    model: *mut Model,
    x: *const f64,
    n: usize,
    forces_out: Option<*mut f64>,
    energies_out: *mut f64,
    n_energies: usize,
    total_out: *mut f64,
) -> Result<(), Failure> {
    // SAFETY: the caller's promises about each pointer are forwarded.
    let h = unsafe { model_mut(model) }?;
    let expected = h.model.n_vertices();
    if n != expected {
        return Err(Failure::new(
            ERYTHRO_ERR_BAD_LENGTH,
            format!("x: {n} vertices given, the model has {expected}"),
        ));
    }
    let n_terms = h.names.len();
    if !energies_out.is_null() && n_energies < n_terms {
        return Err(Failure::new(
            ERYTHRO_ERR_BAD_LENGTH,
            format!("energies_out: room for {n_energies} energies, the model has {n_terms} terms"),
        ));
    }
    let n3 = buffers::times("x", n, 3)?;
    disjoint(&[
        span("x", x, n3),
        span("forces_out", forces_out.unwrap_or(std::ptr::null_mut()), n3),
        span("energies_out", energies_out, n_terms),
        span("total_out", total_out, 1),
    ])?;
    // SAFETY: x holds n * 3 doubles (the caller's promise) that no output overlaps (above).
    let x: &[Point3<f64>] = unsafe { buffers::points("x", x, n) }?;
    finite("x", x)?;
    // SAFETY: a non-NULL energies_out holds n_energies >= n_terms writable doubles.
    let energies = (!energies_out.is_null())
        .then(|| unsafe { buffers::slice_mut("energies_out", energies_out, n_terms) })
        .transpose()?;
    // SAFETY: a non-NULL total_out holds one writable double.
    let total = (!total_out.is_null())
        .then(|| unsafe { buffers::slice_mut("total_out", total_out, 1) })
        .transpose()?;
    let ev = match forces_out {
        Some(f) => {
            // SAFETY: forces_out holds n * 3 writable doubles overlapping no other buffer.
            let forces: &mut [Vector3<f64>] = unsafe { buffers::vectors_mut("forces_out", f, n) }?;
            let ev = h.model.energy_and_gradient_into(x, forces, &mut h.ws);
            // Forces are -grad; negated in place, so no second buffer.
            for g in forces.iter_mut() {
                *g = -*g;
            }
            ev
        }
        None => h.model.energy(x, &mut h.ws),
    };
    if let Some(e) = energies {
        e.copy_from_slice(ev.energies.as_slice());
    }
    if let Some(t) = total {
        t[0] = ev.energies.total();
    }
    let what = match ev.status {
        Status::Ok => return Ok(()),
        Status::FoldedHinge { hinge, cos } => {
            format!("hinge {hinge} is folded (n1.n2 = {cos}): the bending energy diverges")
        }
        Status::DegenerateFace { face } => format!("face {face} has (near) zero area"),
        Status::NonFinite => "the energy or a force is not finite".to_owned(),
    };
    Err(Failure::new(
        ERYTHRO_ERR_EVALUATION,
        format!("at x: {what}"),
    ))
}

/// The energies (J) of `model` at positions `x` (`n * 3` doubles, m; `n` must be
/// [`erythro_model_n_vertices`]).
///
/// - `energies_out`: NULL, or room for `n_energies >= erythro_model_n_terms(model)` doubles;
///   the first `n_terms` receive each term's energy in term order.
/// - `total_out`: NULL, or one double for the total energy.
///
/// Returns `ERYTHRO_OK`; `ERYTHRO_ERR_BAD_LENGTH` when `n` or `n_energies` is wrong;
/// `ERYTHRO_ERR_INVALID_PARAMETER` for a non-finite position; `ERYTHRO_ERR_EVALUATION`
/// when the model cannot be evaluated there (the outputs are then written but are not the
/// model's value). Allocates nothing.
///
/// # Safety
/// `model` must be a live handle used by no other thread; every non-NULL pointer must
/// point to as many elements as its count says.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_model_energy(
    model: *mut Model,
    x: *const f64,
    n: usize,
    energies_out: *mut f64,
    n_energies: usize,
    total_out: *mut f64,
) -> c_int {
    guard("erythro_model_energy", || {
        // SAFETY: forwarded to the caller.
        unsafe { evaluate(model, x, n, None, energies_out, n_energies, total_out) }
    })
}

/// [`erythro_model_energy`] with the forces F = -dE/dx (N) written into `forces_out`
/// (`n * 3` doubles, required, not overlapping `x`) in the order Fx0 Fy0 Fz0 Fx1 ...
/// No copy and no allocation: `x` and `forces_out` are used in place.
///
/// # Safety
/// As [`erythro_model_energy`], and `forces_out` must point to `n * 3` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_model_energy_and_forces(
    model: *mut Model,
    x: *const f64,
    n: usize,
    forces_out: *mut f64,
    energies_out: *mut f64,
    n_energies: usize,
    total_out: *mut f64,
) -> c_int {
    guard("erythro_model_energy_and_forces", || {
        // SAFETY: forwarded to the caller.
        unsafe {
            evaluate(
                model,
                x,
                n,
                Some(forces_out),
                energies_out,
                n_energies,
                total_out,
            )
        }
    })
}
