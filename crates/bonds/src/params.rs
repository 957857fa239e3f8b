//! Micro-parameters of the parallel bond and their valid ranges.

use serde::{Deserialize, Serialize};

/// Errors of bond installation and parameter checks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BondError {
    /// A parameter is outside its valid range.
    #[error("{name} = {value}, valid range {range}")]
    Parameter {
        /// Field name, as in [`ParallelBondParams`] or [`crate::InstallOptions`].
        name: &'static str,
        /// The value given.
        value: f64,
        /// The valid range, in words.
        range: &'static str,
    },
    /// Bonds are installed once, into an empty list.
    #[error("the state already has {0} bonds; bonds are installed once, into an empty list")]
    AlreadyBonded(usize),
    /// A requested pair is not valid.
    #[error("cannot bond particles {i} and {j}: {why}")]
    Pair {
        /// First particle.
        i: u32,
        /// Second particle.
        j: u32,
        /// What is wrong.
        why: String,
    },
}

/// Parallel-bond micro-parameters (Potyondy & Cundall 2004, IJRMMS 41:1329; `docs/physics.md#5-parallel-bonds`),
/// SI units. The defaults are the thesis's synthetic granite (thesis Table 2; `docs/physics.md#bond-geometry-and-stiffness`): bond normal
/// stiffness 7 GPa and shear stiffness 2.8 GPa read as a bond modulus of 7 GPa with a stiffness
/// ratio of 7 / 2.8 = 2.5, bond normal (tensile) strength 10 MPa, shear strength 30 MPa, no
/// spread, radius multiplier 1 and full moment contribution (as in Potyondy & Cundall 2004).
///
/// For a bond between disks A and B (thickness `t = 1 m`):
///
/// ```text
/// Rb = lambda min(RA, RB),  A = 2 Rb t,  I = (2/3) Rb^3 t
/// kn_b = E_b / (RA + RB),   ks_b = kn_b / kratio          (stiffness per unit area, Pa/m)
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParallelBondParams {
    /// `lambda`: bond radius as a fraction of the smaller particle radius, in (0, 1].
    pub bond_radius_multiplier: f64,
    /// `E_b`: bond modulus, Pa (> 0); `kn_b = E_b / (RA + RB)`.
    pub bond_modulus_pa: f64,
    /// `kratio = kn_b / ks_b` (> 0).
    pub stiffness_ratio: f64,
    /// Mean tensile (normal) strength `sigma_c`, Pa (> 0; infinite: the bonds never break in
    /// tension).
    pub tensile_strength_pa: f64,
    /// Standard deviation of the tensile strength over the bonds, Pa (>= 0; 0: every bond has
    /// the mean).
    pub tensile_strength_std_pa: f64,
    /// Mean shear strength `tau_c`, Pa (> 0; infinite: no shear failure).
    pub shear_strength_pa: f64,
    /// Standard deviation of the shear strength over the bonds, Pa (>= 0).
    pub shear_strength_std_pa: f64,
    /// `beta`, the moment-contribution factor of PFC's parallel bond, in [0, 1]: the tensile
    /// stress is `sigma_max = -Fn/A + beta |M| Rb / I` (1 is Potyondy & Cundall 2004).
    pub moment_contribution: f64,
}

impl Default for ParallelBondParams {
    fn default() -> Self {
        Self {
            bond_radius_multiplier: 1.0,
            bond_modulus_pa: 7e9,
            stiffness_ratio: 2.5,
            tensile_strength_pa: 10e6,
            tensile_strength_std_pa: 0.0,
            shear_strength_pa: 30e6,
            shear_strength_std_pa: 0.0,
            moment_contribution: 1.0,
        }
    }
}

pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    range: &'static str,
) -> Result<(), BondError> {
    if ok {
        Ok(())
    } else {
        Err(BondError::Parameter { name, value, range })
    }
}

impl ParallelBondParams {
    /// Checks every parameter against its valid range.
    pub fn validate(&self) -> Result<(), BondError> {
        let p = self;
        let lam = p.bond_radius_multiplier;
        check(
            "bond_radius_multiplier",
            lam,
            lam > 0.0 && lam <= 1.0,
            "(0, 1]",
        )?;
        let e = p.bond_modulus_pa;
        check(
            "bond_modulus_pa",
            e,
            e > 0.0 && e.is_finite(),
            "> 0 Pa, finite",
        )?;
        let k = p.stiffness_ratio;
        check(
            "stiffness_ratio",
            k,
            k > 0.0 && k.is_finite(),
            "> 0, finite",
        )?;
        check(
            "tensile_strength_pa",
            p.tensile_strength_pa,
            p.tensile_strength_pa > 0.0,
            "> 0 Pa (may be infinite)",
        )?;
        check(
            "shear_strength_pa",
            p.shear_strength_pa,
            p.shear_strength_pa > 0.0,
            "> 0 Pa (may be infinite)",
        )?;
        for (name, s) in [
            ("tensile_strength_std_pa", p.tensile_strength_std_pa),
            ("shear_strength_std_pa", p.shear_strength_std_pa),
        ] {
            check(name, s, s >= 0.0 && s.is_finite(), ">= 0 Pa, finite")?;
        }
        let b = p.moment_contribution;
        check("moment_contribution", b, (0.0..=1.0).contains(&b), "[0, 1]")?;
        Ok(())
    }

    /// Bond radius `lambda min(RA, RB)`, m.
    pub fn bond_radius_m(&self, ra: f64, rb: f64) -> f64 {
        self.bond_radius_multiplier * ra.min(rb)
    }

    /// Normal stiffness per unit area `E_b / (RA + RB)`, Pa/m.
    pub fn normal_stiffness_pa_m(&self, ra: f64, rb: f64) -> f64 {
        self.bond_modulus_pa / (ra + rb)
    }

    /// Shear stiffness per unit area `kn_b / kratio`, Pa/m.
    pub fn shear_stiffness_pa_m(&self, ra: f64, rb: f64) -> f64 {
        self.normal_stiffness_pa_m(ra, rb) / self.stiffness_ratio
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_the_field() {
        ParallelBondParams::default().validate().unwrap();
        let bad = ParallelBondParams {
            moment_contribution: 1.5,
            ..Default::default()
        };
        let e = bad.validate().unwrap_err();
        assert!(e.to_string().contains("moment_contribution = 1.5"), "{e}");
        let inf = ParallelBondParams {
            tensile_strength_pa: f64::INFINITY,
            ..Default::default()
        };
        inf.validate().unwrap();
    }
}
