//! `erythro params` and the physical scene keys (`model.kappa`, `model.mu`, `model.C0`,
//! `model.bending`): both forms of the membrane, and bad values named by their key.

fn run(args: &[&str]) -> anyhow::Result<String> {
    let mut out = Vec::new();
    let mut full = vec!["erythro"];
    full.extend_from_slice(args);
    erythro_cli::run_from(full, &mut out)?;
    Ok(String::from_utf8(out).unwrap())
}

fn params(set: &[&str]) -> serde_json::Value {
    let mut args = vec!["params", "--json"];
    for s in set {
        args.extend(["--set", s]);
    }
    serde_json::from_str(&run(&args).unwrap()).unwrap()
}

fn f(v: &serde_json::Value, path: &[&str]) -> f64 {
    path.iter().fold(v, |v, k| &v[k]).as_f64().unwrap()
}

/// The paper scene keeps Table 1 and reports its physical equivalents: mu = sqrt(3) K_S / 4
/// and kappa = K_B a / (8 sqrt(3)) for its mean edge a.
#[test]
fn the_paper_scene_reports_its_physical_equivalents() {
    let p = params(&[]);
    assert_eq!(f(&p, &["discrete", "K_B"]), 1e-11);
    assert_eq!(f(&p, &["discrete", "K_S"]), 1e-6);
    let a = f(&p, &["discrete", "mean_edge_m"]);
    let kappa = 1e-11 * a / (8.0 * 3f64.sqrt());
    assert!((f(&p, &["physical", "kappa_j"]) / kappa - 1.0).abs() < 1e-12);
    assert!((f(&p, &["physical", "mu_n_per_m"]) / (3f64.sqrt() * 1e-6 / 4.0) - 1.0).abs() < 1e-12);
    assert_eq!(p["bending"], "paper");
}

/// With kappa and mu given, the discrete constants follow the mesh: K_B grows as 1 / a when
/// the same scene is refined (`--set mesh.nodes=N`), K_S does not change.
#[test]
fn physical_moduli_give_mesh_dependent_constants() {
    let set = |n: &str| {
        params(&[
            &format!("mesh.nodes={n}"),
            "model.kappa=2e-19",
            "model.mu=5.3e-6",
        ])
    };
    let (coarse, fine) = (set("642"), set("2562"));
    for p in [&coarse, &fine] {
        assert_eq!(f(p, &["physical", "kappa_j"]), 2e-19);
        assert!((f(p, &["physical", "mu_n_per_m"]) / 5.3e-6 - 1.0).abs() < 1e-12);
        assert!((f(p, &["discrete", "K_S"]) - 4.0 * 5.3e-6 / 3f64.sqrt()).abs() < 1e-18);
    }
    let ratio = f(&fine, &["discrete", "K_B"]) / f(&coarse, &["discrete", "K_B"]);
    let edges = f(&coarse, &["discrete", "mean_edge_m"]) / f(&fine, &["discrete", "mean_edge_m"]);
    assert!((ratio / edges - 1.0).abs() < 1e-12, "{ratio} vs {edges}");
    assert!(edges > 1.9 && edges < 2.1, "{edges}");
}

/// Helfrich bending: the model has E_H instead of E_B, and a run reports kappa, the reduced
/// bending energy and the shape class.
#[test]
fn helfrich_bending_runs_and_reports() {
    let p = params(&[
        "model.bending=helfrich",
        "model.kappa=2e-19",
        "model.C0=1e5",
    ]);
    assert_eq!(f(&p, &["discrete", "K_B"]), 0.0);
    assert_eq!(f(&p, &["physical", "c0_per_m"]), 1e5);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("h");
    let s = run(&[
        "form",
        "--quiet",
        "--json",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "mesh.nodes=162",
        "--set",
        "model.bending=helfrich",
        "--set",
        "model.kappa=2e-19",
    ])
    .unwrap();
    let s: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert!(
        s.get("E_B").is_none() && s["E_H"].as_f64().unwrap() > 0.0,
        "{s}"
    );
    assert_eq!(s["kappa_j"], 2e-19);
    let e = s["reduced_bending_energy"].as_f64().unwrap();
    let expected = s["E_H"].as_f64().unwrap() / (8.0 * std::f64::consts::PI * 2e-19);
    assert!((e / expected - 1.0).abs() < 1e-12 && e > 1.0, "{e}");
    let class = s["shape_class"].as_str().unwrap();
    assert!(["discocyte", "oblate", "prolate", "stomatocyte", "other"].contains(&class));
    assert!(s["min_angle_deg"].as_f64().unwrap() > 10.0);
}

/// kappa <= 0, mu < 0, C0 without Helfrich bending, Helfrich without kappa and an unknown
/// bending model are errors that name the key.
#[test]
fn bad_physical_values_name_their_key() {
    for (set, key) in [
        ("model.kappa=0", "model.kappa"),
        ("model.kappa=-2e-19", "model.kappa"),
        ("model.mu=-1e-6", "model.mu"),
        ("model.C0=1e5", "model.C0"),
        ("model.bending=helfrich", "model.kappa"),
        ("model.bending=wlc", "model.bending"),
    ] {
        let err = format!("{:#}", run(&["params", "--set", set]).unwrap_err());
        assert!(err.contains(key), "{set}: {err}");
    }
}
