//! Stanford PLY (`.ply`) through ply-rs: ASCII or binary little-endian, with per-vertex data.
//!
//! Written layout: `element vertex` with `double x, y, z` then one `double` property per
//! point-data scalar and three (`name_x`, `name_y`, `name_z`) per vector; `element face`
//! with `list uchar int vertex_indices`. Reading accepts any scalar type for the
//! coordinates, `vertex_indices` or `vertex_index` lists of any integer type, and ASCII,
//! binary little- or big-endian encodings; faces must be triangles.

use crate::text::error;
use crate::{Encoding, IoError, RawMesh, Surface, WriteOptions};
use erythro_mesh::nalgebra::Point3;
use ply_rs::parser::Parser;
use ply_rs::ply::{
    Addable, DefaultElement, ElementDef, Encoding as PlyEncoding, Ply, Property, PropertyDef,
    PropertyType, ScalarType,
};
use ply_rs::writer::Writer;
use std::io::Write;
use std::path::Path;

pub(crate) fn write(w: &mut dyn Write, s: &Surface, options: &WriteOptions) -> std::io::Result<()> {
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = match options.encoding {
        Encoding::Binary => PlyEncoding::BinaryLittleEndian,
        Encoding::Ascii => PlyEncoding::Ascii,
    };
    ply.header.comments.push("written by erythro".into());
    let pd = &options.point_data;

    let double = || PropertyType::Scalar(ScalarType::Double);
    let mut vertex = ElementDef::new("vertex".into());
    let mut vertex_names: Vec<String> = vec!["x".into(), "y".into(), "z".into()];
    for (name, _) in &pd.scalars {
        vertex_names.push(name.clone());
    }
    for (name, _) in &pd.vectors {
        for c in ["x", "y", "z"] {
            vertex_names.push(format!("{name}_{c}"));
        }
    }
    for name in &vertex_names {
        vertex
            .properties
            .add(PropertyDef::new(name.clone(), double()));
    }
    vertex.count = s.positions.len();
    ply.header.elements.add(vertex);

    let mut face = ElementDef::new("face".into());
    face.properties.add(PropertyDef::new(
        "vertex_indices".into(),
        PropertyType::List(ScalarType::UChar, ScalarType::Int),
    ));
    face.count = s.faces.len();
    ply.header.elements.add(face);

    let vertices: Vec<DefaultElement> = if options.encoding == Encoding::Binary {
        Vec::new()
    } else {
        s.positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut e = DefaultElement::new();
                let mut values = vec![p.x, p.y, p.z];
                values.extend(pd.scalars.iter().map(|(_, v)| v[i]));
                for (_, v) in &pd.vectors {
                    values.extend_from_slice(v[i].as_slice());
                }
                for (name, value) in vertex_names.iter().zip(values) {
                    e.insert(name.clone(), Property::Double(value));
                }
                e
            })
            .collect()
    };
    let faces: Vec<DefaultElement> = s
        .faces
        .iter()
        .map(|f| {
            let mut e = DefaultElement::new();
            // Indices of a validated mesh fit in i32 for any mesh that fits in memory.
            let list = f.iter().map(|&i| i as i32).collect();
            e.insert("vertex_indices".into(), Property::ListInt(list));
            e
        })
        .collect();
    let writer = Writer::new();
    writer.write_header(&mut &mut *w, &ply.header)?;
    match options.encoding {
        Encoding::Ascii => {
            ply.payload.insert("vertex".into(), vertices);
            ply.payload.insert("face".into(), faces);
            writer.write_payload(&mut &mut *w, &ply.payload, &ply.header)?;
        }
        Encoding::Binary => {
            // ply-rs 0.1.3 writes a binary list's length as the element count, so the
            // binary payload (doubles, then uchar 3 + three int32 per face) is written here.
            for (i, p) in s.positions.iter().enumerate() {
                for c in p.iter() {
                    w.write_all(&c.to_le_bytes())?;
                }
                for (_, v) in &pd.scalars {
                    w.write_all(&v[i].to_le_bytes())?;
                }
                for (_, v) in &pd.vectors {
                    for c in v[i].iter() {
                        w.write_all(&c.to_le_bytes())?;
                    }
                }
            }
            for f in s.faces {
                w.write_all(&[3u8])?;
                for &i in f {
                    w.write_all(&(i as i32).to_le_bytes())?;
                }
            }
        }
    }
    Ok(())
}

pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<RawMesh, IoError> {
    let parser = Parser::<DefaultElement>::new();
    let ply = parser.read_ply(&mut &bytes[..]).map_err(|e| {
        let message = e.to_string();
        // ply-rs reports ASCII problems as "Line N: ..." with N the file's 1-based line.
        let line = message
            .strip_prefix("Line ")
            .and_then(|r| r.split(':').next())
            .and_then(|n| n.trim().parse::<usize>().ok())
            .unwrap_or(0);
        error(
            path,
            line,
            format!("malformed PLY: {}", message.replace('\n', " ")),
        )
    })?;
    let vertices = ply
        .payload
        .get("vertex")
        .ok_or_else(|| error(path, 0, "PLY has no \"vertex\" element"))?;
    let mut positions = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        let coord = |name: &str| {
            v.get(name).and_then(scalar).ok_or_else(|| {
                error(
                    path,
                    0,
                    format!("PLY vertex {i} has no numeric property {name:?}"),
                )
            })
        };
        positions.push(Point3::new(coord("x")?, coord("y")?, coord("z")?));
    }
    let faces_in = ply
        .payload
        .get("face")
        .ok_or_else(|| error(path, 0, "PLY has no \"face\" element"))?;
    let mut faces = Vec::with_capacity(faces_in.len());
    for (i, f) in faces_in.iter().enumerate() {
        let list = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .and_then(index_list)
            .ok_or_else(|| {
                error(
                    path,
                    0,
                    format!("PLY face {i} has no integer list \"vertex_indices\""),
                )
            })?;
        let tri: [i64; 3] = list.as_slice().try_into().map_err(|_| {
            error(
                path,
                0,
                format!(
                    "PLY face {i} has {} vertices; only triangles are supported",
                    list.len()
                ),
            )
        })?;
        let mut out = [0u32; 3];
        for (o, &t) in out.iter_mut().zip(&tri) {
            *o = u32::try_from(t)
                .ok()
                .filter(|&t| (t as usize) < positions.len())
                .ok_or_else(|| {
                    error(
                        path,
                        0,
                        format!(
                            "PLY face {i} refers to vertex {t}, but there are {} vertices",
                            positions.len()
                        ),
                    )
                })?;
        }
        faces.push(out);
    }
    Ok((positions, faces))
}

fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(x) => x.into(),
        Property::UChar(x) => x.into(),
        Property::Short(x) => x.into(),
        Property::UShort(x) => x.into(),
        Property::Int(x) => x.into(),
        Property::UInt(x) => x.into(),
        Property::Float(x) => x.into(),
        Property::Double(x) => x,
        _ => return None,
    })
}

fn index_list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListUChar(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListShort(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListUShort(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListInt(v) => v.iter().map(|&x| x.into()).collect(),
        Property::ListUInt(v) => v.iter().map(|&x| x.into()).collect(),
        _ => return None,
    })
}
