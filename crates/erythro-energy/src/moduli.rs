//! The moduli and targets of the paper's membrane model (Table 1).

use crate::error::EnergyError;

/// Moduli and targets of the paper's model (Table 1), all SI.
///
/// There is no `Default`: a physical parameter set has no universal value, so callers start
/// from [`Moduli::paper`] and change what their scene needs. A modulus of `0` switches its
/// term off: the [`crate::Model`] does not build it and it costs nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moduli {
    /// Spring constant K_S for stretching (N/m), paper value 1e-6 (Eq 1).
    pub k_s: f64,
    /// Bending constant K_B (N = J/m, an energy per unit hinge length), paper value 1e-11 (Eq 5).
    pub k_b: f64,
    /// Global area modulus K_A (N/m), paper value 5e-3 (Eq 7).
    pub k_area: f64,
    /// Local (per-triangle) area modulus K_a (N/m), paper value 5e-5 (Eq 8).
    pub k_local: f64,
    /// Volume penalty coefficient K_V (N/m^2 = J/m^3), paper value 2 (Eq 10).
    pub k_v: f64,
    /// Target volume V0 (m^3), paper scene 94e-18 (a healthy mature red blood cell, 94 um^3).
    pub v0: f64,
}

impl Moduli {
    /// The paper's Table 1 moduli with V0 = 94 um^3.
    pub fn paper() -> Self {
        Self {
            k_s: 1e-6,
            k_b: 1e-11,
            k_area: 5e-3,
            k_local: 5e-5,
            k_v: 2.0,
            v0: 94e-18,
        }
    }

    /// Each term's moduli alone, in the order E_S, E_B, E_A, E_a, E_V: these moduli with
    /// every other term's modulus 0 (V0 kept).
    pub fn each_term_alone(&self) -> [Moduli; 5] {
        let off = Self {
            k_s: 0.0,
            k_b: 0.0,
            k_area: 0.0,
            k_local: 0.0,
            k_v: 0.0,
            ..*self
        };
        [
            Self {
                k_s: self.k_s,
                ..off
            },
            Self {
                k_b: self.k_b,
                ..off
            },
            Self {
                k_area: self.k_area,
                ..off
            },
            Self {
                k_local: self.k_local,
                ..off
            },
            Self {
                k_v: self.k_v,
                ..off
            },
        ]
    }

    /// Checks that every modulus is finite and non-negative and that V0 is finite and
    /// positive when the volume term is on.
    pub fn validate(&self) -> Result<(), EnergyError> {
        for (name, value) in [
            ("K_S", self.k_s),
            ("K_B", self.k_b),
            ("K_A", self.k_area),
            ("K_a", self.k_local),
            ("K_V", self.k_v),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EnergyError::InvalidModulus { name, value });
            }
        }
        if self.k_v > 0.0 && !(self.v0.is_finite() && self.v0 > 0.0) {
            return Err(EnergyError::InvalidModulus {
                name: "V0",
                value: self.v0,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_term_alone_keeps_one_modulus_and_v0() {
        let p = Moduli::paper();
        let alone = p.each_term_alone();
        let k = |m: &Moduli| [m.k_s, m.k_b, m.k_area, m.k_local, m.k_v];
        for (i, m) in alone.iter().enumerate() {
            assert_eq!(m.v0, p.v0);
            for (j, (&a, &b)) in k(m).iter().zip(&k(&p)).enumerate() {
                assert_eq!(a, if i == j { b } else { 0.0 }, "term {i}, modulus {j}");
            }
        }
    }

    #[test]
    fn paper_moduli_are_valid_and_bad_ones_are_named() {
        assert!(Moduli::paper().validate().is_ok());
        let bad = Moduli {
            k_b: -1.0,
            ..Moduli::paper()
        };
        assert_eq!(
            bad.validate(),
            Err(EnergyError::InvalidModulus {
                name: "K_B",
                value: -1.0
            })
        );
        let bad = Moduli {
            v0: 0.0,
            ..Moduli::paper()
        };
        assert!(matches!(
            bad.validate(),
            Err(EnergyError::InvalidModulus { name: "V0", .. })
        ));
        let off = Moduli {
            k_v: 0.0,
            v0: f64::NAN,
            ..Moduli::paper()
        };
        assert!(
            off.validate().is_ok(),
            "V0 is unused without the volume term"
        );
    }
}
