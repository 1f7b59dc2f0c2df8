//! Eight f64 lanes, and the vector operations of the kernel per instruction set.
//!
//! The kernel is written once against the [`Isa`] trait: eight-lane values `Isa::V` with
//! arithmetic operators, and methods for what depends on the CPU (fused multiply-add, min,
//! max, compare and select, a gather of eight indices, 1/sqrt(x) and 1/x, interleaving three
//! coordinate registers into points). Values cross to and from memory as [`F8`] blocks.
//! Three implementations:
//! - [`Baseline`]: portable code on `[f64; 8]` arrays, exact square root and division;
//! - `Avx512` (x86-64): one `__m512d` per value, hardware gathers, and the 14-bit
//!   `rsqrt14`/`rcp14` estimates refined by two Newton steps;
//! - `Avx2` (x86-64): the portable arrays compiled for AVX2 + FMA, with the AVX2 gather.
//!
//! [`Isa::vectorize`] runs a closure inside a function compiled with the implementation's
//! target features, so the whole kernel is instantiated once per instruction set.
//!
//! A value of `Avx512` or `Avx2`, and an AVX-512 register value, exists only when the
//! running CPU has their features: the tokens' one constructor checks. That is what makes
//! their intrinsics sound, and it is the only `unsafe` argument of this module (and of the
//! workspace).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// `[f(0), ..., f(7)]` as a plain loop. Not `std::array::from_fn`: its closure may stay a
/// call of its own, compiled without the enclosing function's target features.
macro_rules! per_lane {
    (|$l:ident| $e:expr) => {{
        let mut r = [Default::default(); W];
        for $l in 0..W {
            r[$l] = $e;
        }
        r
    }};
}

/// Lanes of one block.
pub(crate) const W: usize = 8;

/// Eight f64 lanes, one 64-byte aligned block (one AVX-512 register, two AVX2 ones).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct F8(pub [f64; W]);

// SAFETY: `F8` is `repr(C)` around `[f64; 8]`: 64 bytes with alignment 64, no padding, and
// every bit pattern is a valid value. This is what `bytemuck`'s derive would assert.
#[allow(unsafe_code)]
unsafe impl bytemuck::Zeroable for F8 {}
#[allow(unsafe_code)]
unsafe impl bytemuck::Pod for F8 {}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                F8(per_lane!(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(per_lane!(|l| -self.0[l]))
    }
}

impl AddAssign for F8 {
    #[inline(always)]
    fn add_assign(&mut self, o: F8) {
        *self = *self + o;
    }
}

impl F8 {
    pub const ZERO: F8 = F8([0.0; W]);

    #[inline(always)]
    pub fn splat(x: f64) -> F8 {
        F8([x; W])
    }

    /// Lane-wise maximum; where `self` is NaN the result is `o`.
    #[inline(always)]
    pub fn max(self, o: F8) -> F8 {
        F8(per_lane!(|l| if self.0[l] > o.0[l] {
            self.0[l]
        } else {
            o.0[l]
        }))
    }

    /// Lane-wise minimum; where `self` is NaN the result is `o`.
    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        F8(per_lane!(|l| if self.0[l] < o.0[l] {
            self.0[l]
        } else {
            o.0[l]
        }))
    }

    #[inline(always)]
    pub fn gt(self, o: F8) -> M8 {
        M8(per_lane!(|l| self.0[l] > o.0[l]))
    }

    /// The sum of the lanes, as a balanced tree.
    #[inline(always)]
    pub fn sum(self) -> f64 {
        let a = self.0;
        ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
    }

    /// The largest lane (NaN lanes are skipped).
    #[inline(always)]
    pub fn max_lane(self) -> f64 {
        self.0.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// The smallest lane (NaN lanes are skipped).
    #[inline(always)]
    pub fn min_lane(self) -> f64 {
        self.0.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Eight lane conditions.
#[derive(Clone, Copy, Debug)]
pub(crate) struct M8(pub [bool; W]);

impl M8 {
    /// `a` where the condition holds, `b` elsewhere.
    #[inline(always)]
    pub fn select(self, a: F8, b: F8) -> F8 {
        F8(per_lane!(|l| if self.0[l] { a.0[l] } else { b.0[l] }))
    }
}

/// The vector operations of the kernel, per instruction set.
///
/// `V` holds eight f64 lanes and `M` eight lane conditions; values cross to and from memory
/// as [`F8`] (`load`, `store`). `max` and `min` follow the x86 rule: where either lane is
/// NaN the result is the second operand.
pub(crate) trait Isa: Copy + Send + Sync {
    type V: Copy
        + Add<Output = Self::V>
        + Sub<Output = Self::V>
        + Mul<Output = Self::V>
        + Neg<Output = Self::V>
        + AddAssign;
    type M: Copy;

    fn splat(self, x: f64) -> Self::V;
    fn load(self, x: F8) -> Self::V;
    fn store(self, v: Self::V) -> F8;

    /// `a * b + c`, fused where the CPU has FMA.
    fn fma(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    fn max(self, a: Self::V, b: Self::V) -> Self::V;
    fn min(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a > b` (false where either is NaN).
    fn gt(self, a: Self::V, b: Self::V) -> Self::M;

    /// `rows[d][idx[l]]` for each row d and lane l. The portable build panics when an index
    /// is out of bounds; the vector builds clamp indices to the last element of the shortest
    /// row (one vector minimum instead of a test and a branch per call: the kernel's indices
    /// are always in bounds, and the clamp keeps the reads inside the rows regardless), and
    /// check the indices only in debug builds. Panics when a row is empty.
    fn gather3(self, rows: [&[f64]; 3], idx: &[u32; W]) -> [Self::V; 3];

    /// 1/sqrt(x) to within a few ulp where `m` holds, and 0 elsewhere; `m` must imply
    /// x > 0.
    fn rsqrt_where(self, m: Self::M, x: Self::V) -> Self::V;

    /// 1/x for finite x > 0, to within a few ulp.
    fn recip(self, x: Self::V) -> Self::V;

    /// Runs `f` compiled for this instruction set: a closure passed to another thread (a
    /// rayon task) does not inherit the target features of the function that made it.
    fn vectorize<R>(self, f: impl FnOnce() -> R) -> R;
}

/// The methods of an [`Isa`] on [`F8`] arrays that are plain code on every CPU.
macro_rules! f8_plain {
    () => {
        type V = F8;
        type M = M8;

        #[inline(always)]
        fn splat(self, x: f64) -> F8 {
            F8::splat(x)
        }

        #[inline(always)]
        fn load(self, x: F8) -> F8 {
            x
        }

        #[inline(always)]
        fn store(self, v: F8) -> F8 {
            v
        }

        #[inline(always)]
        fn max(self, a: F8, b: F8) -> F8 {
            a.max(b)
        }

        #[inline(always)]
        fn min(self, a: F8, b: F8) -> F8 {
            a.min(b)
        }

        #[inline(always)]
        fn gt(self, a: F8, b: F8) -> M8 {
            a.gt(b)
        }
    };
}

/// Portable code on [`F8`] arrays, with the exact operations, unfused.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Baseline;

impl Isa for Baseline {
    f8_plain!();

    #[inline(always)]
    fn fma(self, a: F8, b: F8, c: F8) -> F8 {
        a * b + c
    }

    #[inline(always)]
    fn gather3(self, rows: [&[f64]; 3], idx: &[u32; W]) -> [F8; 3] {
        let row = |d: usize| F8(per_lane!(|l| rows[d][idx[l] as usize]));
        [row(0), row(1), row(2)]
    }

    #[inline(always)]
    fn rsqrt_where(self, m: M8, x: F8) -> F8 {
        m.select(F8(per_lane!(|l| 1.0 / x.0[l].sqrt())), F8::ZERO)
    }

    #[inline(always)]
    fn recip(self, x: F8) -> F8 {
        F8(per_lane!(|l| 1.0 / x.0[l]))
    }

    #[inline(always)]
    fn vectorize<R>(self, f: impl FnOnce() -> R) -> R {
        f()
    }
}

/// The largest index a hardware gather may read from rows of the shortest length `n`:
/// `min(n, 2^31) - 1` (the gathers take signed 32-bit offsets). Panics when `n` is 0.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn last_index(n: usize) -> i32 {
    assert!(n > 0, "gather from an empty row");
    (n.min(i32::MAX as usize) - 1) as i32
}

/// The length of the shortest of three rows.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn shortest(rows: [&[f64]; 3]) -> usize {
    rows[0].len().min(rows[1].len()).min(rows[2].len())
}

#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{Avx2, Avx512};

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    use super::{Baseline, F8, Isa, M8, W, last_index, shortest};
    use std::arch::x86_64::*;
    use std::ops::{Add, AddAssign, Mul, Neg, Sub};

    /// Proof that the CPU has AVX-512 F and VL and FMA; made only by [`Avx512::detect`].
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx512(());

    impl Avx512 {
        pub fn detect() -> Option<Self> {
            (is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512vl")
                && is_x86_feature_detected!("fma"))
            .then_some(Self(()))
        }
    }

    /// Eight lanes in one AVX-512 register. Made only by the methods of [`Avx512`], so a
    /// value is itself proof that the CPU has AVX-512 F: that is the safety argument of
    /// every intrinsic below.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Z8(__m512d);

    macro_rules! z8_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Z8 {
                type Output = Z8;
                #[inline(always)]
                fn $f(self, o: Z8) -> Z8 {
                    // SAFETY: a `Z8` exists only when the CPU has AVX-512 F (see `Z8`).
                    Z8(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    z8_op!(Add, add, _mm512_add_pd);
    z8_op!(Sub, sub, _mm512_sub_pd);
    z8_op!(Mul, mul, _mm512_mul_pd);

    impl Neg for Z8 {
        type Output = Z8;
        #[inline(always)]
        fn neg(self) -> Z8 {
            // SAFETY: a `Z8` exists only when the CPU has AVX-512 F (see `Z8`).
            Z8(unsafe {
                let sign = _mm512_set1_epi64(i64::MIN);
                _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), sign))
            })
        }
    }

    impl AddAssign for Z8 {
        #[inline(always)]
        fn add_assign(&mut self, o: Z8) {
            *self = *self + o;
        }
    }

    // In the methods below, `self` proves that the CPU has AVX-512 F, VL and FMA.
    impl Isa for Avx512 {
        type V = Z8;
        type M = __mmask8;

        #[inline(always)]
        fn splat(self, x: f64) -> Z8 {
            // SAFETY: see the comment on this impl.
            Z8(unsafe { _mm512_set1_pd(x) })
        }

        #[inline(always)]
        fn load(self, x: F8) -> Z8 {
            Z8(bytemuck::cast(x))
        }

        #[inline(always)]
        fn store(self, v: Z8) -> F8 {
            bytemuck::cast(v.0)
        }

        #[inline(always)]
        fn fma(self, a: Z8, b: Z8, c: Z8) -> Z8 {
            // SAFETY: see the comment on this impl.
            Z8(unsafe { _mm512_fmadd_pd(a.0, b.0, c.0) })
        }

        #[inline(always)]
        fn max(self, a: Z8, b: Z8) -> Z8 {
            // SAFETY: see the comment on this impl.
            Z8(unsafe { _mm512_max_pd(a.0, b.0) })
        }

        #[inline(always)]
        fn min(self, a: Z8, b: Z8) -> Z8 {
            // SAFETY: see the comment on this impl.
            Z8(unsafe { _mm512_min_pd(a.0, b.0) })
        }

        #[inline(always)]
        fn gt(self, a: Z8, b: Z8) -> __mmask8 {
            // SAFETY: see the comment on this impl.
            unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a.0, b.0) }
        }

        #[inline(always)]
        fn gather3(self, rows: [&[f64]; 3], idx: &[u32; W]) -> [Z8; 3] {
            let last = last_index(shortest(rows));
            debug_assert!(idx.iter().all(|&i| i64::from(i) <= i64::from(last)));
            // SAFETY: see the comment on this impl. The unsigned minimum clamps every offset
            // to `last`, so each lane reads an element of its row.
            let offsets =
                unsafe { _mm256_min_epu32(bytemuck::cast(*idx), _mm256_set1_epi32(last)) };
            let row = |d: usize| Z8(unsafe { _mm512_i32gather_pd::<8>(offsets, rows[d].as_ptr()) });
            [row(0), row(1), row(2)]
        }

        #[inline(always)]
        fn vectorize<R>(self, f: impl FnOnce() -> R) -> R {
            #[target_feature(enable = "avx512f,avx512vl,fma")]
            #[inline]
            fn run<R>(f: impl FnOnce() -> R) -> R {
                f()
            }
            // SAFETY: see the comment on this impl.
            unsafe { run(f) }
        }

        /// The 14-bit estimate and two Newton steps, y <- y (3/2 - x y^2 / 2): the relative
        /// error goes 2^-14 -> 2^-27 -> 2^-53. The last multiplication is zero-masked, so
        /// the selection costs no instruction of its own.
        #[inline(always)]
        fn rsqrt_where(self, m: __mmask8, x: Z8) -> Z8 {
            // SAFETY: see the comment on this impl.
            unsafe {
                let y = _mm512_rsqrt14_pd(x.0);
                let h = _mm512_mul_pd(x.0, _mm512_set1_pd(0.5));
                let c = _mm512_set1_pd(1.5);
                let y = _mm512_mul_pd(y, _mm512_fnmadd_pd(_mm512_mul_pd(h, y), y, c));
                let t = _mm512_fnmadd_pd(_mm512_mul_pd(h, y), y, c);
                Z8(_mm512_maskz_mul_pd(m, y, t))
            }
        }

        /// The 14-bit estimate y and, with e = 1 - x y, y (1 + e) (1 + e^2): two Newton
        /// steps (e -> e^2 -> e^4) in product form, so that e^2 and y (1 + e) are computed
        /// side by side (three operations after e in a chain of two instead of four).
        #[inline(always)]
        fn recip(self, x: Z8) -> Z8 {
            // SAFETY: see the comment on this impl.
            let y = Z8(unsafe { _mm512_rcp14_pd(x.0) });
            // SAFETY: see the comment on this impl.
            let e = Z8(unsafe { _mm512_fnmadd_pd(x.0, y.0, self.splat(1.0).0) });
            let t = self.fma(y, e, y);
            self.fma(t, e * e, t)
        }
    }

    /// Proof that the CPU has AVX2 and FMA; made only by [`Avx2::detect`]. Its lanes are
    /// the portable [`F8`] arrays, compiled for AVX2, with the hardware gather.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx2(());

    impl Avx2 {
        pub fn detect() -> Option<Self> {
            (is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"))
                .then_some(Self(()))
        }
    }

    impl Isa for Avx2 {
        f8_plain!();

        #[inline(always)]
        fn fma(self, a: F8, b: F8, c: F8) -> F8 {
            F8(per_lane!(|l| a.0[l].mul_add(b.0[l], c.0[l])))
        }

        #[inline(always)]
        fn gather3(self, rows: [&[f64]; 3], idx: &[u32; W]) -> [F8; 3] {
            let last = last_index(shortest(rows));
            debug_assert!(idx.iter().all(|&i| i64::from(i) <= i64::from(last)));
            let [lo, hi]: [__m128i; 2] = bytemuck::cast(*idx);
            // SAFETY: `self` proves AVX2 (and so SSE4.1). The unsigned minimum clamps every
            // offset to `last`, so each lane below reads an element of its row.
            let (lo, hi) = unsafe {
                let last = _mm_set1_epi32(last);
                (_mm_min_epu32(lo, last), _mm_min_epu32(hi, last))
            };
            let row = |d: usize| -> F8 {
                let base = rows[d].as_ptr();
                let v: [__m256d; 2] = unsafe {
                    [
                        _mm256_i32gather_pd::<8>(base, lo),
                        _mm256_i32gather_pd::<8>(base, hi),
                    ]
                };
                bytemuck::cast(v)
            };
            [row(0), row(1), row(2)]
        }

        #[inline(always)]
        fn rsqrt_where(self, m: M8, x: F8) -> F8 {
            Baseline.rsqrt_where(m, x)
        }

        #[inline(always)]
        fn recip(self, x: F8) -> F8 {
            Baseline.recip(x)
        }

        #[inline(always)]
        fn vectorize<R>(self, f: impl FnOnce() -> R) -> R {
            #[target_feature(enable = "avx2,fma")]
            #[inline]
            fn run<R>(f: impl FnOnce() -> R) -> R {
                f()
            }
            // SAFETY: `self` proves AVX2 and FMA.
            unsafe { run(f) }
        }
    }
}
