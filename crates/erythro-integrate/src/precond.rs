//! A graph-Laplacian preconditioner for L-BFGS: P = L + c I over the mesh edges, factored
//! once by an envelope (skyline) Cholesky in reverse Cuthill-McKee order.
//!
//! The membrane's stiffness is local (stretching and local area couple neighbouring nodes),
//! so its Hessian is spectrally close to a multiple of the graph Laplacian L plus the soft
//! bending and global modes. Used as the initial inverse Hessian of L-BFGS (`gamma P^-1`
//! instead of `gamma I`), it takes most of the mesh-scale stiffness out of the
//! conditioning; `docs/model.md` ("Minimisers") has the measured evaluation counts.
//!
//! The same scalar matrix acts on the x, y and z coordinates, so one factorisation serves
//! all three. Reverse Cuthill-McKee keeps the envelope near the ring width of a closed
//! surface mesh (about 50 nodes at 774), so a solve costs about 2 x 3 x (envelope size)
//! multiply-adds and allocates nothing.

use std::collections::VecDeque;

/// P = L + c I, factored: L the unweighted graph Laplacian of the edges (degree on the
/// diagonal, -1 per edge), c the dimensionless shift that makes P positive definite (the
/// Laplacian alone is singular along uniform translations).
#[derive(Debug, Clone)]
pub struct LaplacianPreconditioner {
    /// perm[k] = node at position k of the elimination order.
    perm: Vec<u32>,
    /// First column of row k of the envelope (in permuted numbering).
    first: Vec<u32>,
    /// Offset of row k in `l`; row k holds columns first[k]..=k.
    start: Vec<usize>,
    /// The Cholesky factor's rows, envelope by envelope.
    l: Vec<f64>,
    /// Scratch: the right-hand side in elimination order.
    work: Vec<[f64; 3]>,
}

impl LaplacianPreconditioner {
    /// Builds and factors P = L + `shift` I over `n` nodes and `edges` (pairs of node
    /// indices). `None` when an edge names a node out of range or `shift` is not positive
    /// and finite.
    pub fn new(n: usize, edges: &[[u32; 2]], shift: f64) -> Option<Self> {
        if !(shift > 0.0 && shift.is_finite()) || edges.iter().flatten().any(|&v| v as usize >= n) {
            return None;
        }
        // Adjacency lists.
        let mut deg = vec![0usize; n];
        for &[a, b] in edges {
            deg[a as usize] += 1;
            deg[b as usize] += 1;
        }
        let mut off = vec![0usize; n + 1];
        for i in 0..n {
            off[i + 1] = off[i] + deg[i];
        }
        let mut adj = vec![0u32; off[n]];
        let mut fill = off.clone();
        for &[a, b] in edges {
            adj[fill[a as usize]] = b;
            fill[a as usize] += 1;
            adj[fill[b as usize]] = a;
            fill[b as usize] += 1;
        }
        // Reverse Cuthill-McKee from a node of least degree, component by component.
        let mut order = Vec::with_capacity(n);
        let mut seen = vec![false; n];
        let mut by_degree: Vec<usize> = (0..n).collect();
        by_degree.sort_by_key(|&i| deg[i]);
        let mut queue = VecDeque::new();
        let mut nbrs = Vec::new();
        for &root in &by_degree {
            if seen[root] {
                continue;
            }
            seen[root] = true;
            queue.push_back(root);
            while let Some(v) = queue.pop_front() {
                order.push(v as u32);
                nbrs.clear();
                nbrs.extend(
                    adj[off[v]..off[v + 1]]
                        .iter()
                        .map(|&u| u as usize)
                        .filter(|&u| !seen[u]),
                );
                nbrs.sort_by_key(|&u| deg[u]);
                for &u in &nbrs {
                    if !seen[u] {
                        seen[u] = true;
                        queue.push_back(u);
                    }
                }
            }
        }
        order.reverse();
        let perm = order;
        let mut pos = vec![0u32; n];
        for (k, &v) in perm.iter().enumerate() {
            pos[v as usize] = k as u32;
        }
        // Envelope.
        let mut first: Vec<u32> = (0..n as u32).collect();
        for &[a, b] in edges {
            let (pa, pb) = (pos[a as usize], pos[b as usize]);
            let (lo, hi) = (pa.min(pb), pa.max(pb));
            first[hi as usize] = first[hi as usize].min(lo);
        }
        let mut start = vec![0usize; n + 1];
        for k in 0..n {
            start[k + 1] = start[k] + (k - first[k] as usize) + 1;
        }
        let mut l = vec![0.0; start[n]];
        for k in 0..n {
            l[start[k] + k - first[k] as usize] = deg[perm[k] as usize] as f64 + shift;
        }
        for &[a, b] in edges {
            let (pa, pb) = (pos[a as usize] as usize, pos[b as usize] as usize);
            let (lo, hi) = (pa.min(pb), pa.max(pb));
            l[start[hi] + lo - first[hi] as usize] -= 1.0;
        }
        // Row-oriented Cholesky inside the envelope: L[i][j] for first[i] <= j <= i.
        for i in 0..n {
            let fi = first[i] as usize;
            for j in fi..=i {
                let fj = first[j] as usize;
                let k0 = fi.max(fj);
                let mut s = l[start[i] + j - fi];
                let ri = &l[start[i] + k0 - fi..start[i] + j - fi];
                let rj = &l[start[j] + k0 - fj..start[j] + j - fj];
                for (a, b) in ri.iter().zip(rj) {
                    s -= a * b;
                }
                if j == i {
                    if s.is_nan() || s <= 0.0 {
                        return None;
                    }
                    l[start[i] + i - fi] = s.sqrt();
                } else {
                    l[start[i] + j - fi] = s / l[start[j] + j - fj];
                }
            }
        }
        Some(Self {
            perm,
            first,
            start,
            l,
            work: vec![[0.0; 3]; n],
        })
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.perm.len()
    }

    /// Entries of the Cholesky factor's envelope (the cost of a solve is about six
    /// multiply-adds per entry).
    pub fn envelope_size(&self) -> usize {
        self.l.len()
    }

    /// x <- P^-1 x for a flat vector of 3 coordinates per node.
    pub fn solve(&mut self, x: &mut [f64]) {
        let n = self.perm.len();
        for (w, &v) in self.work.iter_mut().zip(&self.perm) {
            let v = 3 * v as usize;
            *w = [x[v], x[v + 1], x[v + 2]];
        }
        // L z = b.
        for i in 0..n {
            let fi = self.first[i] as usize;
            let row = &self.l[self.start[i]..self.start[i + 1]];
            let mut s = self.work[i];
            for (lij, z) in row[..i - fi].iter().zip(&self.work[fi..i]) {
                s[0] -= lij * z[0];
                s[1] -= lij * z[1];
                s[2] -= lij * z[2];
            }
            let d = row[i - fi];
            self.work[i] = [s[0] / d, s[1] / d, s[2] / d];
        }
        // L^T x = z.
        for i in (0..n).rev() {
            let fi = self.first[i] as usize;
            let row = &self.l[self.start[i]..self.start[i + 1]];
            let d = row[i - fi];
            let xi = self.work[i];
            let xi = [xi[0] / d, xi[1] / d, xi[2] / d];
            self.work[i] = xi;
            let (before, _) = self.work.split_at_mut(i);
            for (lij, z) in row[..i - fi].iter().zip(&mut before[fi..]) {
                z[0] -= lij * xi[0];
                z[1] -= lij * xi[1];
                z[2] -= lij * xi[2];
            }
        }
        for (w, &v) in self.work.iter().zip(&self.perm) {
            let v = 3 * v as usize;
            x[v..v + 3].copy_from_slice(w);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_solve_inverts_the_shifted_laplacian() {
        // A ring of 7 nodes with two chords.
        let n = 7;
        let mut edges: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, (i + 1) % n as u32]).collect();
        edges.push([0, 3]);
        edges.push([2, 5]);
        let shift = 0.1;
        let mut p = LaplacianPreconditioner::new(n, &edges, shift).unwrap();
        let x: Vec<f64> = (0..3 * n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        // b = P x, then P^-1 b must give x back.
        let mut b = vec![0.0; 3 * n];
        for i in 0..n {
            for k in 0..3 {
                b[3 * i + k] += shift * x[3 * i + k];
            }
        }
        for &[a, c] in &edges {
            let (a, c) = (a as usize, c as usize);
            for k in 0..3 {
                let d = x[3 * a + k] - x[3 * c + k];
                b[3 * a + k] += d;
                b[3 * c + k] -= d;
            }
        }
        p.solve(&mut b);
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12 * 5.0, "{u} vs {v}");
        }
        assert!(LaplacianPreconditioner::new(n, &edges, 0.0).is_none());
        assert!(LaplacianPreconditioner::new(3, &edges, 0.1).is_none());
    }
}
