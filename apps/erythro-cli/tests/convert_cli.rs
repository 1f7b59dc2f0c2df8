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
    let (code, stdout, err) = erythro(&["convert", s(&mesh_1), s(&out), "--exterior"]);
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
    let (code, stdout, err) = erythro(&["convert", s(&tri3d), s(&out), "--allow-open"]);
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
    let (code, _, err) = erythro(&["convert", s(&obj), s(&vtk)]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = erythro(&["convert", s(&vtk), s(&dir.path().join("x.ply"))]);
    assert_eq!(code, 2);
    assert!(err.contains("does not read"), "{err}");
    assert!(!dir.path().join("x.ply").exists());
}
