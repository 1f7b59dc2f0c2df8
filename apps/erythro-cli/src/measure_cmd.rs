//! `erythro measure`: the shape numbers of a mesh file (area, volume, diameter, thicknesses,
//! biconcavity, distance to Evans-Fung).

use anyhow::Context;
use erythro_io::{LengthUnit, ReadOptions};
use erythro_mesh::{Shape, measure};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `erythro measure`.
#[derive(Debug, clap::Args)]
pub struct MeasureArgs {
    /// The mesh file (format by extension: .ply, .stl, .obj, .off or COMSOL .mphtxt).
    pub mesh: PathBuf,
    /// Length unit of the file's coordinates: m, mm or um. Without it they are read as
    /// metres and a mesh that is not 100 nm to 1 mm across is refused (a file in
    /// micrometres read as metres); `--unit m` accepts any size on purpose.
    #[arg(long, value_name = "UNIT")]
    pub unit: Option<LengthUnit>,
    /// Print the numbers as one JSON object (SI units).
    #[arg(long)]
    pub json: bool,
    /// Also print the axisymmetric thickness profile (radius, thickness, upper and lower
    /// sheet, m).
    #[arg(long)]
    pub profile: bool,
}

/// The numbers of `erythro measure --json`, SI units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MeasureReport {
    /// Surface area (m^2).
    pub area_m2: f64,
    /// Enclosed volume (m^3).
    pub volume_m3: f64,
    /// V / ((4/3) pi (A / 4 pi)^(3/2)).
    pub reduced_volume: f64,
    /// Largest extent across the short axis (m).
    pub diameter_m: f64,
    /// Largest thickness (m).
    pub thickness_max_m: f64,
    /// Radius where the thickness is largest (m).
    pub thickness_max_radius_m: f64,
    /// Thickness along the short axis through the centroid (m).
    pub thickness_centre_m: f64,
    /// thickness_max / diameter.
    pub aspect_ratio: f64,
    /// Both sheets dip toward the centre.
    pub biconcave: bool,
    /// RMS half-thickness distance to the Evans-Fung 1972 profile (m).
    pub evans_fung_rms_m: f64,
    /// The thickness profile, when asked for: rows `[r, T, upper, lower]` (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<Vec<[f64; 4]>>,
}

impl MeasureReport {
    /// The report of a measured shape, with its profile or not.
    pub fn new(s: &Shape, with_profile: bool) -> Self {
        let p = &s.profile;
        Self {
            area_m2: s.area,
            volume_m3: s.volume,
            reduced_volume: s.reduced_volume,
            diameter_m: s.diameter,
            thickness_max_m: s.thickness_max,
            thickness_max_radius_m: s.thickness_max_radius,
            thickness_centre_m: s.thickness_centre,
            aspect_ratio: s.aspect_ratio,
            biconcave: s.biconcave,
            evans_fung_rms_m: s.evans_fung_rms,
            profile: with_profile.then(|| {
                (0..p.radius.len())
                    .map(|k| [p.radius[k], p.thickness[k], p.upper[k], p.lower[k]])
                    .collect()
            }),
        }
    }
}

/// Runs `erythro measure`.
pub fn run(args: MeasureArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    // The reader's errors name the file.
    let mesh = erythro_io::read_mesh_with(&args.mesh, &ReadOptions::for_cell(args.unit))?;
    let shape =
        measure(&mesh).with_context(|| format!("cannot measure {}", args.mesh.display()))?;
    let r = MeasureReport::new(&shape, args.profile);
    if args.json {
        serde_json::to_writer(&mut *stdout, &r)?;
        writeln!(stdout)?;
        return Ok(());
    }
    let um = 1e6;
    writeln!(
        stdout,
        "{}: {} nodes, {} faces",
        args.mesh.display(),
        mesh.n_vertices(),
        mesh.n_faces()
    )?;
    writeln!(stdout, "area              {:.4} um^2", r.area_m2 * um * um)?;
    writeln!(
        stdout,
        "volume            {:.4} um^3",
        r.volume_m3 * um.powi(3)
    )?;
    writeln!(stdout, "reduced volume    {:.4}", r.reduced_volume)?;
    writeln!(stdout, "diameter          {:.4} um", r.diameter_m * um)?;
    writeln!(
        stdout,
        "thickness max     {:.4} um at r = {:.4} um",
        r.thickness_max_m * um,
        r.thickness_max_radius_m * um
    )?;
    writeln!(
        stdout,
        "thickness centre  {:.4} um",
        r.thickness_centre_m * um
    )?;
    writeln!(stdout, "aspect ratio      {:.4}", r.aspect_ratio)?;
    writeln!(stdout, "biconcave         {}", r.biconcave)?;
    writeln!(
        stdout,
        "Evans-Fung RMS    {:.4} um",
        r.evans_fung_rms_m * um
    )?;
    if let Some(rows) = &r.profile {
        writeln!(stdout, "r_um thickness_um upper_um lower_um")?;
        for row in rows {
            writeln!(
                stdout,
                "{:.4} {:.4} {:.4} {:.4}",
                row[0] * um,
                row[1] * um,
                row[2] * um,
                row[3] * um
            )?;
        }
    }
    Ok(())
}
