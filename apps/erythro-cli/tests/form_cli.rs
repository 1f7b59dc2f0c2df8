//! `erythro form` and `erythro scene` from the command line: scenes, overrides and the
//! errors a user sees (exit code 2 and a message naming what is wrong).

use std::process::Command;

fn erythro(args: &[&str], dir: &std::path::Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_erythro"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn scene_list_and_show_print_the_builtin_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, _) = erythro(&["scene", "list"], dir.path());
    assert_eq!(code, 0);
    for name in ["paper", "paper-dynamics", "physiological"] {
        assert!(out.contains(name), "{out}");
    }
    let (code, out, _) = erythro(&["scene", "show", "paper"], dir.path());
    assert_eq!(code, 0);
    assert!(
        out.contains("K_B = 1e-11") && out.contains("nodes = 774"),
        "{out}"
    );
    let (code, out, _) = erythro(
        &["scene", "show", "paper", "--set", "model.K_B=2e-11"],
        dir.path(),
    );
    assert_eq!(code, 0);
    assert!(out.contains("K_B = 2e-11"), "{out}");
}

#[test]
fn form_writes_the_outputs_of_a_small_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let (_, text, _) = erythro(&["scene", "show", "paper"], dir.path());
    let text = text.replace("nodes = 774", "nodes = 162");
    std::fs::write(dir.path().join("small.toml"), text).unwrap();
    let (code, out, err) = erythro(
        &[
            "form",
            "--scene",
            "small.toml",
            "--out",
            "res",
            "--method",
            "fire",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("fire") && out.contains("aspect ratio"),
        "{out}"
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("res/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["nodes"], 162);
    assert_eq!(summary["method"], "fire");
}

fn fails_with(args: &[&str], dir: &std::path::Path, needles: &[&str]) {
    let (code, _, err) = erythro(args, dir);
    assert_eq!(code, 2, "{args:?}: exit code {code}, stderr {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}:\n{err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.join("erythro-out").exists(), "{args:?} wrote outputs");
}

#[test]
fn bad_scenes_and_parameters_exit_with_code_2_and_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fails_with(
        &["form", "--scene", "nonexistent"],
        d,
        &["nonexistent", "paper"],
    );
    std::fs::write(d.join("broken.toml"), "name = \"x\"\n[mesh\nkind = 1\n").unwrap();
    fails_with(
        &["form", "--scene", "broken.toml"],
        d,
        &["broken.toml", "line 2"],
    );
    let (_, paper, _) = erythro(&["scene", "show", "paper"], d);
    std::fs::write(
        d.join("unknown.toml"),
        paper.replace("K_S = 1e-6", "K_S = 1e-6\nK_X = 3"),
    )
    .unwrap();
    fails_with(&["form", "--scene", "unknown.toml"], d, &["K_X", "line"]);
    std::fs::write(d.join("missing.toml"), paper.replace("K_B = 1e-11\n", "")).unwrap();
    fails_with(&["form", "--scene", "missing.toml"], d, &["K_B"]);
    fails_with(
        &["form", "--set", "model.K_B=-1e-11"],
        d,
        &["model.K_B", "-0.00000000001"],
    );
    fails_with(&["form", "--set", "model.V0=0"], d, &["model.V0"]);
    fails_with(
        &["form", "--scene", "paper-dynamics", "--set", "method.dt=0"],
        d,
        &["method.dt"],
    );
    fails_with(
        &["form", "--set", "method.name=newton"],
        d,
        &["method.name", "newton"],
    );
    fails_with(&["form", "--set", "model.K_Q=1"], d, &["K_Q"]);
    fails_with(&["form", "--set", "nonsense"], d, &["key=value"]);
}

#[test]
fn an_open_or_missing_input_mesh_exits_with_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // One triangle of a tetrahedron missing: an open surface.
    std::fs::write(
        d.join("open.off"),
        "OFF\n4 3 0\n0 0 0\n1e-6 0 0\n0 1e-6 0\n0 0 1e-6\n3 0 2 1\n3 0 1 3\n3 1 2 3\n",
    )
    .unwrap();
    fails_with(&["form", "--mesh", "open.off"], d, &["open.off", "open"]);
    fails_with(&["form", "--mesh", "absent.ply"], d, &["absent.ply"]);
}

/// `form -q` of `scene` on 162 nodes with these extra overrides.
fn small_scene<'a>(scene: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["form", "-q", "--scene", scene, "--set", "mesh.nodes=162"];
    for e in extra {
        args.extend(["--set", e]);
    }
    args
}

/// [`small_scene`] of the paper scene.
fn small_form<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    small_scene("paper", extra)
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_run_stopped_by_max_steps_exits_3_and_its_summary_says_not_converged() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let dynamics = ["method.dt=4e-3", "stop.max_time=0.2"];
    let dynamics_with_force = [
        "method.dt=4e-3",
        "stop.max_time=0.2",
        "stop.max_force=1e-30",
    ];
    // (scene, overrides, exit code, stopped by, converged)
    let cases: [(&str, &[&str], i32, &str, bool); 4] = [
        ("paper", &["stop.max_steps=5"], 3, "max_steps", false),
        (
            "paper",
            &["stop.relative_force=1e-3"],
            0,
            "force_tolerance",
            true,
        ),
        // Dynamics that reach their model time with no force criterion: the scene's end.
        ("paper-dynamics", &dynamics, 0, "model_time", true),
        // With a force criterion too, reaching the model time first means it was not met.
        (
            "paper-dynamics",
            &dynamics_with_force,
            3,
            "model_time",
            false,
        ),
    ];
    for (scene, extra, expected, stopped_by, converged) in cases {
        let (code, _, err) = erythro(&small_scene(scene, extra), d);
        assert_eq!(code, expected, "{scene} {extra:?}: {err}");
        let s = summary(&d.join("erythro-out"));
        assert_eq!(
            (s["stopped_by"].as_str(), s["converged"].as_bool()),
            (Some(stopped_by), Some(converged)),
            "{scene} {extra:?}"
        );
        if !converged {
            assert!(
                err.contains("not converged") && err.contains(stopped_by),
                "{scene} {extra:?}: {err}"
            );
        }
    }
    // --json still prints the summary, and the exit code still says it.
    let (code, out, _) = erythro(
        &[&small_form(&["stop.max_steps=5"])[..], &["--json"]].concat(),
        d,
    );
    assert_eq!(code, 3);
    assert!(out.contains("\"converged\": false"), "{out}");
}

#[test]
fn what_cannot_converge_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fails_with(
        &[
            "form",
            "--set",
            "model.K_S=0",
            "--set",
            "model.K_B=0",
            "--set",
            "model.K_A=0",
            "--set",
            "model.K_a=0",
            "--set",
            "model.K_V=0",
        ],
        d,
        &["model.K_S", "model.K_V", "every modulus is 0"],
    );
    for r in ["1", "2.5"] {
        fails_with(
            &["form", "--set", &format!("stop.relative_force={r}")],
            d,
            &["stop.relative_force", "must be < 1"],
        );
    }
}

#[test]
fn form_checks_its_output_folder_before_computing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("taken"), "a file").unwrap();
    // A run that would take minutes if it started: the error must come at once.
    let slow = [
        "form",
        "-q",
        "--scene",
        "paper-dynamics",
        "--set",
        "method.dt=1e-5",
    ];
    for (out, words) in [
        (
            "taken",
            &["output folder taken", "is a file, not a folder"][..],
        ),
        (
            "taken/sub",
            &["output folder taken/sub", "cannot be created"][..],
        ),
    ] {
        let start = std::time::Instant::now();
        let (code, stdout, err) = erythro(&[&slow[..], &["--out", out]].concat(), d);
        assert_eq!(code, 2, "{out}: {err}");
        for w in words {
            assert!(err.contains(w), "{out}: {w:?} not in {err}");
        }
        assert!(stdout.is_empty(), "{stdout}");
        assert!(
            start.elapsed().as_secs() < 60,
            "{out}: the run was not refused before it began"
        );
    }
    assert_eq!(std::fs::read_to_string(d.join("taken")).unwrap(), "a file");
    // A mesh given from a previous output folder would be overwritten by cell.ply.
    let (code, _, err) = erythro(&small_form(&["stop.relative_force=1e-2"]), d);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = erythro(
        &[
            "form",
            "-q",
            "--mesh",
            "erythro-out/cell.ply",
            "--set",
            "stop.relative_force=1e-2",
        ],
        d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("cell.ply") && err.contains("refusing to write over an input"),
        "{err}"
    );
}

#[test]
fn a_scene_files_mesh_path_is_relative_to_the_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("scenes")).unwrap();
    let (code, _, err) = erythro(&["mesh", "--nodes", "162", "-o", "scenes/sphere.ply"], d);
    assert_eq!(code, 0, "{err}");
    let (_, paper, _) = erythro(&["scene", "show", "paper"], d);
    let text = paper.replace(
        "kind = \"uniform\"\nnodes = 774\nradius = 3.27e-6",
        "kind = \"file\"\npath = \"sphere.ply\"",
    );
    std::fs::write(d.join("scenes/from_file.toml"), text).unwrap();
    let args = [
        "form",
        "-q",
        "--scene",
        "scenes/from_file.toml",
        "--set",
        "stop.relative_force=1e-2",
    ];
    let (code, _, err) = erythro(&args, d);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary(&d.join("erythro-out"))["nodes"], 162);
    // A path given with --set is relative to the working directory, where it was typed.
    let (code, _, err) = erythro(&[&args[..], &["--set", "mesh.path=sphere.ply"]].concat(), d);
    assert_eq!(code, 2);
    assert!(
        err.contains("sphere.ply") && !err.contains("scenes/sphere.ply"),
        "{err}"
    );
    let (code, _, err) = erythro(
        &[&args[..], &["--set", "mesh.path=scenes/sphere.ply"]].concat(),
        d,
    );
    assert_eq!(code, 0, "{err}");
}
