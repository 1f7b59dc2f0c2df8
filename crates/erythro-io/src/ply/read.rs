//! The PLY reader: header, then ASCII or binary (little- or big-endian) elements.
//!
//! Written here rather than taken from ply-rs so that every error names the file, the line
//! (ASCII; the header's lines too) or the byte offset (binary), the element and its index,
//! in words: ply-rs's messages carry its parser's Debug output.

use crate::text::error;
use crate::{IoError, RawMesh};
use erythro_mesh::nalgebra::Point3;
use std::path::Path;

/// A scalar type of the PLY header, by either of its names (`uchar` or `uint8`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn name(self) -> &'static str {
        match self {
            Self::I8 => "char",
            Self::U8 => "uchar",
            Self::I16 => "short",
            Self::U16 => "ushort",
            Self::I32 => "int",
            Self::U32 => "uint",
            Self::F32 => "float",
            Self::F64 => "double",
        }
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }

    /// The inclusive range of an integer type.
    fn range(self) -> (i64, i64) {
        match self {
            Self::I8 => (i8::MIN.into(), i8::MAX.into()),
            Self::U8 => (0, u8::MAX.into()),
            Self::I16 => (i16::MIN.into(), i16::MAX.into()),
            Self::U16 => (0, u16::MAX.into()),
            Self::I32 => (i32::MIN.into(), i32::MAX.into()),
            Self::U32 => (0, u32::MAX.into()),
            Self::F32 | Self::F64 => (i64::MIN, i64::MAX),
        }
    }

    /// A value written as text; `None` when it is not one of this type.
    fn parse_text(self, token: &str) -> Option<f64> {
        match self {
            // A float property reads as the f32 it names, then widens exactly.
            Self::F32 => token.parse::<f32>().ok().map(f64::from),
            Self::F64 => token.parse::<f64>().ok(),
            _ => {
                let (lo, hi) = self.range();
                let v: i64 = token.parse().ok()?;
                (lo..=hi).contains(&v).then_some(v as f64)
            }
        }
    }

    /// A value stored in binary; `bytes` holds exactly [`Scalar::size`] bytes.
    fn decode(self, bytes: &[u8], big_endian: bool) -> f64 {
        macro_rules! decode {
            ($t:ty) => {{
                let mut b = [0u8; std::mem::size_of::<$t>()];
                b.copy_from_slice(bytes);
                let v = if big_endian {
                    <$t>::from_be_bytes(b)
                } else {
                    <$t>::from_le_bytes(b)
                };
                f64::from(v)
            }};
        }
        match self {
            Self::I8 => decode!(i8),
            Self::U8 => decode!(u8),
            Self::I16 => decode!(i16),
            Self::U16 => decode!(u16),
            Self::I32 => decode!(i32),
            Self::U32 => decode!(u32),
            Self::F32 => decode!(f32),
            Self::F64 => decode!(f64),
        }
    }

    /// What a value of this type is, for messages.
    fn describe(self) -> String {
        if self.is_integer() {
            let (lo, hi) = self.range();
            format!("an integer of type {} ({lo} to {hi})", self.name())
        } else {
            format!("a number of type {}", self.name())
        }
    }
}

/// A property of an element: one scalar, or a list with its count's and items' types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct PropertyDef {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct ElementDef {
    name: String,
    count: usize,
    properties: Vec<PropertyDef>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

struct Header {
    encoding: Encoding,
    elements: Vec<ElementDef>,
    /// Byte offset of the first byte after `end_header`'s line.
    body: usize,
    /// 1-based line of the first line after the header.
    body_line: usize,
}

/// One property's value in one element.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Scalar(f64),
    List(Vec<f64>),
}

/// A header line shortened for a message.
fn shown(line: &[u8]) -> String {
    let text = String::from_utf8_lossy(line);
    let text = text.trim_end();
    let mut short: String = text.chars().take(60).collect();
    if short.len() < text.len() {
        short.push_str("...");
    }
    short
}

fn read_header(path: &Path, bytes: &[u8]) -> Result<Header, IoError> {
    let bad = |line: usize, message: String| error(path, line, format!("malformed PLY: {message}"));
    let mut encoding = None;
    let mut elements: Vec<ElementDef> = Vec::new();
    let mut pos = 0;
    let mut line = 0;
    while pos < bytes.len() {
        line += 1;
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |k| pos + k);
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        if line == 1 {
            if raw.trim_ascii() != b"ply" {
                return Err(bad(
                    1,
                    format!(
                        "not a PLY file: the first line must be \"ply\", found {:?}",
                        shown(raw)
                    ),
                ));
            }
            continue;
        }
        let text = std::str::from_utf8(raw)
            .map_err(|_| bad(line, format!("header line {:?} is not text", shown(raw))))?;
        let tokens: Vec<&str> = text.split_whitespace().collect();
        match tokens.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", name, version] => {
                if encoding.is_some() {
                    return Err(bad(line, "a second format line".into()));
                }
                encoding = Some(match *name {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::LittleEndian,
                    "binary_big_endian" => Encoding::BigEndian,
                    other => {
                        return Err(bad(
                            line,
                            format!(
                                "unknown format {other:?} (expected ascii, binary_little_endian or binary_big_endian)"
                            ),
                        ));
                    }
                });
                if *version != "1.0" {
                    return Err(bad(
                        line,
                        format!("format version {version:?}; erythro reads PLY 1.0"),
                    ));
                }
            }
            ["element", name, count] => {
                let count = count.parse::<usize>().map_err(|_| {
                    bad(
                        line,
                        format!("the count of element {name:?} is {count:?}, not a whole number"),
                    )
                })?;
                elements.push(ElementDef {
                    name: (*name).to_owned(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", rest @ ..] => {
                let (kind, name) = match rest {
                    ["list", count, item, name] => {
                        let count_type = Scalar::parse(count).ok_or_else(|| {
                            bad(line, format!("unknown type {count:?} of a list's count"))
                        })?;
                        if !count_type.is_integer() {
                            return Err(bad(
                                line,
                                format!(
                                    "the count of list {name:?} has type {count}; a count must be an integer type"
                                ),
                            ));
                        }
                        let item = Scalar::parse(item).ok_or_else(|| {
                            bad(line, format!("unknown type {item:?} of a list's items"))
                        })?;
                        (
                            Kind::List {
                                count: count_type,
                                item,
                            },
                            name,
                        )
                    }
                    [ty, name] => {
                        (
                            Kind::Scalar(Scalar::parse(ty).ok_or_else(|| {
                                bad(line, format!("unknown property type {ty:?}"))
                            })?),
                            name,
                        )
                    }
                    _ => {
                        return Err(bad(
                            line,
                            format!(
                                "{:?} is not a property line (\"property TYPE NAME\" or \"property list COUNT_TYPE ITEM_TYPE NAME\")",
                                shown(raw)
                            ),
                        ));
                    }
                };
                let element = elements.last_mut().ok_or_else(|| {
                    bad(
                        line,
                        format!("property {name:?} comes before any element line"),
                    )
                })?;
                element.properties.push(PropertyDef {
                    name: (*name).to_owned(),
                    kind,
                });
            }
            ["end_header"] => {
                let encoding =
                    encoding.ok_or_else(|| bad(line, "the header has no format line".into()))?;
                return Ok(Header {
                    encoding,
                    elements,
                    body: pos,
                    body_line: line + 1,
                });
            }
            _ => {
                return Err(bad(line, format!("unknown header line {:?}", shown(raw))));
            }
        }
    }
    Err(bad(
        line.max(1),
        "the header has no end_header line (the file ends in the header)".into(),
    ))
}

/// The elements of the body, in header order, each as its properties' values. The
/// callback gets the element's definition, its index and values, and the line (0 for
/// binary) it came from, and keeps what it needs.
fn read_body(
    path: &Path,
    bytes: &[u8],
    header: &Header,
    mut keep: impl FnMut(&ElementDef, usize, &[Value], usize) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let mut values: Vec<Value> = Vec::new();
    match header.encoding {
        Encoding::Ascii => {
            let body = crate::text::utf8(path, &bytes[header.body..]).map_err(|e| match e {
                IoError::Parse { line, message, .. } => {
                    error(path, line + header.body_line - 1, message)
                }
                other => other,
            })?;
            let mut lines = body
                .lines()
                .enumerate()
                .map(|(k, l)| (k + header.body_line, l))
                .filter(|(_, l)| !l.trim().is_empty());
            let last_line = header.body_line + body.lines().count().saturating_sub(1);
            for def in &header.elements {
                for i in 0..def.count {
                    let (line, text) = lines.next().ok_or_else(|| {
                        error(
                            path,
                            last_line,
                            format!(
                                "malformed PLY: the file ends early: {} {i} of the {} the header announces is missing",
                                def.name, def.count
                            ),
                        )
                    })?;
                    ascii_element(path, line, text, def, i, &mut values)?;
                    keep(def, i, &values, line)?;
                }
            }
            if let Some((line, _)) = lines.next() {
                return Err(error(
                    path,
                    line,
                    format!(
                        "malformed PLY: more data than the header announces ({})",
                        announced(header)
                    ),
                ));
            }
        }
        Encoding::LittleEndian | Encoding::BigEndian => {
            let big = header.encoding == Encoding::BigEndian;
            let mut pos = header.body;
            for def in &header.elements {
                for i in 0..def.count {
                    binary_element(path, bytes, &mut pos, big, def, i, &mut values)?;
                    keep(def, i, &values, 0)?;
                }
            }
            let rest = &bytes[pos..];
            if !rest.iter().all(|b| b.is_ascii_whitespace()) {
                return Err(error(
                    path,
                    0,
                    format!(
                        "malformed PLY: {} bytes after the last element (at byte {pos}): more data than the header announces ({})",
                        rest.len(),
                        announced(header)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// `8 vertex, 12 face`: what the header announces.
fn announced(header: &Header) -> String {
    header
        .elements
        .iter()
        .map(|e| format!("{} {}", e.count, e.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses one ASCII element line into `values`.
fn ascii_element(
    path: &Path,
    line: usize,
    text: &str,
    def: &ElementDef,
    index: usize,
    values: &mut Vec<Value>,
) -> Result<(), IoError> {
    let bad = |message: String| {
        error(
            path,
            line,
            format!("malformed PLY: {} {index}: {message}", def.name),
        )
    };
    let tokens: Vec<&str> = text.split_whitespace().collect();
    let mut next = tokens.iter();
    let mut take = |ty: Scalar, what: &str| -> Result<f64, IoError> {
        let token = next.next().ok_or_else(|| {
            bad(format!(
                "the line ends before {what} ({} values on the line)",
                tokens.len()
            ))
        })?;
        ty.parse_text(token)
            .ok_or_else(|| bad(format!("{what} is {token:?}, not {}", ty.describe())))
    };
    values.clear();
    for p in &def.properties {
        values.push(match p.kind {
            Kind::Scalar(ty) => Value::Scalar(take(ty, &format!("property {:?}", p.name))?),
            Kind::List { count, item } => {
                let what = format!("the count of list {:?}", p.name);
                let n = take(count, &what)?;
                if n < 0.0 {
                    return Err(bad(format!("{what} is {n}, a negative count")));
                }
                let mut list = Vec::with_capacity((n as usize).min(tokens.len()));
                for k in 0..n as usize {
                    list.push(take(item, &format!("item {k} of list {:?}", p.name))?);
                }
                Value::List(list)
            }
        });
    }
    let used = tokens.len() - next.len();
    if next.len() > 0 {
        return Err(bad(format!(
            "{} values on the line, but its properties take {used}",
            tokens.len()
        )));
    }
    Ok(())
}

/// Decodes one binary element at `*pos` into `values` and moves `*pos` past it.
fn binary_element(
    path: &Path,
    bytes: &[u8],
    pos: &mut usize,
    big: bool,
    def: &ElementDef,
    index: usize,
    values: &mut Vec<Value>,
) -> Result<(), IoError> {
    let ends_early = |what: &str| {
        error(
            path,
            0,
            format!(
                "malformed PLY: the file ends early (at byte {}) in {} {index} of {}, reading {what}",
                bytes.len(),
                def.name,
                def.count
            ),
        )
    };
    let take = |pos: &mut usize, ty: Scalar, what: &dyn Fn() -> String| {
        let end = *pos + ty.size();
        let b = bytes.get(*pos..end).ok_or_else(|| ends_early(&what()))?;
        *pos = end;
        Ok::<f64, IoError>(ty.decode(b, big))
    };
    values.clear();
    for p in &def.properties {
        values.push(match p.kind {
            Kind::Scalar(ty) => Value::Scalar(take(pos, ty, &|| format!("property {:?}", p.name))?),
            Kind::List { count, item } => {
                let at = *pos;
                let n = take(pos, count, &|| format!("the count of list {:?}", p.name))?;
                if n < 0.0 {
                    return Err(error(
                        path,
                        0,
                        format!(
                            "malformed PLY: {} {index}: the count of list {:?} (byte {at}) is {n}, a negative count",
                            def.name, p.name
                        ),
                    ));
                }
                let n = n as usize;
                // A corrupt count must not allocate more than the file could hold.
                let mut list = Vec::with_capacity(n.min((bytes.len() - *pos) / item.size()));
                for k in 0..n {
                    list.push(take(pos, item, &|| format!("item {k} of list {:?}", p.name))?);
                }
                Value::List(list)
            }
        });
    }
    Ok(())
}

/// Where a mesh's data sits in the elements: the vertex element and its `x`, `y`, `z`
/// properties, the face element and its index list.
struct Layout {
    n_vertices: usize,
    n_faces: usize,
    xyz: [usize; 3],
    list: usize,
}

fn layout(path: &Path, header: &Header) -> Result<Layout, IoError> {
    let find = |name: &str| header.elements.iter().find(|e| e.name == name);
    let vertex = find("vertex")
        .ok_or_else(|| error(path, 0, "PLY has no \"vertex\" element in its header"))?;
    let face =
        find("face").ok_or_else(|| error(path, 0, "PLY has no \"face\" element in its header"))?;
    let prop = |e: &ElementDef, name: &str| e.properties.iter().position(|p| p.name == name);
    let mut xyz = [0usize; 3];
    for (slot, name) in xyz.iter_mut().zip(["x", "y", "z"]) {
        *slot = prop(vertex, name)
            .filter(|&k| matches!(vertex.properties[k].kind, Kind::Scalar(_)))
            .ok_or_else(|| {
                error(
                    path,
                    0,
                    format!("PLY vertex element has no scalar property {name:?}"),
                )
            })?;
    }
    let list = prop(face, "vertex_indices")
        .or_else(|| prop(face, "vertex_index"))
        .ok_or_else(|| {
            error(
                path,
                0,
                "PLY face element has no list property \"vertex_indices\" (or \"vertex_index\")",
            )
        })?;
    match face.properties[list].kind {
        Kind::List { item, .. } if item.is_integer() => {}
        Kind::List { item, .. } => {
            return Err(error(
                path,
                0,
                format!(
                    "PLY face vertex indices are a list of {}; indices must be an integer type",
                    item.name()
                ),
            ));
        }
        Kind::Scalar(_) => {
            return Err(error(
                path,
                0,
                "PLY face property \"vertex_indices\" is a scalar; it must be a list",
            ));
        }
    }
    Ok(Layout {
        n_vertices: vertex.count,
        n_faces: face.count,
        xyz,
        list,
    })
}

pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<RawMesh, IoError> {
    let header = read_header(path, bytes)?;
    // A malformed body is reported before a header that lacks the mesh's elements: the
    // body's errors name the line.
    let layout = layout(path, &header);
    let (n_vertices, n_faces) = layout.as_ref().map_or((0, 0), |l| {
        (l.n_vertices.min(bytes.len()), l.n_faces.min(bytes.len()))
    });
    let mut positions = Vec::with_capacity(n_vertices);
    let mut faces = Vec::with_capacity(n_faces);
    read_body(path, bytes, &header, |def, i, values, line| {
        let Ok(layout) = &layout else {
            return Ok(());
        };
        let scalar = |k: usize| match values[k] {
            Value::Scalar(v) => v,
            Value::List(_) => f64::NAN, // not reached: the layout has scalars there
        };
        if def.name == "vertex" {
            let [x, y, z] = layout.xyz.map(scalar);
            positions.push(Point3::new(x, y, z));
        } else if def.name == "face" {
            let Value::List(l) = &values[layout.list] else {
                return Ok(()); // not reached: the layout has a list there
            };
            faces.push(triangle(path, line, i, l, layout.n_vertices)?);
        }
        Ok(())
    })?;
    layout?;
    Ok((positions, faces))
}

/// Face `i`'s vertex list as a triangle of valid vertex indices.
fn triangle(
    path: &Path,
    line: usize,
    i: usize,
    list: &[f64],
    n_vertices: usize,
) -> Result<[u32; 3], IoError> {
    let tri: [f64; 3] = list.try_into().map_err(|_| {
        error(
            path,
            line,
            format!(
                "PLY face {i} has {} vertices; only triangles are supported",
                list.len()
            ),
        )
    })?;
    let mut out = [0u32; 3];
    for (o, &t) in out.iter_mut().zip(&tri) {
        if t < 0.0 || t >= n_vertices as f64 {
            return Err(error(
                path,
                line,
                format!(
                    "PLY face {i} refers to vertex {t}, but there are {n_vertices} vertices (numbered from 0)"
                ),
            ));
        }
        *o = t as u32;
    }
    Ok(out)
}
