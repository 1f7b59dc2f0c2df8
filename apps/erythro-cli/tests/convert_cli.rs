//! `erythro convert`: conversions between formats, units, COMSOL selections, and that
//! malformed input exits with code 2, names file and line, and leaves no output file.

use std::path::{Path, PathBuf};
use std::process::Command;

fn erythro(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_erythro"))
        .args(args)
        .output()
        .expect("the erythro binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fixture of `../shared/fixtures/comsol`; `None` (skipped, or a failure under CI) when
/// that directory is absent.
fn fixture(name: &str) -> Option<PathBuf> {
    let dir = erythro_testkit::require_data(erythro_testkit::shared_path("fixtures/comsol"))?;
    Some(dir.join(name))
}

/// A unit octahedron in micrometres, as OBJ text.
const OCTA_UM: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn converts_between_formats_with_units() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("octa.obj");
    std::fs::write(&obj, OCTA_UM).unwrap();
    let ply = dir.path().join("octa.ply");
    let (code, out, err) = erythro(&["convert", s(&obj), s(&ply), "--unit", "um"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("6 vertices, 8 triangles, closed"), "{out}");
    let mesh = erythro_io::read_mesh(&ply).unwrap();
    assert_eq!(mesh.positions()[0].x, 1e-6);
    // Every writable format, and back to COMSOL in micrometres.
    for ext in ["stl", "off", "vtk", "vtu", "dat", "mphtxt"] {
        let out_path = dir.path().join(format!("octa.{ext}"));
        let (code, _, err) = erythro(&["convert", s(&ply), s(&out_path), "--ascii"]);
        assert_eq!(code, 0, "{ext}: {err}");
        assert!(out_path.exists());
    }
    let um = dir.path().join("octa_um.mphtxt");
    let (code, _, err) = erythro(&["convert", s(&ply), s(&um), "--out-unit", "um"]);
    assert_eq!(code, 0, "{err}");
    let back = erythro_io::read_mesh_with(
        &um,
        &erythro_io::ReadOptions::default().with_unit(erythro_io::LengthUnit::Micrometre),
    )
    .unwrap();
    assert_eq!(back, mesh);
}

#[test]
fn comsol_volume_mesh_needs_the_exterior() {
    let Some(mesh_1) = fixture("mesh_1.mphtxt") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mesh_1.ply");
    let (code, _, err) = erythro(&["convert", s(&mesh_1), s(&out)]);
    assert_eq!(code, 2);
    assert!(
        err.contains("mesh_1.mphtxt") && err.contains("shared by 4 faces"),
        "{err}"
    );
    assert!(!out.exists());
    // deal.II's files are in model units; as metres they would be 35 m across.
    let (code, stdout, err) =
        erythro(&["convert", s(&mesh_1), s(&out), "--exterior", "--unit", "um"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("521 vertices, 1038 triangles, closed"),
        "{stdout}"
    );
    // Two boundaries of the outside are not a closed surface.
    let (code, stdout, err) = erythro(&["convert", s(&mesh_1), s(&out), "--entities", "12,13"]);
    assert_eq!(code, 2, "{stdout}");
    assert!(err.contains("connected components"), "{err}");
}

#[test]
fn open_comsol_surface_only_with_allow_open() {
    let Some(tri3d) = fixture("dealii_triangles_3d.mphtxt") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("open.vtu");
    let (code, _, err) = erythro(&["convert", s(&tri3d), s(&out)]);
    assert_eq!(code, 2);
    assert!(
        err.contains("the surface is open: 244 boundary edges"),
        "{err}"
    );
    assert!(!out.exists());
    let (code, stdout, err) = erythro(&[
        "convert",
        s(&tri3d),
        s(&out),
        "--allow-open",
        "--unit",
        "um",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("8277 vertices, 16308 triangles, open"),
        "{stdout}"
    );
}

#[test]
fn malformed_input_exits_2_names_file_and_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, String, &str); 6] = [
        (
            "bad.obj",
            OCTA_UM.replace("v 0 1 0", "v 0 one 0"),
            ":3: expected a coordinate, found \"one\"",
        ),
        (
            "bad.off",
            "OFF\n6 8 0\n1 0 0\n".into(),
            ":3: file ends early",
        ),
        (
            "bad.mphtxt",
            "0 1\n1\n5 mesh1\n1\n3 obj\n0 0 1\n4 Mesh\n4\n3\n4\n0\n0 0 0\n1 0 0\n0 1 0\n0 0 x\n"
                .into(),
            "line 15: token \"x\"",
        ),
        (
            "bad2.mphtxt",
            "0 1\n1\n5 mesh1\n1\n3 obj\n0 0 1\n4 Mesh\n4\n3\n4\n0\n0 0 0\n1 0".into(),
            "line 13: the file ends early",
        ),
        (
            "bad.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\nabc\n".into(),
            "bad.ply:6: malformed PLY",
        ),
        (
            "bad.stl",
            "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n".into(),
            "malformed STL",
        ),
    ];
    for (name, text, expected) in cases {
        let input = dir.path().join(name);
        std::fs::write(&input, text).unwrap();
        let out = dir.path().join("out.ply");
        let (code, _, err) = erythro(&["convert", s(&input), s(&out)]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.starts_with("error: "), "{name}: {err}");
        assert!(err.contains(name), "{name}: {err}");
        assert!(
            err.contains(expected),
            "{name}: expected {expected:?} in {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(!out.exists(), "{name}: an output file was left");
    }
    // Nothing but the inputs in the directory: no temporary files either.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 6);
}

#[test]
fn bad_arguments_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("octa.obj");
    std::fs::write(&obj, OCTA_UM).unwrap();
    let (code, _, err) = erythro(&["convert", s(&obj), "out.xyz"]);
    assert_eq!(code, 2);
    assert!(err.contains("unsupported format"), "{err}");
    let (code, _, err) = erythro(&["convert", s(&obj), "out.ply", "--unit", "inch"]);
    assert_eq!(code, 2);
    assert!(err.contains("inch"), "{err}");
    let (code, _, err) = erythro(&["convert", "missing.obj", "out.ply"]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.obj"), "{err}");
    let (code, _, err) = erythro(&["convert", s(&obj), "out.ply", "--exterior"]);
    assert_eq!(code, 2);
    assert!(err.contains("COMSOL .mphtxt files only"), "{err}");
    let vtk = dir.path().join("octa.vtk");
    let (code, _, err) = erythro(&["convert", s(&obj), s(&vtk), "--unit", "um"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = erythro(&["convert", s(&vtk), s(&dir.path().join("x.ply"))]);
    assert_eq!(code, 2);
    assert!(err.contains("does not read"), "{err}");
    assert!(!dir.path().join("x.ply").exists());
}

#[test]
fn a_mesh_in_micrometres_read_as_metres_is_refused_by_every_command_that_reads_one() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("octa_um.obj");
    std::fs::write(&obj, OCTA_UM).unwrap();
    let ply = dir.path().join("out.ply");
    let out = dir.path().join("res");
    let refused: [Vec<&str>; 3] = [
        vec!["measure", s(&obj)],
        vec!["convert", s(&obj), s(&ply)],
        vec!["form", "--mesh", s(&obj), "--out", s(&out), "-q"],
    ];
    for args in &refused {
        let (code, stdout, err) = erythro(args);
        assert_eq!(code, 2, "{args:?}: {stdout} {err}");
        for w in ["octa_um.obj", "2.000e0 m across", "--unit um"] {
            assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
        }
    }
    assert!(!ply.exists() && !out.exists());
    // --unit um reads it as the cell it is; --unit m accepts 2 m on purpose.
    let (code, stdout, err) = erythro(&["measure", s(&obj), "--unit", "um", "--json"]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        (m["diameter_m"].as_f64().unwrap() - 2e-6).abs() < 1e-9,
        "{m}"
    );
    let (code, _, err) = erythro(&["measure", s(&obj), "--unit", "m"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = erythro(&["convert", s(&obj), s(&ply), "--unit", "um"]);
    assert_eq!(code, 0, "{err}");
    // A scene's mesh.kind = "file" without mesh.unit is checked the same way.
    let scene = dir.path().join("cell.toml");
    let (_, paper, _) = erythro(&["scene", "show", "paper"]);
    let file_mesh = "[mesh]\nkind = \"file\"\npath = \"octa_um.obj\"\n";
    let text = paper.replace(
        "[mesh]\nkind = \"uniform\"\nnodes = 774\nradius = 3.27e-6\n",
        file_mesh,
    );
    assert!(text.contains(file_mesh), "{text}");
    std::fs::write(&scene, text).unwrap();
    let (code, _, err) = erythro(&["form", "--scene", s(&scene), "--out", s(&out), "-q"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("2.000e0 m across") && err.contains("mesh.unit = \"um\""),
        "{err}"
    );
}

#[test]
fn convert_refuses_to_write_over_its_own_input_unless_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let off = dir.path().join("m.off");
    let obj = dir.path().join("m.obj");
    std::fs::write(&obj, OCTA_UM).unwrap();
    let (code, _, err) = erythro(&["convert", s(&obj), s(&off), "--unit", "um"]);
    assert_eq!(code, 0, "{err}");
    let before = std::fs::read(&off).unwrap();
    // The same file under another spelling, and through a hard link, is the input.
    let dotted = dir.path().join(".").join("m.off");
    let linked = dir.path().join("hard.off");
    std::fs::hard_link(&off, &linked).unwrap();
    for target in [&off, &dotted, &linked] {
        let (code, _, err) = erythro(&["convert", s(&off), s(target)]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("refusing to write over an input") && err.contains("--in-place"),
            "{err}"
        );
        assert_eq!(std::fs::read(&off).unwrap(), before);
    }
    let (code, _, err) = erythro(&["convert", s(&off), s(&off), "--in-place", "--ascii"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(erythro_io::read_mesh(&off).unwrap().n_vertices(), 6);
}

#[test]
fn outputs_are_never_written_through_a_link_over_a_read_only_file_or_onto_a_folder() {
    use erythro_cli::check_output;
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("m.obj");
    std::fs::write(&obj, OCTA_UM).unwrap();
    let kept = dir.path().join("kept.ply");
    std::fs::write(&kept, "keep me").unwrap();
    let link = dir.path().join("link.ply");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&kept, &link).unwrap();
    let read_only = dir.path().join("ro.ply");
    std::fs::write(&read_only, "read only").unwrap();
    let mut perms = std::fs::metadata(&read_only).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&read_only, perms).unwrap();
    let folder = dir.path().join("folder.ply");
    std::fs::create_dir(&folder).unwrap();
    let cases: Vec<(&Path, &str)> = vec![
        #[cfg(unix)]
        (&link, "symbolic link"),
        (&read_only, "read-only"),
        (&folder, "is a folder"),
    ];
    for (target, words) in &cases {
        let e = check_output(target, &[], false).unwrap_err().to_string();
        assert!(e.contains(words), "{e}");
        let e = check_output(target, &[&obj], true).unwrap_err().to_string();
        assert!(e.contains(words), "in place: {e}");
        for args in [
            vec!["convert", s(&obj), s(target), "--unit", "um"],
            vec!["mesh", "--nodes", "50", "-o", s(target)],
        ] {
            let (code, stdout, err) = erythro(&args);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert!(err.contains(words) && stdout.is_empty(), "{args:?}: {err}");
        }
    }
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), "keep me");
    assert_eq!(std::fs::read_to_string(&read_only).unwrap(), "read only");
    // A new file, and an existing writable one that is no input, pass.
    check_output(&dir.path().join("new.ply"), &[&obj], false).unwrap();
    check_output(&kept, &[&obj], false).unwrap();
}
