//! Pass 3: each vertex adds up the gradients that its strip points and face corners
//! received in pass 2.
//!
//! A vertex has as many slots as strips and left-over faces touch it (2 to 4 at most
//! vertices of a strip-covered mesh). The vertices are sorted into classes by that number
//! n, and each class is summed by a loop with n fixed: no padding and no branch per slot.
//! The sums are scalar: blocks of eight consecutive vertices with eight-lane gathers, padded
//! to the deepest vertex of the block, were slower (`docs/performance.md`, "Measured and not
//! kept").
//!
//! The vertices are cut into chunks of [`CHUNK`] consecutive vertices, classes within a
//! chunk: each chunk's class loops read a nearby part of the corner gradients (on large
//! meshes they no longer fit the cache), and the parallel path hands each chunk's slice of
//! the output to a task. The chunk size matters little (`docs/performance.md`).

use super::GradMode;
use super::lanes::W;

/// Vertices per chunk.
pub(crate) const CHUNK: usize = 256;

/// The largest number of slots with a loop of its own; vertices with more go through one
/// loop of variable length.
const MAX_CLASS: usize = 8;

/// The classes of one chunk: where each class's entries lie in [`VertexSums::list`].
#[derive(Debug, Clone)]
struct Chunk {
    /// Number of vertices.
    len: usize,
    /// `list[class[n].0..class[n].1]` holds the entries of the vertices with n slots
    /// (n = 0..=MAX_CLASS), and `class[MAX_CLASS + 1]` those with more.
    class: [(u32, u32); MAX_CLASS + 2],
}

/// The slots of every vertex, sorted into classes, chunk by chunk.
#[derive(Debug, Clone)]
pub(crate) struct VertexSums {
    chunks: Vec<Chunk>,
    /// Entries: for a class n <= MAX_CLASS, `[v, o_1, ..., o_n]`; for the last class,
    /// `[v, n, o_1, ..., o_n]`. v is the vertex's index within its chunk, o_k the offset of a
    /// slot's x in the flat corner gradients (its y and z follow at W and 2 W).
    list: Vec<u32>,
    /// The length the flat corner gradients must have: every o + 2 W is below it.
    limit: usize,
}

impl VertexSums {
    /// `slots[v]`: the offsets of vertex v's slots, each with o + 2 W < `limit`.
    ///
    /// # Panics
    /// When an offset is out of range: the kernel's own layout is then wrong.
    pub fn new(slots: &[Vec<u32>], limit: usize) -> Self {
        let mut list = Vec::new();
        let mut chunks = Vec::new();
        for block in slots.chunks(CHUNK) {
            let mut class = [(0u32, 0u32); MAX_CLASS + 2];
            for (n, range) in class.iter_mut().enumerate() {
                let start = list.len() as u32;
                for (v, s) in block.iter().enumerate() {
                    let fits = if n <= MAX_CLASS {
                        s.len() == n
                    } else {
                        s.len() > MAX_CLASS
                    };
                    if !fits {
                        continue;
                    }
                    for &o in s {
                        assert!(
                            (o as usize) + 2 * W < limit,
                            "erythro-energy: slot offset {o} out of range {limit}"
                        );
                    }
                    list.push(v as u32);
                    if n > MAX_CLASS {
                        list.push(s.len() as u32);
                    }
                    list.extend_from_slice(s);
                }
                *range = (start, list.len() as u32);
            }
            chunks.push(Chunk {
                len: block.len(),
                class,
            });
        }
        Self {
            chunks,
            list,
            limit,
        }
    }

    /// Writes (or, with [`GradMode::Accumulate`], adds) the summed gradient of the vertices of
    /// chunk `chunk`, times `scale`, into `out`, their flat coordinates (3 per vertex), from
    /// the flat corner gradients `c`. Returns `false` when an entry of `out` is not finite.
    ///
    /// # Panics
    /// When `c` is shorter than the layout needs or `out` does not fit the chunk.
    #[inline(always)]
    pub fn sum(
        &self,
        chunk: usize,
        c: &[f64],
        scale: f64,
        out: &mut [f64],
        mode: GradMode,
    ) -> bool {
        let ch = &self.chunks[chunk];
        assert!(
            c.len() >= self.limit,
            "erythro-energy: corner gradients too short"
        );
        assert_eq!(out.len(), 3 * ch.len, "erythro-energy: output chunk size");
        match mode {
            GradMode::Overwrite => self.classes::<false>(ch, c, scale, out),
            GradMode::Accumulate => self.classes::<true>(ch, c, scale, out),
        }
        all_finite(out)
    }

    #[inline(always)]
    #[allow(unsafe_code)]
    fn classes<const ACC: bool>(&self, ch: &Chunk, c: &[f64], scale: f64, out: &mut [f64]) {
        const _: () = assert!(MAX_CLASS == 8, "one `fixed` call per class");
        let entries = |n: usize| &self.list[ch.class[n].0 as usize..ch.class[n].1 as usize];
        // SAFETY: `new` checked o + 2 W < limit for every offset, and `sum` checked
        // c.len() >= limit; every vertex index is below its chunk's length (`new` numbers
        // them so), and `sum` checked out.len() = 3 len.
        unsafe {
            fixed::<0, ACC>(entries(0), c, scale, out);
            fixed::<1, ACC>(entries(1), c, scale, out);
            fixed::<2, ACC>(entries(2), c, scale, out);
            fixed::<3, ACC>(entries(3), c, scale, out);
            fixed::<4, ACC>(entries(4), c, scale, out);
            fixed::<5, ACC>(entries(5), c, scale, out);
            fixed::<6, ACC>(entries(6), c, scale, out);
            fixed::<7, ACC>(entries(7), c, scale, out);
            fixed::<8, ACC>(entries(8), c, scale, out);
            variable::<ACC>(entries(MAX_CLASS + 1), c, scale, out);
        }
    }
}

/// `true` when every entry of `x` is finite: x * 0 is 0 for a finite x and NaN otherwise.
/// Four sums of eight lanes, so that they vectorise and do not wait on each other.
#[inline(always)]
fn all_finite(x: &[f64]) -> bool {
    let mut probe = [[0.0; W]; 4];
    let mut rows = x.chunks_exact(4 * W);
    for row in &mut rows {
        for (p, r) in probe.iter_mut().zip(row.chunks_exact(W)) {
            for (p, &x) in p.iter_mut().zip(r) {
                *p += x * 0.0;
            }
        }
    }
    let tail: f64 = rows.remainder().iter().map(|&x| x * 0.0).sum();
    probe.iter().flatten().sum::<f64>() + tail == 0.0
}

/// Adds (with `ACC`) or writes `s` times `scale` at the vertex whose x is at `out[v]`.
///
/// # Safety
/// v + 2 < out.len().
#[inline(always)]
#[allow(unsafe_code)]
unsafe fn put<const ACC: bool>(out: &mut [f64], v: usize, scale: f64, s: [f64; 3]) {
    debug_assert!(v + 2 < out.len());
    for (d, s) in s.into_iter().enumerate() {
        // SAFETY: v + d <= v + 2 < out.len() (the caller's promise).
        let o = unsafe { out.get_unchecked_mut(v + d) };
        *o = if ACC { *o + scale * s } else { scale * s };
    }
}

/// The x, y and z of the slot at offset `o`.
///
/// # Safety
/// o + 2 W < c.len().
#[inline(always)]
#[allow(unsafe_code)]
unsafe fn slot(c: &[f64], o: usize) -> [f64; 3] {
    debug_assert!(o + 2 * W < c.len());
    // SAFETY: o < o + W < o + 2 W < c.len() (the caller's promise).
    unsafe {
        [
            *c.get_unchecked(o),
            *c.get_unchecked(o + W),
            *c.get_unchecked(o + 2 * W),
        ]
    }
}

/// The vertices with exactly N slots: entries `[v, o_1, ..., o_N]`.
///
/// # Safety
/// 3 v + 2 < out.len() and o + 2 W < c.len() for every entry.
#[inline(always)]
#[allow(unsafe_code)]
unsafe fn fixed<const N: usize, const ACC: bool>(
    entries: &[u32],
    c: &[f64],
    scale: f64,
    out: &mut [f64],
) {
    for e in entries.chunks_exact(N + 1) {
        // SAFETY: the caller's promise.
        unsafe { put::<ACC>(out, 3 * e[0] as usize, scale, sum_slots(c, &e[1..])) };
    }
}

/// The sum of the slots at `offsets`, started from the first (0 + g is not g for g = -0,
/// so a sum started at 0 costs an addition per coordinate that the compiler may not drop).
///
/// # Safety
/// o + 2 W < c.len() for every offset.
#[inline(always)]
#[allow(unsafe_code)]
unsafe fn sum_slots(c: &[f64], offsets: &[u32]) -> [f64; 3] {
    let Some((&first, rest)) = offsets.split_first() else {
        return [0.0; 3];
    };
    // SAFETY: the caller's promise.
    let mut s = unsafe { slot(c, first as usize) };
    for &o in rest {
        // SAFETY: the caller's promise.
        let g = unsafe { slot(c, o as usize) };
        s = [s[0] + g[0], s[1] + g[1], s[2] + g[2]];
    }
    s
}

/// The vertices with more than MAX_CLASS slots: entries `[v, n, o_1, ..., o_n]`.
///
/// # Safety
/// As [`fixed`].
#[inline(always)]
#[allow(unsafe_code)]
unsafe fn variable<const ACC: bool>(mut entries: &[u32], c: &[f64], scale: f64, out: &mut [f64]) {
    while let [v, n, rest @ ..] = entries {
        let (slots, next) = rest.split_at(*n as usize);
        // SAFETY: the caller's promise.
        unsafe { put::<ACC>(out, 3 * *v as usize, scale, sum_slots(c, slots)) };
        entries = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every class, the variable one and both modes against a plain sum.
    #[test]
    fn sums_match_a_plain_loop() {
        let rows = 40;
        let c: Vec<f64> = (0..rows * W).map(|i| (i as f64 * 0.37).sin()).collect();
        let limit = c.len();
        // Vertex v has v % 12 slots (0 to 11), at offsets spread over the valid range.
        let nv = 2 * CHUNK + 77;
        let slots: Vec<Vec<u32>> = (0..nv)
            .map(|v| {
                (0..v % 12)
                    .map(|k| ((v * 7 + k * 13) % (limit - 2 * W)) as u32)
                    .collect()
            })
            .collect();
        let vs = VertexSums::new(&slots, limit);
        let mut out = vec![1.0; 3 * nv];
        let mut acc = vec![1.0; 3 * nv];
        for (i, (o, a)) in out
            .chunks_mut(3 * CHUNK)
            .zip(acc.chunks_mut(3 * CHUNK))
            .enumerate()
        {
            assert!(vs.sum(i, &c, 2.0, o, GradMode::Overwrite));
            assert!(vs.sum(i, &c, 2.0, a, GradMode::Accumulate));
        }
        for (v, s) in slots.iter().enumerate() {
            for d in 0..3 {
                let want: f64 = 2.0 * s.iter().map(|&o| c[o as usize + d * W]).sum::<f64>();
                assert!((out[3 * v + d] - want).abs() < 1e-12, "vertex {v}");
                assert!((acc[3 * v + d] - 1.0 - want).abs() < 1e-12, "vertex {v}");
            }
        }
        // A NaN in a slot is reported.
        let mut bad = c.clone();
        bad[slots[5][0] as usize] = f64::NAN;
        let mut o = vec![0.0; 3 * CHUNK];
        assert!(!vs.sum(0, &bad, 1.0, &mut o, GradMode::Overwrite));
    }
}
