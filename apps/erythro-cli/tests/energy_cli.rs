//! `erythro energy` against the oracle (`../shared/reference/oracle`) and its error paths.

use std::path::PathBuf;

/// `../shared/reference/oracle`; `None` (skipped, or a failure under CI) when absent.
fn oracle() -> Option<PathBuf> {
    erythro_testkit::require_data(erythro_testkit::shared_path("reference/oracle"))
}

fn run(args: &[&str]) -> anyhow::Result<String> {
    let mut out = Vec::new();
    let mut full = vec!["erythro", "energy"];
    full.extend_from_slice(args);
    erythro_cli::run_from(full, &mut out)?;
    Ok(String::from_utf8(out).unwrap())
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

/// Compares the CLI JSON with an oracle JSON: energies to 1e-10 relative (round-off terms
/// absolutely, against the energy scale of the largest force over 1 um).
fn assert_matches(cli: &serde_json::Value, oracle: &serde_json::Value) {
    let f_max = oracle["max_abs_force"].as_f64().unwrap();
    let scale = f_max * 1e-6;
    for key in ["E_S", "E_B", "E_A", "E_a", "E_V"] {
        let a = cli[key].as_f64().unwrap();
        let b = oracle["energies"][key].as_f64().unwrap();
        let tol = (1e-10 * b.abs()).max(1e-15 * scale);
        assert!((a - b).abs() <= tol, "{key}: {a:e} vs oracle {b:e}");
    }
    for (k, o) in [
        ("E_total", "E_total"),
        ("area_m2", "A"),
        ("volume_m3", "V"),
        ("max_force_n", "max_abs_force"),
    ] {
        let a = cli[k].as_f64().unwrap();
        let b = oracle[o].as_f64().unwrap();
        assert!(
            (a - b).abs() <= 1e-10 * b.abs(),
            "{k}: {a:e} vs oracle {b:e}"
        );
    }
}

#[test]
fn json_matches_the_oracle_sphere_and_perturbed_cases() {
    let Some(dir) = oracle() else {
        return;
    };
    for case in ["fib774", "ico642"] {
        let sphere = dir.join(case).join("sphere.ply");
        let out = run(&[sphere.to_str().unwrap(), "--json"]).unwrap();
        let oracle_json =
            json(&std::fs::read_to_string(dir.join(case).join("sphere.json")).unwrap());
        assert_matches(&json(&out), &oracle_json);

        let perturbed = dir.join(case).join("perturbed.ply");
        let out = run(&[
            perturbed.to_str().unwrap(),
            "--reference",
            sphere.to_str().unwrap(),
            "--json",
        ])
        .unwrap();
        let oracle_json =
            json(&std::fs::read_to_string(dir.join(case).join("perturbed.json")).unwrap());
        assert_matches(&json(&out), &oracle_json);
    }
}

#[test]
fn forces_csv_has_total_and_per_term_columns() {
    let Some(dir) = oracle() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("forces.csv");
    let case = dir.join("fib774");
    let text = run(&[
        case.join("perturbed.ply").to_str().unwrap(),
        "--reference",
        case.join("sphere.ply").to_str().unwrap(),
        "--forces",
        csv.to_str().unwrap(),
    ])
    .unwrap();
    assert!(text.contains("E_total") && text.contains("max |F|"));
    let body = std::fs::read_to_string(&csv).unwrap();
    let mut lines = body.lines();
    assert_eq!(lines.next().unwrap(), "fx,fy,fz,F_S,F_B,F_A,F_a,F_V");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|w| w.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 774);
    let reference = erythro_testkit::read_rows(case.join("perturbed_forces.txt")).unwrap();
    let f_max = reference
        .iter()
        .map(|r| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt())
        .fold(0.0, f64::max);
    for (row, r) in rows.iter().zip(&reference) {
        for c in 0..3 {
            assert!((row[c] - r[c]).abs() <= 1e-9 * f_max);
        }
    }
    let bending = erythro_testkit::read_rows(case.join("perturbed_forces_E_B.txt")).unwrap();
    let first = &bending[0];
    let norm = (first[0] * first[0] + first[1] * first[1] + first[2] * first[2]).sqrt();
    assert!((rows[0][4] - norm).abs() <= 1e-9 * norm);
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "no temporary file is left behind");
}

#[test]
fn set_changes_moduli_and_bad_keys_fail() {
    let Some(dir) = oracle() else {
        return;
    };
    let sphere = dir.join("ico642/sphere.ply");
    let s = sphere.to_str().unwrap();
    let base = json(&run(&[s, "--json"]).unwrap());
    let doubled = json(&run(&[s, "--set", "K_B=2e-11", "K_V=0", "--json"]).unwrap());
    let ratio = doubled["E_B"].as_f64().unwrap() / base["E_B"].as_f64().unwrap();
    assert!((ratio - 2.0).abs() < 1e-12);
    // A term switched off is not in the model, so not in the report.
    assert!(doubled.get("E_V").is_none(), "{doubled}");
    let v0 = json(&run(&[s, "--set", "V0=1.4e-16", "--json"]).unwrap());
    assert!(v0["E_V"].as_f64().unwrap() < base["E_V"].as_f64().unwrap());

    let err = run(&[s, "--set", "K_X=1"]).unwrap_err().to_string();
    assert!(err.contains("unknown key"), "{err}");
    let err = run(&[s, "--set", "K_B=abc"]).unwrap_err().to_string();
    assert!(err.contains("not a number"), "{err}");
    let err = format!("{:#}", run(&[s, "--set", "K_S=-1"]).unwrap_err());
    assert!(err.contains("K_S"), "{err}");
    let err = run(&[s, "--set", "K_B"]).unwrap_err().to_string();
    assert!(err.contains("KEY=VALUE"), "{err}");
}

#[test]
fn missing_mesh_and_mismatched_reference_fail_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("nope.ply");
    let err = format!("{:#}", run(&[missing.to_str().unwrap()]).unwrap_err());
    assert!(err.contains("nope.ply"), "{err}");
    let Some(dir) = oracle() else {
        return;
    };
    let csv = tmp.path().join("f.csv");
    let err = format!(
        "{:#}",
        run(&[
            dir.join("fib774/sphere.ply").to_str().unwrap(),
            "--reference",
            dir.join("ico642/sphere.ply").to_str().unwrap(),
            "--forces",
            csv.to_str().unwrap(),
        ])
        .unwrap_err()
    );
    assert!(err.contains("vertices"), "{err}");
    assert!(!csv.exists(), "no output on failure");
}

#[test]
fn repeat_times_the_evaluation_and_leaves_the_numbers_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let disc = tmp.path().join("disc.ply");
    let args = ["erythro", "mesh", "--evans-fung", "--nodes", "300", "-o"];
    let mut sink = Vec::new();
    erythro_cli::run_from(args.into_iter().chain([disc.to_str().unwrap()]), &mut sink).unwrap();
    let d = disc.to_str().unwrap();

    let once = json(&run(&[d, "--json"]).unwrap());
    assert!(once.get("seconds_per_evaluation").is_none(), "{once}");
    let timed = json(&run(&[d, "--repeat", "5", "--json"]).unwrap());
    let t = timed["seconds_per_evaluation"].as_f64().unwrap();
    assert!(t > 0.0 && t.is_finite(), "seconds_per_evaluation = {t}");
    // Every other number is the same, bit for bit.
    let mut rest = timed.as_object().unwrap().clone();
    rest.remove("seconds_per_evaluation");
    assert_eq!(serde_json::Value::Object(rest), once);
    assert!(once["E_total"].as_f64().unwrap() > 0.0);

    let text = run(&[d, "--repeat", "2"]).unwrap();
    assert!(text.contains("s per evaluation (fastest of 2)"), "{text}");
    let err = run(&[d, "--repeat", "0"]).unwrap_err().to_string();
    assert!(
        err.contains("--repeat 0") && err.contains("N >= 1"),
        "{err}"
    );
}

/// `erythro energy m.off --forces m.off` used to overwrite its own input with CSV: it is
/// refused before any work and the input is unchanged; a mesh in micrometres is refused
/// without `--unit um` and read with it.
#[test]
fn energy_never_writes_over_its_input_and_takes_a_unit() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.off");
    let m = m.to_str().unwrap();
    let mut out = Vec::new();
    erythro_cli::run_from(["erythro", "mesh", "--nodes", "162", "-o", m], &mut out).unwrap();
    let before = std::fs::read(m).unwrap();
    let err = format!("{:#}", run(&[m, "--forces", m]).unwrap_err());
    assert!(err.contains("refusing to write over an input"), "{err}");
    assert_eq!(std::fs::read(m).unwrap(), before, "the input was changed");
    let um = dir.path().join("um.off");
    let um = um.to_str().unwrap();
    erythro_cli::run_from(["erythro", "convert", m, um, "--out-unit", "um"], &mut out).unwrap();
    let err = format!("{:#}", run(&[um]).unwrap_err());
    assert!(err.contains("--unit um"), "{err}");
    let a = json(&run(&[m, "--json"]).unwrap());
    let b = json(&run(&[um, "--unit", "um", "--json"]).unwrap());
    let (ea, eb) = (
        a["E_total"].as_f64().unwrap(),
        b["E_total"].as_f64().unwrap(),
    );
    assert!((ea - eb).abs() <= 1e-6 * ea, "{ea:e} vs {eb:e}");
}
