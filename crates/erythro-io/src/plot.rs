//! PNG plots fit for a paper: energy and force histories and the cross-section of the cell.
//!
//! Text is drawn with the embedded DejaVu Sans font, so plots look the same on every
//! machine and need no system fonts. Files are written atomically.

use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Why a plot could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing to plot: every series is empty or has no finite (and, on a log axis,
    /// positive) value.
    #[error("{path}: nothing to plot ({what})")]
    Empty {
        /// The file that was to be written.
        path: PathBuf,
        /// Which data were missing.
        what: String,
    },
    /// The drawing backend or the file system failed.
    #[error("{path}: {message}")]
    Draw {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

/// One curve of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// The points `(x, y)` in the plot's units.
    pub points: Vec<(f64, f64)>,
    /// Draw markers instead of a line.
    pub markers: bool,
}

impl Series {
    /// A line through `points`.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            markers: false,
        }
    }

    /// Markers at `points`.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            markers: true,
        }
    }
}

/// A 2-D plot of one or more series.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Title above the plot.
    pub title: String,
    /// x-axis label, with its unit, e.g. `time t (s)`.
    pub x_label: String,
    /// y-axis label, with its unit.
    pub y_label: String,
    /// Logarithmic y axis (non-positive values are left out).
    pub log_y: bool,
    /// Equal scale on both axes (for shapes).
    pub equal_aspect: bool,
    /// The curves.
    pub series: Vec<Series>,
}

/// Image size of every plot (pixels).
pub const PLOT_SIZE: (u32, u32) = (1000, 650);

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // Registration only fails on malformed font bytes, which the dejavu crate does not ship.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 0, 0),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draws `plot` and writes it to `path` as PNG, atomically (a temporary file in the same
/// folder, then a rename).
pub fn write_png(path: &Path, plot: &Plot) -> Result<(), PlotError> {
    register_font();
    let keep = |y: f64| y.is_finite() && (!plot.log_y || y > 0.0);
    let pts: Vec<(f64, f64)> = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|&(x, y)| x.is_finite() && keep(y))
        .collect();
    if pts.is_empty() {
        return Err(PlotError::Empty {
            path: path.to_owned(),
            what: format!("no finite points in {} series", plot.series.len()),
        });
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if plot.log_y {
        y0 /= 2.0;
        y1 *= 2.0;
    } else {
        let pad = 0.05 * (y1 - y0).max(1e-300);
        y0 -= pad;
        y1 += pad;
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if plot.equal_aspect {
        // Grow the shorter range so one unit is the same length on both axes.
        let (w, h) = (f64::from(PLOT_SIZE.0 - 140), f64::from(PLOT_SIZE.1 - 130));
        let (dx, dy) = (x1 - x0, y1 - y0);
        if dx / w > dy / h {
            let c = 0.5 * (y0 + y1);
            y0 = c - 0.5 * dx * h / w;
            y1 = c + 0.5 * dx * h / w;
        } else {
            let c = 0.5 * (x0 + x1);
            x0 = c - 0.5 * dy * w / h;
            x1 = c + 0.5 * dy * w / h;
        }
    }

    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plot".into());
    let tmp = dir
        .unwrap_or_else(|| Path::new("."))
        .join(format!(".{name}.{}.tmp.png", std::process::id()));
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let result = (|| -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(&tmp, PLOT_SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(&plot.title, ("sans-serif", 28))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(95);
        // A log axis is drawn as a linear axis of log10(y) with labels 10^v: plotters' own
        // log coordinates label too few decades for ranges of a few orders of magnitude.
        let (ly0, ly1) = if plot.log_y {
            (y0.log10(), y1.log10())
        } else {
            (y0, y1)
        };
        let mut chart = builder.build_cartesian_2d(x0..x1, ly0..ly1)?;
        let log_y = plot.log_y;
        chart
            .configure_mesh()
            .x_desc(&plot.x_label)
            .y_desc(&plot.y_label)
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .y_label_formatter(&|v| {
                if log_y {
                    format!("{:.0e}", 10f64.powf(*v))
                } else {
                    format_tick(*v)
                }
            })
            .x_label_formatter(&|v| format_tick(*v))
            .draw()?;
        let map = |y: f64| if log_y { y.log10() } else { y };
        draw_series(&mut chart, plot, keep, map)?;
        root.present()?;
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            draw_err(&e)
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(draw_err(&e))
        }
    }
}

fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        format!("{v:.1e}")
    }
}

fn draw_series<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    plot: &Plot,
    keep: impl Fn(f64) -> bool,
    map: impl Fn(f64) -> f64,
) -> Result<(), Box<dyn std::error::Error + 'a>>
where
    DB: DrawingBackend + 'a,
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    for (n, s) in plot.series.iter().enumerate() {
        let color = PALETTE[n % PALETTE.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| x.is_finite() && keep(y))
            .map(|(x, y)| (x, map(y)))
            .collect();
        let style = color.stroke_width(2);
        if s.markers {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?
                .label(&s.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 18))
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// A shaded picture of a closed triangle mesh (the paper's Figure 7): the faces drawn back
/// to front (painter's algorithm) with Lambert shading, seen from `elevation` above the
/// xy plane and `azimuth` around z (radians). Positions in metres; the picture is to scale.
pub fn write_mesh_png(
    path: &Path,
    title: &str,
    positions: &[nalgebra::Point3<f64>],
    faces: &[[u32; 3]],
    elevation: f64,
    azimuth: f64,
) -> Result<(), PlotError> {
    register_font();
    if positions.is_empty() || faces.is_empty() {
        return Err(PlotError::Empty {
            path: path.to_owned(),
            what: "a mesh without faces".into(),
        });
    }
    let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), elevation)
        * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), -azimuth);
    let c: nalgebra::Vector3<f64> = positions
        .iter()
        .map(|p| p.coords)
        .sum::<nalgebra::Vector3<f64>>()
        / positions.len() as f64;
    // View coordinates: x to the right, z up, y into the screen after the rotation.
    let view: Vec<nalgebra::Vector3<f64>> = positions
        .iter()
        .map(|p| rot * (p.coords - c) * 1e6)
        .collect();
    let light = nalgebra::Vector3::new(-0.4, -0.8, 0.6).normalize();
    let mut order: Vec<(f64, usize)> = faces
        .iter()
        .enumerate()
        .map(|(f, t)| (t.iter().map(|&i| view[i as usize].y).sum::<f64>(), f))
        .collect();
    // Farthest (largest y) first.
    order.sort_by(|a, b| b.0.total_cmp(&a.0));
    let extent = view
        .iter()
        .map(|v| v.x.abs().max(v.z.abs()))
        .fold(0.0f64, f64::max)
        * 1.1;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".into());
    let tmp = dir
        .unwrap_or_else(|| Path::new("."))
        .join(format!(".{name}.{}.tmp.png", std::process::id()));
    let result = (|| -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(&tmp, (900, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 28))
            .margin(20)
            .build_cartesian_2d(-extent * 9.0 / 7.0..extent * 9.0 / 7.0, -extent..extent)?;
        for &(_, f) in &order {
            let [a, b, cc] = faces[f].map(|i| view[i as usize]);
            let n = (b - a).cross(&(cc - a));
            let norm = n.norm();
            if norm == 0.0 || n.y > 0.0 {
                continue; // degenerate or facing away
            }
            let shade = 0.25 + 0.75 * (n / norm).dot(&light).abs();
            let col = RGBColor(
                (200.0 * shade) as u8,
                (40.0 * shade) as u8,
                (45.0 * shade) as u8,
            );
            let pts = vec![(a.x, a.z), (b.x, b.z), (cc.x, cc.z)];
            chart.draw_series(std::iter::once(Polygon::new(pts.clone(), col.filled())))?;
            let mut outline = pts;
            outline.push(outline[0]);
            chart.draw_series(std::iter::once(PathElement::new(
                outline,
                RGBColor(60, 10, 12).mix(0.35),
            )))?;
        }
        // A 1 um scale bar.
        let (x0, y0) = (-extent * 1.1, -extent * 0.92);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x0, y0), (x0 + 1.0, y0)],
            BLACK.stroke_width(3),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            "1 um",
            (x0, y0 + extent * 0.09),
            ("sans-serif", 18),
        )))?;
        root.present()?;
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            PlotError::Draw {
                path: path.to_owned(),
                message: e.to_string(),
            }
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(PlotError::Draw {
                path: path.to_owned(),
                message: e.to_string(),
            })
        }
    }
}
