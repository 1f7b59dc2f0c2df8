//! Snakes: zigzag strips longer than [`K`] faces, cut into strips of K faces (pieces) that
//! follow each other in one lane of consecutive blocks.
//!
//! Piece t + 1 of a snake starts where piece t ends: its points Q_0, Q_1 are piece t's
//! Q_K, Q_{K+1}, and its first face is across piece t's last chain side. The strip passes
//! carry what the two share from one block to the next (`strips`): the two points are
//! read once, the side between them is done once and without a gather, and the vertex pass
//! sums one slot less for each of them. All eight lanes of a block continue together: the
//! pieces are laid out in groups of eight snakes of equal length, one block per piece.
//!
//! The faces that no strip takes go through the per-face passes.

use super::face_order;
use super::lanes::W;
use super::strips::{K, Link, P, Strip, adjacency, grow_strip, side_of};
use erythro_mesh::{NO_FACE, TriMesh};
use std::collections::VecDeque;

/// Blocks per page: no snake crosses a page boundary, so that the parallel passes can cut
/// their ranges at any multiple of `PAGE` blocks.
pub(crate) const PAGE: usize = 32;

/// The strips of a mesh in block order (strip s in lane s % W of block s / W; only the
/// last block may have ghost lanes), how each block links to its neighbours, and the faces
/// no strip takes (in the kernel's face order).
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub strips: Vec<Strip>,
    pub links: Vec<Link>,
    pub left: Vec<u32>,
}

/// Pieces per run at most: snakes are cut into runs of at most `RUN` pieces, because runs
/// of a few fixed lengths fill groups of equal length more often than the snakes' own
/// lengths would. At 774 nodes 3, 4, 6, 8 and 16 keep 25, 27, 31, 32 and 29 of the 47
/// blocks linked.
const RUN: usize = 8;

/// Zigzag steps over a mesh.
struct Zigzag<'a> {
    faces: &'a [[u32; 3]],
    adj: &'a [[u32; 3]],
}

impl Zigzag<'_> {
    /// The face across side {u, v} of face `f` and its third point.
    fn step(&self, f: u32, u: u32, v: u32) -> Option<(u32, u32)> {
        let k = side_of(self.faces[f as usize], u, v)?;
        let g = self.adj[f as usize][k];
        if g == NO_FACE {
            return None;
        }
        let w = *self.faces[g as usize].iter().find(|&&x| x != u && x != v)?;
        Some((g, w))
    }

    /// The piece that continues `p`'s zigzag past its last chain side, if its K faces are
    /// free and its P points distinct.
    fn next(&self, p: &Strip, used: &[bool]) -> Option<Strip> {
        let mut q = [0u32; P];
        let mut faces = [0u32; K];
        let (mut f, mut u, mut v) = (p.faces[K - 1], p.q[K], p.q[K + 1]);
        (q[0], q[1]) = (u, v);
        for i in 0..K {
            let (g, w) = self.step(f, u, v)?;
            if used[g as usize] || faces[..i].contains(&g) {
                return None;
            }
            (faces[i], q[i + 2]) = (g, w);
            (f, u, v) = (g, v, w);
        }
        (1..P)
            .all(|a| !q[..a].contains(&q[a]))
            .then_some(Strip { q, faces })
    }
}

/// `s` read backwards.
fn reversed(s: &Strip) -> Strip {
    let mut r = *s;
    r.q.reverse();
    r.faces.reverse();
    r
}

/// Collects runs (snakes as lists of pieces) into groups of W runs of equal length: a
/// group is complete as soon as W runs of its length are in, so that nearby runs share
/// blocks.
#[derive(Default)]
struct Groups {
    /// Runs waiting for a group, by length.
    waiting: Vec<Vec<Vec<Strip>>>,
    done: Vec<Vec<Vec<Strip>>>,
}

impl Groups {
    fn push(&mut self, run: Vec<Strip>) {
        let n = run.len();
        if self.waiting.len() <= n {
            self.waiting.resize_with(n + 1, Vec::new);
        }
        self.waiting[n].push(run);
        if self.waiting[n].len() == W {
            self.done.push(std::mem::take(&mut self.waiting[n]));
        }
    }

    /// Completes the groups: a waiting run of length n is cut into n - 1 and 1, from the
    /// longest down; the single pieces left form the last group, with ghost lanes.
    fn finish(mut self) -> Vec<Vec<Vec<Strip>>> {
        for n in (2..self.waiting.len()).rev() {
            for mut run in std::mem::take(&mut self.waiting[n]) {
                let last = run.split_off(n - 1);
                self.push(run);
                self.push(last);
            }
        }
        if let Some(singles) = self.waiting.get_mut(1)
            && !singles.is_empty()
        {
            self.done.push(std::mem::take(singles));
        }
        self.done
    }
}

/// Snakes and left-over faces, laid out in blocks and pages. Each face, in the kernel's
/// face order, that no strip has taken yet starts a strip (`strips::grow_strip`), which
/// then grows into a snake at both ends for as long as the next K faces of its zigzag
/// are free.
pub(crate) fn layout(mesh: &TriMesh) -> Layout {
    let order = face_order(mesh);
    let faces = mesh.faces();
    let adj = adjacency(mesh);
    let zz = Zigzag { faces, adj: &adj };
    let mut used = vec![false; faces.len()];
    let take = |p: Strip, used: &mut [bool]| {
        for &g in &p.faces {
            used[g as usize] = true;
        }
        p
    };
    let mut groups = Groups::default();
    for &f in &order {
        if used[f as usize] {
            continue;
        }
        let Some(first) = grow_strip(faces, &adj, &used, f) else {
            continue;
        };
        let mut run = VecDeque::from([take(first, &mut used)]);
        while let Some(p) = run.back().and_then(|p| zz.next(p, &used)) {
            run.push_back(take(p, &mut used));
        }
        while let Some(p) = run.front().and_then(|p| zz.next(&reversed(p), &used)) {
            run.push_front(reversed(&take(p, &mut used)));
        }
        for piece in Vec::from(run).chunks(RUN) {
            groups.push(piece.to_vec());
        }
    }
    let left = order
        .iter()
        .copied()
        .filter(|&f| !used[f as usize])
        .collect();

    let mut strips = Vec::new();
    let mut links: Vec<Link> = Vec::new();
    for group in groups.finish() {
        let n = group[0].len();
        let mut t0 = 0;
        while t0 < n {
            let len = (PAGE - links.len() % PAGE).min(n - t0);
            for t in t0..t0 + len {
                links.push(Link {
                    from_prev: t > t0,
                    to_next: t + 1 < t0 + len,
                });
                strips.extend(group.iter().map(|run| run[t]));
            }
            t0 += len;
        }
    }
    debug_assert!(strips.len().div_ceil(W) == links.len());
    Layout {
        strips,
        links,
        left,
    }
}

#[cfg(test)]
mod tests {
    use super::super::{FusedWorkspace, GradMode, Prepared, evaluate};
    use super::*;
    use crate::Moduli;
    use crate::reference::ReferenceState;
    use erythro_mesh::generate::{geodesic, uniform_sphere};
    use erythro_mesh::nalgebra::{Point3, Vector3};

    /// Every linked pair of blocks continues lane by lane, no link crosses a page, and
    /// only the last block has ghost lanes.
    fn check_links(mesh: &TriMesh) -> (f64, f64) {
        let lay = layout(mesh);
        let n = lay.links.len();
        for (b, link) in lay.links.iter().enumerate() {
            assert_eq!(link.to_next, b + 1 < n && lay.links[b + 1].from_prev);
            if link.from_prev {
                assert!(b % PAGE != 0, "a snake crosses the page boundary at {b}");
            }
            if !link.to_next {
                continue;
            }
            for l in 0..W {
                let (a, c) = (lay.strips[b * W + l], lay.strips[(b + 1) * W + l]);
                assert_eq!(a.q[K..], c.q[..2], "block {b} lane {l}: the points differ");
                let f = mesh.faces()[c.faces[0] as usize];
                let g = mesh.faces()[a.faces[K - 1] as usize];
                assert!(
                    f.contains(&c.q[0]) && f.contains(&c.q[1]) && g.contains(&c.q[0]),
                    "block {b} lane {l}: the faces do not meet at the carried side"
                );
            }
        }
        assert!(lay.strips.len() > (n - 1) * W);
        let linked = lay.links.iter().filter(|l| l.from_prev).count() as f64 / n as f64;
        let covered = (lay.strips.len() * K) as f64 / mesh.n_faces() as f64;
        (linked, covered)
    }

    #[test]
    fn snakes_continue_lane_by_lane() {
        let (linked, covered) = check_links(&uniform_sphere(774, 3.27e-6).unwrap());
        eprintln!("774: {linked:.3} of blocks linked, {covered:.3} of faces in strips");
        assert!(linked > 0.6 && covered > 0.95, "{linked} {covered}");
        let (linked, covered) = check_links(&geodesic(16, 0, 1.0).unwrap());
        eprintln!("2562: {linked:.3} of blocks linked, {covered:.3} of faces in strips");
        assert!(linked > 0.6 && covered > 0.9, "{linked} {covered}");
    }

    /// The passes that carry a snake from block to block give what the same pieces give
    /// as independent strips, for every term alone and all together, serial and parallel.
    #[test]
    fn carried_snakes_equal_independent_strips() {
        let mesh = uniform_sphere(774, 3.27e-6).unwrap();
        let linked = layout(&mesh);
        let mut cut = linked.clone();
        cut.links.fill(Link::default());
        assert!(linked.links.iter().filter(|l| l.from_prev).count() > 20);
        let reference = || ReferenceState::from_mesh(&mesh);
        let a = Prepared::with_layout(&mesh, reference(), linked);
        let b = Prepared::with_layout(&mesh, reference(), cut);
        let mut s = 1u64;
        let x: Vec<Point3<f64>> = mesh
            .positions()
            .iter()
            .map(|p| {
                let mut u = || {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                };
                p + Vector3::new(u(), u(), u()) * 0.1e-6
            })
            .collect();
        let paper = Moduli::paper();
        for k in paper.each_term_alone().iter().chain([&paper]) {
            for parallel in [false, true] {
                let run = |prep: &Prepared| {
                    let mut ws = FusedWorkspace::new(prep);
                    let mut g = vec![Vector3::zeros(); mesh.n_vertices()];
                    let ev = evaluate(
                        prep,
                        k,
                        &x,
                        Some((&mut g, GradMode::Overwrite)),
                        &mut ws,
                        parallel,
                        crate::Isa::Auto,
                    );
                    assert!(ev.1.is_ok());
                    (ev.0.iter().sum::<f64>(), g)
                };
                let ((ea, ga), (eb, gb)) = (run(&a), run(&b));
                assert!((ea - eb).abs() <= 1e-13 * eb.abs(), "{ea} vs {eb}");
                let gmax = gb.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let diff = ga.iter().zip(&gb).map(|(p, q)| (p - q).norm());
                assert!(diff.fold(0.0, f64::max) <= 1e-12 * gmax, "gradients differ");
            }
        }
    }
}

/// The strips of a layout cover every face once.
#[cfg(test)]
mod cover_tests {
    use super::*;
    use erythro_mesh::MeshOptions;
    use erythro_mesh::generate::{geodesic, uniform_sphere};
    use erythro_mesh::nalgebra::Point3;

    /// Every face in exactly one strip or among the leftovers, every strip a strip of
    /// distinct points; returns the share of faces in strips.
    fn check_cover(mesh: &TriMesh) -> f64 {
        let Layout { strips, left, .. } = layout(mesh);
        let mut seen = vec![0u32; mesh.n_faces()];
        for st in &strips {
            for (i, &f) in st.faces.iter().enumerate() {
                seen[f as usize] += 1;
                let mut fv = mesh.faces()[f as usize];
                let mut tri = [st.q[i], st.q[i + 1], st.q[i + 2]];
                fv.sort_unstable();
                tri.sort_unstable();
                assert_eq!(fv, tri, "face {i} of a strip is not Q_i Q_i+1 Q_i+2");
            }
            for a in 0..P {
                assert!(!st.q[..a].contains(&st.q[a]), "a strip repeats a point");
            }
        }
        for &f in &left {
            seen[f as usize] += 1;
        }
        assert!(
            seen.iter().all(|&n| n == 1),
            "a face is covered {seen:?} times"
        );
        (strips.len() * K) as f64 / mesh.n_faces() as f64
    }

    #[test]
    fn strips_cover_every_face_once() {
        let sphere = uniform_sphere(774, 3.27e-6).unwrap();
        let s = check_cover(&sphere);
        assert!(s > 0.95, "sphere {s}");
        let g = check_cover(&geodesic(8, 0, 1.0).unwrap());
        assert!(g > 0.9, "geodesic {g}");
        // A tetrahedron has no strip of four faces (it would need six points).
        let tet = TriMesh::new(
            vec![
                Point3::new(1.0, 1.0, 1.0),
                Point3::new(1.0, -1.0, -1.0),
                Point3::new(-1.0, 1.0, -1.0),
                Point3::new(-1.0, -1.0, 1.0),
            ],
            vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
        )
        .unwrap();
        assert_eq!(check_cover(&tet), 0.0);
        // An open cap: faces with boundary sides.
        let cap = geodesic(4, 0, 1.0).unwrap();
        let p = cap.positions();
        let faces: Vec<[u32; 3]> = cap
            .faces()
            .iter()
            .copied()
            .filter(|f| f.iter().all(|&v| p[v as usize].z > -0.2))
            .collect();
        let mut used: Vec<u32> = faces.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        let positions = used.iter().map(|&v| p[v as usize]).collect();
        let faces = faces
            .iter()
            .map(|f| f.map(|v| used.binary_search(&v).unwrap() as u32))
            .collect();
        let options = MeshOptions::default().with_allow_open(true);
        let open = TriMesh::with_options(positions, faces, &options).unwrap();
        assert!(!open.topology().boundary_edges().is_empty());
        assert!(check_cover(&open) > 0.8);
    }
}
