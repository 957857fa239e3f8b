//! `darcy-permeability`: steady flow across a bonded specimen (inlet on the left, outlet on the
//! right, top and bottom sealed) for each initial aperture; the network permeability from
//! Darcy's law `k = Q mu W / (H t dP)` (T3.1-3.2) with W the specimen length along the flow and H
//! its height; and the exact check on a regular hexagonal packing of equal disks, whose network
//! permeability is `k = w0^3 / (24 sqrt(3) R)` (derived in `crates/hydro/tests/permeability.rs`).
//!
//! The skeleton is held still (no mechanics): a permeability test at the genesis stress.

use super::fluid_param_checks;
use crate::cases::lab::{lab_checks, LabSpecimens, Rock};
use crate::cases::{pipeline_error, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel, MAX_PARTICLES};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric};
use hfdem_bonds::{install_bonds, specimen::HexBlock, InstallOptions};
use hfdem_core::{
    state_fingerprint_all, DVec2, Pipeline, StageList, State, TimeStepControl, BOND_THICKNESS_M,
};
use hfdem_hydro::{
    Boundaries, Boundary, FluidParams, FluidUpdate, HydroParams, HydroReadout, PoreNetwork,
};
use serde::{Deserialize, Serialize};

/// The exact check of `darcy-permeability`: a regular hexagonal packing of equal bonded disks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HexCheck {
    /// Disks per row (>= 8; columns x rows <= `format::MAX_PARTICLES`).
    pub columns: usize,
    /// Rows (>= 4; columns x rows <= `format::MAX_PARTICLES`).
    pub rows: usize,
    /// Disk radius, m (> 0).
    pub radius_m: f64,
}

/// `darcy-permeability` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DarcyPermeability {
    /// The rock: only `bond_gap_ratio` is read (the skeleton is held still), the other fields
    /// are refused unless at their defaults.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock, relative to the scenario file's directory.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimen (first seed).
    pub specimen: LabSpecimens,
    /// Fluid (its `initial_aperture_m` is replaced by each of `apertures_m`, and refused here
    /// unless left at its default).
    #[serde(default)]
    pub fluid: hfdem_hydro::FluidParams,
    /// Initial apertures w0 to test, m (at least one, each in (0, 1e-3]).
    pub apertures_m: Vec<f64>,
    /// Inlet minus outlet pressure, Pa (> 0); flow from left to right, top and bottom sealed.
    pub pressure_difference_pa: f64,
    /// The exact check.
    pub hex: HexCheck,
    /// Relative tolerance of the hexagonal packing's permeability against its closed form, in
    /// (0, 1].
    pub hex_tolerance: f64,
    /// Largest relative mass-balance error, in (0, 1].
    pub mass_tolerance: f64,
}

impl Case for DarcyPermeability {
    const KIND: &'static str = "darcy-permeability";
    const USES: &'static [TopLevel] = &[];
    fn instead(block: TopLevel) -> String {
        match block {
            TopLevel::Time => "(the steady flow is solved with backward-Euler steps of 1e9 s, not with the time-step control); remove it".into(),
            TopLevel::RecordEverySteps => "(its flow solves are not recorded); remove it".into(),
            other => super::unused_note(other, "setup"),
        }
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.rock_file, &self.specimen);
        fluid_param_checks(c, "setup.fluid", &self.fluid);
        unread_rock_fields(c, &self.rock);
        crate::cases::lab::one_seed(c, "setup.specimen", Self::KIND, &self.specimen);
        if self.fluid.initial_aperture_m != FluidParams::default().initial_aperture_m {
            c.unused(
                "setup.fluid.initial_aperture_m",
                "setup.fluid.initial_aperture_m: the darcy-permeability case replaces it by each of setup.apertures_m; remove it".into(),
            );
        }
        if self.fluid.broken_aperture_m != FluidParams::default().broken_aperture_m {
            c.unused(
                "setup.fluid.broken_aperture_m",
                "setup.fluid.broken_aperture_m: the darcy-permeability case breaks no bond (its skeleton is still); remove it".into(),
            );
        }
        c.list(
            "setup.apertures_m",
            &self.apertures_m,
            1,
            |w| w > 0.0 && w <= 1e-3,
            "in (0, 1e-3] m",
        );
        c.positive(
            "setup.pressure_difference_pa",
            self.pressure_difference_pa,
            " Pa",
        );
        // the hexagonal packing holds columns x rows disks, at most MAX_PARTICLES
        let most = MAX_PARTICLES as u64;
        let columns = self.hex.columns as u64;
        c.count(
            "setup.hex.columns",
            columns,
            8,
            most / 4,
            &format!("8 to {} (columns x rows <= {most} disks)", most / 4),
        );
        let rows_most = most / columns.max(8);
        c.count(
            "setup.hex.rows",
            self.hex.rows as u64,
            4,
            rows_most,
            &format!("4 to {rows_most} (columns x rows <= {most} disks)"),
        );
        c.positive("setup.hex.radius_m", self.hex.radius_m, " m");
        c.relative_tolerance("setup.hex_tolerance", self.hex_tolerance);
        c.relative_tolerance("setup.mass_tolerance", self.mass_tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// The skeleton is held still, so of the rock only `bond_gap_ratio` (which pairs are bonded,
/// hence the channels) enters: the other fields given other than their defaults are refused.
fn unread_rock_fields(c: &mut Check, rock: &Rock) {
    let d = Rock::default();
    let fields = [
        (
            "contact_modulus_pa",
            rock.contact_modulus_pa != d.contact_modulus_pa,
        ),
        (
            "contact_stiffness_ratio",
            rock.contact_stiffness_ratio != d.contact_stiffness_ratio,
        ),
        ("friction", rock.friction != d.friction),
        ("density_kg_m3", rock.density_kg_m3 != d.density_kg_m3),
        ("bonds", rock.bonds != d.bonds),
        ("local_damping", rock.local_damping != d.local_damping),
    ];
    for (name, given) in fields {
        if given {
            let at = format!("setup.rock.{name}");
            let message = format!(
                "{at}: the darcy-permeability case holds the skeleton still (no mechanics), so of the rock only setup.rock.bond_gap_ratio is read; remove it"
            );
            c.unused(&at, message);
        }
    }
}

/// A steady state of the network on a still skeleton: backward-Euler steps with a step far
/// beyond the network's diffusion time until the flow out equals the flow in.
pub fn steady_flow(
    state: &mut State,
    fluid: FluidParams,
    dp: f64,
) -> Result<(PoreNetwork, HydroReadout, f64), ScenarioError> {
    let mut hp = HydroParams::new(fluid);
    hp.update = FluidUpdate::Implicit;
    hp.pressure_forces = false;
    hp.boundaries = Boundaries {
        left: Boundary::Drained { pressure_pa: dp },
        right: Boundary::Drained { pressure_pa: 0.0 },
        ..Boundaries::sealed()
    };
    // the network alone: no mechanics, a step far beyond the diffusion time
    let mut stages = StageList::new();
    let net = stages.add(PoreNetwork::new(hp));
    let mut pipe =
        Pipeline::build(stages, TimeStepControl::Fixed(1e9), state).map_err(pipeline_error)?;
    let (mut last_out, mut last_in) = (0.0, 0.0);
    let mut q = f64::NAN;
    for _ in 0..40 {
        pipe.step(state).map_err(pipeline_error)?;
        let r = pipe.get(net).readout();
        let (qo, qi) = (
            (r.outflow_m3 - last_out) / state.clock.dt_s,
            (r.inflow_m3 - last_in) / state.clock.dt_s,
        );
        last_out = r.outflow_m3;
        last_in = r.inflow_m3;
        q = qo;
        if qo > 0.0 && ((qo - qi) / qo).abs() < 1e-9 {
            break;
        }
    }
    let readout = pipe.get(net).readout().clone();
    Ok((pipe.into_stage(net), readout, q))
}

/// Domain centroids (mean of the polygon's centres).
fn centroids(net: &PoreNetwork, state: &State) -> Vec<DVec2> {
    let t = net.topology();
    (0..t.domain_count() as u32)
        .map(|d| t.domain_centroid(&state.particles.position, d))
        .collect()
}

/// The hexagonal packing's permeability from the interior pressure gradient and the flux
/// through the mid-line, and the largest departure of the interior field from a line, Pa.
fn hex_permeability(
    net: &PoreNetwork,
    state: &State,
    fluid: &FluidParams,
    height: f64,
) -> (f64, f64) {
    let cs = centroids(net, state);
    let p = net.pressures();
    let (xmin, xmax) = cs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, c| {
        (a.0.min(c.x), a.1.max(c.x))
    });
    let w = xmax - xmin;
    let pts: Vec<(f64, f64)> = cs
        .iter()
        .zip(p)
        .filter(|(c, _)| c.x > xmin + 0.3 * w && c.x < xmin + 0.7 * w)
        .map(|(c, &pr)| (c.x, pr))
        .collect();
    let x: Vec<f64> = pts.iter().map(|q| q.0).collect();
    let y: Vec<f64> = pts.iter().map(|q| q.1).collect();
    let (a, b) = hfdem_lab::fit_line(&x, &y);
    let worst = pts
        .iter()
        .map(|q| (q.1 - (a + b * q.0)).abs())
        .fold(0.0, f64::max);
    // flux through the mid-line from the channels that cross it
    let q = net.flow_across_x(state, 0.5 * (xmin + xmax) + 1e-9 * w);
    (
        fluid.viscosity_pa_s * q / (height * BOND_THICKNESS_M * -b),
        worst,
    )
}

/// Runs the case.
pub fn run(
    _sc: &Scenario,
    s: &DarcyPermeability,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let (rock, sp) = crate::cases::lab::first_specimen(&s.rock, &s.rock_file, &s.specimen, ctx)?;
    let size = sp.packing.box_size_m;
    let mut out = CaseOutcome {
        particles: sp.state.particles.len(),
        ..Default::default()
    };
    let mut finals = Vec::new();
    let mut fig = Figure::new(
        "permeability",
        "network permeability of the bonded specimen against the initial aperture",
        ("w0", "m"),
        ("k", "m^2"),
    )
    .log_x()
    .log_y();
    let mut points = Vec::new();
    let n = s.apertures_m.len();
    for (k, &w0) in s.apertures_m.iter().enumerate() {
        let mut state = sp.state.clone();
        let fluid = FluidParams {
            initial_aperture_m: w0,
            ..s.fluid.clone()
        };
        let (net, r, q) = steady_flow(&mut state, fluid, s.pressure_difference_pa)?;
        finals.push(state.clone());
        let perm = q * s.fluid.viscosity_pa_s * size.x
            / (size.y * BOND_THICKNESS_M * s.pressure_difference_pa);
        out.metrics
            .push(Metric::info(format!("k (w0 = {w0:e} m)"), "m^2", perm));
        out.metrics.push(Metric::info(
            format!("flow rate Q (w0 = {w0:e} m)"),
            "m^3/s",
            q,
        ));
        // over the fluid that passed through (the store is a few mm^3; the flow over the
        // 1e9 s steps is far more)
        out.metrics.push(Metric::checked(
            format!("mass balance error over the inflow (w0 = {w0:e} m)"),
            "-",
            r.mass_balance_residual_m3() / r.inflow_m3.abs().max(f64::MIN_POSITIVE),
            0.0,
            s.mass_tolerance,
        ));
        out.metrics.push(Metric::info(
            format!("domains (w0 = {w0:e} m)"),
            "-",
            net.topology().domain_count() as f64,
        ));
        points.push((w0, perm));
        out.steps += state.clock.step;
        ctx.progress((k + 1) as f64 / (n + 1) as f64);
    }
    // k ~ w0^3 between the apertures
    if points.len() >= 2 {
        let (a, b) = (points[0], points[points.len() - 1]);
        out.metrics.push(Metric::compared(
            "exponent of k against w0 (cubic law: 3; exact while no contact closes the channels)",
            "-",
            (b.1 / a.1).ln() / (b.0 / a.0).ln(),
            3.0,
        ));
    }
    fig = fig.curve("bonded specimen", CurveStyle::Points, points.clone());
    // the exact check
    let h = s.hex;
    let mut hex = State::new(vec![hfdem_lab::rock_material(&rock)]);
    HexBlock {
        columns: h.columns,
        rows: h.rows,
        radius_m: h.radius_m,
        origin: DVec2::ZERO,
        material: 0,
    }
    .push(&mut hex, rock.density_kg_m3);
    install_bonds(
        &mut hex,
        &rock.bonds,
        &InstallOptions {
            gap_tolerance_m: 1e-9 * h.radius_m,
            seed: 1,
        },
    )
    .map_err(|e| ScenarioError::Setup(format!("setup.hex: {e}")))?;
    let w0 = s.apertures_m[0];
    let fluid = FluidParams {
        initial_aperture_m: w0,
        ..s.fluid.clone()
    };
    let (net, _, _) = steady_flow(&mut hex, fluid.clone(), s.pressure_difference_pa)?;
    let height = (h.rows as f64 - 1.0) * 3f64.sqrt() * h.radius_m;
    let (k_net, worst) = hex_permeability(&net, &hex, &fluid, height);
    let k_exact = w0.powi(3) / (24.0 * 3f64.sqrt() * h.radius_m);
    out.metrics.push(Metric::checked(
        format!("hexagonal packing k vs w0^3 / (24 sqrt(3) R) (w0 = {w0:e} m)"),
        "m^2",
        k_net,
        k_exact,
        s.hex_tolerance,
    ));
    out.metrics.push(Metric::info(
        "hexagonal packing: interior field's largest departure from linear (fraction of dP)",
        "-",
        worst / s.pressure_difference_pa,
    ));
    let r_mean = sp.state.particles.radius.iter().sum::<f64>() / sp.state.particles.len() as f64;
    fig = fig.curve(
        format!(
            "hexagonal packing closed form, R = mean radius {:.3} mm",
            r_mean * 1e3
        ),
        CurveStyle::Line,
        points
            .iter()
            .map(|&(w, _)| (w, w.powi(3) / (24.0 * 3f64.sqrt() * r_mean)))
            .collect(),
    );
    out.figures.push(fig);
    finals.push(hex);
    out.fingerprint = state_fingerprint_all(finals.iter());
    ctx.progress(1.0);
    Ok(out)
}
