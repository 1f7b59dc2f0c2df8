//! Shape measurement of a closed membrane: area, volume, principal frame, diameter,
//! thicknesses, biconcavity and the distance to the Evans-Fung profile.
//!
//! The frame: `c` is the area-weighted centroid of the surface and the axes are the
//! eigenvectors of the surface's area-weighted second moment about `c` (exact per triangle).
//! The short axis (the disc's axis) is the eigenvector of the smallest eigenvalue. Heights
//! `w` are measured along it, in-plane coordinates `(u, v)` across it.
//!
//! Thicknesses come from rays parallel to the short axis, intersected with every triangle
//! (not from nearest nodes): at an in-plane point the ray's highest hit is the upper sheet,
//! its lowest hit the lower sheet and their difference the thickness.

use crate::error::MeshError;
use crate::generate::EvansFung;
use crate::trimesh::TriMesh;
use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// Knobs of [`measure`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeasureOptions {
    /// Number of radii of the thickness profile, from 0 up to (not including) the largest
    /// radial distance of a node from the axis. Default 96.
    pub n_radii: usize,
    /// Number of azimuths averaged at each radius. Default 12.
    pub n_azimuths: usize,
    /// Depth of the central dimple, as a fraction of the diameter, that both sheets must
    /// show for [`Shape::biconcave`]. Dimensionless, default 0.01 (well above the sag of a
    /// flat facet on a sphere of a few hundred nodes).
    pub biconcave_tolerance: f64,
    /// The reference surface of [`Shape::evans_fung_rms`]. Default
    /// [`EvansFung::evans_fung_1972`].
    pub reference: EvansFung,
}

impl Default for MeasureOptions {
    fn default() -> Self {
        Self {
            n_radii: 96,
            n_azimuths: 12,
            biconcave_tolerance: 0.01,
            reference: EvansFung::evans_fung_1972(),
        }
    }
}

/// The axisymmetric thickness profile: for each sampled radius `r` from the short axis, the
/// heights of the upper and lower sheets and the thickness, each averaged over the azimuths
/// whose rays hit the surface. A radius is kept only when every azimuth hits.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ThicknessProfile {
    /// Radii `r` (m), increasing, the first 0.
    pub radius: Vec<f64>,
    /// Height of the upper sheet above the centroid along the short axis (m).
    pub upper: Vec<f64>,
    /// Height of the lower sheet (m, negative below the centroid).
    pub lower: Vec<f64>,
    /// Thickness `T(r)` = mean over azimuths of (upper hit - lower hit) (m).
    pub thickness: Vec<f64>,
}

/// What [`measure`] finds. Lengths in m, areas in m^2, volumes in m^3.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Surface area A (m^2).
    pub area: f64,
    /// Enclosed volume V (m^3).
    pub volume: f64,
    /// Reduced volume v = V / ((4/3) pi (A / 4 pi)^(3/2)): 1 for a sphere.
    pub reduced_volume: f64,
    /// Area-weighted centroid of the surface (m).
    pub centroid: Point3<f64>,
    /// Unit short axis (the disc's axis), with its largest component positive.
    pub axis: Vector3<f64>,
    /// The two in-plane principal directions; `(in_plane[0], in_plane[1], axis)` is
    /// right-handed.
    pub in_plane: [Vector3<f64>; 2],
    /// Diameter D (m): the largest extent of the nodes across the short axis, the maximum over
    /// 360 in-plane directions (0.5 degree apart) of the width of the nodes' projections.
    pub diameter: f64,
    /// Largest thickness h_max of the profile (m).
    pub thickness_max: f64,
    /// Radius from the axis at which [`Shape::thickness_max`] is reached (m).
    pub thickness_max_radius: f64,
    /// Thickness along the short axis through the centroid (m), by ray-triangle intersection.
    pub thickness_centre: f64,
    /// Aspect ratio h_max / D.
    pub aspect_ratio: f64,
    /// Both sheets dip toward the centre: the upper sheet's centre is lower than its highest
    /// profile point, and the lower sheet's centre higher than its lowest, each by more than
    /// [`MeasureOptions::biconcave_tolerance`] times D.
    pub biconcave: bool,
    /// The axisymmetric thickness profile.
    pub profile: ThicknessProfile,
    /// RMS distance to the reference Evans-Fung profile (m):
    /// `sqrt(mean_k ((T(r_k) - T_EF(r_k)) / 2)^2)` over the profile radii `r_k` below both the
    /// mesh's radius and R0, without any scaling or fitting (a half-thickness difference, so
    /// that a sheet displaced by d counts d).
    pub evans_fung_rms: f64,
}

/// Measures `mesh` with the default [`MeasureOptions`].
pub fn measure(mesh: &TriMesh) -> Result<Shape, MeshError> {
    measure_with(mesh, &MeasureOptions::default())
}

/// Measures `mesh` with the given options.
///
/// Fails with [`MeshError::InvalidParameter`] when an option is out of range
/// (`n_radii < 2`, `n_azimuths < 1`, negative tolerance) or the mesh is open.
pub fn measure_with(mesh: &TriMesh, options: &MeasureOptions) -> Result<Shape, MeshError> {
    if options.n_radii < 2 {
        return Err(invalid(
            "n_radii",
            options.n_radii.to_string(),
            "at least 2",
        ));
    }
    if options.n_azimuths < 1 {
        return Err(invalid(
            "n_azimuths",
            options.n_azimuths.to_string(),
            "at least 1",
        ));
    }
    if !(options.biconcave_tolerance >= 0.0 && options.biconcave_tolerance.is_finite()) {
        return Err(invalid(
            "biconcave_tolerance",
            options.biconcave_tolerance.to_string(),
            "finite and >= 0",
        ));
    }
    if !mesh.is_closed() {
        return Err(invalid(
            "mesh",
            format!("{} boundary edges", mesh.topology().boundary_edges().len()),
            "a closed surface",
        ));
    }
    let area = mesh.area();
    let volume = mesh.volume();
    let reduced_volume = volume
        / (4.0 / 3.0 * std::f64::consts::PI * (area / (4.0 * std::f64::consts::PI)).powf(1.5));
    let (centroid, axis, in_plane) = principal_frame(mesh);

    let local: Vec<Vector3<f64>> = mesh
        .positions()
        .iter()
        .map(|p| {
            let d = p - centroid;
            Vector3::new(d.dot(&in_plane[0]), d.dot(&in_plane[1]), d.dot(&axis))
        })
        .collect();
    let diameter = in_plane_diameter(&local);
    let r_mesh = local
        .iter()
        .map(|q| (q.x * q.x + q.y * q.y).sqrt())
        .fold(0.0, f64::max);

    let caster = RayCaster::new(mesh.faces(), &local);
    let (thickness_centre, centre_upper, centre_lower) = match caster.cast(0.0, 0.0) {
        Some((lo, hi)) => (hi - lo, hi, lo),
        None => (0.0, 0.0, 0.0),
    };
    let mut profile = ThicknessProfile::default();
    for k in 0..options.n_radii {
        let r = r_mesh * k as f64 / options.n_radii as f64;
        let (mut up, mut lo, mut th, mut hits) = (0.0, 0.0, 0.0, 0usize);
        if k == 0 {
            if thickness_centre > 0.0 {
                (up, lo, th, hits) = (centre_upper, centre_lower, thickness_centre, 1);
            }
        } else {
            for j in 0..options.n_azimuths {
                let a = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / options.n_azimuths as f64;
                if let Some((l, h)) = caster.cast(r * a.cos(), r * a.sin()) {
                    up += h;
                    lo += l;
                    th += h - l;
                    hits += 1;
                }
            }
        }
        let expected = if k == 0 { 1 } else { options.n_azimuths };
        if hits < expected {
            continue;
        }
        let w = 1.0 / hits as f64;
        profile.radius.push(r);
        profile.upper.push(up * w);
        profile.lower.push(lo * w);
        profile.thickness.push(th * w);
    }

    let (mut thickness_max, mut thickness_max_radius) = (0.0, 0.0);
    for (r, t) in profile.radius.iter().zip(&profile.thickness) {
        if *t > thickness_max {
            thickness_max = *t;
            thickness_max_radius = *r;
        }
    }
    let biconcave = if profile.radius.first() == Some(&0.0) {
        let tol = options.biconcave_tolerance * diameter;
        let top = profile
            .upper
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let bottom = profile.lower.iter().copied().fold(f64::INFINITY, f64::min);
        top - profile.upper[0] > tol && profile.lower[0] - bottom > tol
    } else {
        false
    };
    let reference = &options.reference;
    let r_cut = r_mesh.min(reference.r0);
    let (mut sum, mut count) = (0.0, 0usize);
    for (r, t) in profile.radius.iter().zip(&profile.thickness) {
        if *r < r_cut {
            let d = 0.5 * (t - reference.thickness(*r));
            sum += d * d;
            count += 1;
        }
    }
    let evans_fung_rms = if count > 0 {
        (sum / count as f64).sqrt()
    } else {
        f64::NAN
    };
    Ok(Shape {
        area,
        volume,
        reduced_volume,
        centroid,
        axis,
        in_plane,
        diameter,
        thickness_max,
        thickness_max_radius,
        thickness_centre,
        aspect_ratio: thickness_max / diameter,
        biconcave,
        profile,
        evans_fung_rms,
    })
}

fn invalid(name: &'static str, value: String, what: &str) -> MeshError {
    MeshError::InvalidParameter {
        name,
        value,
        reason: format!("must be {what}"),
    }
}

/// Area centroid, short axis and in-plane axes of the surface.
fn principal_frame(mesh: &TriMesh) -> (Point3<f64>, Vector3<f64>, [Vector3<f64>; 2]) {
    let mut total = 0.0;
    let mut c = Vector3::zeros();
    for f in 0..mesh.n_faces() {
        let [a, b, cc] = mesh.triangle(f);
        let ar = 0.5 * (b - a).cross(&(cc - a)).norm();
        total += ar;
        c += (a.coords + b.coords + cc.coords) * (ar / 3.0);
    }
    let centroid = Point3::from(c / total);
    // Exact second moment of each triangle about the centroid: A/12 (sum d d^T + s s^T).
    let mut m = Matrix3::zeros();
    for f in 0..mesh.n_faces() {
        let t = mesh.triangle(f);
        let ar = 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm();
        let d = t.map(|p| p - centroid);
        let s = d[0] + d[1] + d[2];
        let sum = d[0] * d[0].transpose() + d[1] * d[1].transpose() + d[2] * d[2].transpose();
        m += (sum + s * s.transpose()) * (ar / 12.0);
    }
    let eig = SymmetricEigen::new(m);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let canon = |v: Vector3<f64>| {
        let k = v.iamax();
        if v[k] < 0.0 { -v } else { v }
    };
    let axis = canon(eig.eigenvectors.column(order[0]).into_owned()).normalize();
    let e1 = canon(eig.eigenvectors.column(order[2]).into_owned());
    let e1 = (e1 - axis * e1.dot(&axis)).normalize();
    let e2 = axis.cross(&e1);
    (centroid, axis, [e1, e2])
}

/// Largest width of the nodes' in-plane projections over 360 directions.
fn in_plane_diameter(local: &[Vector3<f64>]) -> f64 {
    let mut best = 0.0f64;
    for k in 0..360 {
        let a = std::f64::consts::PI * k as f64 / 360.0;
        let (c, s) = (a.cos(), a.sin());
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for q in local {
            let x = q.x * c + q.y * s;
            lo = lo.min(x);
            hi = hi.max(x);
        }
        best = best.max(hi - lo);
    }
    best
}

/// Rays parallel to the short axis against the triangles, bucketed on an in-plane grid.
struct RayCaster<'a> {
    faces: &'a [[u32; 3]],
    local: &'a [Vector3<f64>],
    lo: [f64; 2],
    cell: f64,
    n_cells: usize,
    buckets: Vec<Vec<u32>>,
}

impl<'a> RayCaster<'a> {
    fn new(faces: &'a [[u32; 3]], local: &'a [Vector3<f64>]) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in local {
            lo = [lo[0].min(q.x), lo[1].min(q.y)];
            hi = [hi[0].max(q.x), hi[1].max(q.y)];
        }
        let n_cells = ((faces.len() as f64).sqrt() / 2.0).ceil().max(1.0) as usize;
        let cell = ((hi[0] - lo[0]).max(hi[1] - lo[1]) / n_cells as f64).max(f64::MIN_POSITIVE);
        let mut buckets = vec![Vec::new(); n_cells * n_cells];
        let idx = |x: f64, lo: f64| (((x - lo) / cell) as usize).min(n_cells - 1);
        for (f, tri) in faces.iter().enumerate() {
            let p = tri.map(|i| local[i as usize]);
            let (x0, x1) = (
                p[0].x.min(p[1].x).min(p[2].x),
                p[0].x.max(p[1].x).max(p[2].x),
            );
            let (y0, y1) = (
                p[0].y.min(p[1].y).min(p[2].y),
                p[0].y.max(p[1].y).max(p[2].y),
            );
            for i in idx(x0, lo[0])..=idx(x1, lo[0]) {
                for j in idx(y0, lo[1])..=idx(y1, lo[1]) {
                    buckets[i * n_cells + j].push(f as u32);
                }
            }
        }
        Self {
            faces,
            local,
            lo,
            cell,
            n_cells,
            buckets,
        }
    }

    /// Lowest and highest heights where the ray through in-plane point `(x, y)` meets the
    /// surface, or `None` when it misses.
    fn cast(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let fi = (x - self.lo[0]) / self.cell;
        let fj = (y - self.lo[1]) / self.cell;
        if fi < 0.0 || fj < 0.0 || fi > self.n_cells as f64 || fj > self.n_cells as f64 {
            return None;
        }
        let (i, j) = (
            (fi as usize).min(self.n_cells - 1),
            (fj as usize).min(self.n_cells - 1),
        );
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &f in &self.buckets[i * self.n_cells + j] {
            let [a, b, c] = self.faces[f as usize].map(|v| self.local[v as usize]);
            let det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            let scale = (b - a).xy().norm_squared().max((c - a).xy().norm_squared());
            if det.abs() <= 1e-14 * scale {
                continue; // edge-on to the ray
            }
            let l1 = ((x - a.x) * (c.y - a.y) - (c.x - a.x) * (y - a.y)) / det;
            let l2 = ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / det;
            let l0 = 1.0 - l1 - l2;
            const EPS: f64 = -1e-12;
            if l0 < EPS || l1 < EPS || l2 < EPS {
                continue;
            }
            let w = l0 * a.z + l1 * b.z + l2 * c.z;
            lo = lo.min(w);
            hi = hi.max(w);
        }
        (lo <= hi).then_some((lo, hi))
    }
}
