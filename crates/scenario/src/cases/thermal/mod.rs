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

/// The checks the fracture-flow cases (`channel-heat`, `lauwerier`) share: the aperture, the
/// fluid, the inlet pressure, the inlet temperature against the rock's at `rock_path` (they must
/// differ), and a fixed step.
pub(crate) fn fracture_flow_checks(
    sc: &crate::format::Scenario,
    c: &mut Check,
    flow: &FractureFlow,
    rock_path: &str,
    rock_kelvin: f64,
) {
    c.range(
        "setup.aperture_m",
        flow.aperture_m,
        flow.aperture_m > 0.0 && flow.aperture_m <= 1e-3,
        "in (0, 1e-3] m",
    );
    channel_heat::fluid_checks(c, "setup.fluid", &flow.fluid);
    c.range(
        "setup.inlet_pressure_pa",
        flow.inlet_pressure_pa,
        flow.inlet_pressure_pa > 0.0 && flow.inlet_pressure_pa <= 1e9,
        "in (0, 1e9] Pa",
    );
    kelvin_check(c, rock_path, rock_kelvin);
    kelvin_check(c, "setup.inlet_kelvin", flow.inlet_kelvin);
    if flow.inlet_kelvin == rock_kelvin {
        c.error(
            "setup.inlet_kelvin".into(),
            format!("{}", flow.inlet_kelvin),
            format!("different from {rock_path} (nothing to exchange)"),
        );
    }
    if sc.time.dt_s.is_none() {
        c.error(
            "time.dt_s".into(),
            "unset".into(),
            "a fixed step (> 0 s) that keeps the heat advection's Courant number at most 1 (the implicit pore network reports no step bound)".into(),
        );
    }
}

/// The fracture-flow fields of a case, gathered for the shared set-up.
pub(crate) struct FractureFlow {
    pub aperture_m: f64,
    pub fluid: channel_heat::ChannelFluid,
    pub inlet_pressure_pa: f64,
    pub inlet_kelvin: f64,
}

/// The pore network of the fracture-flow cases: the fluid `base` (its apertures) with the
/// fluid's viscosity, implicit, no pressure forces, drained left at the inlet pressure and right
/// at 0, carrying heat (advected when `advect`) from `initial_kelvin`, the inflow at the inlet's.
pub(crate) fn fracture_flow_hydro(
    flow: &FractureFlow,
    base: hfdem_hydro::FluidParams,
    initial_kelvin: f64,
    advect: bool,
) -> hfdem_hydro::HydroParams {
    use hfdem_hydro::{Boundaries, Boundary, FluidHeat, FluidUpdate, HydroParams};
    let f = flow.fluid;
    let mut hp = HydroParams::new(hfdem_hydro::FluidParams {
        viscosity_pa_s: f.viscosity_pa_s,
        ..base
    });
    hp.update = FluidUpdate::Implicit;
    hp.pressure_forces = false;
    hp.boundaries = Boundaries {
        left: Boundary::Drained {
            pressure_pa: flow.inlet_pressure_pa,
        },
        right: Boundary::Drained { pressure_pa: 0.0 },
        ..Boundaries::sealed()
    };
    hp.heat = Some(FluidHeat {
        heat_capacity_j_m3_k: f.density_kg_m3 * f.specific_heat_j_kg_k,
        initial_kelvin,
        injection_kelvin: flow.inlet_kelvin,
        drained_inflow_kelvin: flow.inlet_kelvin,
        advect,
    });
    hp
}

/// The exchange stage's parameters for the case's fluid and `coupling`.
pub(crate) fn fracture_heat_params(
    fluid: &channel_heat::ChannelFluid,
    coupling: hfdem_thermal::Coupling,
) -> hfdem_thermal::FractureHeatParams {
    hfdem_thermal::FractureHeatParams {
        fluid_conductivity_w_m_k: fluid.conductivity_w_m_k,
        fluid_density_kg_m3: fluid.density_kg_m3,
        fluid_viscosity_pa_s: fluid.viscosity_pa_s,
        coupling,
    }
}
