//! A scene's membrane in physical terms: the model built from the physical keys
//! (`model.mu`, `model.kappa`, `model.C0`, `model.bending`) or from the paper's constants,
//! and both forms, physical and discrete, for reports (`erythro params`, `summary.json`).

use crate::scene::{Scene, SceneError};
use erythro_energy::physical::{
    k_b_from_kappa, k_s_from_mu, kappa_from_k_b, mean_edge, mu_from_k_s,
};
use erythro_energy::{EnergyError, Helfrich, Model, Moduli};
use erythro_mesh::TriMesh;
use serde::Serialize;

/// The bending models of `model.bending`.
pub const BENDING: [&str; 2] = ["paper", "helfrich"];

/// Checks the physical keys of `scene`'s `[model]` (origin: where the scene came from).
pub fn validate(scene: &Scene, origin: &str) -> Result<(), SceneError> {
    let m = &scene.model;
    let bad = |key: &str, value: &dyn std::fmt::Display, reason: &str| SceneError::Invalid {
        origin: origin.to_owned(),
        key: key.to_owned(),
        value: value.to_string(),
        reason: reason.to_owned(),
    };
    let bending = m.bending.as_deref().unwrap_or("paper");
    if !BENDING.contains(&bending) {
        return Err(bad(
            "model.bending",
            &bending,
            "must be \"paper\" or \"helfrich\"",
        ));
    }
    if let Some(k) = m.kappa
        && !(k > 0.0 && k.is_finite())
    {
        return Err(bad(
            "model.kappa",
            &k,
            "the bending rigidity must be finite and > 0 (J)",
        ));
    }
    if bending == "helfrich" && m.kappa.is_none() {
        return Err(bad(
            "model.kappa",
            &"(missing)",
            "model.bending = \"helfrich\" needs the bending rigidity kappa (J)",
        ));
    }
    if let Some(mu) = m.mu
        && !(mu >= 0.0 && mu.is_finite())
    {
        return Err(bad(
            "model.mu",
            &mu,
            "the shear modulus must be finite and >= 0 (N/m)",
        ));
    }
    if let Some(c0) = m.c0 {
        if !c0.is_finite() {
            return Err(bad(
                "model.C0",
                &c0,
                "the spontaneous curvature must be finite (1/m)",
            ));
        }
        if bending != "helfrich" {
            return Err(bad("model.C0", &c0, "needs model.bending = \"helfrich\""));
        }
    }
    Ok(())
}

/// The membrane's physical moduli in force, given or derived (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Physical {
    /// Bending rigidity kappa (J): given, or derived from K_B on this mesh.
    pub kappa_j: f64,
    /// Shear modulus mu (N/m) of the spring network: given, or derived from K_S.
    pub mu_n_per_m: f64,
    /// Spontaneous curvature C0 (1/m) of Helfrich bending; 0 for the paper's.
    pub c0_per_m: f64,
    /// Target volume V0 (m^3) of the volume penalty.
    pub v0_m3: f64,
}

/// The discrete constants of the terms in force, for the mesh at hand (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Discrete {
    /// K_S (N/m).
    #[serde(rename = "K_S")]
    pub k_s: f64,
    /// K_B (N); 0 with Helfrich bending.
    #[serde(rename = "K_B")]
    pub k_b: f64,
    /// K_A (N/m).
    #[serde(rename = "K_A")]
    pub k_area: f64,
    /// K_a (N/m).
    #[serde(rename = "K_a")]
    pub k_local: f64,
    /// K_V (N/m^2).
    #[serde(rename = "K_V")]
    pub k_v: f64,
    /// V0 (m^3).
    #[serde(rename = "V0")]
    pub v0: f64,
    /// The mean rest edge length a (m) that the mappings use.
    pub mean_edge_m: f64,
    /// Number of nodes of the mesh.
    pub nodes: usize,
}

/// A scene's membrane on one mesh: the moduli of the paper's terms, Helfrich's parameters
/// when it bends that way, and both forms of its parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Membrane {
    /// `paper` or `helfrich`.
    pub bending: String,
    /// The physical form.
    pub physical: Physical,
    /// The discrete form.
    pub discrete: Discrete,
}

impl Membrane {
    /// The membrane of `scene` on the reference mesh `reference`.
    ///
    /// `model.mu` (N/m), when given, sets K_S = 4 mu / sqrt(3). With `model.bending =
    /// "paper"` (the default) `model.kappa` (J), when given, sets K_B = 8 sqrt(3) kappa / a on
    /// this mesh; with `"helfrich"` kappa is required, K_B is not used, and `model.C0` (1/m,
    /// default 0) is the spontaneous curvature (`docs/model.md`, "Physical moduli").
    pub fn new(scene: &Scene, reference: &TriMesh) -> Result<Self, SceneError> {
        validate(scene, &scene.name)?;
        let m = &scene.model;
        let bending = m.bending.clone().unwrap_or_else(|| "paper".to_owned());
        let edge = mean_edge(&reference.edge_lengths());
        let k_s = m.mu.map_or(m.k_s, k_s_from_mu);
        let (k_b, kappa) = match (bending.as_str(), m.kappa) {
            ("helfrich", kappa) => (0.0, kappa.unwrap_or(0.0)),
            (_, Some(kappa)) => (k_b_from_kappa(kappa, edge), kappa),
            (_, None) => (m.k_b, kappa_from_k_b(m.k_b, edge)),
        };
        Ok(Self {
            bending,
            physical: Physical {
                kappa_j: kappa,
                mu_n_per_m: mu_from_k_s(k_s),
                c0_per_m: m.c0.unwrap_or(0.0),
                v0_m3: m.v0,
            },
            discrete: Discrete {
                k_s,
                k_b,
                k_area: m.k_area,
                k_local: m.k_local,
                k_v: m.k_v,
                v0: m.v0,
                mean_edge_m: edge,
                nodes: reference.n_vertices(),
            },
        })
    }

    /// The moduli of the paper's terms.
    pub fn moduli(&self) -> Moduli {
        let d = &self.discrete;
        Moduli {
            k_s: d.k_s,
            k_b: d.k_b,
            k_area: d.k_area,
            k_local: d.k_local,
            k_v: d.k_v,
            v0: d.v0,
        }
    }

    /// `true` with Helfrich bending.
    pub fn is_helfrich(&self) -> bool {
        self.bending == "helfrich"
    }

    /// The model of this membrane on `mesh`, its own reference state: the paper's terms,
    /// with Helfrich bending added after them when the scene bends that way.
    pub fn model(&self, mesh: &TriMesh) -> Result<Model, EnergyError> {
        let model = Model::new(mesh, self.moduli())?;
        if self.is_helfrich() {
            let p = &self.physical;
            model.with_term(Helfrich::new(mesh, p.kappa_j, p.c0_per_m)?)
        } else {
            Ok(model)
        }
    }

    /// The name of the bending term in force (`E_B` or `E_H`).
    pub fn bending_term(&self) -> &'static str {
        if self.is_helfrich() { "E_H" } else { "E_B" }
    }
}
