//! The bonded rock's micro-parameters and the materials made from them.

use hfdem_bonds::ParallelBondParams;
use hfdem_core::{Material, BOND_THICKNESS_M};
use serde::{Deserialize, Serialize};

/// The synthetic rock of the lab tests: particle contacts (PFC2D contact modulus) and parallel
/// bonds. The defaults are the thesis's granite (Table 2); the contact modulus, which the table
/// does not give, is taken equal to the bond modulus (as in Potyondy & Cundall 2004, where
/// `E_c = E_b`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rock {
    /// Contact modulus `E_c`, Pa (> 0): particle normal stiffness `k_n = 2 E_c t`.
    pub contact_modulus_pa: f64,
    /// Contact stiffness ratio `k_n / k_s` (> 0).
    pub contact_stiffness_ratio: f64,
    /// Particle friction coefficient (>= 0).
    pub friction: f64,
    /// Particle density, kg/m^3 (> 0).
    pub density_kg_m3: f64,
    /// The parallel bonds.
    pub bonds: ParallelBondParams,
    /// Pairs with a surface gap up to this fraction of the smallest radius are bonded, in
    /// [0, 0.5].
    pub bond_gap_ratio: f64,
    /// PFC local damping of the tests, in [0, 1) (0.7 for quasi-static tests).
    pub local_damping: f64,
}

impl Default for Rock {
    fn default() -> Self {
        Self {
            contact_modulus_pa: 7e9,
            contact_stiffness_ratio: 2.5,
            friction: 0.5,
            density_kg_m3: 2630.0,
            bonds: ParallelBondParams::default(),
            bond_gap_ratio: 1e-3,
            local_damping: 0.7,
        }
    }
}

/// The particle material of a rock (PFC2D contact modulus: `k_n = 2 E_c t`).
pub fn rock_material(rock: &Rock) -> Material {
    let kn = 2.0 * rock.contact_modulus_pa * BOND_THICKNESS_M;
    Material {
        density_kg_m3: rock.density_kg_m3,
        normal_stiffness_n_m: kn,
        shear_stiffness_n_m: kn / rock.contact_stiffness_ratio,
        friction: rock.friction,
    }
}

/// The wall material of the tests: as stiff as the particles, frictionless (smooth platens).
pub fn wall_material(rock: &Rock) -> Material {
    Material {
        friction: 0.0,
        ..rock_material(rock)
    }
}
