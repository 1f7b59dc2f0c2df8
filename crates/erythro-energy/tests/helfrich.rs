//! Helfrich bending against shapes of known energy: spheres of any radius and resolution
//! (8 pi kappa), a sphere at its spontaneous curvature (0), and spheroids whose energy comes
//! from a quadrature of the continuum formula.

mod common;

use common::{R, icosphere};
use erythro_energy::{Energy, Helfrich, Workspace};
use erythro_mesh::TriMesh;
use erythro_mesh::generate::geodesic;
use erythro_mesh::nalgebra::Point3;

const KAPPA: f64 = 2e-19;

fn energy(mesh: &TriMesh, kappa: f64, c0: f64) -> f64 {
    let term = Helfrich::new(mesh, kappa, c0).unwrap();
    let (e, status) = term.energy(mesh.positions(), &mut Workspace::default());
    assert!(status.is_ok(), "{status:?}");
    e
}

/// A sphere's Helfrich energy is 8 pi kappa at any radius, within 2 % from 642 to 10,242
/// nodes, and converges with the mesh.
#[test]
fn a_sphere_has_eight_pi_kappa_at_every_resolution_and_radius() {
    let exact = 8.0 * std::f64::consts::PI * KAPPA;
    let mut errors = Vec::new();
    for n in [3, 4, 5] {
        for r in [1e-6, R, 10e-6] {
            let e = energy(&icosphere(n, r), KAPPA, 0.0);
            let err = (e / exact - 1.0).abs();
            eprintln!(
                "{} nodes, R {r:e} m: E/(8 pi kappa) = {:.5}",
                10 * 4usize.pow(n as u32) + 2,
                e / exact
            );
            assert!(
                err < 0.02,
                "{n} subdivisions, R {r:e}: {e:e} J against {exact:e} J"
            );
            if r == R {
                errors.push(err);
            }
        }
    }
    assert!(errors[2] < errors[0], "no convergence: {errors:?}");
}

/// With C0 = 2/R (H = C0/2) a sphere of radius R is at its minimum: E = 8 pi kappa (1 - C0 R/2)^2.
#[test]
fn spontaneous_curvature_shifts_the_sphere_energy() {
    let mesh = icosphere(4, R);
    let exact = |c0: f64| 8.0 * std::f64::consts::PI * KAPPA * (1.0 - c0 * R / 2.0).powi(2);
    let zero = energy(&mesh, KAPPA, 2.0 / R);
    assert!(zero < 1e-3 * exact(0.0), "{zero:e}");
    for c0 in [-1.0 / R, 0.5 / R, 4.0 / R] {
        let e = energy(&mesh, KAPPA, c0);
        assert!(
            (e / exact(c0) - 1.0).abs() < 0.03,
            "C0 {c0:e}: {e:e} vs {:e}",
            exact(c0)
        );
    }
}

/// The continuum Helfrich energy 2 kappa int H^2 dA (C0 = 0) of the spheroid with semi-axes
/// a (equatorial) and c (polar), by the midpoint rule over the meridian r = a sin t,
/// z = c cos t: principal curvatures k1 = (r' z'' - r'' z') / s^3 and k2 = z' / (r s), with
/// s = sqrt(r'^2 + z'^2), and dA = 2 pi r s dt.
fn spheroid_quadrature(a: f64, c: f64) -> f64 {
    let n = 200_000;
    let dt = std::f64::consts::PI / n as f64;
    let mut e = 0.0;
    for i in 0..n {
        let t = (i as f64 + 0.5) * dt;
        let (st, ct) = t.sin_cos();
        let (r, dr, ddr) = (a * st, a * ct, -a * st);
        let (dz, ddz) = (-c * st, -c * ct);
        let s = (dr * dr + dz * dz).sqrt();
        let k1 = (dr * ddz - ddr * dz) / (s * s * s);
        let k2 = dz / (r * s);
        let h = 0.5 * (k1 + k2);
        e += 2.0 * KAPPA * h * h * 2.0 * std::f64::consts::PI * r * s * dt;
    }
    e
}

/// Oblate and prolate spheroids (a geodesic sphere of 2,562 nodes stretched along z) against
/// the quadrature, within 2 %.
#[test]
fn spheroids_match_the_continuum_energy() {
    let sphere = geodesic(16, 0, 1.0).unwrap();
    // The quadrature on a sphere is the exact 8 pi kappa.
    let eight_pi = 8.0 * std::f64::consts::PI * KAPPA;
    assert!((spheroid_quadrature(R, R) / eight_pi - 1.0).abs() < 1e-8);
    for aspect in [0.5, 0.7, 1.5, 2.0] {
        let (a, c) = (R, aspect * R);
        let x: Vec<Point3<f64>> = sphere
            .positions()
            .iter()
            .map(|p| Point3::new(a * p.x, a * p.y, c * p.z))
            .collect();
        let mesh = sphere.with_positions(x).unwrap();
        let (e, q) = (energy(&mesh, KAPPA, 0.0), spheroid_quadrature(a, c));
        eprintln!(
            "c/a = {aspect}: E/(8 pi kappa) = {:.4}, quadrature {:.4}",
            e / eight_pi,
            q / eight_pi
        );
        assert!((e / q - 1.0).abs() < 0.02, "c/a {aspect}: {e:e} vs {q:e}");
    }
}
