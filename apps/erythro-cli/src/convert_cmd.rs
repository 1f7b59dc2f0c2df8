//! `erythro convert`: reads a mesh in one format and writes it in another, both chosen by
//! the file extension.

use crate::{RunFailed, check_output};
use anyhow::Context;
use erythro_io::{Encoding, Format, LengthUnit, ReadOptions, WriteOptions};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `erythro convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// The mesh to read: .ply, .stl, .obj, .off or .mphtxt (COMSOL; its `tri` elements).
    pub input: PathBuf,
    /// The file to write: .ply, .stl, .obj, .off, .vtk, .vtu, .dat (Tecplot) or .mphtxt.
    /// Written atomically: on any error no file is left here.
    pub output: PathBuf,
    /// Length unit of the input's coordinates, converted to metres: m, mm or um (COMSOL
    /// writes model units, often um). Without it they are read as metres and a mesh that is
    /// not 100 nm to 1 mm across is refused (a file in micrometres read as metres);
    /// `--unit m` accepts any size on purpose.
    #[arg(long, value_name = "UNIT")]
    pub unit: Option<LengthUnit>,
    /// Length unit of the written coordinates: m, mm or um. Default m (SI).
    #[arg(long, default_value = "m", value_name = "UNIT")]
    pub out_unit: LengthUnit,
    /// COMSOL: import only the `tri` elements of these geometric entity (boundary) indices,
    /// comma-separated, as numbered in the file.
    #[arg(long, value_delimiter = ',', value_name = "I,J,...")]
    pub entities: Option<Vec<i64>>,
    /// COMSOL: import only the boundaries on the outside of the volume mesh (interior
    /// boundaries between domains make the full `tri` set non-manifold).
    #[arg(long)]
    pub exterior: bool,
    /// Accept an open surface (by default the surface must be closed, like a membrane).
    #[arg(long)]
    pub allow_open: bool,
    /// Write PLY and STL as text instead of binary.
    #[arg(long)]
    pub ascii: bool,
    /// Allow the output to be the input file itself (`convert m.off m.off --in-place`),
    /// replaced once it is read; without it that is refused.
    #[arg(long)]
    pub in_place: bool,
}

/// Runs `erythro convert`.
pub fn run(args: ConvertArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    // Check the output before reading, so a typo costs nothing.
    let out_format = Format::from_path(&args.output)?;
    check_output(&args.output, &[&args.input], args.in_place).with_context(|| {
        format!(
            "convert {} {}{}",
            args.input.display(),
            args.output.display(),
            if args.in_place {
                ""
            } else {
                " (--in-place replaces the input on purpose)"
            }
        )
    })?;
    let mut read = ReadOptions::for_cell(args.unit)
        .with_allow_open(args.allow_open)
        .with_exterior(args.exterior);
    read.entities = args.entities.clone();
    let mesh = erythro_io::read_mesh_with(&args.input, &read)?;
    let write = WriteOptions::default()
        .with_unit(args.out_unit)
        .with_encoding(if args.ascii {
            Encoding::Ascii
        } else {
            Encoding::Binary
        });
    erythro_io::write_mesh_with(&args.output, &mesh, &write)
        .context(RunFailed("writing the converted mesh".into()))?;
    writeln!(
        stdout,
        "read {}: {} vertices, {} triangles, {} surface",
        args.input.display(),
        mesh.n_vertices(),
        mesh.n_faces(),
        if mesh.is_closed() { "closed" } else { "open" },
    )
    .context("writing the report")?;
    writeln!(
        stdout,
        "wrote {} ({}, coordinates in {})",
        args.output.display(),
        out_format.name(),
        args.out_unit
    )
    .context("writing the report")?;
    Ok(())
}
