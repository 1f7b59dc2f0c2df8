//! Error codes, the thread-local last-error message, and the guard that keeps panics on the
//! Rust side of the boundary.

use std::cell::RefCell;
use std::ffi::{CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Success.
pub const ERYTHRO_OK: c_int = 0;
/// A pointer argument that must not be NULL was NULL.
pub const ERYTHRO_ERR_NULL_POINTER: c_int = 1;
/// A length or shape does not match: a vertex count other than the model's, a buffer too
/// short, a count whose byte size overflows.
pub const ERYTHRO_ERR_BAD_LENGTH: c_int = 2;
/// The vertices and faces do not make a valid closed membrane (an out-of-range or repeated
/// index, a degenerate face, a non-finite vertex, an open or non-manifold surface), or a
/// reference mesh does not fit the mesh.
pub const ERYTHRO_ERR_INVALID_MESH: c_int = 3;
/// A parameter is out of its range: a negative or non-finite modulus, a non-finite position,
/// an unknown method name, a non-finite tolerance, overlapping input and output buffers,
/// an unsupported file extension.
pub const ERYTHRO_ERR_INVALID_PARAMETER: c_int = 4;
/// Reading or writing a file failed (missing file, permissions, a malformed file).
pub const ERYTHRO_ERR_IO: c_int = 5;
/// The model could not be evaluated at the given positions (a folded hinge, a degenerate
/// face, non-finite numbers), or a relaxation failed. Output buffers hold finite numbers
/// that are not the model's value.
pub const ERYTHRO_ERR_EVALUATION: c_int = 6;
/// A bug inside erythro panicked; the call was abandoned. Free the handles it touched.
pub const ERYTHRO_ERR_PANIC: c_int = 7;
/// A buffer is not aligned to its element type (8 bytes for `double`, 4 for `uint32_t`).
pub const ERYTHRO_ERR_MISALIGNED: c_int = 8;

/// A failed call: its code and what went wrong.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Failure {
    pub(crate) code: c_int,
    pub(crate) message: String,
}

impl Failure {
    pub(crate) fn new(code: c_int, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
        }
    }
}

thread_local! {
    static LAST_ERROR: RefCell<Option<CString>> = const { RefCell::new(None) };
}

fn set_last_error(message: String) {
    // A C string ends at its first NUL; keep the rest of the message readable.
    let message = CString::new(message.replace('\0', "?")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = Some(message));
}

/// Runs `body` for the entry point `name`: a failure or a panic is recorded as this
/// thread's last error (prefixed with `name`) and comes back as its code.
pub(crate) fn catch<T>(name: &str, body: impl FnOnce() -> Result<T, Failure>) -> Result<T, c_int> {
    // Unwind safety: a panic abandons the call, and the code tells the caller so; the only
    // state a call mutates is a handle's scratch workspace, which every evaluation
    // overwrites before reading.
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(failure)) => {
            set_last_error(format!("{name}: {}", failure.message));
            Err(failure.code)
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            set_last_error(format!("{name}: internal error (panic): {what}"));
            Err(ERYTHRO_ERR_PANIC)
        }
    }
}

/// [`catch`] for an entry point that returns an error code.
pub(crate) fn guard(name: &str, body: impl FnOnce() -> Result<(), Failure>) -> c_int {
    match catch(name, body) {
        Ok(()) => ERYTHRO_OK,
        Err(code) => code,
    }
}

/// The message of the most recent failed call on this thread, naming the function and what
/// was wrong; an empty string when no call on this thread has failed. A successful call
/// leaves it unchanged.
///
/// The pointer stays valid until the next failed call on this thread; copy the text to keep
/// it. Never free it.
#[unsafe(no_mangle)]
pub extern "C" fn erythro_last_error() -> *const c_char {
    LAST_ERROR.with(|e| match &*e.borrow() {
        // The CString's heap buffer is not moved or freed until a later failure replaces it.
        Some(message) => message.as_ptr(),
        None => c"".as_ptr(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    fn last() -> String {
        // SAFETY: erythro_last_error returns a NUL-terminated string that lives until the
        // next failure on this thread, and nothing fails while it is read.
        unsafe { CStr::from_ptr(erythro_last_error()) }
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn a_failure_sets_the_code_and_the_message() {
        let code = guard("erythro_f", || {
            Err(Failure::new(ERYTHRO_ERR_BAD_LENGTH, "x: 3 vertices"))
        });
        assert_eq!(code, ERYTHRO_ERR_BAD_LENGTH);
        assert_eq!(last(), "erythro_f: x: 3 vertices");
        assert_eq!(guard("erythro_g", || Ok(())), ERYTHRO_OK);
        assert_eq!(
            last(),
            "erythro_f: x: 3 vertices",
            "success keeps the message"
        );
    }

    #[test]
    fn a_panic_becomes_a_code() {
        let code = guard("erythro_p", || panic!("boom {}", 7));
        assert_eq!(code, ERYTHRO_ERR_PANIC);
        assert!(
            last().contains("erythro_p") && last().contains("boom 7"),
            "{}",
            last()
        );
        let code = guard("erythro_q", || Err(Failure::new(1, "a\0b")));
        assert_eq!(code, 1);
        assert_eq!(last(), "erythro_q: a?b");
    }
}
