//! The thermal cases (`conduction-1d`, `thermal-expansion`, `channel-heat`, `lauwerier`): the heat
//! conduction, thermal expansion and fracture-fluid exchange stages of `hfdem-thermal` on bonded
//! specimens, against closed forms. What they
//! share: the bonded hexagonal strip, the pipe resistance from a conductivity on that lattice,
//! the checks of the thermal material block.

pub mod channel_heat;
pub mod conduction_1d;
pub mod expansion;
pub mod lauwerier;

use crate::format::{Check, TopLevel};
use hfdem_bonds::specimen::HexBlock;
use hfdem_bonds::{install_bonds, InstallOptions};
use hfdem_core::{DVec2, Material, State};
use serde::{Deserialize, Serialize};

/// The thermal material of a case (the thesis's Table 3, granite at 200 C, by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThermalMaterial {
    /// Conductivity of the rock `k`, W/(m K), in [1e-3, 1e3] (thesis Table 3: 3).
    pub conductivity_w_m_k: f64,
    /// Specific heat of the grains `c_v`, J/(kg K), in (0, 1e5] (thesis Table 3: 1050).
    pub specific_heat_j_kg_k: f64,
    /// Grain density, kg/m^3, in (0, 1e5] (the study's granite: 2630).
    pub density_kg_m3: f64,
}

impl Default for ThermalMaterial {
    fn default() -> Self {
        Self {
            conductivity_w_m_k: 3.0,
            specific_heat_j_kg_k: 1050.0,
            density_kg_m3: 2630.0,
        }
    }
}

/// Checks a [`ThermalMaterial`] at `path`.
pub(crate) fn material_checks(c: &mut Check, path: &str, m: &ThermalMaterial) {
    let k = m.conductivity_w_m_k;
    c.range(
        &format!("{path}.conductivity_w_m_k"),
        k,
        (1e-3..=1e3).contains(&k),
        "in [1e-3, 1e3] W/(m K)",
    );
    let cv = m.specific_heat_j_kg_k;
    c.range(
        &format!("{path}.specific_heat_j_kg_k"),
        cv,
        cv > 0.0 && cv <= 1e5,
        "in (0, 1e5] J/(kg K)",
    );
    let rho = m.density_kg_m3;
    c.range(
        &format!("{path}.density_kg_m3"),
        rho,
        rho > 0.0 && rho <= 1e5,
        "in (0, 1e5] kg/m^3",
    );
}

/// Checks an absolute temperature at `path`: in (0, 1e4] K.
pub(crate) fn kelvin_check(c: &mut Check, path: &str, t: f64) {
    c.range(path, t, t > 0.0 && t <= 1e4, "in (0, 1e4] K (absolute)");
}

/// What a thermal case does instead of a top-level block it does not use.
pub(crate) fn unused_note(block: TopLevel) -> String {
    match block {
        TopLevel::Seed => "(the case draws no random numbers); remove it".into(),
        TopLevel::Gravity => "(the specimen is weightless: no gravity acts); remove it".into(),
        TopLevel::Material => {
            "(its material is setup.material); remove it or set setup.material.*".into()
        }
        TopLevel::Contact | TopLevel::Integrator => {
            "(the case has no mechanics: heat only); remove it".into()
        }
        _ => "(the case does not read it); remove it".into(),
    }
}

/// A hexagonal strip of `columns x rows` equal touching disks of radius `r` (rows along x,
/// odd rows shifted by `r`, [`HexBlock`]), every touching pair bonded (the bonds carry the
/// thermal pipes; their strengths do not matter to heat).
pub(crate) fn hex_strip(columns: usize, rows: usize, r: f64, density_kg_m3: f64) -> State {
    let mut state = State::new(vec![Material {
        density_kg_m3,
        ..Material::default()
    }]);
    state.gravity_m_s2 = DVec2::ZERO;
    HexBlock {
        columns,
        rows,
        radius_m: r,
        origin: DVec2::ZERO,
        material: 0,
    }
    .push(&mut state, density_kg_m3);
    install_bonds(
        &mut state,
        &hfdem_lab::Rock::default().bonds,
        &InstallOptions {
            gap_tolerance_m: 1e-9 * r,
            seed: 1,
        },
    )
    .expect("a hexagonal lattice of touching disks bonds");
    state
}

/// The pipe resistance per unit length `eta` that gives a hexagonal lattice of disks of
/// radius `r` the conductivity `k`: thesis Eq. 2.39 over the infinite lattice (per node three
/// pipes of length `2 r` and the cell area `2 sqrt(3) r^2`), `eta = sqrt(3) / (2 r k)`, K/(W m).
///
/// Eq. 2.39 over a finite strip's own pipes would count the pipes missing at its free sides
/// and bias the strip's conductivity by `O(r / width)`; with this `eta` the strip conducts
/// exactly `k` across its rows over the width between its outer centres
/// ([`HexBlock::width_m`]; the unit test `a_hexagonal_block_conducts_the_closed_form_flux` of
/// `hfdem-thermal`).
pub(crate) fn hex_eta_k_per_w_m(r: f64, k: f64) -> f64 {
    let l = 2.0 * r;
    hfdem_thermal::pipes::uniform_eta_k_per_w_m(k, 3f64.sqrt() / 2.0 * l * l, 3.0 * l)
}
