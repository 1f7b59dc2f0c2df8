//! COMSOL text mesh (`.mphtxt`) through [`erythro_mesh::comsol`]: surface import of the
//! `tri` elements, and a Mesh version 4 writer with round-trip precision.

use crate::text::utf8;
use crate::{IoError, ReadOptions, Surface};
use erythro_mesh::TriMesh;
use erythro_mesh::comsol::{self, ComsolError, SurfaceOptions};
use std::io::Write;
use std::path::Path;

pub(crate) fn write(w: &mut dyn Write, s: &Surface) -> std::io::Result<()> {
    comsol::write_triangles(w, s.positions, s.faces)
}

pub(crate) fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<TriMesh, IoError> {
    let text = utf8(path, bytes)?;
    let wrap = |error: ComsolError| IoError::Comsol {
        path: path.to_owned(),
        error,
    };
    let file = comsol::parse(text).map_err(wrap)?;
    if file.meshes.is_empty() {
        return Err(wrap(ComsolError::NoMesh {
            line: text.lines().count(),
        }));
    }
    let mut entities = options.entities.clone();
    if options.exterior {
        let mesh = &file.meshes[0];
        let exterior = mesh.exterior_tri_entities().ok_or_else(|| {
            wrap(ComsolError::Unsupported {
                line: mesh.line,
                what: "finding the exterior boundaries of a mesh without tet elements (or with other volume elements)".into(),
            })
        })?;
        entities = Some(match entities {
            Some(wanted) => wanted
                .into_iter()
                .filter(|e| exterior.contains(e))
                .collect(),
            None => exterior,
        });
    }
    let surface = SurfaceOptions {
        unit: options.unit,
        entities,
        mesh: options.mesh.clone(),
    };
    file.surface(&surface).map_err(wrap)
}
