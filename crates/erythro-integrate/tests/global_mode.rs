//! The membrane model's global stiff mode (`ModelProblem::global_mode_into`) against the
//! mesh area by finite differences.

use erythro_energy::{Model, Moduli};
use erythro_integrate::nalgebra::Vector3;
use erythro_integrate::{ModelProblem, Perturbation, Problem};
use erythro_mesh::uniform_sphere;

#[test]
fn the_global_mode_is_the_area_gradient_with_its_rank_one_stiffness() {
    let mesh = uniform_sphere(162, 3.27e-6).unwrap();
    let moduli = Moduli::paper();
    let model = Model::new(&mesh, moduli).unwrap();
    let mut problem = ModelProblem::new(&model);
    // Off the reference (A != A0): a seeded perturbation, then 3 % larger.
    let mut x = mesh.positions().to_vec();
    Perturbation::default().apply(&mut x);
    for p in &mut x {
        p.coords *= 1.03;
    }
    let mut u = vec![Vector3::zeros(); x.len()];
    let k = problem.global_mode_into(&x, &mut u).expect("a mode off A0");
    let norm: f64 = u.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12, "{norm}");
    // u.grad A by central differences of the mesh area along u is |grad A| when u is
    // parallel to grad A; the stiffness is then K_A |grad A|^2 / A0.
    let area = |t: f64| {
        let y = x.iter().zip(&u).map(|(p, v)| p + v * t).collect();
        mesh.with_positions(y).unwrap().area()
    };
    let h = 1e-9;
    let ug = (area(h) - area(-h)) / (2.0 * h);
    let a0 = model.reference().area();
    let expected = moduli.k_area * ug * ug / a0;
    assert!((k - expected).abs() < 1e-6 * expected, "{k} vs {expected}");
    // Parallel: a direction orthogonal to u changes the area only to second order.
    let mut w: Vec<Vector3<f64>> = (0..x.len())
        .map(|i| Vector3::new((i as f64).sin(), (2.0 * i as f64).cos(), 0.3))
        .collect();
    let wu: f64 = w.iter().zip(&u).map(|(a, b)| a.dot(b)).sum();
    for (a, b) in w.iter_mut().zip(&u) {
        *a -= b * wu;
    }
    let wn: f64 = w.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
    let along_w = {
        let at = |t: f64| {
            let y = x.iter().zip(&w).map(|(p, v)| p + v * (t / wn)).collect();
            mesh.with_positions(y).unwrap().area()
        };
        (at(h) - at(-h)) / (2.0 * h)
    };
    assert!(along_w.abs() < 1e-6 * ug.abs(), "{along_w} vs {ug}");
    // Without the term there is no mode.
    let off = Model::new(
        &mesh,
        Moduli {
            k_area: 0.0,
            ..moduli
        },
    )
    .unwrap();
    assert!(
        ModelProblem::new(&off)
            .global_mode_into(&x, &mut u)
            .is_none()
    );
}
