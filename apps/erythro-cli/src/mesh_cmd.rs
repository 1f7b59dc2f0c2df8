//! `erythro mesh`: generates a sphere (uniform or geodesic) or an Evans-Fung disc, writes it
//! and prints its statistics.

use crate::{RunFailed, check_output};
use anyhow::Context;
use erythro_mesh::{EvansFung, TriMesh, evans_fung, geodesic, uniform_sphere};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `erythro mesh`.
#[derive(Debug, clap::Args)]
pub struct MeshArgs {
    /// Number of nodes of the near-uniform sphere (or of the sphere mapped onto the
    /// Evans-Fung disc); at least 4. Default 774, the paper's mesh.
    #[arg(long, default_value_t = 774, conflicts_with = "geodesic")]
    pub nodes: usize,
    /// Sphere radius R (m). Default 3.27e-6, the paper's sphere (the equal-area sphere of
    /// the Evans-Fung cell).
    #[arg(long, default_value_t = 3.27e-6, conflicts_with = "evans_fung")]
    pub radius: f64,
    /// An icosahedral geodesic sphere for the Goldberg-Coxeter pair `M,N` (e.g. `9,0`, `5,5`,
    /// `4,6`) instead of the near-uniform sphere: 10 T + 2 nodes with T = M^2 + M N + N^2.
    #[arg(long, value_name = "M,N", value_parser = parse_pair, conflicts_with = "evans_fung")]
    pub geodesic: Option<(u32, u32)>,
    /// The Evans & Fung (1972) biconcave disc (D = 7.82 um) mapped from a near-uniform sphere
    /// of `--nodes` nodes.
    #[arg(long)]
    pub evans_fung: bool,
    /// Where to write the mesh; the format follows the extension (.ply, .stl, .obj, .off,
    /// .vtk, ...). Nothing is written without it.
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Print the statistics as one JSON object (SI units).
    #[arg(long)]
    pub json: bool,
}

fn parse_pair(s: &str) -> Result<(u32, u32), String> {
    let err = || format!("expected two non-negative integers M,N such as 9,0; got {s:?}");
    let (m, n) = s.split_once(',').ok_or_else(err)?;
    let m: u32 = m.trim().parse().map_err(|_| err())?;
    let n: u32 = n.trim().parse().map_err(|_| err())?;
    if m == 0 && n == 0 {
        return Err("M and N cannot both be 0".into());
    }
    Ok((m, n))
}

/// Statistics of a mesh, as printed by `erythro mesh`. Lengths in m, area in m^2, volume in
/// m^3, angles in degrees.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MeshStats {
    /// Number of nodes.
    pub nodes: usize,
    /// Number of triangles.
    pub faces: usize,
    /// Number of unique edges.
    pub edges: usize,
    /// Shortest edge (m).
    pub edge_min_m: f64,
    /// Mean edge (m).
    pub edge_mean_m: f64,
    /// Longest edge (m).
    pub edge_max_m: f64,
    /// Smallest triangle angle (degrees).
    pub angle_min_deg: f64,
    /// Largest triangle angle (degrees).
    pub angle_max_deg: f64,
    /// Surface area (m^2).
    pub area_m2: f64,
    /// Enclosed volume (m^3).
    pub volume_m3: f64,
}

impl MeshStats {
    /// The statistics of `mesh`.
    pub fn of(mesh: &TriMesh) -> Self {
        let e = mesh.edge_lengths();
        let (angle_min_deg, angle_max_deg) = mesh.angle_range_deg();
        Self {
            nodes: mesh.n_vertices(),
            faces: mesh.n_faces(),
            edges: e.len(),
            edge_min_m: e.iter().copied().fold(f64::INFINITY, f64::min),
            edge_mean_m: e.iter().sum::<f64>() / e.len() as f64,
            edge_max_m: e.iter().copied().fold(0.0, f64::max),
            angle_min_deg,
            angle_max_deg,
            area_m2: mesh.area(),
            volume_m3: mesh.volume(),
        }
    }
}

/// Runs `erythro mesh`.
pub fn run(args: MeshArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    if let Some(path) = &args.output {
        erythro_io::Format::from_path(path)?;
        check_output(path, &[], false)?;
    }
    let (mesh, what) = if let Some((m, n)) = args.geodesic {
        let mesh = geodesic(m, n, args.radius)
            .with_context(|| format!("cannot make the geodesic sphere ({m}, {n})"))?;
        (
            mesh,
            format!("geodesic sphere ({m}, {n}), R = {:e} m", args.radius),
        )
    } else if args.evans_fung {
        let mesh = evans_fung(args.nodes, &EvansFung::evans_fung_1972())
            .with_context(|| format!("cannot make the Evans-Fung disc of {} nodes", args.nodes))?;
        (mesh, "Evans-Fung (1972) biconcave disc".to_string())
    } else {
        let mesh = uniform_sphere(args.nodes, args.radius).with_context(|| {
            format!(
                "cannot make a sphere of {} nodes and radius {:e} m",
                args.nodes, args.radius
            )
        })?;
        (
            mesh,
            format!("near-uniform sphere, R = {:e} m", args.radius),
        )
    };
    if let Some(path) = &args.output {
        erythro_io::write_mesh(path, &mesh)
            .with_context(|| RunFailed(format!("cannot write the mesh to {}", path.display())))?;
    }
    let s = MeshStats::of(&mesh);
    if args.json {
        serde_json::to_writer(&mut *stdout, &s)?;
        writeln!(stdout)?;
    } else {
        writeln!(stdout, "{what}")?;
        writeln!(stdout, "nodes        {}", s.nodes)?;
        writeln!(stdout, "faces        {}", s.faces)?;
        writeln!(stdout, "edges        {}", s.edges)?;
        writeln!(
            stdout,
            "edge length  min {:.4e} m  mean {:.4e} m  max {:.4e} m  (max/min {:.3})",
            s.edge_min_m,
            s.edge_mean_m,
            s.edge_max_m,
            s.edge_max_m / s.edge_min_m
        )?;
        writeln!(
            stdout,
            "angles       {:.2} .. {:.2} deg",
            s.angle_min_deg, s.angle_max_deg
        )?;
        writeln!(stdout, "area         {:.6e} m^2", s.area_m2)?;
        writeln!(stdout, "volume       {:.6e} m^3", s.volume_m3)?;
        if let Some(path) = &args.output {
            writeln!(stdout, "wrote        {}", path.display())?;
        }
    }
    Ok(())
}
