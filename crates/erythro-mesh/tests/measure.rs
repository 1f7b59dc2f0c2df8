//! `measure` on shapes with known answers: sphere, oblate ellipsoid, Evans-Fung disc.

use erythro_mesh::measure::{MeasureOptions, measure_with};
use erythro_mesh::nalgebra::{Point3, Rotation3, Unit, Vector3};
use erythro_mesh::{EvansFung, Shape, TriMesh, evans_fung, geodesic, measure, uniform_sphere};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn sphere_known_answers_converge() {
    let r = 3.27e-6;
    // Discretisation errors of a sphere scale with (h / R)^2: allow ~1.2 % at 774 nodes and a
    // quarter of that at four times the nodes.
    for (n, tol) in [(774usize, 0.012), (3096, 0.003)] {
        let s = measure(&uniform_sphere(n, r).unwrap()).unwrap();
        assert!(
            rel(s.area, 4.0 * PI * r * r) < tol / 2.0,
            "n {n} area {}",
            s.area
        );
        assert!(
            rel(s.volume, 4.0 / 3.0 * PI * r.powi(3)) < tol,
            "n {n} volume"
        );
        assert!(
            (s.reduced_volume - 1.0).abs() < tol / 4.0,
            "v {}",
            s.reduced_volume
        );
        assert!(rel(s.diameter, 2.0 * r) < tol / 2.0, "D {}", s.diameter);
        assert!(rel(s.thickness_max, 2.0 * r) < tol, "h {}", s.thickness_max);
        assert!(
            rel(s.thickness_centre, 2.0 * r) < tol,
            "h0 {}",
            s.thickness_centre
        );
        assert!(s.thickness_centre <= 2.0 * r);
        assert!((s.aspect_ratio - 1.0).abs() < tol);
        assert!(!s.biconcave);
        assert!(s.centroid.coords.norm() < 1e-3 * r);
        // The profile of a sphere is 2 sqrt(R^2 - r^2).
        for (rr, t) in s.profile.radius.iter().zip(&s.profile.thickness) {
            if *rr < 0.9 * r {
                let exact = 2.0 * (r * r - rr * rr).sqrt();
                assert!(
                    (t - exact).abs() < 2.0 * tol * r,
                    "T({rr}) = {t}, exact {exact}"
                );
            }
        }
    }
}

#[test]
fn geodesic_sphere_measures_like_a_sphere() {
    let s = measure(&geodesic(16, 0, 1.0).unwrap()).unwrap();
    assert!(rel(s.area, 4.0 * PI) < 2e-3);
    assert!(rel(s.diameter, 2.0) < 2e-3);
    assert!(!s.biconcave);
}

fn oblate(a: f64, c: f64, n: usize) -> TriMesh {
    let s = uniform_sphere(n, 1.0).unwrap();
    let p = s
        .positions()
        .iter()
        .map(|q| Point3::new(a * q.x, a * q.y, c * q.z))
        .collect();
    s.with_positions(p).unwrap()
}

#[test]
fn oblate_ellipsoid_known_answers() {
    let (a, c) = (4.0e-6, 1.5e-6);
    let s = measure(&oblate(a, c, 3000)).unwrap();
    let e = (1.0 - c * c / (a * a)).sqrt();
    let area = 2.0 * PI * a * a * (1.0 + (1.0 - e * e) / e * e.atanh());
    assert!(rel(s.area, area) < 3e-3, "area {} vs {area}", s.area);
    assert!(rel(s.volume, 4.0 / 3.0 * PI * a * a * c) < 5e-3);
    assert!(rel(s.diameter, 2.0 * a) < 2e-3, "D {}", s.diameter);
    assert!(
        rel(s.thickness_max, 2.0 * c) < 5e-3,
        "h {}",
        s.thickness_max
    );
    assert!(rel(s.thickness_centre, 2.0 * c) < 5e-3);
    assert!(rel(s.aspect_ratio, c / a) < 7e-3);
    assert!(s.axis.z.abs() > 0.999_999, "axis {:?}", s.axis);
    assert!(!s.biconcave);
}

/// The integrated Evans-Fung values of `../shared/reference/rbc_reference_geometry.json`
/// (`computed_from_formula`), in SI.
const A_EF: f64 = 134.09e-12;
const V_EF: f64 = 94.09e-18;
const H_MAX_EF: f64 = 2.566e-6;
const R_H_MAX_EF: f64 = 2.738e-6;
const H0_EF: f64 = 0.81e-6;
const D_EF: f64 = 7.82e-6;

fn errors(s: &Shape) -> [f64; 5] {
    [
        rel(s.area, A_EF),
        rel(s.volume, V_EF),
        rel(s.thickness_max, H_MAX_EF),
        rel(s.thickness_centre, H0_EF),
        rel(s.diameter, D_EF),
    ]
}

#[test]
fn evans_fung_mesh_matches_the_integrated_values() {
    let ef = EvansFung::evans_fung_1972();
    // Tolerances at 774 nodes (h ~ 0.45 um): area 1 %, volume 1.5 %, h_max 1 %, centre 5 %
    // (flat facets bridge the dimple), D 0.5 %. Errors fall roughly as 1/N (as h^2).
    let coarse = measure(&evans_fung(774, &ef).unwrap()).unwrap();
    let tol = [0.01, 0.015, 0.01, 0.05, 0.005];
    let err = errors(&coarse);
    for k in 0..5 {
        assert!(
            err[k] < tol[k],
            "quantity {k}: error {} >= {}",
            err[k],
            tol[k]
        );
    }
    assert!(coarse.biconcave);
    assert!((coarse.reduced_volume - 0.644).abs() < 0.005);
    assert!((coarse.thickness_max_radius - R_H_MAX_EF).abs() < 0.1e-6);
    assert!(
        coarse.evans_fung_rms < 0.03e-6,
        "rms {}",
        coarse.evans_fung_rms
    );
    assert!(coarse.axis.z > 0.999_999);

    let fine = measure(&evans_fung(3000, &ef).unwrap()).unwrap();
    let err_fine = errors(&fine);
    for k in [0, 1, 2, 3] {
        assert!(
            err_fine[k] < err[k] / 2.0,
            "quantity {k}: {} vs {}",
            err_fine[k],
            err[k]
        );
    }
    assert!(err_fine[4] < 0.003);
    assert!(fine.evans_fung_rms < coarse.evans_fung_rms / 2.0);
}

#[test]
fn measure_is_invariant_under_rotation_and_translation() {
    let m = evans_fung(774, &EvansFung::evans_fung_1972()).unwrap();
    let rot = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)), 1.1);
    let shift = Vector3::new(1e-5, -2e-5, 3e-6);
    let moved = m
        .with_positions(m.positions().iter().map(|p| rot * p + shift).collect())
        .unwrap();
    let (a, b) = (measure(&m).unwrap(), measure(&moved).unwrap());
    assert!(rel(b.area, a.area) < 1e-12);
    assert!(rel(b.volume, a.volume) < 1e-9);
    assert!((rot * a.axis).dot(&b.axis).abs() > 1.0 - 1e-9);
    assert!(rel(b.diameter, a.diameter) < 1e-3);
    assert!(rel(b.thickness_max, a.thickness_max) < 1e-2);
    assert!(rel(b.thickness_centre, a.thickness_centre) < 1e-6);
    assert_eq!(a.biconcave, b.biconcave);
}

#[test]
fn sphere_is_far_from_evans_fung_and_options_are_checked() {
    let s = measure(&uniform_sphere(500, 3.27e-6).unwrap()).unwrap();
    assert!(s.evans_fung_rms > 1e-6, "rms {}", s.evans_fung_rms);
    let m = uniform_sphere(100, 1.0).unwrap();
    for o in [
        MeasureOptions {
            n_radii: 1,
            ..Default::default()
        },
        MeasureOptions {
            n_azimuths: 0,
            ..Default::default()
        },
        MeasureOptions {
            biconcave_tolerance: f64::NAN,
            ..Default::default()
        },
    ] {
        assert!(measure_with(&m, &o).is_err());
    }
}
