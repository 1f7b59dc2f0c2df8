//! The C interface to erythro: meshes, the membrane model's energies and forces, and
//! relaxation, over caller-owned buffers, for C, C++ and Fortran programs.
//!
//! The header is `include/erythro.h`, generated from this crate by cbindgen (`tests/header.rs`
//! checks that the committed file is current; `ERYTHRO_BLESS=1` rewrites it). Build with
//! `cargo build --release -p erythro-capi` and link `target/release/liberythro_capi.a` with
//! `-lpthread -ldl -lm` (or the shared `liberythro_capi.so`).
//!
//! Conventions, all SI (m, N, J):
//! - positions and forces are `double[n][3]` in row order x0 y0 z0 x1 ..., faces are
//!   `uint32_t[f][3]` 0-based; `n` counts vertices, not doubles;
//! - every fallible function returns an `int`: `ERYTHRO_OK` (0) or an `ERYTHRO_ERR_*` code,
//!   and [`erythro_last_error`] tells what was wrong, naming the function and argument;
//! - nothing panics across the boundary: each entry point catches panics
//!   (`ERYTHRO_ERR_PANIC`); NULL pointers, wrong lengths, misaligned buffers and non-finite
//!   positions are error codes, checked before any buffer is read;
//! - the evaluation reads `x` and writes forces in place, with no copy and no allocation;
//! - a model handle keeps scratch memory and is not thread-safe: one handle per thread.
//!
//! ```
//! use erythro_capi::*;
//! let r = 3.27e-6; // m
//! let x = [r, 0., 0., -r, 0., 0., 0., r, 0., 0., -r, 0., 0., 0., r, 0., 0., -r];
//! let f: [u32; 24] = [0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5];
//! let mut model = std::ptr::null_mut();
//! let mut forces = [0.0; 18];
//! let (mut energies, mut total) = ([0.0; 5], 0.0);
//! // SAFETY: every pointer points to as many elements as its count says.
//! unsafe {
//!     let (no_moduli, no_reference) = (std::ptr::null(), std::ptr::null());
//!     let code = erythro_model_new(x.as_ptr(), 6, f.as_ptr(), 8, no_moduli, no_reference, &mut model);
//!     assert_eq!(code, ERYTHRO_OK);
//!     let code = erythro_model_energy_and_forces(
//!         model, x.as_ptr(), 6, forces.as_mut_ptr(), energies.as_mut_ptr(), 5, &mut total);
//!     assert_eq!(code, ERYTHRO_OK);
//!     assert_eq!(erythro_model_n_terms(model), 5);
//!     erythro_model_free(model);
//! }
//! assert!(total > 0.0 && forces.iter().all(|f| f.is_finite()));
//! ```

// This crate is the C boundary, so it cannot avoid unsafe code (the workspace denies it):
// raw pointers from C become slices and handles here, each after checks for NULL,
// alignment, size and overlap, and every unsafe block states why it is sound.
#![allow(unsafe_code)]

mod buffers;
mod error;
mod mesh;
mod model;
mod relax;

pub use error::*;
pub use mesh::*;
pub use model::*;
pub use relax::*;
