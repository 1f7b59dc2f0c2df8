//! End-to-end tests of the `form` pipeline on the built-in scenes (run them in release).

use erythro::Scene;
use erythro::form::{Summary, form};
use std::path::Path;

/// h_max / D of the paper model's equilibrium on `uniform_sphere(774)`, documented in
/// `docs/model.md` ("The paper model's equilibrium").
const PAPER_ASPECT: f64 = 0.314;

fn run(scene: &Scene, dir: &Path) -> Summary {
    let (summary, written) = form(scene, dir, None).expect("the scene runs");
    for f in &written.files {
        assert!(f.exists(), "{} was reported but not written", f.display());
    }
    summary
}

#[test]
fn paper_scene_forms_a_biconcave_disc_with_the_documented_aspect_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load("paper", &[]).unwrap();
    let s = run(&scene, dir.path());
    assert!(s.biconcave, "not biconcave: {s:?}");
    assert!(
        (s.aspect_ratio / PAPER_ASPECT - 1.0).abs() < 0.05,
        "aspect ratio {} is more than 5 % from {PAPER_ASPECT}",
        s.aspect_ratio
    );
    // A stays near the sphere's A0 (stiff K_A); V ends between V0 = 94 um^3 and the sphere's.
    assert!(
        (s.area_m2 / 133.8e-12 - 1.0).abs() < 0.01,
        "area {}",
        s.area_m2
    );
    assert!(
        s.volume_m3 > 94e-18 && s.volume_m3 < 146e-18,
        "volume {}",
        s.volume_m3
    );
    assert_eq!(s.stopped_by, "force_tolerance");
    assert_eq!((s.nodes, s.faces), (774, 1544));
    for name in [
        "cell.ply",
        "cell.vtu",
        "history.csv",
        "cross_section.csv",
        "summary.json",
        "energy.png",
        "forces.png",
        "cross_section.png",
        "shape.png",
    ] {
        let p = dir.path().join(name);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{name} missing"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    for key in [
        "scene",
        "nodes",
        "faces",
        "method",
        "steps",
        "force_evaluations",
        "wall_s",
        "stopped_by",
        "E_S",
        "E_B",
        "E_A",
        "E_a",
        "E_V",
        "E_total",
        "max_force_n",
        "area_m2",
        "volume_m3",
        "reduced_volume",
        "diameter_m",
        "thickness_max_m",
        "thickness_centre_m",
        "aspect_ratio",
        "biconcave",
        "evans_fung_rms_m",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    // The history has one row per iteration plus a header.
    let history = std::fs::read_to_string(dir.path().join("history.csv")).unwrap();
    assert!(history.lines().count() as u64 > s.steps / 2);
}

#[test]
fn shortened_paper_dynamics_ends_in_the_paper_shape() {
    let dir = tempfile::tempdir().unwrap();
    let paper = run(
        &Scene::load("paper", &[]).unwrap(),
        &dir.path().join("paper"),
    );
    // The paper's mass, damping and 250 s, with a step 400 times the paper's (stable below
    // about 5e-3 s, docs/model.md) so the test takes seconds, not half an hour.
    let scene = Scene::load(
        "paper-dynamics",
        &["method.dt=4e-3".into(), "stop.max_steps=100000".into()],
    )
    .unwrap();
    let dynamics = run(&scene, &dir.path().join("dynamics"));
    assert_eq!(dynamics.stopped_by, "model_time");
    assert!(dynamics.biconcave);
    for (name, a, b) in [
        ("diameter", paper.diameter_m, dynamics.diameter_m),
        ("h_max", paper.thickness_max_m, dynamics.thickness_max_m),
        (
            "centre",
            paper.thickness_centre_m,
            dynamics.thickness_centre_m,
        ),
        ("volume", paper.volume_m3, dynamics.volume_m3),
    ] {
        assert!(
            (a / b - 1.0).abs() < 0.01,
            "{name}: paper {a:e}, dynamics {b:e}"
        );
    }
    assert!((paper.energy.e_total / dynamics.energy.e_total - 1.0).abs() < 1e-4);
}

#[test]
fn a_scene_without_history_writes_no_history_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load(
        "paper",
        &[
            "mesh.nodes=162".into(),
            "output.history=false".into(),
            "output.plots=false".into(),
            "output.mesh_formats=[\"off\"]".into(),
        ],
    )
    .unwrap();
    run(&scene, dir.path());
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["cell.off", "cross_section.csv", "summary.json"]);
}

#[test]
fn every_method_name_of_the_integrators_is_a_valid_scene_method() {
    for m in erythro::integrate::Method::ALL {
        let set = [format!("method.name={}", m.name())];
        let scene = Scene::load("paper", &set).unwrap_or_else(|e| panic!("{}: {e}", m.name()));
        assert_eq!(scene.method.name, m.name());
    }
    assert!(Scene::load("paper", &["method.name=newton".into()]).is_err());
}
