//! Mesh files: read into a handle and copy out, or write from caller arrays.

use crate::buffers;
use crate::error::{
    ERYTHRO_ERR_BAD_LENGTH, ERYTHRO_ERR_INVALID_MESH, ERYTHRO_ERR_INVALID_PARAMETER,
    ERYTHRO_ERR_IO, ERYTHRO_ERR_NULL_POINTER, Failure, catch, guard,
};
use erythro_io::IoError;
use erythro_mesh::TriMesh;
use std::ffi::{c_char, c_int};

/// A validated closed triangle mesh read from a file.
pub struct Mesh {
    mesh: TriMesh,
}

/// The handle behind a non-NULL pointer.
///
/// # Safety
/// When not NULL, `ptr` must come from [`erythro_mesh_read`] and not yet be freed.
unsafe fn mesh_ref<'a>(ptr: *const Mesh) -> Result<&'a TriMesh, Failure> {
    // SAFETY: NULL is caught; the caller promises a live handle.
    unsafe { ptr.as_ref() }
        .map(|m| &m.mesh)
        .ok_or_else(|| Failure::new(ERYTHRO_ERR_NULL_POINTER, "mesh is NULL"))
}

fn io_failure(e: IoError) -> Failure {
    let code = match e {
        IoError::UnsupportedFormat { .. } | IoError::WriteOnly { .. } => {
            ERYTHRO_ERR_INVALID_PARAMETER
        }
        IoError::Mesh { .. } => ERYTHRO_ERR_INVALID_MESH,
        _ => ERYTHRO_ERR_IO,
    };
    Failure::new(code, e.to_string())
}

/// Reads a mesh from `path`, the format named by its extension (`.ply`, `.stl`, `.obj`,
/// `.off`, `.vtk`, `.vtu`, `.mphtxt`), lengths in metres, the orientation made outward.
/// `out` receives the handle (NULL on failure); free it with [`erythro_mesh_free`].
///
/// Returns `ERYTHRO_ERR_IO` when the file cannot be read or parsed (the message names the
/// path), `ERYTHRO_ERR_INVALID_MESH` when it is not a closed membrane,
/// `ERYTHRO_ERR_INVALID_PARAMETER` for an extension erythro does not read.
///
/// # Safety
/// `path` must be NULL or a NUL-terminated string; `out` must be NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_mesh_read(path: *const c_char, out: *mut *mut Mesh) -> c_int {
    guard("erythro_mesh_read", || {
        if out.is_null() {
            return Err(Failure::new(ERYTHRO_ERR_NULL_POINTER, "out is NULL"));
        }
        // SAFETY: out is non-NULL and writable (the caller's promise); cleared so that a
        // failure leaves no stale handle.
        unsafe { out.write(std::ptr::null_mut()) };
        // SAFETY: forwarded to the caller.
        let path = unsafe { buffers::path("path", path) }?;
        let mesh = erythro_io::read_mesh(&path).map_err(io_failure)?;
        // SAFETY: as above.
        unsafe { out.write(Box::into_raw(Box::new(Mesh { mesh }))) };
        Ok(())
    })
}

/// Frees a mesh; NULL is ignored.
///
/// # Safety
/// `mesh` must be NULL or a handle from [`erythro_mesh_read`] not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_mesh_free(mesh: *mut Mesh) {
    if !mesh.is_null() {
        // SAFETY: the handle came from Box::into_raw in erythro_mesh_read, freed once.
        drop(unsafe { Box::from_raw(mesh) });
    }
}

/// Number of vertices of `mesh`; 0 for NULL.
///
/// # Safety
/// `mesh` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_mesh_n_vertices(mesh: *const Mesh) -> usize {
    // SAFETY: forwarded to the caller.
    catch("erythro_mesh_n_vertices", || {
        Ok(unsafe { mesh_ref(mesh) }?.n_vertices())
    })
    .unwrap_or(0)
}

/// Number of faces of `mesh`; 0 for NULL.
///
/// # Safety
/// `mesh` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_mesh_n_faces(mesh: *const Mesh) -> usize {
    // SAFETY: forwarded to the caller.
    catch("erythro_mesh_n_faces", || {
        Ok(unsafe { mesh_ref(mesh) }?.n_faces())
    })
    .unwrap_or(0)
}

fn count(what: &str, given: usize, expected: usize, of: &str) -> Result<(), Failure> {
    if given == expected {
        Ok(())
    } else {
        Err(Failure::new(
            ERYTHRO_ERR_BAD_LENGTH,
            format!("{what}: {given} {of} given, the mesh has {expected}"),
        ))
    }
}

/// Copies the vertex positions (m) of `mesh` into `vertices_out`, `n * 3` doubles;
/// `n` must be [`erythro_mesh_n_vertices`].
///
/// # Safety
/// `mesh` must be a live handle; `vertices_out` must point to `n * 3` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_mesh_vertices(
    mesh: *const Mesh,
    vertices_out: *mut f64,
    n: usize,
) -> c_int {
    guard("erythro_mesh_vertices", || {
        // SAFETY: forwarded to the caller.
        let mesh = unsafe { mesh_ref(mesh) }?;
        count("vertices_out", n, mesh.n_vertices(), "vertices")?;
        // SAFETY: the caller promises n * 3 writable doubles.
        let out = unsafe { buffers::vectors_mut("vertices_out", vertices_out, n) }?;
        for (o, p) in out.iter_mut().zip(mesh.positions()) {
            *o = p.coords;
        }
        Ok(())
    })
}

/// Copies the faces of `mesh` (0-based vertex indices, outward orientation) into
/// `faces_out`, `f * 3` indices; `f` must be [`erythro_mesh_n_faces`].
///
/// # Safety
/// `mesh` must be a live handle; `faces_out` must point to `f * 3` writable `uint32_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_mesh_faces(
    mesh: *const Mesh,
    faces_out: *mut u32,
    f: usize,
) -> c_int {
    guard("erythro_mesh_faces", || {
        // SAFETY: forwarded to the caller.
        let mesh = unsafe { mesh_ref(mesh) }?;
        count("faces_out", f, mesh.n_faces(), "faces")?;
        let n3 = buffers::times("faces_out", f, 3)?;
        // SAFETY: the caller promises f * 3 writable indices.
        let out = unsafe { buffers::slice_mut("faces_out", faces_out, n3) }?;
        out.copy_from_slice(bytemuck::cast_slice(mesh.faces()));
        Ok(())
    })
}

/// Writes the mesh of `n` vertices (`n * 3` doubles, m) and `f` faces (`f * 3` indices) to
/// `path`, the format named by its extension (`.ply` binary, `.stl`, `.obj`, `.off`,
/// `.vtk`, `.vtu`, `.dat` Tecplot, `.mphtxt` COMSOL). The mesh is validated first
/// (`ERYTHRO_ERR_INVALID_MESH`); the write is atomic (`ERYTHRO_ERR_IO` leaves no file).
///
/// # Safety
/// `path` must be NULL or a NUL-terminated string; `vertices` and `faces` must be NULL or
/// point to `n * 3` doubles and `f * 3` indices.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_mesh_write(
    path: *const c_char,
    vertices: *const f64,
    n: usize,
    faces: *const u32,
    f: usize,
) -> c_int {
    guard("erythro_mesh_write", || {
        // SAFETY: forwarded to the caller.
        let path = unsafe { buffers::path("path", path) }?;
        // SAFETY: as above.
        let positions = unsafe { buffers::points("vertices", vertices, n) }?;
        // SAFETY: as above.
        let faces = unsafe { buffers::faces("faces", faces, f) }?;
        let mesh = TriMesh::new(positions.to_vec(), faces.to_vec()).map_err(|e| {
            Failure::new(ERYTHRO_ERR_INVALID_MESH, format!("vertices and faces: {e}"))
        })?;
        erythro_io::write_mesh(&path, &mesh).map_err(io_failure)
    })
}
