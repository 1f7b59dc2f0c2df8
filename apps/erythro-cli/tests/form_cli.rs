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
