//! Caller buffers seen as Rust slices, with the checks that make the view sound: not NULL,
//! aligned, a byte size that fits, and no overlap between an input and an output.

use crate::error::{
    ERYTHRO_ERR_BAD_LENGTH, ERYTHRO_ERR_INVALID_PARAMETER, ERYTHRO_ERR_MISALIGNED,
    ERYTHRO_ERR_NULL_POINTER, Failure,
};
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::ffi::{CStr, c_char};
use std::mem::{align_of, size_of};
use std::path::PathBuf;

/// Checks that `ptr` may be the start of a slice of `len` elements of `T`: not NULL,
/// aligned, and `len * size_of::<T>()` at most `isize::MAX` bytes.
fn check<T>(what: &str, ptr: *const T, len: usize) -> Result<(), Failure> {
    if ptr.is_null() {
        return Err(Failure::new(
            ERYTHRO_ERR_NULL_POINTER,
            format!("{what} is NULL"),
        ));
    }
    if !ptr.is_aligned() {
        return Err(Failure::new(
            ERYTHRO_ERR_MISALIGNED,
            format!(
                "{what} ({ptr:p}) is not aligned to {} bytes, the alignment of its elements",
                align_of::<T>()
            ),
        ));
    }
    if len
        .checked_mul(size_of::<T>())
        .is_none_or(|bytes| bytes > isize::MAX as usize)
    {
        return Err(Failure::new(
            ERYTHRO_ERR_BAD_LENGTH,
            format!("{what}: {len} elements do not fit in memory"),
        ));
    }
    Ok(())
}

/// `n * k`, or a length error naming `what`.
pub(crate) fn times(what: &str, n: usize, k: usize) -> Result<usize, Failure> {
    n.checked_mul(k).ok_or_else(|| {
        Failure::new(
            ERYTHRO_ERR_BAD_LENGTH,
            format!("{what}: a count of {n} overflows"),
        )
    })
}

/// A read-only view of `len` elements at `ptr`.
///
/// # Safety
/// When `ptr` is not NULL it must point to `len` initialised elements of `T` that nobody
/// writes while the slice lives ([`check`] does the rest).
pub(crate) unsafe fn slice<'a, T>(
    what: &str,
    ptr: *const T,
    len: usize,
) -> Result<&'a [T], Failure> {
    check(what, ptr, len)?;
    // SAFETY: `check` proved ptr non-NULL, aligned and the byte size within isize::MAX;
    // the caller promises `len` initialised, unaliased-for-writes elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// A writable view of `len` elements at `ptr`.
///
/// # Safety
/// When `ptr` is not NULL it must point to `len` elements of `T` (initialised or not: `T`
/// here is a plain number type for which every bit pattern is valid) that nobody else reads
/// or writes while the slice lives.
pub(crate) unsafe fn slice_mut<'a, T>(
    what: &str,
    ptr: *mut T,
    len: usize,
) -> Result<&'a mut [T], Failure> {
    check(what, ptr.cast_const(), len)?;
    // SAFETY: as in `slice`, and the caller promises exclusive access.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// `n` points (m) from `3 n` doubles at `ptr`, without a copy.
///
/// # Safety
/// As [`slice`] for `3 n` doubles.
pub(crate) unsafe fn points<'a>(
    what: &str,
    ptr: *const f64,
    n: usize,
) -> Result<&'a [Point3<f64>], Failure> {
    // SAFETY: forwarded to the caller.
    let flat = unsafe { slice(what, ptr, times(what, n, 3)?) }?;
    // Point3<f64> is repr(C) [f64; 3] (bytemuck Pod), so `3 n` doubles are `n` points.
    Ok(bytemuck::cast_slice(flat))
}

/// `n` vectors from `3 n` doubles at `ptr`, to write into, without a copy.
///
/// # Safety
/// As [`slice_mut`] for `3 n` doubles.
pub(crate) unsafe fn vectors_mut<'a>(
    what: &str,
    ptr: *mut f64,
    n: usize,
) -> Result<&'a mut [Vector3<f64>], Failure> {
    // SAFETY: forwarded to the caller.
    let flat = unsafe { slice_mut(what, ptr, times(what, n, 3)?) }?;
    Ok(bytemuck::cast_slice_mut(flat))
}

/// `f` faces from `3 f` indices at `ptr`.
///
/// # Safety
/// As [`slice`] for `3 f` `uint32_t`.
pub(crate) unsafe fn faces<'a>(
    what: &str,
    ptr: *const u32,
    f: usize,
) -> Result<&'a [[u32; 3]], Failure> {
    // SAFETY: forwarded to the caller.
    let flat = unsafe { slice(what, ptr, times(what, f, 3)?) }?;
    Ok(bytemuck::cast_slice(flat))
}

/// The bytes of a caller buffer, for the overlap check.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Span<'a> {
    name: &'a str,
    start: usize,
    bytes: usize,
}

/// The span of `len` elements at `ptr` (empty for NULL, which [`slice`] rejects later).
pub(crate) fn span<T>(name: &str, ptr: *const T, len: usize) -> Span<'_> {
    Span {
        name,
        start: ptr as usize,
        bytes: if ptr.is_null() {
            0
        } else {
            len.saturating_mul(size_of::<T>())
        },
    }
}

/// An error unless the buffers are pairwise disjoint. Checked before any view is made:
/// Rust may not hold a shared and a mutable view (or two mutable views) of the same memory.
pub(crate) fn disjoint(spans: &[Span]) -> Result<(), Failure> {
    for (i, a) in spans.iter().enumerate() {
        for b in &spans[i + 1..] {
            let overlap = a.bytes > 0
                && b.bytes > 0
                && a.start < b.start.saturating_add(b.bytes)
                && b.start < a.start.saturating_add(a.bytes);
            if overlap {
                return Err(Failure::new(
                    ERYTHRO_ERR_INVALID_PARAMETER,
                    format!("{} and {} overlap; pass separate buffers", a.name, b.name),
                ));
            }
        }
    }
    Ok(())
}

/// A non-finite position as an error naming its vertex.
pub(crate) fn finite(what: &str, x: &[Point3<f64>]) -> Result<(), Failure> {
    match x.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        None => Ok(()),
        Some(i) => {
            let p = x[i];
            Err(Failure::new(
                ERYTHRO_ERR_INVALID_PARAMETER,
                format!(
                    "{what}: vertex {i} has a non-finite coordinate ({}, {}, {})",
                    p.x, p.y, p.z
                ),
            ))
        }
    }
}

/// A file path from a NUL-terminated C string (bytes as they are on Unix, UTF-8 elsewhere).
///
/// # Safety
/// When `ptr` is not NULL it must point to a NUL-terminated string.
pub(crate) unsafe fn path(what: &str, ptr: *const c_char) -> Result<PathBuf, Failure> {
    // SAFETY: forwarded to the caller.
    let s = unsafe { c_str(what, ptr) }?;
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        Ok(PathBuf::from(std::ffi::OsStr::from_bytes(s.to_bytes())))
    }
    #[cfg(not(unix))]
    {
        utf8(what, s).map(PathBuf::from)
    }
}

/// A NUL-terminated C string.
///
/// # Safety
/// When `ptr` is not NULL it must point to a NUL-terminated string that lives as long as
/// the result.
pub(crate) unsafe fn c_str<'a>(what: &str, ptr: *const c_char) -> Result<&'a CStr, Failure> {
    if ptr.is_null() {
        return Err(Failure::new(
            ERYTHRO_ERR_NULL_POINTER,
            format!("{what} is NULL"),
        ));
    }
    // SAFETY: non-NULL, and the caller promises a NUL-terminated string.
    Ok(unsafe { CStr::from_ptr(ptr) })
}

/// The UTF-8 text of a C string.
pub(crate) fn utf8<'a>(what: &str, s: &'a CStr) -> Result<&'a str, Failure> {
    s.to_str().map_err(|_| {
        Failure::new(
            ERYTHRO_ERR_INVALID_PARAMETER,
            format!("{what} is not UTF-8: {:?}", s.to_string_lossy()),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disjoint_sees_overlap_and_neighbours() {
        let buf = [0.0f64; 12];
        let p = buf.as_ptr();
        let at = |name, i: usize, len| span(name, p.wrapping_add(i), len);
        assert!(
            disjoint(&[
                at("a", 0, 6),
                at("b", 6, 6),
                span("c", std::ptr::null::<f64>(), 3)
            ])
            .is_ok()
        );
        let e = disjoint(&[
            at("total_out", 11, 1),
            at("x", 0, 7),
            at("forces_out", 6, 6),
        ])
        .unwrap_err();
        assert_eq!(e.code, ERYTHRO_ERR_INVALID_PARAMETER);
        assert!(
            e.message.contains("total_out and forces_out overlap"),
            "{}",
            e.message
        );
    }

    #[test]
    fn sizes_that_overflow_are_length_errors() {
        let x = [0.0f64; 3];
        // SAFETY: the check fails before any view is made.
        let e = unsafe { points("x", x.as_ptr(), usize::MAX / 2) }.unwrap_err();
        assert_eq!(e.code, ERYTHRO_ERR_BAD_LENGTH);
        // SAFETY: as above.
        let e = unsafe { points("x", x.as_ptr(), usize::MAX / 16) }.unwrap_err();
        assert_eq!(e.code, ERYTHRO_ERR_BAD_LENGTH);
    }
}
