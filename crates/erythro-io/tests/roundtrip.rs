//! Write-then-read round trips for every readable format, and atomic-write behaviour.

mod common;

use erythro_io::{
    Encoding, Format, IoError, LengthUnit, PointData, ReadOptions, WriteOptions, read_mesh,
    read_mesh_with, write_mesh, write_mesh_with,
};
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::Vector3;

fn roundtrip(ext: &str, options: &WriteOptions) -> (TriMesh, TriMesh) {
    let mesh = common::sphere(common::R, 3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("cell.{ext}"));
    write_mesh_with(&path, &mesh, options).unwrap();
    let back = read_mesh(&path).unwrap_or_else(|e| panic!("{ext}: {e}"));
    (mesh, back)
}

#[test]
fn binary_ply_is_bit_exact() {
    let (mesh, back) = roundtrip("ply", &WriteOptions::default());
    assert_eq!(back, mesh);
}

#[test]
fn ascii_ply_is_bit_exact() {
    let (mesh, back) = roundtrip(
        "ply",
        &WriteOptions::default().with_encoding(Encoding::Ascii),
    );
    assert_eq!(back, mesh);
}

#[test]
fn ply_with_point_data_still_reads_back() {
    let mesh = common::sphere(common::R, 2);
    let n = mesh.n_vertices();
    let pd = PointData::default()
        .with_scalar(
            "force_magnitude",
            (0..n).map(|i| i as f64 * 1e-12).collect(),
        )
        .with_vector(
            "force",
            (0..n)
                .map(|i| Vector3::new(i as f64, -1.0, 0.5) * 1e-12)
                .collect(),
        );
    for encoding in [Encoding::Binary, Encoding::Ascii] {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.ply");
        let options = WriteOptions::default()
            .with_encoding(encoding)
            .with_point_data(pd.clone());
        write_mesh_with(&path, &mesh, &options).unwrap();
        let text = std::fs::read(&path).unwrap();
        let header = String::from_utf8_lossy(&text[..400.min(text.len())]).into_owned();
        assert!(
            header.contains("property double force_magnitude"),
            "{header}"
        );
        assert!(header.contains("property double force_z"), "{header}");
        assert_eq!(read_mesh(&path).unwrap(), mesh);
    }
}

#[test]
fn obj_and_off_are_bit_exact() {
    for ext in ["obj", "off"] {
        let (mesh, back) = roundtrip(ext, &WriteOptions::default());
        assert_eq!(back, mesh, "{ext}");
    }
}

#[test]
fn stl_round_trips_within_f32() {
    for encoding in [Encoding::Binary, Encoding::Ascii] {
        let (mesh, back) = roundtrip("stl", &WriteOptions::default().with_encoding(encoding));
        assert_eq!(back.n_vertices(), mesh.n_vertices(), "{encoding:?}");
        assert_eq!(back.n_faces(), mesh.n_faces(), "{encoding:?}");
        // STL lists corners face by face, so welded vertices come in first-use order: match
        // them through the faces, which keep their order and orientation.
        for (fa, fb) in mesh.faces().iter().zip(back.faces()) {
            for (&a, &b) in fa.iter().zip(fb) {
                let (pa, pb) = (mesh.positions()[a as usize], back.positions()[b as usize]);
                for c in 0..3 {
                    assert_eq!(pb[c], f64::from(pa[c] as f32), "{encoding:?}");
                }
            }
        }
    }
}

#[test]
fn comsol_round_trip_is_bit_exact() {
    let (mesh, back) = roundtrip("mphtxt", &WriteOptions::default());
    assert_eq!(back, mesh);
}

#[test]
fn unit_scaling_round_trips_to_rounding() {
    let mesh = common::sphere(common::R, 2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("um.obj");
    write_mesh_with(
        &path,
        &mesh,
        &WriteOptions::default().with_unit(LengthUnit::Micrometre),
    )
    .unwrap();
    let raw = read_mesh(&path).unwrap();
    let radius = raw.positions()[0].coords.norm();
    assert!((radius - 3.27).abs() < 0.01, "written in um: {radius}");
    let back = read_mesh_with(
        &path,
        &ReadOptions::default().with_unit(LengthUnit::Micrometre),
    )
    .unwrap();
    for (a, b) in mesh.positions().iter().zip(back.positions()) {
        assert!((a - b).norm() <= 4.0 * f64::EPSILON * common::R, "{a} {b}");
    }
}

#[test]
fn every_format_writes_and_readable_ones_read() {
    let mesh = common::sphere(common::R, 1);
    let dir = tempfile::tempdir().unwrap();
    for format in Format::ALL {
        let path = dir.path().join(format!("m.{}", format.extension()));
        write_mesh(&path, &mesh).unwrap_or_else(|e| panic!("{format:?}: {e}"));
        assert!(path.exists());
        match read_mesh(&path) {
            Ok(back) => {
                assert!(format.can_read(), "{format:?}");
                assert_eq!(back.n_faces(), mesh.n_faces());
            }
            Err(IoError::WriteOnly { .. }) => assert!(!format.can_read(), "{format:?}"),
            Err(e) => panic!("{format:?}: {e}"),
        }
    }
}

#[test]
fn failed_write_leaves_no_file_and_keeps_an_old_one() {
    let mesh = common::sphere(common::R, 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.vtk");
    let bad =
        WriteOptions::default().with_point_data(PointData::default().with_scalar("s", vec![1.0]));
    let err = write_mesh_with(&path, &mesh, &bad).unwrap_err();
    assert!(
        matches!(err, IoError::PointDataLength { len: 1, .. }),
        "{err}"
    );
    assert!(!path.exists());
    std::fs::write(&path, b"old").unwrap();
    assert!(write_mesh_with(&path, &mesh, &bad).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    // No temporary files are left behind either.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[cfg(unix)]
#[test]
fn written_files_are_not_private() {
    use std::os::unix::fs::PermissionsExt;
    let mesh = common::sphere(common::R, 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ply");
    write_mesh(&path, &mesh).unwrap();
    let mode = std::fs::metadata(&path).unwrap().permissions().mode();
    // The same mode as a file created the ordinary way (0666 less the umask).
    let plain = dir.path().join("plain");
    std::fs::write(&plain, b"x").unwrap();
    let plain_mode = std::fs::metadata(&plain).unwrap().permissions().mode();
    assert_eq!(
        mode & 0o777,
        plain_mode & 0o777,
        "{mode:o} vs {plain_mode:o}"
    );
}

#[test]
fn unknown_extension_is_an_error() {
    let mesh = common::sphere(common::R, 1);
    let dir = tempfile::tempdir().unwrap();
    let err = write_mesh(&dir.path().join("m.xyz"), &mesh).unwrap_err();
    assert!(err.to_string().contains("unsupported format"), "{err}");
    assert!(!dir.path().join("m.xyz").exists());
}

mod exact {
    //! Text formats written with round-trip precision read back bit-exactly for any scale
    //! and any mantissa bits, not only for the test sphere.
    use super::common;
    use erythro_io::{Encoding, WriteOptions, read_mesh, write_mesh_with};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn text_formats_are_bit_exact(exponent in -30i32..30, seed in any::<u64>()) {
            let base = common::sphere(1.0, 1);
            // Per-vertex factors with random low bits, at a random power-of-ten scale.
            let mut state = seed | 1;
            let positions = base
                .positions()
                .iter()
                .map(|p| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    let f = 1.0 + (state >> 11) as f64 / (1u64 << 53) as f64 * 1e-3;
                    p * (f * 10f64.powi(exponent))
                })
                .collect();
            let mesh = base.with_positions(positions).unwrap();
            let dir = tempfile::tempdir().unwrap();
            for ext in ["obj", "off", "ply", "mphtxt"] {
                let path = dir.path().join(format!("m.{ext}"));
                let options = WriteOptions::default().with_encoding(Encoding::Ascii);
                write_mesh_with(&path, &mesh, &options).unwrap();
                prop_assert_eq!(&read_mesh(&path).unwrap(), &mesh, "{}", ext);
            }
        }
    }
}
