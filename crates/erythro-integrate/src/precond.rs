//! A graph-Laplacian preconditioner for L-BFGS: P = L + c I (or b L^2 + L + c I) over the
//! mesh edges, factored once by a sparse Cholesky in nested-dissection order, optionally
//! thinned.
//!
//! The membrane's stiffness is local (stretching and local area couple neighbouring nodes),
//! so its Hessian is spectrally close to a multiple of the graph Laplacian L plus the soft
//! bending and global modes. Used as the initial inverse Hessian of L-BFGS (`gamma P^-1`
//! instead of `gamma I`), it takes most of the mesh-scale stiffness out of the
//! conditioning; `docs/model.md` ("Minimisers") has the measured evaluation counts.
//!
//! The same scalar matrix acts on the x, y and z coordinates, so one factorisation serves
//! all three. The elimination order is a nested dissection by level-structure separators
//! (rings, on a closed surface): 20,550 factor entries at 774 nodes against 34,445 in the
//! reverse Cuthill-McKee envelope used before (a minimum-degree order gave 18,082 but took
//! 3.5 ms to compute against 0.2 ms). [`LaplacianPreconditioner::truncated`] drops the
//! factor's small entries, which cuts the cost of a solve, about 2 x 3 multiply-adds per
//! entry, with little loss. A solve allocates nothing.

/// P = L + c I, factored: L the unweighted graph Laplacian of the edges (degree on the
/// diagonal, -1 per edge), c the dimensionless shift that makes P positive definite (the
/// Laplacian alone is singular along uniform translations).
#[derive(Debug, Clone)]
pub struct LaplacianPreconditioner {
    /// `perm[k]` = node at position k of the elimination order.
    perm: Vec<u32>,
    /// `1 / L[k][k]`.
    inv_diag: Vec<f64>,
    /// Column k of the strict lower factor: rows `row[start[k]..start[k + 1]]` (positions
    /// after k, ascending), values `val[..]`.
    start: Vec<usize>,
    row: Vec<u32>,
    val: Vec<f64>,
    /// Row i of the strict lower factor: columns `col[row_start[i]..row_start[i + 1]]`
    /// (ascending), values `row_val[..]`.
    row_start: Vec<usize>,
    col: Vec<u32>,
    row_val: Vec<f64>,
    /// Scratch: the right-hand side in elimination order.
    work: Vec<[f64; 3]>,
}

/// Parts of at most this many nodes are not dissected further.
const LEAF: usize = 16;

/// Nested dissection by level-structure separators (George 1973, "Nested dissection of a
/// regular finite element mesh", SIAM J. Numer. Anal. 10; George and Liu 1981, "Computer
/// solution of large sparse positive definite systems", ch. 8): a breadth-first level
/// structure from a pseudo-peripheral node, its middle level as the separator, ordered
/// last, and both sides dissected again. On a closed triangulated surface the levels are
/// rings, so the separators are short closed curves.
struct Dissection<'a> {
    adj: &'a [Vec<u32>],
    /// Id of the part each node currently belongs to.
    set: Vec<u32>,
    n_sets: u32,
    seen: Vec<u32>,
    n_seen: u32,
    order: Vec<u32>,
}

impl Dissection<'_> {
    /// Breadth-first order of the nodes of part `id` reachable from `root`, with the end
    /// of each level in that order.
    fn levels(&mut self, root: u32, id: u32) -> (Vec<u32>, Vec<usize>) {
        self.n_seen += 1;
        let stamp = self.n_seen;
        let mut bfs = vec![root];
        let mut ends = Vec::new();
        self.seen[root as usize] = stamp;
        let mut begin = 0;
        while begin < bfs.len() {
            let end = bfs.len();
            for k in begin..end {
                let v = bfs[k] as usize;
                for &u in &self.adj[v] {
                    let ui = u as usize;
                    if self.set[ui] == id && self.seen[ui] != stamp {
                        self.seen[ui] = stamp;
                        bfs.push(u);
                    }
                }
            }
            ends.push(end);
            begin = end;
        }
        (bfs, ends)
    }

    fn dissect(&mut self, nodes: Vec<u32>) {
        if nodes.len() <= LEAF {
            self.order.extend(nodes);
            return;
        }
        self.n_sets += 1;
        let id = self.n_sets;
        for &v in &nodes {
            self.set[v as usize] = id;
        }
        let (bfs, _) = self.levels(nodes[0], id);
        if bfs.len() < nodes.len() {
            // Disconnected: one component, then the rest.
            let stamp = self.n_seen;
            let rest = nodes
                .into_iter()
                .filter(|&v| self.seen[v as usize] != stamp)
                .collect();
            self.dissect(bfs);
            self.dissect(rest);
            return;
        }
        let far = *bfs.last().expect("a connected part has nodes");
        let (bfs, ends) = self.levels(far, id);
        if ends.len() < 3 {
            self.order.extend(bfs);
            return;
        }
        let half = bfs.len() / 2;
        let l = ends
            .iter()
            .position(|&e| e > half)
            .unwrap_or(0)
            .clamp(1, ends.len() - 2);
        let (near, sep, far) = (
            &bfs[..ends[l - 1]],
            &bfs[ends[l - 1]..ends[l]],
            &bfs[ends[l]..],
        );
        let sep = sep.to_vec();
        self.dissect(near.to_vec());
        self.dissect(far.to_vec());
        self.order.extend(sep);
    }
}

/// A nested-dissection elimination order of the graph `adj`.
fn nested_dissection(adj: &[Vec<u32>]) -> Vec<u32> {
    let n = adj.len();
    let mut d = Dissection {
        adj,
        set: vec![0; n],
        n_sets: 0,
        seen: vec![0; n],
        n_seen: 0,
        order: Vec::with_capacity(n),
    };
    d.dissect((0..n as u32).collect());
    d.order
}

/// Column structures of the Cholesky factor for the elimination order `pos` (node to
/// position): `structure[k]` lists, ascending, the positions after k with `L[i][k] != 0`.
/// Each column is the matrix's own entries below the diagonal together with its children's
/// columns in the elimination tree (the parent of k being its first entry).
fn symbolic(adj: &[Vec<u32>], perm: &[u32], pos: &[u32]) -> Vec<Vec<u32>> {
    let n = perm.len();
    let mut structure: Vec<Vec<u32>> = Vec::with_capacity(n);
    let mut children: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut mark = vec![u32::MAX; n];
    for k in 0..n {
        let mut col = Vec::new();
        let ku = k as u32;
        for &u in &adj[perm[k] as usize] {
            let p = pos[u as usize];
            if p > ku && mark[p as usize] != ku {
                mark[p as usize] = ku;
                col.push(p);
            }
        }
        for &c in &children[k] {
            for &p in &structure[c as usize] {
                if p > ku && mark[p as usize] != ku {
                    mark[p as usize] = ku;
                    col.push(p);
                }
            }
        }
        col.sort_unstable();
        if let Some(&parent) = col.first() {
            children[parent as usize].push(ku);
        }
        structure.push(col);
    }
    structure
}

impl LaplacianPreconditioner {
    /// Builds and factors P = L + `shift` I over `n` nodes and `edges` (pairs of node
    /// indices), exactly. `None` when an edge names a node out of range or `shift` is not
    /// positive and finite.
    pub fn new(n: usize, edges: &[[u32; 2]], shift: f64) -> Option<Self> {
        Self::truncated(n, edges, shift, 0.0)
    }

    /// As [`LaplacianPreconditioner::new`], then drops the factor's entries `L_ik` with
    /// `|L_ik| < drop sqrt(L_ii L_kk)` (dimensionless `drop` >= 0; 0 keeps the exact
    /// factor). The thinned factor L~ still defines a symmetric positive definite
    /// P~ = L~ L~^T, close to P because the entries of P^-1 decay with graph distance. At 774
    /// nodes `drop = 0.01` keeps 8,241 of the 20,550 entries (a solve 2.5 times cheaper)
    /// for a few per cent more L-BFGS iterations (`docs/model.md`, "Minimisers"). `None`
    /// also when `drop` is negative or not finite.
    pub fn truncated(n: usize, edges: &[[u32; 2]], shift: f64, drop: f64) -> Option<Self> {
        Self::biharmonic(n, edges, 0.0, shift, drop)
    }

    /// P = b L^2 + L + c I (`square` = b >= 0, `shift` = c > 0, both dimensionless), factored
    /// and thinned as in [`LaplacianPreconditioner::truncated`]; `square = 0` is exactly that
    /// preconditioner. The L^2 term is the graph analogue of the biharmonic operator of
    /// bending (Eq 5 penalises differences of neighbouring normals, a fourth-order
    /// operator on the positions), L the second-order one of stretching and local area; its
    /// stencil is the 2-ring, so the factor fills more. `None` when an edge names a node
    /// out of range, `shift` is not positive and finite, or `square` or `drop` is negative
    /// or not finite.
    pub fn biharmonic(
        n: usize,
        edges: &[[u32; 2]],
        square: f64,
        shift: f64,
        drop: f64,
    ) -> Option<Self> {
        let valid = shift > 0.0
            && shift.is_finite()
            && drop >= 0.0
            && drop.is_finite()
            && square >= 0.0
            && square.is_finite();
        if !valid || edges.iter().flatten().any(|&v| v as usize >= n) {
            return None;
        }
        // The Laplacian: -1 per edge off the diagonal (repeated edges add up), the degrees
        // on it.
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(2 * edges.len());
        let mut degree = vec![0.0; n];
        for &[a, b] in edges {
            if a != b {
                pairs.push((a, b));
                pairs.push((b, a));
                degree[a as usize] += 1.0;
                degree[b as usize] += 1.0;
            }
        }
        pairs.sort_unstable();
        let mut lap: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for &(a, b) in &pairs {
            let list = &mut lap[a as usize];
            match list.last_mut() {
                Some((c, w)) if *c == b => *w -= 1.0,
                _ => list.push((b, -1.0)),
            }
        }
        // P row by row in a dense scratch row: c I + L + b L^2, L^2 = sum_k L_ik L_kj.
        let mut diag = vec![0.0; n];
        let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut weight: Vec<Vec<f64>> = vec![Vec::new(); n];
        let mut dense = vec![0.0f64; n];
        let mut touched: Vec<u32> = Vec::new();
        let add = |dense: &mut [f64], touched: &mut Vec<u32>, j: u32, v: f64| {
            if dense[j as usize] == 0.0 {
                touched.push(j);
            }
            dense[j as usize] += v;
            if dense[j as usize] == 0.0 {
                // Keep the entry in the pattern with a tiny value rather than lose track.
                dense[j as usize] = f64::MIN_POSITIVE;
            }
        };
        for i in 0..n {
            let iu = i as u32;
            add(&mut dense, &mut touched, iu, shift + degree[i]);
            for &(j, w) in &lap[i] {
                add(&mut dense, &mut touched, j, w);
            }
            if square > 0.0 {
                // Row i of L^2: L_ii L_i. + sum_{k ~ i} L_ik L_k.
                let lii = degree[i];
                add(&mut dense, &mut touched, iu, square * lii * lii);
                for &(j, w) in &lap[i] {
                    add(&mut dense, &mut touched, j, square * lii * w);
                }
                for &(k, wik) in &lap[i] {
                    let k = k as usize;
                    add(&mut dense, &mut touched, k as u32, square * wik * degree[k]);
                    for &(j, wkj) in &lap[k] {
                        add(&mut dense, &mut touched, j, square * wik * wkj);
                    }
                }
            }
            touched.sort_unstable();
            for &j in &touched {
                let v = dense[j as usize];
                dense[j as usize] = 0.0;
                if j == iu {
                    diag[i] = v;
                } else {
                    adj[i].push(j);
                    weight[i].push(v);
                }
            }
            touched.clear();
        }
        let perm = nested_dissection(&adj);
        let mut pos = vec![0u32; n];
        for (k, &v) in perm.iter().enumerate() {
            pos[v as usize] = k as u32;
        }
        let structure = symbolic(&adj, &perm, &pos);
        let mut start = vec![0usize; n + 1];
        let mut row: Vec<u32> = Vec::new();
        for (k, col) in structure.iter().enumerate() {
            row.extend_from_slice(col);
            start[k + 1] = row.len();
        }
        // Rows of the factor: for each position i the columns j < i with L[i][j] != 0.
        let mut row_cols: Vec<Vec<u32>> = vec![Vec::new(); n];
        for j in 0..n {
            for &i in &row[start[j]..start[j + 1]] {
                row_cols[i as usize].push(j as u32);
            }
        }
        // Left-looking numeric factorisation with a dense scratch column.
        let mut val = vec![0.0; row.len()];
        let mut inv_diag = vec![0.0; n];
        let mut x = vec![0.0f64; n];
        // next[j]: where column j's entry in the current row k sits. Rows are visited in
        // increasing order and each column's rows are sorted, so it only moves forward.
        let mut next = start[..n].to_vec();
        for k in 0..n {
            let v = perm[k] as usize;
            x[k] = diag[v];
            for (&u, &w) in adj[v].iter().zip(&weight[v]) {
                let p = pos[u as usize] as usize;
                if p > k {
                    x[p] = w;
                }
            }
            for &j in &row_cols[k] {
                let j = j as usize;
                let at = next[j];
                next[j] += 1;
                debug_assert_eq!(row[at] as usize, k);
                let lkj = val[at];
                let end = start[j + 1];
                for (&i, &lij) in row[at..end].iter().zip(&val[at..end]) {
                    x[i as usize] -= lij * lkj;
                }
            }
            let d = x[k];
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let d = d.sqrt();
            inv_diag[k] = 1.0 / d;
            x[k] = 0.0;
            let (rows, vals) = (
                &row[start[k]..start[k + 1]],
                &mut val[start[k]..start[k + 1]],
            );
            for (&i, l) in rows.iter().zip(vals) {
                *l = x[i as usize] / d;
                x[i as usize] = 0.0;
            }
        }
        // Truncation: a lower-triangular factor with a positive diagonal, however thinned,
        // still gives a symmetric positive definite L~ L~^T.
        if drop > 0.0 {
            let (mut kept_row, mut kept_val) = (Vec::new(), Vec::new());
            let mut kept_start = vec![0usize; n + 1];
            for k in 0..n {
                let (rows, vals) = (&row[start[k]..start[k + 1]], &val[start[k]..start[k + 1]]);
                for (&i, &l) in rows.iter().zip(vals) {
                    if l.abs() >= drop / (inv_diag[k] * inv_diag[i as usize]).sqrt() {
                        kept_row.push(i);
                        kept_val.push(l);
                    }
                }
                kept_start[k + 1] = kept_row.len();
            }
            (row, val, start) = (kept_row, kept_val, kept_start);
            for r in &mut row_cols {
                r.clear();
            }
            for j in 0..n {
                for &i in &row[start[j]..start[j + 1]] {
                    row_cols[i as usize].push(j as u32);
                }
            }
        }
        // The same factor by rows, for a forward substitution that gathers.
        let mut row_start = vec![0usize; n + 1];
        for (i, cols) in row_cols.iter().enumerate() {
            row_start[i + 1] = row_start[i] + cols.len();
        }
        let mut col = vec![0u32; row.len()];
        let mut row_val = vec![0.0; row.len()];
        let mut fill = row_start.clone();
        for j in 0..n {
            for (&i, &l) in row[start[j]..start[j + 1]]
                .iter()
                .zip(&val[start[j]..start[j + 1]])
            {
                let f = &mut fill[i as usize];
                col[*f] = j as u32;
                row_val[*f] = l;
                *f += 1;
            }
        }
        Some(Self {
            perm,
            inv_diag,
            start,
            row,
            val,
            row_start,
            col,
            row_val,
            work: vec![[0.0; 3]; n],
        })
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.perm.len()
    }

    /// Entries of the Cholesky factor, diagonal included (the cost of a solve is about six
    /// multiply-adds per entry).
    pub fn factor_size(&self) -> usize {
        self.val.len() + self.inv_diag.len()
    }

    /// x <- P^-1 x for a flat vector of 3 coordinates per node.
    pub fn solve(&mut self, x: &mut [f64]) {
        self.load_permuted(x);
        self.forward();
        self.backward();
        self.store_permuted(x);
    }
}

impl LaplacianPreconditioner {
    /// The first half of a solve: with P = Q^T L L^T Q (Q the elimination order),
    /// x <- L^-1 Q x, three coordinates per node, left in elimination order. With
    /// [`LaplacianPreconditioner::upper_solve`] it gives the congruence L^-1 Q H Q^T L^-T of
    /// a matrix H, which has the inertia of H (Sylvester) and the spectrum of P^-1 H.
    pub fn lower_solve(&mut self, x: &mut [f64]) {
        self.load_permuted(x);
        self.forward();
        for (c, w) in x.chunks_exact_mut(3).zip(&self.work) {
            c.copy_from_slice(w);
        }
    }

    /// The second half of a solve: x <- Q^T L^-T x, from elimination order back to node
    /// order; `upper_solve(lower_solve(x))` is `solve(x)`.
    pub fn upper_solve(&mut self, x: &mut [f64]) {
        assert_eq!(x.len(), 3 * self.perm.len(), "three coordinates per node");
        for (w, c) in self.work.iter_mut().zip(x.chunks_exact(3)) {
            *w = [c[0], c[1], c[2]];
        }
        self.backward();
        self.store_permuted(x);
    }

    /// `work` <- Q x: the right-hand side in elimination order.
    fn load_permuted(&mut self, x: &[f64]) {
        assert_eq!(x.len(), 3 * self.perm.len(), "three coordinates per node");
        for (w, &v) in self.work.iter_mut().zip(&self.perm) {
            let v = 3 * v as usize;
            *w = [x[v], x[v + 1], x[v + 2]];
        }
    }

    /// x <- Q^T `work`: back to node order.
    fn store_permuted(&self, x: &mut [f64]) {
        for (w, &v) in self.work.iter().zip(&self.perm) {
            let v = 3 * v as usize;
            x[v..v + 3].copy_from_slice(w);
        }
    }

    /// `work` <- L^-1 `work` (L z = b, row by row).
    fn forward(&mut self) {
        for i in 0..self.perm.len() {
            let (cols, vals) = (
                &self.col[self.row_start[i]..self.row_start[i + 1]],
                &self.row_val[self.row_start[i]..self.row_start[i + 1]],
            );
            let s = gather(self.work[i], cols, vals, &self.work);
            let d = self.inv_diag[i];
            self.work[i] = [s[0] * d, s[1] * d, s[2] * d];
        }
    }

    /// `work` <- L^-T `work` (L^T x = z, column by column from the last).
    fn backward(&mut self) {
        for k in (0..self.perm.len()).rev() {
            let (rows, vals) = (
                &self.row[self.start[k]..self.start[k + 1]],
                &self.val[self.start[k]..self.start[k + 1]],
            );
            let s = gather(self.work[k], rows, vals, &self.work);
            let d = self.inv_diag[k];
            self.work[k] = [s[0] * d, s[1] * d, s[2] * d];
        }
    }
}

/// `b - sum_j l_j z[idx_j]` for three coordinates, in two interleaved partial sums so that
/// the subtractions do not form one dependency chain.
fn gather(b: [f64; 3], idx: &[u32], l: &[f64], z: &[[f64; 3]]) -> [f64; 3] {
    let mut s = b;
    let mut t = [0.0; 3];
    let (ip, lp) = (idx.chunks_exact(2), l.chunks_exact(2));
    if let (&[j], &[lj]) = (ip.remainder(), lp.remainder()) {
        let zj = z[j as usize];
        for c in 0..3 {
            t[c] -= lj * zj[c];
        }
    }
    for (i2, l2) in ip.zip(lp) {
        let (za, zb) = (z[i2[0] as usize], z[i2[1] as usize]);
        for c in 0..3 {
            s[c] -= l2[0] * za[c];
            t[c] -= l2[1] * zb[c];
        }
    }
    [s[0] + t[0], s[1] + t[1], s[2] + t[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest |a_i - b_i|.
    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max)
    }

    /// P x for the shifted Laplacian of `edges` over `_n` nodes.
    fn apply(_n: usize, edges: &[[u32; 2]], shift: f64, x: &[f64]) -> Vec<f64> {
        let mut b: Vec<f64> = x.iter().map(|x| shift * x).collect();
        for &[a, c] in edges {
            let (a, c) = (a as usize, c as usize);
            for k in 0..3 {
                let d = x[3 * a + k] - x[3 * c + k];
                b[3 * a + k] += d;
                b[3 * c + k] -= d;
            }
        }
        b
    }

    #[test]
    fn the_solve_inverts_the_shifted_laplacian() {
        // A ring of 7 nodes with two chords and one repeated edge.
        let n = 7;
        let mut edges: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, (i + 1) % n as u32]).collect();
        edges.push([0, 3]);
        edges.push([2, 5]);
        edges.push([5, 2]);
        let shift = 0.1;
        let mut p = LaplacianPreconditioner::new(n, &edges, shift).unwrap();
        let x: Vec<f64> = (0..3 * n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let mut b = apply(n, &edges, shift, &x);
        p.solve(&mut b);
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12 * 5.0, "{u} vs {v}");
        }
        assert!(LaplacianPreconditioner::new(n, &edges, 0.0).is_none());
        assert!(LaplacianPreconditioner::new(3, &edges, 0.1).is_none());
    }

    #[test]
    fn a_truncated_factor_is_sparser_and_still_close() {
        let (n, edges) = grid(20);
        let shift = 0.1;
        let exact = LaplacianPreconditioner::new(n, &edges, shift).unwrap();
        let mut thin = LaplacianPreconditioner::truncated(n, &edges, shift, 0.01).unwrap();
        assert!(thin.factor_size() < exact.factor_size());
        // P~^-1 P x stays close to x, and P~^-1 is positive definite along it.
        let x: Vec<f64> = (0..3 * n)
            .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let mut b = apply(n, &edges, shift, &x);
        let bx: f64 = b.iter().zip(&x).map(|(a, b)| a * b).sum();
        let pb = b.clone();
        thin.solve(&mut b);
        let rel = b
            .iter()
            .zip(&x)
            .map(|(u, v)| (u - v).powi(2))
            .sum::<f64>()
            .sqrt()
            / x.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(rel < 0.2, "{rel}");
        assert!(bx > 0.0 && b.iter().zip(&pb).map(|(a, b)| a * b).sum::<f64>() > 0.0);
        assert!(LaplacianPreconditioner::truncated(n, &edges, shift, -1.0).is_none());
    }

    /// (b L^2 + L + c I) x, from two applications of the shifted Laplacian.
    fn apply_biharmonic(n: usize, edges: &[[u32; 2]], b: f64, c: f64, x: &[f64]) -> Vec<f64> {
        let lx = apply(n, edges, 0.0, x);
        let llx = apply(n, edges, 0.0, &lx);
        (0..x.len())
            .map(|i| b * llx[i] + lx[i] + c * x[i])
            .collect()
    }

    #[test]
    fn the_biharmonic_solve_inverts_its_matrix_and_the_halves_compose() {
        let (n, edges) = grid(12);
        let (b, c) = (0.1, 0.1);
        let mut p = LaplacianPreconditioner::biharmonic(n, &edges, b, c, 0.0).unwrap();
        let x: Vec<f64> = (0..3 * n)
            .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let mut y = apply_biharmonic(n, &edges, b, c, &x);
        let mut halves = y.clone();
        p.solve(&mut y);
        let err = max_diff(&y, &x);
        assert!(err < 1e-10, "{err}");
        p.lower_solve(&mut halves);
        p.upper_solve(&mut halves);
        let err = max_diff(&halves, &x);
        assert!(err < 1e-10, "{err}");
        // The congruence L^-1 P L^-T is the identity.
        let mut u = x.clone();
        p.upper_solve(&mut u);
        let mut pu = apply_biharmonic(n, &edges, b, c, &u);
        p.lower_solve(&mut pu);
        let err = max_diff(&pu, &x);
        assert!(err < 1e-10, "{err}");
        // b = 0 is the shifted Laplacian; the L^2 stencil fills more.
        let lap = LaplacianPreconditioner::biharmonic(n, &edges, 0.0, c, 0.0).unwrap();
        assert_eq!(
            lap.factor_size(),
            LaplacianPreconditioner::new(n, &edges, c)
                .unwrap()
                .factor_size()
        );
        assert!(p.factor_size() > lap.factor_size());
        assert!(LaplacianPreconditioner::biharmonic(n, &edges, -0.1, c, 0.0).is_none());
    }

    /// A triangulated m x m grid (one diagonal per square).
    fn grid(m: u32) -> (usize, Vec<[u32; 2]>) {
        let id = |i: u32, j: u32| i * m + j;
        let mut edges = Vec::new();
        for i in 0..m {
            for j in 0..m {
                if i + 1 < m {
                    edges.push([id(i, j), id(i + 1, j)]);
                }
                if j + 1 < m {
                    edges.push([id(i, j), id(i, j + 1)]);
                }
                if i + 1 < m && j + 1 < m {
                    edges.push([id(i, j), id(i + 1, j + 1)]);
                }
            }
        }
        ((m * m) as usize, edges)
    }

    #[test]
    fn a_triangulated_grid_factors_sparsely_and_solves() {
        let (n, edges) = grid(20);
        let shift = 0.1;
        let mut p = LaplacianPreconditioner::new(n, &edges, shift).unwrap();
        // Nested dissection keeps the factor (6,377 entries) below the n * 20 of a band.
        assert!(p.factor_size() < n * 20, "{}", p.factor_size());
        let x: Vec<f64> = (0..3 * n)
            .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let mut b = apply(n, &edges, shift, &x);
        p.solve(&mut b);
        let err = max_diff(&b, &x);
        assert!(err < 1e-10, "{err}");
    }
}
