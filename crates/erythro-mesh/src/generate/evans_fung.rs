//! The Evans & Fung (1972) biconcave disc, mapped from a sphere mesh.

use super::sphere::uniform_sphere;
use crate::error::MeshError;
use crate::trimesh::TriMesh;
use nalgebra::Point3;

/// The Evans & Fung (1972) axisymmetric biconcave surface
/// `z(r) = ±(1/2) sqrt(1 - (r/R0)^2) (C0 + C2 (r/R0)^2 + C4 (r/R0)^4)` for `0 <= r <= R0`.
///
/// Source: E. Evans, Y.C. Fung, *Improved measurements of the erythrocyte geometry*,
/// Microvasc. Res. 4 (1972) 335-347. Integrated over the surface the 1972 coefficients give
/// D = 7.82 um, A = 134.09 um^2, V = 94.09 um^3, h_max = 2.566 um at r = 2.738 um, centre
/// thickness 0.81 um, reduced volume 0.644.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvansFung {
    /// Radius R0 of the disc (m); 1972 value 3.91e-6 (half the diameter 7.82 um).
    pub r0: f64,
    /// Coefficient C0 (m): the thickness at the centre; 1972 value 0.81e-6.
    pub c0: f64,
    /// Coefficient C2 (m); 1972 value 7.83e-6.
    pub c2: f64,
    /// Coefficient C4 (m); 1972 value -4.39e-6.
    pub c4: f64,
}

impl EvansFung {
    /// The mean shape measured by Evans & Fung (1972): R0 = 3.91 um, C0 = 0.81 um,
    /// C2 = 7.83 um, C4 = -4.39 um.
    pub fn evans_fung_1972() -> Self {
        Self {
            r0: 3.91e-6,
            c0: 0.81e-6,
            c2: 7.83e-6,
            c4: -4.39e-6,
        }
    }

    fn polynomial(&self, rho2: f64) -> f64 {
        self.c0 + self.c2 * rho2 + self.c4 * rho2 * rho2
    }

    /// Height `z(r)` of the upper sheet above the mid-plane (m) at distance `r` (m) from the
    /// axis; 0 for `r >= R0`.
    pub fn half_thickness(&self, r: f64) -> f64 {
        let rho2 = (r / self.r0).powi(2);
        if rho2 >= 1.0 {
            return 0.0;
        }
        0.5 * (1.0 - rho2).sqrt() * self.polynomial(rho2)
    }

    /// Full thickness `T(r) = 2 z(r)` (m) at distance `r` (m) from the axis; 0 for `r >= R0`.
    pub fn thickness(&self, r: f64) -> f64 {
        2.0 * self.half_thickness(r)
    }

    /// The point of the meridian (upper half) at parameter `phi` in `[0, pi/2]`:
    /// `(r, z) = (R0 sin phi, (1/2) cos phi P(sin^2 phi))` (m), where P is the polynomial.
    pub fn meridian(&self, phi: f64) -> (f64, f64) {
        let s = phi.sin();
        (self.r0 * s, 0.5 * phi.cos() * self.polynomial(s * s))
    }

    /// `d(r, z)/d phi` along [`EvansFung::meridian`] (m).
    fn meridian_derivative(&self, phi: f64) -> (f64, f64) {
        let (s, c) = phi.sin_cos();
        let u = s * s;
        let dp_du = self.c2 + 2.0 * self.c4 * u;
        (
            self.r0 * c,
            0.5 * (-s * self.polynomial(u) + c * dp_du * 2.0 * s * c),
        )
    }

    fn check(&self) -> Result<(), MeshError> {
        let bad = |name: &'static str, v: f64| MeshError::InvalidParameter {
            name,
            value: v.to_string(),
            reason: "Evans-Fung R0 and C0 must be finite and positive (m), C2 and C4 finite, \
                     and the thickness positive for r < R0"
                .into(),
        };
        if !(self.r0.is_finite() && self.r0 > 0.0) {
            return Err(bad("r0", self.r0));
        }
        if !(self.c0.is_finite() && self.c0 > 0.0) {
            return Err(bad("c0", self.c0));
        }
        if !self.c2.is_finite() {
            return Err(bad("c2", self.c2));
        }
        if !self.c4.is_finite() {
            return Err(bad("c4", self.c4));
        }
        // The polynomial must stay positive on [0, 1] (min at the ends or the vertex).
        let mut worst = self.polynomial(0.0).min(self.polynomial(1.0));
        if self.c4 != 0.0 {
            let u = -self.c2 / (2.0 * self.c4);
            if (0.0..=1.0).contains(&u) {
                worst = worst.min(self.polynomial(u));
            }
        }
        if worst <= 0.0 {
            return Err(bad("c4", self.c4));
        }
        Ok(())
    }
}

/// How [`map_to_evans_fung`] places a sphere node on the Evans-Fung surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvansFungMapping {
    /// The plain map `(x, y, z) -> (R0 x, R0 y, sign(z) z_EF(R0 sqrt(x^2 + y^2)))` of the unit
    /// sphere: the polar angle of the sphere is the meridian parameter. Nodes crowd where the
    /// surface is steep and near the dimple they spread out.
    PolarAngle,
    /// Keeps the azimuth and the sign of z and moves each node along the meridian so that the
    /// fraction of the sheet's area between the pole and the node equals the fraction of the
    /// hemisphere's area between the pole and the sphere node (`1 - |z|` on a unit sphere).
    /// Uniform sphere nodes then give uniform node density on the disc (the triangles are
    /// stretched, not shrunk). The default of [`evans_fung`].
    EqualArea,
}

/// Table of the upper sheet's area `A(phi)` from the pole, for the equal-area map.
struct AreaTable {
    phi: Vec<f64>,
    area: Vec<f64>,
}

impl AreaTable {
    fn new(shape: &EvansFung) -> Self {
        const N: usize = 4096;
        let h = std::f64::consts::FRAC_PI_2 / N as f64;
        let integrand = |phi: f64| {
            let (r, _) = shape.meridian(phi);
            let (dr, dz) = shape.meridian_derivative(phi);
            2.0 * std::f64::consts::PI * r * (dr * dr + dz * dz).sqrt()
        };
        let mut phi = Vec::with_capacity(N + 1);
        let mut area = Vec::with_capacity(N + 1);
        phi.push(0.0);
        area.push(0.0);
        for k in 0..N {
            let (a, b) = (k as f64 * h, (k + 1) as f64 * h);
            // Simpson on each interval.
            let s = (integrand(a) + 4.0 * integrand(0.5 * (a + b)) + integrand(b)) * h / 6.0;
            phi.push(b);
            area.push(area[k] + s);
        }
        Self { phi, area }
    }

    /// The parameter phi at which the area from the pole is `fraction` of the sheet's area.
    fn phi_at_fraction(&self, fraction: f64) -> f64 {
        let target = fraction.clamp(0.0, 1.0) * self.area[self.area.len() - 1];
        let k = self
            .area
            .partition_point(|&a| a < target)
            .clamp(1, self.area.len() - 1);
        let (a0, a1) = (self.area[k - 1], self.area[k]);
        let w = if a1 > a0 {
            (target - a0) / (a1 - a0)
        } else {
            0.0
        };
        self.phi[k - 1] + w * (self.phi[k] - self.phi[k - 1])
    }
}

/// Maps a sphere mesh (centred at the origin, any radius: only the node directions are used)
/// onto the Evans-Fung surface `shape`, keeping its connectivity. The disc's axis is z.
pub fn map_to_evans_fung(
    sphere: &TriMesh,
    shape: &EvansFung,
    mapping: EvansFungMapping,
) -> Result<TriMesh, MeshError> {
    shape.check()?;
    let table = (mapping == EvansFungMapping::EqualArea).then(|| AreaTable::new(shape));
    let mut positions = Vec::with_capacity(sphere.n_vertices());
    for (v, p) in sphere.positions().iter().enumerate() {
        let norm = p.coords.norm();
        if norm == 0.0 {
            return Err(MeshError::InvalidParameter {
                name: "sphere",
                value: format!("vertex {v}"),
                reason: "a node sits at the origin, so it has no direction".into(),
            });
        }
        let u = p.coords / norm;
        let rho = (u.x * u.x + u.y * u.y).sqrt();
        let phi = match &table {
            None => rho.min(1.0).asin(),
            Some(t) => t.phi_at_fraction(1.0 - u.z.abs()),
        };
        let (r, z) = shape.meridian(phi);
        let (cx, cy) = if rho > 0.0 {
            (u.x / rho, u.y / rho)
        } else {
            (0.0, 0.0)
        };
        let sign = if u.z < 0.0 { -1.0 } else { 1.0 };
        positions.push(Point3::new(r * cx, r * cy, sign * z));
    }
    TriMesh::new(positions, sphere.faces().to_vec())
}

/// The Evans-Fung disc `shape` meshed with `n_nodes` nodes: [`super::uniform_sphere`] mapped
/// by [`EvansFungMapping::EqualArea`]. Axis along z, centred at the origin.
pub fn evans_fung(n_nodes: usize, shape: &EvansFung) -> Result<TriMesh, MeshError> {
    shape.check()?;
    let sphere = uniform_sphere(n_nodes, 1.0)?;
    map_to_evans_fung(&sphere, shape, EvansFungMapping::EqualArea)
}
