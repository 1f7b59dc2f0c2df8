//! `erythro mesh` and `erythro measure` driven through `run_from`.

use erythro_cli::run_from;

fn run(args: &[&str]) -> anyhow::Result<String> {
    let mut out = Vec::new();
    let mut full = vec!["erythro"];
    full.extend_from_slice(args);
    run_from(full, &mut out)?;
    Ok(String::from_utf8(out).expect("utf-8 output"))
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&run(args).unwrap()).unwrap()
}

#[test]
fn mesh_json_has_the_paper_counts_and_every_key() {
    let v = json(&["mesh", "--nodes", "774", "--json"]);
    assert_eq!(v["nodes"], 774);
    assert_eq!(v["faces"], 1544);
    assert_eq!(v["edges"], 2316);
    for key in [
        "edge_min_m",
        "edge_mean_m",
        "edge_max_m",
        "angle_min_deg",
        "angle_max_deg",
        "area_m2",
        "volume_m3",
    ] {
        assert!(v[key].as_f64().unwrap() > 0.0, "{key}");
    }
    let r: f64 = 3.27e-6;
    let area = v["area_m2"].as_f64().unwrap();
    assert!((area / (4.0 * std::f64::consts::PI * r * r) - 1.0).abs() < 0.01);
    assert!(v["edge_max_m"].as_f64().unwrap() / v["edge_min_m"].as_f64().unwrap() <= 1.5);
}

#[test]
fn mesh_text_report_and_other_generators() {
    let text = run(&["mesh", "--nodes", "101", "--radius", "1e-6"]).unwrap();
    assert!(text.contains("nodes        101"), "{text}");
    assert!(text.contains("faces        198"), "{text}");
    let g = json(&["mesh", "--geodesic", "9,0", "--json"]);
    assert_eq!(
        (g["nodes"].as_u64(), g["faces"].as_u64()),
        (Some(812), Some(1620))
    );
    let g = json(&["mesh", "--geodesic", "4,6", "--json"]);
    assert_eq!(g["nodes"], 762);
    let ef = json(&["mesh", "--evans-fung", "--nodes", "500", "--json"]);
    assert_eq!(ef["nodes"], 500);
    let v = ef["volume_m3"].as_f64().unwrap();
    assert!((v - 94.09e-18).abs() < 0.03 * 94.09e-18, "{v}");
}

#[test]
fn bad_mesh_arguments_are_errors() {
    let e = run(&["mesh", "--nodes", "3"]).unwrap_err();
    assert!(format!("{e:#}").contains("n_nodes"), "{e:#}");
    for bad in ["9", "9,x", "-1,0", "0,0", "1,2,3"] {
        assert!(run(&["mesh", "--geodesic", bad]).is_err(), "{bad}");
    }
    assert!(run(&["mesh", "--radius", "-1"]).is_err());
    assert!(run(&["mesh", "--geodesic", "2,0", "--nodes", "12"]).is_err());
}

#[test]
fn mesh_then_measure_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("disc.ply");
    let p = path.to_str().unwrap();
    run(&["mesh", "--evans-fung", "--nodes", "774", "-o", p]).unwrap();
    assert!(path.exists());
    let m = json(&["measure", p, "--json"]);
    for key in [
        "area_m2",
        "volume_m3",
        "reduced_volume",
        "diameter_m",
        "thickness_max_m",
        "thickness_centre_m",
        "aspect_ratio",
        "evans_fung_rms_m",
    ] {
        assert!(m[key].as_f64().is_some(), "{key}: {m}");
    }
    assert_eq!(m["biconcave"], true);
    let d = m["diameter_m"].as_f64().unwrap();
    assert!((d - 7.82e-6).abs() < 0.05e-6, "{d}");
    let text = run(&["measure", p, "--profile"]).unwrap();
    assert!(text.contains("biconcave         true"), "{text}");
    assert!(text.contains("r_um thickness_um"), "{text}");

    let sphere = dir.path().join("sphere.ply");
    let s = sphere.to_str().unwrap();
    run(&["mesh", "--nodes", "300", "-o", s]).unwrap();
    let m = json(&["measure", s, "--json"]);
    assert_eq!(m["biconcave"], false);
    assert!((m["reduced_volume"].as_f64().unwrap() - 1.0).abs() < 0.01);
}

#[test]
fn measure_rejects_unreadable_files() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.ply");
    let e = run(&["measure", missing.to_str().unwrap()]).unwrap_err();
    assert!(format!("{e:#}").contains("missing.ply"), "{e:#}");
    let junk = dir.path().join("junk.ply");
    std::fs::write(&junk, b"not a ply file").unwrap();
    assert!(run(&["measure", junk.to_str().unwrap()]).is_err());
}

#[test]
fn failed_write_leaves_no_stats_claiming_success() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("no_such_dir").join("sphere.ply");
    assert!(run(&["mesh", "--nodes", "50", "-o", bad.to_str().unwrap()]).is_err());
    assert!(!bad.exists());
}
