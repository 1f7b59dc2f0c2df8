//! A term of your own in the membrane model: harmonic traps that pull chosen nodes towards
//! points, added to the paper's five terms and relaxed with the scene's minimiser.
//!
//! Run with `cargo run --release --example custom_term`. The term lives in this file, not
//! in `erythro-energy`: any type that implements `Energy` joins a `Model`, and the
//! minimisers, the dynamics and the `form` pipeline (history columns, `summary.json`,
//! per-term force magnitudes in `cell.vtu`) use it under its own name.

use erythro::Scene;
use erythro::energy::{Energy, Status, Workspace};
use erythro::form::{Prepared, Relaxed, prepare, relax};
use erythro::mesh::nalgebra::{Point3, Vector3};

/// Harmonic traps: `E = 1/2 k sum_i |x_i - p_i|^2` over the trapped nodes i, with
/// stiffness `k` (N/m) and trap centres `p_i` (m). The gradient on node i is `k (x_i - p_i)`.
///
/// erythro-energy's own `ExternalLoad` traps a node set on one point (or pulls it with a
/// constant force); this term, a centre per node, is written here to show how a term of your
/// own joins the model.
#[derive(Debug, Clone)]
pub struct Traps {
    /// The trapped nodes (vertex indices) and their trap centres p_i (m).
    pub traps: Vec<(u32, Point3<f64>)>,
    /// The trap stiffness k (N/m).
    pub k: f64,
}

impl Energy for Traps {
    fn name(&self) -> &str {
        "E_trap"
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        mut grad: Option<&mut [Vector3<f64>]>,
        _ws: &mut Workspace,
    ) -> (f64, Status) {
        let mut e = 0.0;
        for &(i, p) in &self.traps {
            let d = x[i as usize] - p;
            e += 0.5 * self.k * d.norm_squared();
            if let Some(g) = grad.as_deref_mut() {
                g[i as usize] += d * self.k;
            }
        }
        (e, Status::Ok)
    }
}

/// Forms `scene` (with `overrides`, e.g. `method.name=fire`) with its two nodes of smallest
/// and largest x each trapped by `k` (N/m) at a point `pull` (m) further out along x: the
/// cell is stretched between them. Returns the scene made ready (its model with the traps),
/// the two nodes and the relaxed result.
pub fn stretched_cell(
    scene: &str,
    overrides: &[String],
    k: f64,
    pull: f64,
) -> Result<(Prepared, [u32; 2], Relaxed), Box<dyn std::error::Error>> {
    let scene = Scene::load(scene, overrides)?;
    let mut prepared = prepare(&scene)?;
    let x = prepared.mesh.positions();
    let by_x = |a: &usize, b: &usize| x[*a].x.total_cmp(&x[*b].x);
    let left = (0..x.len()).min_by(by_x).unwrap_or(0);
    let right = (0..x.len()).max_by(by_x).unwrap_or(0);
    let traps = Traps {
        traps: vec![
            (left as u32, x[left] - Vector3::new(pull, 0.0, 0.0)),
            (right as u32, x[right] + Vector3::new(pull, 0.0, 0.0)),
        ],
        k,
    };
    prepared.model = prepared.model.with_term(traps)?;
    let relaxed = relax(&prepared, None)?;
    Ok((prepared, [left as u32, right as u32], relaxed))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 1e-6 N/m, traps 1 um beyond each end: pulls of up to 1e-12 N, the size of the
    // membrane's own forces on the sphere.
    let (prepared, [a, b], relaxed) = stretched_cell("paper", &[], 1e-6, 1e-6)?;
    for (name, e) in prepared.model.named(&relaxed.outcome.energy.terms) {
        println!("{name:<7} {e:.6e} J");
    }
    let span = |x: &[Point3<f64>]| (x[b as usize].x - x[a as usize].x) * 1e6;
    println!(
        "trapped nodes {a} and {b}: {:.3} um apart at the start, {:.3} um relaxed \
         (D {:.3} um, h_max {:.3} um)",
        span(prepared.mesh.positions()),
        span(relaxed.mesh.positions()),
        relaxed.shape.diameter * 1e6,
        relaxed.shape.thickness_max * 1e6
    );
    Ok(())
}
