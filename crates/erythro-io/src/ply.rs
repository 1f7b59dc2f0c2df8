//! Stanford PLY (`.ply`): ASCII or binary little-endian, with per-vertex data; ply-rs writes
//! the ASCII form, `read` is erythro's own reader (clear errors with line and element).
//!
//! Written layout: `element vertex` with `double x, y, z` then one `double` property per
//! point-data scalar and three (`name_x`, `name_y`, `name_z`) per vector; `element face`
//! with `list uchar int vertex_indices`. Reading accepts any scalar type for the
//! coordinates, `vertex_indices` or `vertex_index` lists of any integer type, and ASCII,
//! binary little- or big-endian encodings; faces must be triangles.

use crate::{Encoding, Surface, WriteOptions};
use ply_rs::ply::{
    Addable, DefaultElement, ElementDef, Encoding as PlyEncoding, Ply, Property, PropertyDef,
    PropertyType, ScalarType,
};
use ply_rs::writer::Writer;
use std::io::Write;

mod read;
pub(crate) use read::read;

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
