//! Outside readers check erythro's files: every written format is opened with meshio and/or
//! trimesh (Python; `.ci/run` installs them from requirements-dev.txt) and the counts,
//! triangle corners and point data must match what was written.
//!
//! Which reader checks what: PLY (binary, ASCII), STL (binary, ASCII), OBJ and OFF by both
//! meshio and trimesh; VTK, VTU and Tecplot by meshio. COMSOL `.mphtxt` has no outside
//! reader (meshio has none); it is checked by erythro's own reader in `roundtrip.rs`.
//! Without python3 or the packages the test prints that it skips, except on CI (`CI=true`),
//! where it fails so that a broken install cannot pass unnoticed.

mod common;

use erythro_io::{Encoding, PointData, WriteOptions, write_mesh_with};
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::Vector3;
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// The files written, and which outside readers must check each.
const CASES: &[(&str, Encoding, &[&str])] = &[
    ("bin.ply", Encoding::Binary, &["meshio", "trimesh"]),
    ("ascii.ply", Encoding::Ascii, &["meshio", "trimesh"]),
    ("bin.stl", Encoding::Binary, &["meshio", "trimesh"]),
    ("ascii.stl", Encoding::Ascii, &["meshio", "trimesh"]),
    ("mesh.obj", Encoding::Ascii, &["meshio", "trimesh"]),
    ("mesh.off", Encoding::Ascii, &["meshio", "trimesh"]),
    ("mesh.vtk", Encoding::Ascii, &["meshio"]),
    ("mesh.vtu", Encoding::Ascii, &["meshio"]),
    ("mesh.dat", Encoding::Ascii, &["meshio"]),
];

fn skip_or_fail(reason: &str) {
    erythro_testkit::skip_or_fail(format_args!("outside readers: {reason}"));
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

fn expected_corners(mesh: &TriMesh, f32_precision: bool) -> Vec<f64> {
    let mut c = Vec::with_capacity(9 * mesh.n_faces());
    for f in 0..mesh.n_faces() {
        for p in mesh.triangle(f) {
            for x in p.iter() {
                c.push(if f32_precision {
                    f64::from(*x as f32)
                } else {
                    *x
                });
            }
        }
    }
    c
}

#[test]
fn outside_readers_see_what_was_written() {
    let mesh = common::sphere(common::R, 2);
    let n = mesh.n_vertices();
    let magnitude: Vec<f64> = (0..n).map(|i| 1e-12 * (1.0 + i as f64 / 7.0)).collect();
    let force: Vec<Vector3<f64>> = (0..n)
        .map(|i| Vector3::new(i as f64, -0.5, 1.0 / (1.0 + i as f64)) * 1e-12)
        .collect();
    let pd = PointData::default()
        .with_scalar("force_bending", magnitude.clone())
        .with_vector("force", force.clone());

    let dir = tempfile::tempdir().unwrap();
    let mut paths: Vec<PathBuf> = Vec::new();
    for &(name, encoding, _) in CASES {
        let path = dir.path().join(name);
        let options = WriteOptions::default()
            .with_encoding(encoding)
            .with_point_data(pd.clone());
        write_mesh_with(&path, &mesh, &options).unwrap();
        paths.push(path);
    }

    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/outside_reader.py");
    let output = match Command::new("python3").arg(script).args(&paths).output() {
        Ok(o) => o,
        Err(e) => return skip_or_fail(&format!("python3 cannot be run: {e}")),
    };
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: Value = serde_json::from_slice(&output.stdout).expect("the script prints JSON");
    if let Some(reason) = report.get("skip") {
        return skip_or_fail(reason.as_str().unwrap_or("packages missing"));
    }

    let mut checked = Vec::new();
    for (&(name, _, readers), path) in CASES.iter().zip(&paths) {
        let seen = &report[path.to_str().unwrap()];
        let is_stl = name.ends_with(".stl");
        let want = expected_corners(&mesh, is_stl);
        for &reader in readers {
            let r = &seen[reader];
            assert!(
                r.get("error").is_none(),
                "{reader} on {name}: {}",
                r["error"]
            );
            // STL has no shared vertices: readers see 3 per face or weld them back.
            let n_points = r["n_points"].as_u64().unwrap() as usize;
            if is_stl {
                assert!(
                    n_points == n || n_points == 3 * mesh.n_faces(),
                    "{reader} {name}: {n_points}"
                );
            } else {
                assert_eq!(n_points, n, "{reader} on {name}");
            }
            let got = floats(&r["corners"]);
            assert_eq!(got.len(), want.len(), "{reader} on {name}: triangle count");
            // STL holds f32: ASCII STL readers may parse its shortest f32 text as f64, so
            // compare STL coordinates as f32; everything else bit for bit.
            let differs = |i: usize| {
                if is_stl {
                    got[i] as f32 != want[i] as f32
                } else {
                    got[i] != want[i]
                }
            };
            if let Some(i) = (0..got.len()).find(|&i| differs(i)) {
                panic!(
                    "{reader} on {name}: coordinate {i} (triangle {}) is {:e}, written {:e}",
                    i / 9,
                    got[i],
                    want[i]
                );
            }
            if reader == "meshio"
                && !is_stl
                && ["ply", "vtk", "vtu", "dat"]
                    .iter()
                    .any(|e| name.ends_with(e))
            {
                let data = &r["point_data"];
                assert_eq!(
                    floats(&data["force_bending"]),
                    magnitude,
                    "{reader} on {name}"
                );
                let flat: Vec<f64> = force.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
                let got_force = if data.get("force").is_some() {
                    floats(&data["force"])
                } else {
                    // PLY and Tecplot store a vector as three scalar fields.
                    let (x, y, z) = (
                        floats(&data["force_x"]),
                        floats(&data["force_y"]),
                        floats(&data["force_z"]),
                    );
                    (0..n).flat_map(|i| [x[i], y[i], z[i]]).collect()
                };
                assert_eq!(got_force, flat, "{reader} on {name}: force");
            }
            checked.push(format!("{reader}:{name}"));
        }
    }
    println!("checked by outside readers: {}", checked.join(", "));
}
