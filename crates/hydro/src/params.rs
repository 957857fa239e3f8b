//! Parameters of the pore-network stage: fluid, aperture law, update scheme, boundary
//! conditions and the borehole.

use hfdem_core::DVec2;
use serde::{Deserialize, Serialize};

/// The fluid and the channel law (fields left out of a scenario take their defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FluidParams {
    /// Dynamic viscosity mu, Pa s (water 1e-3). Valid: 1e-12 ..= 1e4.
    pub viscosity_pa_s: f64,
    /// Fluid bulk modulus K_f, Pa (water 2.2e9; PFC users lower it to save run time).
    /// Valid: 1e5 ..= 1e11.
    pub bulk_modulus_pa: f64,
    /// Aperture w0 of an intact bonded or touching channel without load, m (0: impermeable
    /// rock). Valid: 0 ..= 1e-3.
    pub initial_aperture_m: f64,
    /// Closure under compression: `a = w0 F0 / (F0 + Fn)` with `F0 = sigma0 (R_A + R_B) t`;
    /// this is `sigma0` in Pa, the normal stress at which the aperture halves. Valid: > 0.
    pub half_closure_stress_pa: f64,
    /// Residual aperture `w_r` of a broken bond, m: the channel of a broken pair has the base
    /// aperture `max(w0, w_r)` (closing under compression like an intact one, `+ gap` once the
    /// disks separate), so a crack conducts even in impermeable rock (`w0 = 0`; the study's
    /// channels are "closed until the parallel bond breaks"). Default 1e-5 m, the study's
    /// largest `w0`: a fresh crack conducts at least like the most permeable intact rock it
    /// used. Valid: 0 ..= 1e-3.
    pub broken_aperture_m: f64,
    /// A broken bond whose disks have separated stays a channel of aperture `w0 + gap` while
    /// `gap < ratio (R_A + R_B) / 2`; beyond that the pair is no edge and the domains on both
    /// sides merge. Valid: 0 ..= 10.
    pub open_crack_max_gap_ratio: f64,
    /// Floor of a domain's apparent volume as a fraction of its polygon area (keeps a domain
    /// squeezed by overlapping disks from a zero or negative volume). Valid: 1e-4 ..= 1.
    pub min_volume_fraction: f64,
    /// Initial pore pressure P0 of every domain (saturated), Pa. Valid: >= 0.
    pub initial_pressure_pa: f64,
}

impl Default for FluidParams {
    fn default() -> Self {
        Self {
            viscosity_pa_s: 1e-3,
            bulk_modulus_pa: 2.2e9,
            initial_aperture_m: 1e-7,
            broken_aperture_m: 1e-5,
            half_closure_stress_pa: 10e6,
            open_crack_max_gap_ratio: 0.5,
            min_volume_fraction: 0.05,
            initial_pressure_pa: 0.0,
        }
    }
}

/// How the domain pressures are advanced.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum FluidUpdate {
    /// PFC-style explicit update of every domain; when the mechanical step exceeds the fluid's
    /// stable step the fluid sub-steps, up to `max_substeps` (more is an error that says what to
    /// change).
    Explicit {
        /// Largest number of fluid sub-steps per mechanical step. Valid: 1 ..= 100000.
        max_substeps: u32,
    },
    /// Backward Euler over the whole network (sparse conjugate-gradient solve): stable at any
    /// viscosity and step.
    Implicit,
    /// Explicit where a domain's stable step exceeds the mechanical step, backward Euler in the
    /// domains where it does not (the stiff ones: wide cracks, low viscosity).
    #[default]
    Auto,
}

/// One edge of the specimen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum Boundary {
    /// No flow across it (undrained).
    #[default]
    Sealed,
    /// Drained to a reservoir at the given pressure, Pa (an inlet or an outlet).
    Drained {
        /// Reservoir pressure, Pa.
        pressure_pa: f64,
    },
}

/// Boundary conditions on the four sides of the specimen's bounding box; a channel to the
/// exterior belongs to the side its mid-point is nearest to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Boundaries {
    /// x = min side.
    #[serde(default)]
    pub left: Boundary,
    /// x = max side.
    #[serde(default)]
    pub right: Boundary,
    /// y = min side.
    #[serde(default)]
    pub bottom: Boundary,
    /// y = max side.
    #[serde(default)]
    pub top: Boundary,
}

impl Boundaries {
    /// All four sides sealed.
    pub fn sealed() -> Self {
        Self::default()
    }

    /// All four sides drained at pressure `p`.
    pub fn drained(p: f64) -> Self {
        let d = Boundary::Drained { pressure_pa: p };
        Self {
            left: d,
            right: d,
            bottom: d,
            top: d,
        }
    }

    /// Side `k` (0 left, 1 right, 2 bottom, 3 top).
    pub fn side(&self, k: u8) -> Boundary {
        match k {
            0 => self.left,
            1 => self.right,
            2 => self.bottom,
            _ => self.top,
        }
    }
}

/// One stage of a staged pressure schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureStage {
    /// The stage holds until this time after the start of injection, s.
    pub until_s: f64,
    /// Borehole pressure during the stage, Pa.
    pub pressure_pa: f64,
}

/// How the borehole is loaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum BoreholeLoading {
    /// Constant injection rate (per unit thickness), m^3/s, starting from `initial_pressure_pa`
    /// in the borehole (the thesis starts at 12-18 MPa to save run time).
    Rate {
        /// Injection rate Q, m^3/s (t = 1 m).
        flow_rate_m3_s: f64,
        /// Borehole pressure at the start, Pa.
        initial_pressure_pa: f64,
    },
    /// Prescribed pressure ramp `P = start + rate t`.
    Ramp {
        /// Pressure at t = 0, Pa.
        start_pa: f64,
        /// dP/dt, Pa/s.
        rate_pa_s: f64,
    },
    /// Prescribed pressure easing from `from_pa` to `to_pa` over `duration_s` along a half
    /// cosine, `P = from + (to - from) (1 - cos(pi t / T)) / 2` (no jump in pressure or in its
    /// rate at either end), then held at `to_pa`: a borehole brought to its start pressure
    /// without a shock.
    Ease {
        /// Pressure at t = 0, Pa.
        from_pa: f64,
        /// Pressure from `duration_s` on, Pa.
        to_pa: f64,
        /// Length of the easing T, s.
        duration_s: f64,
    },
    /// Prescribed pressure held in stages (the last stage holds for ever).
    Staged {
        /// The stages, in time order.
        stages: Vec<PressureStage>,
    },
}

impl BoreholeLoading {
    /// The prescribed borehole pressure at time `t` since injection started (None for a rate).
    pub fn pressure_at(&self, t: f64) -> Option<f64> {
        match self {
            Self::Rate { .. } => None,
            Self::Ramp {
                start_pa,
                rate_pa_s,
            } => Some(start_pa + rate_pa_s * t),
            Self::Ease {
                from_pa,
                to_pa,
                duration_s,
            } => Some(if t >= *duration_s {
                *to_pa
            } else {
                let f = 0.5 * (1.0 - (std::f64::consts::PI * t.max(0.0) / duration_s).cos());
                from_pa + (to_pa - from_pa) * f
            }),
            Self::Staged { stages } => stages
                .iter()
                .find(|s| t < s.until_s)
                .or(stages.last())
                .map(|s| s.pressure_pa),
        }
    }
}

/// A borehole: the domain that contains `centre_m` (a hole cut in the specimen), loaded by
/// `loading` from `start_time_s` of the run on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Borehole {
    /// A point inside the hole, m.
    pub centre_m: DVec2,
    /// The loading.
    pub loading: BoreholeLoading,
}

/// Everything the pore-network stage needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HydroParams {
    /// Fluid and channel law.
    pub fluid: FluidParams,
    /// Update scheme.
    pub update: FluidUpdate,
    /// Safety factor on the explicit fluid step. Valid: (0, 1].
    pub explicit_safety: f64,
    /// Specimen edges.
    pub boundaries: Boundaries,
    /// The borehole, if any.
    pub borehole: Option<Borehole>,
    /// Whether pressure forces act on the particles (off for a permeability test on a fixed
    /// skeleton).
    pub pressure_forces: bool,
    /// Heat carried by the fluid (none: the fluid carries no temperature). The stage advects it
    /// with the fluid; the exchange with the rock is `hfdem-thermal`'s (`FractureHeat`).
    pub heat: Option<FluidHeat>,
}

/// The heat the pore fluid carries: each domain holds the heat `H_d = rho_f c_p S_d T_d` of its
/// store `S_d` (J per metre of depth), moved upwind with the fluid along the channels, through
/// the borehole and the drained edges, and shared by volume in merges and splits like the
/// fluid. Other stages add heat to the domains through [`crate::FluidHeatInput`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidHeat {
    /// Volumetric heat capacity `rho_f c_p` of the fluid, J/(m^3 K) (water: 4.18e6). Valid:
    /// (0, 1e8].
    pub heat_capacity_j_m3_k: f64,
    /// Temperature of the fluid in every domain at the start (the borehole's holds the injected
    /// fluid: `injection_kelvin`), K. Valid: (0, 1e4].
    pub initial_kelvin: f64,
    /// Temperature of the fluid the borehole injects, K. Valid: (0, 1e4].
    pub injection_kelvin: f64,
    /// Temperature of the fluid that enters through a drained edge, K. Valid: (0, 1e4].
    pub drained_inflow_kelvin: f64,
    /// Whether the stage moves the heat with the fluid (`true`). `false`: it only publishes the
    /// channels' flows ([`crate::FluidHeatView`]) for an exchange that solves the fluid's
    /// temperatures itself (`hfdem-thermal`'s quasi-steady coupling); the domains' heat then
    /// stays as it started, and no Courant number limits the step.
    pub advect: bool,
}

impl HydroParams {
    /// Defaults: water, Auto update, sealed edges, no borehole, pressure forces on.
    pub fn new(fluid: FluidParams) -> Self {
        Self {
            fluid,
            update: FluidUpdate::Auto,
            explicit_safety: 0.5,
            boundaries: Boundaries::sealed(),
            borehole: None,
            pressure_forces: true,
            heat: None,
        }
    }

    /// Checks every field against its valid range; the message names the field and the range.
    pub fn validate(&self) -> Result<(), String> {
        let f = &self.fluid;
        let check = |name: &str, v: f64, lo: f64, hi: f64| -> Result<(), String> {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(format!(
                    "{name} = {v} is outside the valid range {lo} ..= {hi}"
                ))
            }
        };
        check("fluid.viscosity_pa_s", f.viscosity_pa_s, 1e-12, 1e4)?;
        check("fluid.bulk_modulus_pa", f.bulk_modulus_pa, 1e5, 1e11)?;
        check("fluid.initial_aperture_m", f.initial_aperture_m, 0.0, 1e-3)?;
        check("fluid.broken_aperture_m", f.broken_aperture_m, 0.0, 1e-3)?;
        check(
            "fluid.half_closure_stress_pa",
            f.half_closure_stress_pa,
            1e-3,
            1e12,
        )?;
        check(
            "fluid.open_crack_max_gap_ratio",
            f.open_crack_max_gap_ratio,
            0.0,
            10.0,
        )?;
        check(
            "fluid.min_volume_fraction",
            f.min_volume_fraction,
            1e-4,
            1.0,
        )?;
        check(
            "fluid.initial_pressure_pa",
            f.initial_pressure_pa,
            0.0,
            1e10,
        )?;
        check("explicit_safety", self.explicit_safety, 1e-6, 1.0)?;
        if let Some(h) = &self.heat {
            if !(h.heat_capacity_j_m3_k > 0.0 && h.heat_capacity_j_m3_k <= 1e8) {
                return Err(format!(
                    "heat.heat_capacity_j_m3_k = {} is outside the valid range (0, 1e8]",
                    h.heat_capacity_j_m3_k
                ));
            }
            for (name, t) in [
                ("heat.initial_kelvin", h.initial_kelvin),
                ("heat.injection_kelvin", h.injection_kelvin),
                ("heat.drained_inflow_kelvin", h.drained_inflow_kelvin),
            ] {
                if !(t > 0.0 && t <= 1e4) {
                    return Err(format!(
                        "{name} = {t} is outside the valid range (0, 1e4] K"
                    ));
                }
            }
        }
        if let FluidUpdate::Explicit { max_substeps } = self.update {
            if !(1..=100_000).contains(&max_substeps) {
                return Err(format!(
                    "update.max_substeps = {max_substeps} is outside the valid range 1 ..= 100000"
                ));
            }
        }
        if let Some(b) = &self.borehole {
            match &b.loading {
                BoreholeLoading::Rate {
                    flow_rate_m3_s,
                    initial_pressure_pa,
                } => {
                    if !(*flow_rate_m3_s > 0.0 && *flow_rate_m3_s <= 1e3) {
                        return Err(format!(
                            "borehole.flow_rate_m3_s = {flow_rate_m3_s} is outside the valid range (0, 1000]"
                        ));
                    }
                    check(
                        "borehole.initial_pressure_pa",
                        *initial_pressure_pa,
                        0.0,
                        1e10,
                    )?;
                }
                BoreholeLoading::Ramp {
                    start_pa,
                    rate_pa_s,
                } => {
                    check("borehole.start_pa", *start_pa, 0.0, 1e10)?;
                    if !(*rate_pa_s > 0.0 && *rate_pa_s <= 1e15) {
                        return Err(format!(
                            "borehole.rate_pa_s = {rate_pa_s} is outside the valid range (0, 1e15]"
                        ));
                    }
                }
                BoreholeLoading::Ease {
                    from_pa,
                    to_pa,
                    duration_s,
                } => {
                    check("borehole.from_pa", *from_pa, 0.0, 1e10)?;
                    check("borehole.to_pa", *to_pa, 0.0, 1e10)?;
                    check("borehole.duration_s", *duration_s, 1e-12, 1e6)?;
                }
                BoreholeLoading::Staged { stages } => {
                    if stages.is_empty() {
                        return Err("borehole.stages is empty: give at least one stage".into());
                    }
                    for (k, s) in stages.iter().enumerate() {
                        check(
                            &format!("borehole.stages[{k}].pressure_pa"),
                            s.pressure_pa,
                            0.0,
                            1e10,
                        )?;
                        if k > 0 && s.until_s <= stages[k - 1].until_s {
                            return Err(format!(
                                "borehole.stages[{k}].until_s = {} must be later than the stage before ({})",
                                s.until_s, stages[k - 1].until_s
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ease_starts_and_ends_without_a_jump() {
        let l = BoreholeLoading::Ease {
            from_pa: 1e6,
            to_pa: 9e6,
            duration_s: 2e-3,
        };
        assert_eq!(l.pressure_at(0.0), Some(1e6));
        assert_eq!(l.pressure_at(1e-3), Some(5e6));
        assert_eq!(l.pressure_at(2e-3), Some(9e6));
        assert_eq!(l.pressure_at(1.0), Some(9e6));
        // zero rate at both ends: the first and last small intervals change far less than a
        // linear ramp's
        let h = 1e-6;
        let linear = 8e6 * h / 2e-3;
        let first = l.pressure_at(h).unwrap() - 1e6;
        let last = 9e6 - l.pressure_at(2e-3 - h).unwrap();
        assert!(
            first < 0.01 * linear && last < 0.01 * linear,
            "{first} {last} {linear}"
        );
        let bad = BoreholeLoading::Ease {
            from_pa: 0.0,
            to_pa: 1e6,
            duration_s: 0.0,
        };
        let mut p = HydroParams::new(FluidParams::default());
        p.borehole = Some(Borehole {
            centre_m: DVec2::ZERO,
            loading: bad,
        });
        let e = p.validate().unwrap_err();
        assert!(e.contains("borehole.duration_s"), "{e}");
    }
}
