//! `--backend`: `erythro energy` and `erythro form` give the same numbers on the reference
//! terms and on the fused kernel.

use std::path::Path;

fn run(args: &[&str]) -> String {
    let mut out = Vec::new();
    let mut full = vec!["erythro"];
    full.extend_from_slice(args);
    erythro_cli::run_from(full, &mut out).unwrap_or_else(|e| panic!("{args:?}: {e:#}"));
    String::from_utf8(out).unwrap()
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

/// Per-node force rows (fx, fy, fz, then each term's |F|) of a `--forces` CSV.
fn forces(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Generated meshes of several kinds, one of them moved off its reference (a perturbed copy
/// read with `--reference`), so that every term is away from its minimum.
#[test]
fn energy_agrees_to_1e_11_on_every_backend() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    run(&["mesh", "--nodes", "774", "-o", &d("uniform.ply")]);
    run(&["mesh", "--geodesic", "5,3", "-o", &d("geodesic.off")]);
    run(&[
        "mesh",
        "--evans-fung",
        "--nodes",
        "500",
        "-o",
        &d("disc.obj"),
    ]);
    let mesh = erythro_io::read_mesh(Path::new(&d("uniform.ply"))).unwrap();
    let x = erythro_testkit::perturbed(&mesh, 0.02e-6, 3);
    erythro_io::write_mesh(Path::new(&d("moved.ply")), &mesh.with_positions(x).unwrap()).unwrap();
    let cases: [&[&str]; 4] = [
        &["uniform.ply"],
        &["geodesic.off"],
        &["disc.obj"],
        &["moved.ply", "--reference", "uniform.ply"],
    ];
    for case in cases {
        let mut args = vec!["energy".to_owned(), d(case[0])];
        args.extend(case[1..].iter().map(|a| {
            if a.ends_with(".ply") {
                d(a)
            } else {
                a.to_string()
            }
        }));
        let mut out = Vec::new();
        for backend in ["reference", "fused", "auto"] {
            let csv = d(&format!("forces_{backend}.csv"));
            let mut a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
            a.extend(["--backend", backend, "--json", "--forces", &csv]);
            let report = json(&run(&a));
            assert_eq!(report["backend"], backend);
            out.push((report, forces(Path::new(&csv))));
        }
        let (reference, (header, fr)) = &out[0];
        for (report, (h, f)) in &out[1..] {
            for key in ["E_S", "E_B", "E_A", "E_a", "E_V", "E_total"] {
                let (a, b) = (
                    reference[key].as_f64().unwrap(),
                    report[key].as_f64().unwrap(),
                );
                // A term at its minimum is round-off: compare it on the scale of the total.
                let scale = a.abs().max(1e-9 * reference["E_total"].as_f64().unwrap());
                assert!(
                    (a - b).abs() <= 1e-11 * scale,
                    "{case:?} {key}: {a:e} vs {b:e}"
                );
            }
            assert_eq!(header, h);
            let max = fr
                .iter()
                .flat_map(|r| r[..3].iter())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            for (ra, rb) in fr.iter().zip(f) {
                for (a, b) in ra.iter().zip(rb) {
                    assert!(
                        (a - b).abs() <= 1e-11 * max,
                        "{case:?}: force {a:e} vs {b:e}"
                    );
                }
            }
        }
    }
}

/// `erythro form --backend reference` relaxes to the same cell as the fused kernel, and
/// `summary.json` says which backend ran; a bad name is refused with the choices.
#[test]
fn form_runs_on_the_reference_backend() {
    let dir = tempfile::tempdir().unwrap();
    let mut shapes = Vec::new();
    for backend in ["reference", "fused"] {
        let out = dir.path().join(backend);
        let s = run(&[
            "form",
            "--set",
            "mesh.nodes=162",
            "--backend",
            backend,
            "--quiet",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ]);
        let s = json(&s);
        assert_eq!(s["backend"], backend);
        assert_eq!(s["stopped_by"], "force_tolerance");
        shapes.push([
            s["diameter_m"].as_f64().unwrap(),
            s["thickness_max_m"].as_f64().unwrap(),
        ]);
    }
    for (a, b) in shapes[0].iter().zip(&shapes[1]) {
        assert!((a - b).abs() <= 1e-4 * a, "{a:e} vs {b:e}");
    }
    let mut out = Vec::new();
    let err =
        erythro_cli::run_from(["erythro", "form", "--backend", "fast"], &mut out).unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("model.backend") && msg.contains("reference"),
        "{msg}"
    );
}
