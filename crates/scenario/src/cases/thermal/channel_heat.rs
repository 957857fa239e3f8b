//! `channel-heat`: fluid flowing along a straight chain of pore-network channels between
//! isothermal walls, against the exponential outlet temperature of the study's convective model
//! (thesis T2.45).
//!
//! The strip is two rows of equal bonded disks (radius `R`, the top row shifted by `R`: a
//! hexagonal strip of two rows). Its pore-network domains are the triangles between the rows,
//! linked in one chain by the diagonal pairs (channels of length `2R` and aperture `w0`, the
//! bonds carry no force): fluid enters through the left diagonal (a drained edge at
//! `inlet_pressure_pa`, water at `inlet_kelvin`), crosses `2 n - 1` diagonal channels in
//! series (`n` disks per row) and leaves through the right diagonal (drained at 0); the rows'
//! own pairs face the sealed top and bottom. Every disk is held at `wall_kelvin` (no
//! conduction stage runs: the heat the walls give is booked but never changes them), so each
//! channel is the isothermal slit of the model, and in steady state the fluid that has crossed
//! `k` channels has
//!
//! ```text
//! theta_k = (T_s - T_k) / (T_s - T_in) = exp(-k beta),   beta = 2 h L / (rho c_p q),  h = 7.541 k_f / (2 w0)
//! ```
//!
//! exactly (every channel alike). Measured at the last step: each domain's fluid temperature
//! (after `k` channels: its heat, with the exchange's heat of the step that reaches it at the
//! next, over its store) and the outlet's (the heat the fluid leaving through the right edge
//! carried from the last pore plus what it gained in the last channel, over `rho c_p` times its
//! volume), against `theta_k`; the flow rate against the series cubic law
//! `q = dP / ((2 n - 1) 12 mu L / w0^3)`; and the channel's Reynolds number and thermal
//! entrance length `0.05 Re Pr D_h` against `L` (the fully developed assumption).
//!
//! The pore network runs implicit (its pressures are steady from the first step) at the fixed
//! step `time.dt_s`, which must keep the heat advection's Courant number (reported) at most 1.

use crate::cases::{build, pipeline_error, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric};
use hfdem_core::{state_fingerprint_all, StageList};
use hfdem_hydro::{FluidHeatInput, FluidParams, PoreFluid, PoreNetwork};
use hfdem_thermal::convection::{heat_transfer_coefficient_w_m2_k, FluidThermal};
use hfdem_thermal::{Coupling, FractureHeat, ThermalState};
use serde::{Deserialize, Serialize};

/// The fluid of `channel-heat`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelFluid {
    /// Viscosity, Pa s, in [1e-6, 10] (water at 20 C: 1e-3).
    pub viscosity_pa_s: f64,
    /// Density, kg/m^3, in (0, 1e5] (water: 998).
    pub density_kg_m3: f64,
    /// Specific heat at constant pressure, J/(kg K), in (0, 1e5] (water: 4182).
    pub specific_heat_j_kg_k: f64,
    /// Thermal conductivity, W/(m K), in [1e-3, 1e3] (water at 20 C: 0.598).
    pub conductivity_w_m_k: f64,
}

impl Default for ChannelFluid {
    fn default() -> Self {
        Self {
            viscosity_pa_s: 1e-3,
            density_kg_m3: 998.0,
            specific_heat_j_kg_k: 4182.0,
            conductivity_w_m_k: 0.598,
        }
    }
}

/// Checks a [`ChannelFluid`] at `path`.
pub(crate) fn fluid_checks(c: &mut Check, path: &str, f: &ChannelFluid) {
    c.range(
        &format!("{path}.viscosity_pa_s"),
        f.viscosity_pa_s,
        (1e-6..=10.0).contains(&f.viscosity_pa_s),
        "in [1e-6, 10] Pa s",
    );
    c.range(
        &format!("{path}.density_kg_m3"),
        f.density_kg_m3,
        f.density_kg_m3 > 0.0 && f.density_kg_m3 <= 1e5,
        "in (0, 1e5] kg/m^3",
    );
    c.range(
        &format!("{path}.specific_heat_j_kg_k"),
        f.specific_heat_j_kg_k,
        f.specific_heat_j_kg_k > 0.0 && f.specific_heat_j_kg_k <= 1e5,
        "in (0, 1e5] J/(kg K)",
    );
    c.range(
        &format!("{path}.conductivity_w_m_k"),
        f.conductivity_w_m_k,
        (1e-3..=1e3).contains(&f.conductivity_w_m_k),
        "in [1e-3, 1e3] W/(m K)",
    );
}

/// `channel-heat` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelHeat {
    /// Disk radius `R`, m (> 0): channel length `2 R`.
    pub radius_m: f64,
    /// Disks per row `n`, 2 to 1000: `2 n - 1` channels in series.
    pub disks_per_row: usize,
    /// Channel aperture `w0`, m, in (0, 1e-3].
    pub aperture_m: f64,
    /// The fluid.
    #[serde(default)]
    pub fluid: ChannelFluid,
    /// Pressure at the inlet (left) edge, Pa, in (0, 1e9]; the outlet is at 0.
    pub inlet_pressure_pa: f64,
    /// Temperature of the entering fluid, K.
    pub inlet_kelvin: f64,
    /// Temperature of every wall disk (and of the fluid at the start), K; differs from the
    /// inlet's.
    pub wall_kelvin: f64,
    /// Steps run, 10 to 1e7 (the last one is measured: enough for the pores to reach their
    /// steady temperatures, some tens of residence times).
    pub steps: u64,
    /// Largest relative error of `theta` (domains and outlet) and of the flow rate, in (0, 1].
    pub tolerance: f64,
    /// The quasi-steady coupling (the fluid stores no heat; its steady temperatures are solved
    /// each step), for steps longer than a pore's transit time; default `false`: the two-way
    /// coupling, whose heat advection needs a Courant number <= 1.
    #[serde(default)]
    pub quasi_steady: bool,
}

impl Case for ChannelHeat {
    const KIND: &'static str = "channel-heat";
    const USES: &'static [TopLevel] = &[TopLevel::Time];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block)
    }
    fn validate(&self, sc: &Scenario, c: &mut Check) {
        c.positive("setup.radius_m", self.radius_m, " m");
        c.count(
            "setup.disks_per_row",
            self.disks_per_row as u64,
            2,
            1000,
            "2 to 1000",
        );
        super::fracture_flow_checks(sc, c, &self.flow(), "setup.wall_kelvin", self.wall_kelvin);
        c.count("setup.steps", self.steps, 10, 10_000_000, "10 to 10000000");
        c.relative_tolerance("setup.tolerance", self.tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

impl ChannelHeat {
    fn flow(&self) -> super::FractureFlow {
        super::FractureFlow {
            aperture_m: self.aperture_m,
            fluid: self.fluid,
            inlet_pressure_pa: self.inlet_pressure_pa,
            inlet_kelvin: self.inlet_kelvin,
        }
    }
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &ChannelHeat,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let r = s.radius_m;
    let n = s.disks_per_row;
    let mut state = super::hex_strip(n, 2, r, 2630.0);
    let np = state.particles.len();
    state
        .resources
        .insert_particle_data(ThermalState::uniform(np, s.wall_kelvin, 1050.0));
    let f = s.fluid;
    let rho_c = f.density_kg_m3 * f.specific_heat_j_kg_k;
    let hp = super::fracture_flow_hydro(
        &s.flow(),
        FluidParams {
            initial_aperture_m: s.aperture_m,
            ..FluidParams::default()
        },
        s.wall_kelvin,
        !s.quasi_steady,
    );
    let mut stages = StageList::new();
    let net = stages.add(PoreNetwork::new(hp));
    let coupling = if s.quasi_steady {
        Coupling::QuasiSteady {
            inflow_kelvin: s.inlet_kelvin,
        }
    } else {
        Coupling::TwoWay
    };
    let fh = stages.add(FractureHeat::new(super::fracture_heat_params(&f, coupling)));
    let mut pipe = build(sc, &mut state, stages, ctx)?;
    let mut max_courant = 0.0f64;
    for k in 0..s.steps {
        pipe.step(&mut state).map_err(pipeline_error)?;
        let fl = state.resources.get::<PoreFluid>().expect("published");
        max_courant = max_courant.max(fl.heat.as_ref().map_or(0.0, |h| h.max_courant));
        if k % 1000 == 0 {
            ctx.progress(k as f64 / s.steps as f64);
        }
    }
    // the outlet: the fluid leaving through the right edge in the last step, the heat it
    // carried from the last pore plus what it gained in the last channel, over its volume
    let dt = state.clock.dt_s;
    let (mut moved, mut heat) = (0.0, 0.0);
    {
        let fl = state.resources.get::<PoreFluid>().expect("published");
        let v = fl.heat.as_ref().expect("heat on");
        let gain = pipe.get(fh).channel_gain_j();
        let steady = pipe.get(fh).steady_kelvin();
        for e in 0..v.moved_m3.len() {
            if v.domain_b[e] == u32::MAX && v.moved_m3[e] > 0.0 {
                moved += v.moved_m3[e];
                // the heat it carried from the last pore: advected, or (quasi-steady) at the
                // pore's steady temperature
                let carried = if s.quasi_steady {
                    rho_c * v.moved_m3[e] * steady[v.domain_a[e] as usize]
                } else {
                    v.moved_heat_j[e]
                };
                heat += carried + gain[e];
            }
        }
    }
    let outlet_kelvin = heat / (rho_c * moved);
    let q = moved / dt;
    // references
    let channels = 2 * n - 1;
    let length = 2.0 * r;
    let q_exact = s.inlet_pressure_pa
        / (channels as f64 * 12.0 * f.viscosity_pa_s * length / s.aperture_m.powi(3));
    let fluid = FluidThermal {
        conductivity_w_m_k: f.conductivity_w_m_k,
        heat_capacity_j_m3_k: rho_c,
    };
    let h = heat_transfer_coefficient_w_m2_k(&fluid, s.aperture_m);
    let beta = 2.0 * h * length / (rho_c * q_exact);
    let (ts, tin) = (s.wall_kelvin, s.inlet_kelvin);
    let theta = |t: f64| (ts - t) / (ts - tin);
    let mut out = CaseOutcome {
        particles: np,
        ..Default::default()
    };
    out.metrics.push(Metric::checked(
        "flow rate vs the series cubic law",
        "m^3/s",
        q,
        q_exact,
        s.tolerance,
    ));
    out.metrics.push(Metric::info(
        "beta = 2 h L / (rho c_p q) per channel",
        "-",
        beta,
    ));
    out.metrics
        .push(Metric::info("channels in series", "-", channels as f64));
    out.metrics.push(Metric::checked(
        format!("outlet theta = (T_s - T_out) / (T_s - T_in) vs exp(-{channels} beta)"),
        "-",
        theta(outlet_kelvin),
        (-(channels as f64) * beta).exp(),
        s.tolerance,
    ));
    out.metrics
        .push(Metric::info("outlet temperature", "K", outlet_kelvin));
    // the domains along the chain, in x order: after k + 1 channels
    let stage = pipe.get(net);
    let topo = stage.topology();
    let fl = state.resources.get::<PoreFluid>().expect("published");
    let view = fl.heat.as_ref().expect("heat on");
    // the exchange's heat of this step reaches the domains at the start of the next
    // (FluidHeatInput): a domain's fluid now holds its heat plus that
    let pending = state
        .resources
        .get::<FluidHeatInput>()
        .map(|i| i.joules.clone())
        .unwrap_or_default();
    let steady = pipe.get(fh).steady_kelvin();
    let mut domains: Vec<(f64, f64)> = (0..topo.domain_count() as u32)
        .map(|d| {
            let c = topo.domain_centroid(&state.particles.position, d);
            if s.quasi_steady {
                return (c.x, steady[d as usize]);
            }
            let heat =
                view.domain_heat_j[d as usize] + pending.get(d as usize).copied().unwrap_or(0.0);
            (c.x, heat / (rho_c * view.domain_stored_m3[d as usize]))
        })
        .collect();
    domains.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut worst = 0.0f64;
    for (k, &(_, t)) in domains.iter().enumerate() {
        let exact = (-((k + 1) as f64) * beta).exp();
        worst = worst.max((theta(t) - exact).abs() / exact);
    }
    out.metrics.push(Metric::checked(
        "domains: largest relative error of theta after k channels vs exp(-k beta)",
        "-",
        worst,
        0.0,
        s.tolerance,
    ));
    let rd = pipe.get(fh).readout();
    out.metrics.push(Metric::info(
        "channel Reynolds number (largest)",
        "-",
        rd.max_reynolds,
    ));
    out.metrics.push(Metric::info(
        "thermal entrance length 0.05 Re Pr D_h over channel length (largest; the fully developed model wants it small)",
        "-",
        rd.max_entrance_ratio,
    ));
    out.metrics.push(Metric::info(
        "heat advection Courant number (largest per step; at most 1)",
        "-",
        max_courant,
    ));
    let fig = Figure::new(
        "fluid-temperature",
        "channel-heat: fluid temperature along the chain of channels",
        ("channels crossed", "-"),
        ("T", "K"),
    )
    .curve(
        "domains",
        CurveStyle::Points,
        domains
            .iter()
            .enumerate()
            .map(|(k, &(_, t))| ((k + 1) as f64, t))
            .collect(),
    )
    .curve(
        "outlet",
        CurveStyle::Points,
        vec![(channels as f64, outlet_kelvin)],
    )
    .curve(
        "T_s - (T_s - T_in) exp(-k beta)",
        CurveStyle::Line,
        (0..=100)
            .map(|j| {
                let k = channels as f64 * j as f64 / 100.0;
                (k, ts - (ts - tin) * (-k * beta).exp())
            })
            .collect(),
    );
    out.figures.push(fig);
    out.steps = state.clock.step;
    out.sim_time_s = state.clock.time_s;
    out.dt_s = dt;
    out.dt_bound = state.clock.dt_bound.clone();
    drop(pipe);
    out.fingerprint = state_fingerprint_all([&state]);
    ctx.progress(1.0);
    Ok(out)
}
