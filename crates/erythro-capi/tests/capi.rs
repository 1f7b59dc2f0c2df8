//! The C interface called as C would call it: the numbers equal the Rust model's, and each
//! misuse (NULL, wrong length, NaN, misalignment, bad index, bad path) is a code with a
//! message that names what is wrong.

// Calling the C entry points from Rust is unsafe by nature; each call passes buffers of
// the sizes it states.
#![allow(unsafe_code)]

use erythro_capi::*;
use erythro_energy::{Model, Moduli};
use erythro_mesh::TriMesh;
use erythro_mesh::generate::geodesic;
use erythro_mesh::nalgebra::Vector3;
use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

/// The 162-node geodesic sphere of radius 3.27 um, as flat arrays.
fn sphere() -> (TriMesh, Vec<f64>, Vec<u32>) {
    let mesh = geodesic(4, 0, 3.27e-6).unwrap();
    let x = bytemuck::cast_slice(mesh.positions()).to_vec();
    let f = bytemuck::cast_slice(mesh.faces()).to_vec();
    (mesh, x, f)
}

/// The sphere's positions squashed along z and rippled, so that every term has energy.
fn deformed(x: &[f64]) -> Vec<f64> {
    x.chunks(3)
        .enumerate()
        .flat_map(|(i, p)| {
            let s = 1.0 + 0.02 * ((i as f64) * 0.7).sin();
            [p[0] * s, p[1] * s, p[2] * 0.8 * s]
        })
        .collect()
}

fn last_error() -> String {
    // SAFETY: the message is NUL-terminated and lives until the next failure on this thread.
    unsafe { CStr::from_ptr(erythro_last_error()) }
        .to_string_lossy()
        .into_owned()
}

/// Asserts `code` and that the last error contains each of `words`.
#[track_caller]
fn assert_fails(code: i32, expected: i32, words: &[&str]) {
    let message = last_error();
    assert_eq!(code, expected, "message: {message}");
    for w in words {
        assert!(message.contains(w), "{message:?} does not mention {w:?}");
    }
}

fn new_model(x: &[f64], f: &[u32]) -> *mut erythro_capi::Model {
    let mut model = null_mut();
    // SAFETY: x and f hold n * 3 and f * 3 elements.
    let code = unsafe {
        erythro_model_new(
            x.as_ptr(),
            x.len() / 3,
            f.as_ptr(),
            f.len() / 3,
            null(),
            null(),
            &mut model,
        )
    };
    assert_eq!(code, ERYTHRO_OK, "{}", last_error());
    model
}

#[test]
fn energies_and_forces_equal_the_rust_models() {
    let (mesh, x0, f) = sphere();
    let x = deformed(&x0);
    let model = new_model(&x0, &f);
    // SAFETY: a live handle.
    let n_terms = unsafe { erythro_model_n_terms(model) };
    assert_eq!(n_terms, 5);
    assert_eq!(unsafe { erythro_model_n_vertices(model) }, 162);
    let mut forces = vec![f64::NAN; x.len()];
    let mut energies = [f64::NAN; 8];
    let mut total = f64::NAN;
    // SAFETY: buffers of n * 3, 8 >= n_terms and 1 doubles.
    let code = unsafe {
        erythro_model_energy_and_forces(
            model,
            x.as_ptr(),
            162,
            forces.as_mut_ptr(),
            energies.as_mut_ptr(),
            energies.len(),
            &mut total,
        )
    };
    assert_eq!(code, ERYTHRO_OK, "{}", last_error());

    let rust = Model::new(&mesh, Moduli::paper()).unwrap();
    let xs: &[erythro_mesh::nalgebra::Point3<f64>] = bytemuck::cast_slice(&x);
    let mut grad = vec![Vector3::zeros(); 162];
    let ev = rust.energy_and_gradient_into(xs, &mut grad, &mut rust.workspace());
    assert!(ev.status.is_ok());
    for (i, (name, e)) in rust.named(&ev.energies).enumerate() {
        // SAFETY: i < n_terms; the name lives as long as the model.
        let c_name = unsafe { CStr::from_ptr(erythro_model_term_name(model, i)) };
        assert_eq!(c_name.to_str().unwrap(), name);
        assert_eq!(energies[i], e, "{name}: same code, same numbers");
        assert!(e > 0.0, "{name} has energy on the deformed sphere");
    }
    assert!(
        energies[n_terms..].iter().all(|e| e.is_nan()),
        "only n_terms are written"
    );
    assert_eq!(total, ev.energies.total());
    let flat: &[f64] = bytemuck::cast_slice(&grad);
    assert!(
        forces.iter().zip(flat).all(|(f, g)| *f == -*g),
        "forces are -grad"
    );

    // Energies alone, and the optional outputs left out.
    let mut e2 = [0.0; 5];
    // SAFETY: as above.
    let code =
        unsafe { erythro_model_energy(model, x.as_ptr(), 162, e2.as_mut_ptr(), 5, null_mut()) };
    assert_eq!(code, ERYTHRO_OK);
    assert_eq!(e2[..], energies[..5]);
    // SAFETY: as above.
    let code = unsafe { erythro_model_energy(model, x.as_ptr(), 162, null_mut(), 0, &mut total) };
    assert_eq!(code, ERYTHRO_OK);
    assert_eq!(total, ev.energies.total());
    // SAFETY: freed once.
    unsafe { erythro_model_free(model) };
}

#[test]
fn moduli_and_reference_reach_the_model() {
    let (mesh, x0, f) = sphere();
    let x = deformed(&x0);
    let moduli = erythro_capi::Moduli {
        k_b: 2e-11,
        k_local: 0.0,
        ..erythro_moduli_paper()
    };
    let mut model = null_mut();
    // SAFETY: every array holds its count; the reference has n * 3 doubles.
    let code = unsafe {
        erythro_model_new(
            x.as_ptr(),
            162,
            f.as_ptr(),
            f.len() / 3,
            &moduli,
            x0.as_ptr(),
            &mut model,
        )
    };
    assert_eq!(code, ERYTHRO_OK, "{}", last_error());
    let mut energies = [0.0; 4];
    // SAFETY: buffers of the stated sizes.
    let code = unsafe {
        erythro_model_energy(model, x.as_ptr(), 162, energies.as_mut_ptr(), 4, null_mut())
    };
    assert_eq!(code, ERYTHRO_OK);
    let deformed_mesh =
        TriMesh::new(bytemuck::cast_slice(&x).to_vec(), mesh.faces().to_vec()).unwrap();
    let rust = Model::with_reference(&deformed_mesh, &mesh, moduli.into()).unwrap();
    let ev = rust.energy(deformed_mesh.positions(), &mut rust.workspace());
    assert_eq!(
        rust.term_names().collect::<Vec<_>>(),
        ["E_S", "E_B", "E_A", "E_V"]
    );
    assert_eq!(energies[..], *ev.energies.as_slice());
    // SAFETY: freed once.
    unsafe { erythro_model_free(model) };
}

#[test]
fn null_pointers_are_named() {
    let (_, x, f) = sphere();
    let mut model = null_mut();
    // SAFETY: NULL is checked before anything is read.
    unsafe {
        let code = erythro_model_new(null(), 162, f.as_ptr(), 320, null(), null(), &mut model);
        assert_fails(
            code,
            ERYTHRO_ERR_NULL_POINTER,
            &["erythro_model_new", "vertices is NULL"],
        );
        assert!(model.is_null());
        let code = erythro_model_new(x.as_ptr(), 162, null(), 320, null(), null(), &mut model);
        assert_fails(code, ERYTHRO_ERR_NULL_POINTER, &["faces is NULL"]);
        let code = erythro_model_new(x.as_ptr(), 162, f.as_ptr(), 320, null(), null(), null_mut());
        assert_fails(code, ERYTHRO_ERR_NULL_POINTER, &["out is NULL"]);
        let code = erythro_model_energy(null_mut(), x.as_ptr(), 162, null_mut(), 0, null_mut());
        assert_fails(
            code,
            ERYTHRO_ERR_NULL_POINTER,
            &["erythro_model_energy", "model is NULL"],
        );
        assert_eq!(erythro_model_n_terms(null()), 0);
        assert!(erythro_model_term_name(null(), 0).is_null());
        assert_fails(
            ERYTHRO_ERR_NULL_POINTER,
            ERYTHRO_ERR_NULL_POINTER,
            &["model is NULL"],
        );
        erythro_model_free(null_mut());

        let model = new_model(&x, &f);
        let code = erythro_model_energy(model, null(), 162, null_mut(), 0, null_mut());
        assert_fails(code, ERYTHRO_ERR_NULL_POINTER, &["x is NULL"]);
        let code = erythro_model_energy_and_forces(
            model,
            x.as_ptr(),
            162,
            null_mut(),
            null_mut(),
            0,
            null_mut(),
        );
        assert_fails(code, ERYTHRO_ERR_NULL_POINTER, &["forces_out is NULL"]);
        let mut mesh = null_mut();
        let code = erythro_mesh_read(null(), &mut mesh);
        assert_fails(
            code,
            ERYTHRO_ERR_NULL_POINTER,
            &["erythro_mesh_read", "path is NULL"],
        );
        let mut xi = x.clone();
        let code = erythro_relax(
            null_mut(),
            xi.as_mut_ptr(),
            162,
            null(),
            1e-3,
            10,
            null_mut(),
        );
        assert_fails(
            code,
            ERYTHRO_ERR_NULL_POINTER,
            &["erythro_relax", "model is NULL"],
        );
        erythro_model_free(model);
    }
}

#[test]
fn wrong_lengths_are_named() {
    let (_, x, f) = sphere();
    let model = new_model(&x, &f);
    let mut forces = vec![0.0; x.len()];
    let mut energies = [0.0; 5];
    // SAFETY: every length passed is at most the buffer's; the wrong ones are rejected
    // before anything is read.
    unsafe {
        let code = erythro_model_energy(model, x.as_ptr(), 161, null_mut(), 0, null_mut());
        assert_fails(
            code,
            ERYTHRO_ERR_BAD_LENGTH,
            &["x: 161 vertices given, the model has 162"],
        );
        let code =
            erythro_model_energy(model, x.as_ptr(), 162, energies.as_mut_ptr(), 4, null_mut());
        assert_fails(
            code,
            ERYTHRO_ERR_BAD_LENGTH,
            &["energies_out: room for 4 energies, the model has 5 terms"],
        );
        let code = erythro_model_energy_and_forces(
            model,
            x.as_ptr(),
            0,
            forces.as_mut_ptr(),
            null_mut(),
            0,
            null_mut(),
        );
        assert_fails(code, ERYTHRO_ERR_BAD_LENGTH, &["x: 0 vertices"]);
        assert!(erythro_model_term_name(model, 5).is_null());
        assert_fails(
            ERYTHRO_ERR_BAD_LENGTH,
            ERYTHRO_ERR_BAD_LENGTH,
            &["term index 5 is out of range"],
        );
        let mut xi = x.clone();
        let code = erythro_relax(model, xi.as_mut_ptr(), 100, null(), 1e-3, 10, null_mut());
        assert_fails(
            code,
            ERYTHRO_ERR_BAD_LENGTH,
            &["x_inout: 100 vertices given"],
        );
        // Too few faces for the vertices: an unreferenced vertex, or a mesh too small.
        let mut m = null_mut();
        let code = erythro_model_new(x.as_ptr(), 162, f.as_ptr(), 3, null(), null(), &mut m);
        assert_fails(
            code,
            ERYTHRO_ERR_INVALID_MESH,
            &["erythro_model_new", "too small"],
        );
        erythro_model_free(model);
    }
}

#[test]
fn nan_is_an_error_not_a_crash() {
    let (_, x, f) = sphere();
    let model = new_model(&x, &f);
    let mut bad = x.clone();
    bad[7 * 3 + 1] = f64::NAN;
    let mut forces = vec![0.0; x.len()];
    let mut total = 0.0;
    // SAFETY: buffers of the stated sizes.
    unsafe {
        let code = erythro_model_energy_and_forces(
            model,
            bad.as_ptr(),
            162,
            forces.as_mut_ptr(),
            null_mut(),
            0,
            &mut total,
        );
        assert_fails(
            code,
            ERYTHRO_ERR_INVALID_PARAMETER,
            &["x: vertex 7 has a non-finite coordinate", "NaN"],
        );
        let code = erythro_relax(model, bad.as_mut_ptr(), 162, null(), 1e-3, 10, null_mut());
        assert_fails(code, ERYTHRO_ERR_INVALID_PARAMETER, &["x_inout: vertex 7"]);
        let mut xi = x.clone();
        let code = erythro_relax(
            model,
            xi.as_mut_ptr(),
            162,
            null(),
            f64::NAN,
            10,
            null_mut(),
        );
        assert_fails(
            code,
            ERYTHRO_ERR_INVALID_PARAMETER,
            &["relative_force_tol NaN"],
        );
        assert_eq!(xi, x, "a failed relaxation leaves x alone");
        let mut m = null_mut();
        let code = erythro_model_new(bad.as_ptr(), 162, f.as_ptr(), 320, null(), null(), &mut m);
        assert_fails(
            code,
            ERYTHRO_ERR_INVALID_MESH,
            &["vertex 7 has a non-finite coordinate"],
        );
        let moduli = erythro_capi::Moduli {
            k_b: f64::NAN,
            ..erythro_moduli_paper()
        };
        let code = erythro_model_new(x.as_ptr(), 162, f.as_ptr(), 320, &moduli, null(), &mut m);
        assert_fails(code, ERYTHRO_ERR_INVALID_PARAMETER, &["K_B"]);
        assert!(m.is_null());
        erythro_model_free(model);
    }
}

#[test]
fn misaligned_buffers_are_refused() {
    let (_, x, f) = sphere();
    let model = new_model(&x, &f);
    // The positions again, one byte into a byte buffer: a double* that is not 8-aligned.
    let mut bytes = vec![0u8; x.len() * 8 + 8];
    let start = bytes.as_ptr().align_offset(8) + 1;
    bytes[start..start + x.len() * 8].copy_from_slice(bytemuck::cast_slice(&x));
    let misaligned = bytes[start..].as_ptr().cast::<f64>();
    let mut forces = vec![0.0; x.len()];
    // SAFETY: the pointers cover enough bytes; the alignment check runs before any read.
    unsafe {
        let code = erythro_model_energy_and_forces(
            model,
            misaligned,
            162,
            forces.as_mut_ptr(),
            null_mut(),
            0,
            null_mut(),
        );
        assert_fails(
            code,
            ERYTHRO_ERR_MISALIGNED,
            &["x (0x", "is not aligned to 8 bytes"],
        );
        let mut fbytes = vec![0u8; f.len() * 4 + 8];
        let fstart = fbytes.as_ptr().align_offset(4) + 2;
        fbytes[fstart..fstart + f.len() * 4].copy_from_slice(bytemuck::cast_slice(&f));
        let mut m = null_mut();
        let code = erythro_model_new(
            x.as_ptr(),
            162,
            fbytes[fstart..].as_ptr().cast(),
            320,
            null(),
            null(),
            &mut m,
        );
        assert_fails(
            code,
            ERYTHRO_ERR_MISALIGNED,
            &["faces", "aligned to 4 bytes"],
        );
        erythro_model_free(model);
    }
}

#[test]
fn overlapping_input_and_output_are_refused() {
    let (_, x, f) = sphere();
    let model = new_model(&x, &f);
    let mut buf = x.clone();
    // SAFETY: the overlap check runs before any view is made.
    unsafe {
        let p = buf.as_mut_ptr();
        let code = erythro_model_energy_and_forces(model, p, 162, p, null_mut(), 0, null_mut());
        assert_fails(
            code,
            ERYTHRO_ERR_INVALID_PARAMETER,
            &["x and forces_out overlap"],
        );
        let code = erythro_model_energy(model, p, 162, p.add(3), 5, null_mut());
        assert_fails(
            code,
            ERYTHRO_ERR_INVALID_PARAMETER,
            &["x and energies_out overlap"],
        );
        erythro_model_free(model);
    }
}

#[test]
fn out_of_range_face_index_is_named() {
    let (_, x, mut f) = sphere();
    f[3 * 3 + 2] = 999;
    let mut m = null_mut();
    // SAFETY: buffers of the stated sizes.
    let code =
        unsafe { erythro_model_new(x.as_ptr(), 162, f.as_ptr(), 320, null(), null(), &mut m) };
    assert_fails(
        code,
        ERYTHRO_ERR_INVALID_MESH,
        &["face 3 refers to vertex 999", "162 vertices"],
    );
    // SAFETY: as above.
    let code =
        unsafe { erythro_mesh_write(c"never.ply".as_ptr(), x.as_ptr(), 162, f.as_ptr(), 320) };
    assert_fails(
        code,
        ERYTHRO_ERR_INVALID_MESH,
        &["erythro_mesh_write", "face 3 refers to vertex 999"],
    );
    assert!(!std::path::Path::new("never.ply").exists());
}

#[test]
fn bad_paths_are_io_errors() {
    let mut mesh = null_mut();
    // SAFETY: NUL-terminated paths; out is writable.
    unsafe {
        let code = erythro_mesh_read(c"/nonexistent/dir/cell.ply".as_ptr(), &mut mesh);
        assert_fails(
            code,
            ERYTHRO_ERR_IO,
            &["erythro_mesh_read", "/nonexistent/dir/cell.ply"],
        );
        assert!(mesh.is_null());
        let code = erythro_mesh_read(c"cell.xyz".as_ptr(), &mut mesh);
        assert_fails(
            code,
            ERYTHRO_ERR_INVALID_PARAMETER,
            &["cell.xyz", "unsupported format"],
        );
        let (_, x, f) = sphere();
        let code = erythro_mesh_write(
            c"/nonexistent/dir/cell.ply".as_ptr(),
            x.as_ptr(),
            162,
            f.as_ptr(),
            320,
        );
        assert_fails(
            code,
            ERYTHRO_ERR_IO,
            &["erythro_mesh_write", "/nonexistent/dir/cell.ply"],
        );
    }
}

#[test]
fn meshes_round_trip_through_a_file() {
    let (_, x, f) = sphere();
    let dir = tempfile::tempdir().unwrap();
    let path = CString::new(dir.path().join("sphere.ply").to_str().unwrap()).unwrap();
    let mut mesh = null_mut();
    // SAFETY: buffers of the stated sizes; the handle is freed once.
    unsafe {
        assert_eq!(
            erythro_mesh_write(path.as_ptr(), x.as_ptr(), 162, f.as_ptr(), 320),
            ERYTHRO_OK
        );
        assert_eq!(
            erythro_mesh_read(path.as_ptr(), &mut mesh),
            ERYTHRO_OK,
            "{}",
            last_error()
        );
        assert_eq!(erythro_mesh_n_vertices(mesh), 162);
        assert_eq!(erythro_mesh_n_faces(mesh), 320);
        let (mut x2, mut f2) = (vec![0.0; 486], vec![0u32; 960]);
        assert_eq!(
            erythro_mesh_vertices(mesh, x2.as_mut_ptr(), 162),
            ERYTHRO_OK
        );
        assert_eq!(erythro_mesh_faces(mesh, f2.as_mut_ptr(), 320), ERYTHRO_OK);
        assert_eq!((x2, f2), (x, f), "binary PLY keeps every bit");
        let code = erythro_mesh_faces(mesh, vec![0u32; 30].as_mut_ptr(), 10);
        assert_fails(
            code,
            ERYTHRO_ERR_BAD_LENGTH,
            &["faces_out: 10 faces given, the mesh has 320"],
        );
        erythro_mesh_free(mesh);
    }
}

#[test]
fn relax_lowers_the_force_by_each_method() {
    let (_, x0, f) = sphere();
    let model = new_model(&x0, &f);
    for method in [c"lbfgs", c"plbfgs", c"fire", c"verlet"] {
        let mut x = deformed(&x0);
        let mut info = RelaxInfo::default();
        // SAFETY: x holds n * 3 doubles; info is writable.
        let code = unsafe {
            erythro_relax(
                model,
                x.as_mut_ptr(),
                162,
                method.as_ptr(),
                1e-2,
                20_000,
                &mut info,
            )
        };
        assert_eq!(code, ERYTHRO_OK, "{method:?}: {}", last_error());
        assert_eq!(
            info.stop, ERYTHRO_STOP_FORCE_TOLERANCE,
            "{method:?}: {info:?}"
        );
        assert!(
            info.max_force < 1e-2 * info.initial_max_force && info.steps > 0,
            "{info:?}"
        );
        let mut total = 0.0;
        // SAFETY: as above.
        let code =
            unsafe { erythro_model_energy(model, x.as_ptr(), 162, null_mut(), 0, &mut total) };
        assert_eq!(code, ERYTHRO_OK);
        assert_eq!(
            total, info.energy,
            "{method:?}: x_inout holds the final positions"
        );
    }
    let mut x = deformed(&x0);
    // SAFETY: as above.
    let code = unsafe {
        erythro_relax(
            model,
            x.as_mut_ptr(),
            162,
            c"newton".as_ptr(),
            1e-2,
            10,
            null_mut(),
        )
    };
    assert_fails(
        code,
        ERYTHRO_ERR_INVALID_PARAMETER,
        &["method \"newton\" is unknown", "lbfgs"],
    );
    // SAFETY: freed once.
    unsafe { erythro_model_free(model) };
}
