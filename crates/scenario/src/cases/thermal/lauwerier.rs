//! `lauwerier`: cold fluid injected into one fracture between two hot bonded rock blocks; the
//! fluid temperature along the fracture over time against the Lauwerier (1955) closed form.
//!
//! ## The closed form
//!
//! A fracture (flow `q` per metre of depth, m^2/s) between two rock half-spaces at `T_0`; from
//! `t = 0` fluid enters at `x = 0` at `T_in`. Lauwerier's assumptions: heat crosses the rock
//! normal to the fracture only (no conduction along x), the fluid takes the temperature of the
//! fracture faces, conducts nothing along the fracture, and its own heat storage is neglected but
//! for its arrival delay. With `theta = (T_0 - T) / (T_0 - T_in)`:
//!
//! ```text
//! rock:   d theta_r / dt = kappa_r d^2 theta_r / dz^2,    theta_r(z = 0) = theta_f(x, t)
//! fluid:  rho_w c_w q d theta_f / dx = 2 k_r d theta_r / dz (z = 0)     (two faces)
//! ```
//!
//! Laplace-transforming in `t` (`theta_r ~ exp(-z sqrt(s / kappa_r))`), the fluid's equation
//! gives `theta_f^ = exp(-2 k_r x sqrt(s / kappa_r) / (rho_w c_w q)) / s`, whose inverse is
//!
//! ```text
//! theta_f(x, t) = erfc( k_r x / (rho_w c_w q sqrt(kappa_r (t - t_x))) )   for t > t_x, else 0
//! ```
//!
//! with `t_x` the fluid's arrival time at `x` (its pore volume up to `x` over `q`). Lauwerier
//! (1955), Appl. Sci. Res. A5:145, in the thin-fracture limit; the same form as Gringarten &
//! Witherspoon (1975), Eq. 7, with one fracture.
//!
//! ## The model
//!
//! A hexagonal lattice of bonded disks (`columns` per row, `2 m` rows), impermeable (`w0 = 0`);
//! the diagonal bonds between rows `m - 1` and `m` are broken (a crack of residual aperture
//! `aperture_m`): the pores between those rows are a chain of channels from the left edge
//! (drained at `inlet_pressure_pa`, fluid at `T_in`) to the right (drained at 0). The rock
//! conducts through its bonds only (the broken pairs carry no pipe), with `eta` from its `k` on
//! the hexagonal lattice; its capacity per area is the lattice's, `C = rho c pi / (2 sqrt 3)`,
//! so `kappa_r = k / C`. The exchange is the study's convective model (`FractureHeat`, two-way),
//! whose finite `h` and the first particle row's distance `sqrt(3) R / 2` from the fracture
//! plane are the model's departures from the closed form's perfect contact; the rock's
//! conduction along x is what the closed form neglects. The outer rows are held at `T_0`
//! (the half-spaces' far field: the block must be deep enough, `m sqrt(3) R >> sqrt(kappa t)`).
//!
//! Measured at each time: every fracture pore's fluid temperature (its heat, with the exchange's
//! heat of the step, over its store) against the closed form at its centroid's distance from
//! the inlet, where the fluid has arrived; the metric is the largest difference in `theta`.

use super::{hex_eta_k_per_w_m, hex_strip, material_checks, ThermalMaterial};
use crate::cases::thermal::channel_heat::ChannelFluid;
use crate::cases::{build, pipeline_error, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel, MAX_PARTICLES};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric};

use hfdem_core::{state_fingerprint_all, Crack, CrackKind, DVec2, StageList};
use hfdem_hydro::{FluidHeatInput, FluidParams, PoreFluid, PoreNetwork};
use hfdem_thermal::{
    Conduction, ConductionParams, Coupling, FractureHeat, ParticleSet, PipeResistance,
    ThermalBoundary, ThermalState,
};
use serde::{Deserialize, Serialize};

/// `lauwerier` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lauwerier {
    /// Disk radius `R`, m (> 0).
    pub radius_m: f64,
    /// Disks per row, 4 to 100000.
    pub columns: usize,
    /// Rows on each side of the fracture `m`, 3 to 100000.
    pub rows_each_side: usize,
    /// Aperture of the fracture's channels, m, in (0, 1e-3].
    pub aperture_m: f64,
    /// The rock's thermal properties.
    #[serde(default)]
    pub rock: ThermalMaterial,
    /// The fluid.
    #[serde(default)]
    pub fluid: ChannelFluid,
    /// Pressure at the inlet (left) edge, Pa, in (0, 1e9]; the outlet is at 0.
    pub inlet_pressure_pa: f64,
    /// Temperature of the rock at the start (and of its outer rows, held), K.
    pub rock_kelvin: f64,
    /// Temperature of the injected fluid, K (different from the rock's).
    pub inlet_kelvin: f64,
    /// Times of the comparisons, s (at least one, each > 0).
    pub times_s: Vec<f64>,
    /// Largest difference in `theta` from the closed form, in (0, 1].
    pub tolerance: f64,
    /// Whether to run the block again at half the inlet pressure (half the flow: a front half
    /// as long, so the rock's conduction along the fracture, which the closed form neglects,
    /// counts four times more), its departures reported, not judged.
    #[serde(default)]
    pub half_flow_comparison: bool,
}

impl Case for Lauwerier {
    const KIND: &'static str = "lauwerier";
    const USES: &'static [TopLevel] = &[TopLevel::Time];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block)
    }
    fn validate(&self, sc: &Scenario, c: &mut Check) {
        c.positive("setup.radius_m", self.radius_m, " m");
        c.count(
            "setup.columns",
            self.columns as u64,
            4,
            100_000,
            "4 to 100000",
        );
        c.count(
            "setup.rows_each_side",
            self.rows_each_side as u64,
            3,
            100_000,
            "3 to 100000",
        );
        let n = (self.columns as u64).saturating_mul(2 * self.rows_each_side as u64);
        if n > MAX_PARTICLES as u64 {
            c.error(
                "setup.columns".into(),
                format!("{}", self.columns),
                format!("columns x 2 rows_each_side <= {MAX_PARTICLES} disks (this block: {n})"),
            );
        }
        material_checks(c, "setup.rock", &self.rock);
        let flow = self.flow(self.inlet_pressure_pa);
        super::fracture_flow_checks(sc, c, &flow, "setup.rock_kelvin", self.rock_kelvin);
        c.list("setup.times_s", &self.times_s, 1, |t| t > 0.0, "> 0 s");
        c.relative_tolerance("setup.tolerance", self.tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

impl Lauwerier {
    fn flow(&self, inlet_pressure_pa: f64) -> super::FractureFlow {
        super::FractureFlow {
            aperture_m: self.aperture_m,
            fluid: self.fluid,
            inlet_pressure_pa,
            inlet_kelvin: self.inlet_kelvin,
        }
    }
}

/// The closed form's `theta_f` at distance `x` and time `t` since the fluid arrived there.
fn lauwerier_theta(k_r: f64, kappa_r: f64, rho_c_w: f64, q: f64, x: f64, t_since: f64) -> f64 {
    if t_since <= 0.0 {
        return 0.0;
    }
    libm::erfc(k_r * x / (rho_c_w * q * (kappa_r * t_since).sqrt()))
}

/// Runs the case: the judged flow, and the same block at half its inlet pressure when asked.
pub fn run(
    sc: &Scenario,
    s: &Lauwerier,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let mut out = CaseOutcome::default();
    let share = if s.half_flow_comparison { 0.5 } else { 1.0 };
    let mut finals = vec![simulate(
        sc,
        s,
        s.inlet_pressure_pa,
        None,
        &mut out,
        ctx,
        (0.0, share),
    )?];
    if s.half_flow_comparison {
        finals.push(simulate(
            sc,
            s,
            0.5 * s.inlet_pressure_pa,
            Some("half flow"),
            &mut out,
            ctx,
            (share, 1.0),
        )?);
    }
    out.fingerprint = state_fingerprint_all(finals.iter());
    ctx.progress(1.0);
    Ok(out)
}

/// One run at `inlet_pressure_pa`: its metrics (judged when `label` is `None`, reported with
/// the label otherwise) and figure go to `out`; returns the final state.
#[allow(clippy::too_many_arguments)]
fn simulate(
    sc: &Scenario,
    s: &Lauwerier,
    inlet_pressure_pa: f64,
    label: Option<&str>,
    out: &mut CaseOutcome,
    ctx: &mut CaseContext,
    progress: (f64, f64),
) -> Result<hfdem_core::State, ScenarioError> {
    let tag = label.map_or(String::new(), |l| format!(" ({l})"));
    let r = s.radius_m;
    let (nx, m) = (s.columns, s.rows_each_side);
    let mut state = hex_strip(nx, 2 * m, r, s.rock.density_kg_m3);
    let np = state.particles.len();
    let h = 3f64.sqrt() * r;
    // the fracture: the bonds between rows m - 1 and m broken (cracks of the log)
    let y_frac = (m as f64 - 0.5) * h;
    for k in 0..state.bonds.len() {
        let (i, j) = (state.bonds.i[k] as usize, state.bonds.j[k] as usize);
        let (yi, yj) = (state.particles.position[i].y, state.particles.position[j].y);
        if (yi - y_frac) * (yj - y_frac) < 0.0 {
            state.bonds.intact[k] = false;
            let (pi, pj) = (state.particles.position[i], state.particles.position[j]);
            let d = pj - pi;
            state.cracks.push(Crack {
                time_s: 0.0,
                step: 0,
                location_m: 0.5 * (pi + pj),
                orientation_rad: (d.y.atan2(d.x) + 0.5 * std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::PI),
                length_m: 2.0 * state.bonds.radius_m[k],
                kind: CrackKind::Tensile,
                particles: [i as u32, j as u32],
                bond: k as u32,
                sigma_max_pa: 0.0,
                tau_max_pa: 0.0,
            });
        }
    }
    state.resources.insert_particle_data(ThermalState::uniform(
        np,
        s.rock_kelvin,
        s.rock.specific_heat_j_kg_k,
    ));
    let f = s.fluid;
    let rho_c = f.density_kg_m3 * f.specific_heat_j_kg_k;
    let hp = super::fracture_flow_hydro(
        &s.flow(inlet_pressure_pa),
        FluidParams {
            initial_aperture_m: 0.0,
            broken_aperture_m: s.aperture_m,
            ..FluidParams::default()
        },
        s.rock_kelvin,
        true,
    );
    let top = (2 * m - 1) as f64 * h;
    let row_box = |y: f64| ParticleSet::Region {
        min_m: DVec2::new(-2.0 * r, y - 0.25 * h),
        max_m: DVec2::new(2.0 * r * nx as f64 + 2.0 * r, y + 0.25 * h),
    };
    let mut stages = StageList::new();
    let net = stages.add(PoreNetwork::new(hp));
    let fh = stages.add(FractureHeat::new(super::fracture_heat_params(
        &f,
        Coupling::TwoWay,
    )));
    stages.add(Conduction::new(ConductionParams {
        resistance: PipeResistance::Uniform {
            eta_k_per_w_m: hex_eta_k_per_w_m(r, s.rock.conductivity_w_m_k),
        },
        initial_kelvin: s.rock_kelvin,
        specific_heat_j_kg_k: s.rock.specific_heat_j_kg_k,
        boundaries: vec![
            ThermalBoundary::held(row_box(0.0), s.rock_kelvin),
            ThermalBoundary::held(row_box(top), s.rock_kelvin),
        ],
        cracks_insulate: true,
        ..ConductionParams::default()
    }));
    let mut pipe = build(sc, &mut state, stages, ctx)?;
    // the continuum
    let k_r = s.rock.conductivity_w_m_k;
    let capacity = s.rock.density_kg_m3 * s.rock.specific_heat_j_kg_k * std::f64::consts::PI
        / (2.0 * 3f64.sqrt());
    let kappa_r = k_r / capacity;
    let mut times = s.times_s.clone();
    times.sort_by(f64::total_cmp);
    let end = *times.last().expect("validated");
    out.particles = out.particles.max(np);
    let mut fig = Figure::new(
        format!(
            "fracture-temperature{}",
            label.map_or(String::new(), |l| format!("-{}", l.replace(' ', "-")))
        ),
        format!(
            "lauwerier{tag}: fluid temperature along the fracture, pores against the closed form"
        ),
        ("x from the inlet", "m"),
        ("theta = (T_0 - T) / (T_0 - T_in)", "-"),
    );
    let x_inlet = 0.5 * r; // the left diagonal's midpoint, between x = 0 and x = R
    let mut max_courant = 0.0f64;
    let mut q_measured = f64::NAN;
    let mut since = 0u32;
    for &t in &times {
        while state.clock.time_s + 0.5 * state.clock.dt_s < t {
            pipe.step(&mut state).map_err(pipeline_error)?;
            let fl = state.resources.get::<PoreFluid>().expect("published");
            max_courant = max_courant.max(fl.heat.as_ref().map_or(0.0, |h| h.max_courant));
            since += 1;
            if since >= 200 {
                since = 0;
                ctx.progress(progress.0 + (progress.1 - progress.0) * state.clock.time_s / end);
            }
        }
        // the fracture's pores: the domains that moved fluid, in x order, with their stores
        let fl = state.resources.get::<PoreFluid>().expect("published");
        let v = fl.heat.as_ref().expect("heat on");
        let dt = state.clock.dt_s;
        let pending = state
            .resources
            .get::<FluidHeatInput>()
            .map(|i| i.joules.clone())
            .unwrap_or_default();
        let mut carries = vec![0.0f64; v.domain_heat_j.len()];
        let mut q_in = 0.0;
        for e in 0..v.moved_m3.len() {
            let mv = v.moved_m3[e].abs();
            for d in [v.domain_a[e], v.domain_b[e]] {
                if d != u32::MAX {
                    carries[d as usize] = carries[d as usize].max(mv);
                }
            }
            if v.domain_b[e] == u32::MAX && v.moved_m3[e] < 0.0 {
                q_in += -v.moved_m3[e] / dt;
            }
        }
        q_measured = q_in;
        let topo = pipe.get(net).topology();
        let mut pores: Vec<(f64, f64, f64)> = Vec::new();
        for d in 0..v.domain_heat_j.len() {
            if carries[d] > 0.0 {
                let c = topo.domain_centroid(&state.particles.position, d as u32);
                let heat = v.domain_heat_j[d] + pending.get(d).copied().unwrap_or(0.0);
                let temp = heat / (rho_c * v.domain_stored_m3[d]);
                pores.push((c.x - x_inlet, temp, v.domain_stored_m3[d]));
            }
        }
        pores.sort_by(|a, b| a.0.total_cmp(&b.0));
        let theta = |temp: f64| (s.rock_kelvin - temp) / (s.rock_kelvin - s.inlet_kelvin);
        let mut worst = 0.0f64;
        let mut arrived = 0.0;
        let mut points = Vec::new();
        for &(x, temp, store) in &pores {
            // the fluid reaches a pore's centre after half its store more
            let t_x = (arrived + 0.5 * store) / q_in;
            arrived += store;
            let exact = lauwerier_theta(k_r, kappa_r, rho_c, q_in, x, state.clock.time_s - t_x);
            worst = worst.max((theta(temp) - exact).abs());
            points.push((x, theta(temp)));
        }
        let name =
            format!("largest |theta - theta_Lauwerier| along the fracture at t = {t} s{tag}");
        out.metrics.push(match label {
            None => Metric::checked(name, "-", worst, 0.0, s.tolerance),
            Some(_) => Metric::info(name, "-", worst),
        });
        let length = pores.last().map_or(0.0, |p| p.0);
        fig = fig
            .curve(format!("pores, t = {t} s"), CurveStyle::Points, points)
            .curve(
                format!("Lauwerier, t = {t} s"),
                CurveStyle::Line,
                (0..=200)
                    .map(|j| {
                        let x = length * j as f64 / 200.0;
                        (
                            x,
                            lauwerier_theta(k_r, kappa_r, rho_c, q_in, x, state.clock.time_s),
                        )
                    })
                    .collect(),
            );
        let depth = (kappa_r * state.clock.time_s).sqrt();
        out.metrics.push(Metric::info(
            format!(
                "diffusion length sqrt(kappa_r t) over the block's half height at t = {t} s{tag}"
            ),
            "-",
            depth / (m as f64 * h),
        ));
    }
    out.figures.push(fig);
    out.metrics.push(Metric::info(
        format!("flow rate in the fracture q{tag}"),
        "m^2/s",
        q_measured,
    ));
    if label.is_none() {
        out.metrics.push(Metric::info(
            "rock diffusivity kappa_r = k / C",
            "m^2/s",
            kappa_r,
        ));
    }
    let rd = pipe.get(fh).readout();
    out.metrics.push(Metric::info(
        format!("channel Reynolds number (largest){tag}"),
        "-",
        rd.max_reynolds,
    ));
    out.metrics.push(Metric::info(
        format!("thermal entrance length over channel length (largest){tag}"),
        "-",
        rd.max_entrance_ratio,
    ));
    out.metrics.push(Metric::info(
        format!("heat advection Courant number (largest per step; at most 1){tag}"),
        "-",
        max_courant,
    ));
    out.metrics.push(Metric::info(
        format!("heat the fluid took from the rock{tag}"),
        "J",
        rd.to_fluid_j,
    ));
    out.steps += state.clock.step;
    out.sim_time_s += state.clock.time_s;
    out.dt_s = state.clock.dt_s;
    out.dt_bound = state.clock.dt_bound.clone();
    drop(pipe);
    Ok(state)
}
