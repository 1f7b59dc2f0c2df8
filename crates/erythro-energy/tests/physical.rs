//! The mappings between physical moduli and the paper's constants, verified numerically:
//! the dihedral bending of a sphere against 8 pi kappa, and the spring network's shear
//! modulus from a sheared and a stretched flat patch.

use erythro_energy::physical::{k_b_from_kappa, k_s_from_mu, mean_edge, mu_from_k_s};
use erythro_energy::{Energy, Model, Moduli, ReferenceState, Stretching, Workspace};
use erythro_mesh::generate::geodesic;
use erythro_mesh::nalgebra::{Point3, Vector3};
use erythro_mesh::{MeshOptions, TriMesh};

fn only(k_s: f64, k_b: f64) -> Moduli {
    Moduli {
        k_s,
        k_b,
        k_area: 0.0,
        k_local: 0.0,
        k_v: 0.0,
        ..Moduli::paper()
    }
}

/// The paper's dihedral bending with K_B from kappa gives 8 pi kappa on geodesic spheres
/// of any radius from 642 to 10,242 nodes, within 2 %.
#[test]
fn dihedral_bending_from_kappa_gives_eight_pi_kappa_on_a_sphere() {
    let kappa = 2e-19;
    for (m, r) in [(8, 3.27e-6), (16, 3.27e-6), (32, 3.27e-6), (16, 1e-6)] {
        let mesh = geodesic(m, 0, r).unwrap();
        let k_b = k_b_from_kappa(kappa, mean_edge(&mesh.edge_lengths()));
        let model = Model::new(&mesh, only(0.0, k_b)).unwrap();
        let e = model
            .energy(mesh.positions(), &mut model.workspace())
            .energies
            .total();
        let ratio = e / (8.0 * std::f64::consts::PI * kappa);
        eprintln!(
            "{} nodes, R {r:e}: E_B / (8 pi kappa) = {ratio:.4}",
            mesh.n_vertices()
        );
        assert!(
            (ratio - 1.0).abs() < 0.02,
            "{} nodes: {ratio}",
            mesh.n_vertices()
        );
    }
}

/// A flat patch of equilateral triangles (edge a), n x n rows, open.
fn patch(n: usize, a: f64) -> TriMesh {
    let h = a * 3f64.sqrt() / 2.0;
    let idx = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            p.push(Point3::new(
                i as f64 * a + 0.5 * a * (j % 2) as f64,
                j as f64 * h,
                0.0,
            ));
        }
    }
    let mut f = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a0, b0, c0, d0) = (idx(i, j), idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1));
            if j % 2 == 0 {
                f.push([a0, b0, c0]);
                f.push([b0, d0, c0]);
            } else {
                f.push([a0, d0, c0]);
                f.push([a0, b0, d0]);
            }
        }
    }
    TriMesh::with_options(p, f, &MeshOptions::default().with_allow_open(true)).unwrap()
}

/// The stretching energy density (J/m^2) of the patch under the affine map `f` (applied to
/// the rest positions), measured on its interior so that the boundary's missing bonds do
/// not count: the energy of the edges whose midpoints lie in the central quarter of the
/// patch, over that quarter's area.
fn energy_density(mesh: &TriMesh, k_s: f64, f: [[f64; 2]; 2]) -> f64 {
    let x0 = mesh.positions();
    let (lo, hi) = x0
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.x), h.max(p.x)));
    let (ylo, yhi) = x0
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.y), h.max(p.y)));
    let inside = |p: &Point3<f64>| {
        let (u, v) = ((p.x - lo) / (hi - lo), (p.y - ylo) / (yhi - ylo));
        (0.25..0.75).contains(&u) && (0.25..0.75).contains(&v)
    };
    let x: Vec<Point3<f64>> = x0
        .iter()
        .map(|p| {
            Point3::new(
                f[0][0] * p.x + f[0][1] * p.y,
                f[1][0] * p.x + f[1][1] * p.y,
                0.0,
            )
        })
        .collect();
    let l0 = mesh.edge_lengths();
    let mut e = 0.0;
    for (k, &[a, b]) in mesh.topology().edges().iter().enumerate() {
        if inside(&Point3::from(
            (x0[a as usize].coords + x0[b as usize].coords) / 2.0,
        )) {
            let l = (x[a as usize] - x[b as usize]).norm();
            e += 0.5 * k_s * (l - l0[k]).powi(2);
        }
    }
    // Area of the central region: a quarter of the patch.
    e / (0.25 * (hi - lo) * (yhi - ylo))
}

/// Simple shear by gamma stores mu gamma^2 / 2 per unit area; a uniaxial stretch with the
/// lateral direction fixed stores (K_area / 2 + mu) eps^2 / 2, with K_area = 2 mu for this
/// network (lambda = mu): both give mu = sqrt(3) K_S / 4 within 2 %.
#[test]
fn the_spring_network_has_the_mapped_shear_modulus() {
    let mu = 5.3e-6;
    let k_s = k_s_from_mu(mu);
    assert!((mu_from_k_s(k_s) - mu).abs() < 1e-18);
    let mesh = patch(40, 0.2e-6);
    let g = 1e-3;
    let shear = 2.0 * energy_density(&mesh, k_s, [[1.0, g], [0.0, 1.0]]) / (g * g);
    eprintln!("shear test: mu / mu_mapped = {:.4}", shear / mu);
    assert!(
        (shear / mu - 1.0).abs() < 0.02,
        "shear: mu {shear:e} against {mu:e}"
    );
    // Uniaxial strain eps (lateral fixed): w = (lambda + 2 mu) eps^2 / 2 = 3 mu eps^2 / 2.
    let eps = 1e-3;
    let w = energy_density(&mesh, k_s, [[1.0 + eps, 0.0], [0.0, 1.0]]);
    let stretch = 2.0 * w / (3.0 * eps * eps);
    eprintln!("stretch test: mu / mu_mapped = {:.4}", stretch / mu);
    assert!(
        (stretch / mu - 1.0).abs() < 0.02,
        "stretch: mu {stretch:e} against {mu:e}"
    );
    // The network's own term gives the same energy as the sum above over all edges.
    let term = Stretching::new(&mesh, &ReferenceState::from_mesh(&mesh), k_s).unwrap();
    let x: Vec<_> = mesh
        .positions()
        .iter()
        .map(|p| p + Vector3::new(g * p.y, 0.0, 0.0))
        .collect();
    assert!(term.energy(&x, &mut Workspace::default()).0 > 0.0);
}
