//! The hydraulic cases of the bonded rock (`darcy-permeability`, `hydrofrac`,
//! `hydrofrac-viscosity`, `hydrofrac-loading-rate`): the block with its borehole, confinement by
//! servo walls, the injection run with the pore-network stage of `hfdem-hydro`, and the
//! analysis of the fracture it leaves (crack cloud axis, length, wetted length, speed, branches,
//! principal stress directions: the measurements are the lab library's, `hfdem-lab`, re-exported
//! here).

pub mod darcy;
pub mod hydrofrac;
pub mod loading_rate;
pub mod sweeps;
pub mod viscosity;

use super::lab::{genesis_for, specimen_path, LabSpecimens, Rock};
use super::{build, lab_error, pipeline_error, with_lab, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{Colour, MapFigure, MapSegment};
use hfdem_core::{state_fingerprint, Crack, CrackKind, DVec2, Pipeline, State};
use hfdem_hydro::{
    Borehole, BoreholeLoading, Boundaries, DomainView, HydroParams, HydroReadout, PoreNetwork,
};
pub use hfdem_lab::{
    arms, crack_axis, extent_along, most_compressive, particle_stresses, span_along, tip_speed,
};
use hfdem_lab::{bonded_stages, specimen};
use hfdem_specimen::{
    load_or_generate, read_frame, unbalanced_force_ratio, AxisControl, FrameWalls, LoadFrame,
};
use hydrofrac::Hydrofrac;
use serde::{Deserialize, Serialize};

/// Where the tensile strength `T` of the breakdown references comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TensionSource {
    /// A given value.
    Given {
        /// T, Pa (> 0).
        tensile_strength_pa: f64,
    },
    /// A direct tension test of the same rock (the first seed of `specimen`).
    DirectTension {
        /// The tension specimens.
        specimen: LabSpecimens,
        /// Strain rate of the grips, 1/s (> 0).
        strain_rate_1_s: f64,
        /// Grip depth, largest radii (> 0).
        grip_depth_radii: f64,
    },
}

/// The fluid block of a hydraulic case at `path`, through the stage's own range checks.
pub(crate) fn fluid_param_checks(c: &mut Check, path: &str, f: &hfdem_hydro::FluidParams) {
    let p = hfdem_hydro::HydroParams::new(f.clone());
    if let Err(msg) = p.validate() {
        stage_error(c, &msg, "fluid", path);
    }
}

/// The fluid update scheme at `path` (`setup.update`), through the stage's range checks.
pub(crate) fn update_checks(c: &mut Check, path: &str, update: hfdem_hydro::FluidUpdate) {
    let mut p = hfdem_hydro::HydroParams::new(hfdem_hydro::FluidParams::default());
    p.update = update;
    if let Err(msg) = p.validate() {
        stage_error(c, &msg, "update", path);
    }
}

/// The borehole loading at `path` (`setup.injection`): the stages of a `Staged` loading (at
/// least one, each `until_s` later than the one before, the first after 0), then the stage's
/// range checks.
pub(crate) fn injection_checks(c: &mut Check, path: &str, loading: &BoreholeLoading) {
    if let BoreholeLoading::Staged { stages } = loading {
        c.non_empty(&format!("{path}.stages"), stages.len(), "stage");
        if stages.is_empty() {
            return;
        }
        let mut before = 0.0;
        for (k, st) in stages.iter().enumerate() {
            c.range(
                &format!("{path}.stages[{k}].until_s"),
                st.until_s,
                st.until_s > before,
                &format!("> {before} s (later than the stage before; the first after 0)"),
            );
            if st.until_s.is_finite() {
                before = st.until_s.max(before);
            }
        }
    }
    let mut p = hfdem_hydro::HydroParams::new(hfdem_hydro::FluidParams::default());
    p.borehole = Some(Borehole {
        centre_m: DVec2::ZERO,
        loading: loading.clone(),
    });
    if let Err(msg) = p.validate() {
        stage_error(c, &msg, "borehole", path);
    }
}

/// A message of the pore-network stage's `HydroParams::validate`, `from.x = v is outside the
/// valid range lo ..= hi`, as the error of the field `path.x`.
fn stage_error(c: &mut Check, msg: &str, from: &str, path: &str) {
    let (field, rest) = msg.split_once(" = ").unwrap_or((msg, ""));
    let field = field.strip_prefix(from).unwrap_or(field);
    let (value, valid) = match rest.split_once(" is outside the valid range ") {
        Some((value, range)) => (value.to_string(), range.to_string()),
        // a relation the stage checks (a stage later than the one before): its whole message
        None => (rest.to_string(), msg.to_string()),
    };
    c.error(format!("{path}{field}"), value, valid);
}

/// What a hydraulic case does instead of the top-level block it does not use: as the lab
/// cases (`super::lab::unused_note`).
pub(crate) fn unused_note(block: TopLevel, setup: &str) -> String {
    super::lab::unused_note(block, setup)
}

/// One sample of the borehole during injection.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time since injection started, s.
    pub time_s: f64,
    /// Borehole pressure, Pa (NaN once the borehole opened to the outside).
    pub pressure_pa: f64,
    /// Tensile cracks since injection started.
    pub tensile: u64,
    /// Shear cracks since injection started.
    pub shear: u64,
    /// Cracks of the injection that belong to the fracture grown from the borehole wall.
    pub fracture: u64,
    /// Fluid injected, m^3 (t = 1 m).
    pub injected_m3: f64,
    /// Wall time since the confinement started, s (a run time, not a result: it differs
    /// between runs and hosts).
    pub wall_s: f64,
}

impl Sample {
    /// All cracks since injection started.
    pub fn cracks(&self) -> u64 {
        self.tensile + self.shear
    }
}

/// How the start state was reached (reported by every hydraulic-fracturing case).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StartReport {
    /// Steps of the confinement.
    pub confine_steps: u64,
    /// Unbalanced force ratio at the end of the confinement.
    pub confine_ratio: f64,
    /// Largest relative wall stress error at the end of the confinement.
    pub confine_stress_error: f64,
    /// Cracks made by the confinement.
    pub confine_cracks: usize,
    /// Borehole pressure the easing brought the borehole to, Pa.
    pub start_pressure_pa: f64,
    /// Steps of the easing and the hold after it (0: no easing).
    pub ease_steps: u64,
    /// Unbalanced force ratio at the end of the hold.
    pub hold_ratio: f64,
    /// Largest relative wall stress error at the end of the hold.
    pub hold_stress_error: f64,
    /// Cracks made by the easing and the hold.
    pub ease_cracks: usize,
}

/// One point of the fracture's evolution.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Growth {
    /// Time since injection started, s.
    pub time_s: f64,
    /// Tip-to-tip length of the borehole fracture, m.
    pub length_m: f64,
    /// Tip-to-tip extent of its wet domains, m.
    pub wetted_length_m: f64,
    /// Tips of the fracture: 2 with cracks on both sides of the borehole along its axis, 1 for
    /// a single wing (0 without a fracture).
    pub tips: usize,
}

impl Growth {
    /// The dry (un-wetted) zone per tip, m: the length the wet domains do not reach, shared
    /// among the tips.
    pub fn dry_tip_m(&self) -> f64 {
        (self.length_m - self.wetted_length_m).max(0.0) / self.tips.max(1) as f64
    }
}

/// Tips of a fracture of `cracks` along `axis` from a borehole at `centre`: the sides holding
/// cracks (2 for two wings, 1 for one, 0 for none).
pub fn tips_along(cracks: &[Crack], centre: DVec2, axis: DVec2) -> usize {
    let (mut plus, mut minus) = (false, false);
    for c in cracks {
        let s = (c.location_m - centre).dot(axis);
        plus |= s > 0.0;
        minus |= s < 0.0;
    }
    plus as usize + minus as usize
}

/// What one injection run left.
pub struct Injection {
    /// Borehole samples.
    pub samples: Vec<Sample>,
    /// Why the run stopped.
    pub stop_reason: String,
    /// The final state.
    pub state: State,
    /// Cracks formed before injection (confinement, easing, hold).
    pub cracks_before: usize,
    /// How the start state was reached.
    pub start: StartReport,
    /// Borehole centre, m.
    pub centre: DVec2,
    /// Half the block side (the smaller), m.
    pub half_size_m: f64,
    /// The borehole radius as the nearest particle surface to the centre at the start, m.
    pub borehole_radius_m: f64,
    /// The network at the end.
    pub domains: Vec<DomainView>,
    /// The fluid readout at the end.
    pub readout: HydroReadout,
    /// Largest disk radius, m.
    pub r_max_m: f64,
    /// Wall time of each stage during the injection, `(name, s)`.
    pub stage_timings: Vec<(String, f64)>,
    /// Steps of the injection.
    pub injection_steps: u64,
    /// Direction of sigma_max (x or y).
    pub sigma_max_direction: DVec2,
    /// A domain whose pressure is at least this is wet (the closure stress sigma_min), Pa.
    pub wet_pressure_pa: f64,
    /// Length and wetted length of the borehole fracture through the injection.
    pub growth: Vec<Growth>,
}

impl Injection {
    /// Cracks formed during injection.
    pub fn injection_cracks(&self) -> &[Crack] {
        &self.state.cracks.all()[self.cracks_before..]
    }

    /// Which of the injection's cracks belong to the fracture grown from the borehole wall.
    pub fn fracture_membership(&self) -> Vec<bool> {
        borehole_fracture(
            self.injection_cracks(),
            self.centre,
            self.borehole_radius_m,
            self.r_max_m,
        )
    }
}

/// The direct tensile strength `T` of the breakdown references, Pa.
pub fn tensile_strength(
    sc: &Scenario,
    rock: &Rock,
    source: &TensionSource,
    ctx: &mut CaseContext,
) -> Result<f64, ScenarioError> {
    match source {
        TensionSource::Given {
            tensile_strength_pa,
        } => Ok(*tensile_strength_pa),
        TensionSource::DirectTension {
            specimen: sp,
            strain_rate_1_s,
            grip_depth_radii,
        } => {
            let seed = sp.seeds[0];
            let g = genesis_for(sp, seed);
            let path = specimen_path(ctx, sp, seed, None);
            let t = with_lab(sc, ctx, |run| {
                let spec = specimen(rock, &g, &path, None)?;
                hfdem_lab::direct_tension(rock, spec, *grip_depth_radii, *strain_rate_1_s, run)
            })?;
            Ok(t.peak_pa)
        }
    }
}

/// The cracks of a fracture grown from the borehole wall: those within two disk layers of the
/// wall (at most `r_wall + 4 r_max` from the centre, a crack's location being the contact point
/// of its bond: the hoop stress peaks at the wall but the first bond to fail can be one layer
/// in), and every crack linked to them through a chain of cracks at
/// most `3 r_max` apart (neighbouring bonds on a crack path are about one disk diameter apart).
/// Cracks elsewhere (at a corner of the block, in the confinement's damage) are not part of it.
pub fn borehole_fracture(cracks: &[Crack], centre: DVec2, r_wall: f64, r_max: f64) -> Vec<bool> {
    let n = cracks.len();
    let mut member = vec![false; n];
    if n == 0 {
        return member;
    }
    let link = 3.0 * r_max;
    // cells of side `link`: a linked pair lies in the same or a neighbouring cell
    let cell = |p: DVec2| ((p.x / link).floor() as i64, (p.y / link).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<u32>> =
        std::collections::HashMap::new();
    for (k, c) in cracks.iter().enumerate() {
        grid.entry(cell(c.location_m)).or_default().push(k as u32);
    }
    let mut stack: Vec<u32> = Vec::new();
    for (k, c) in cracks.iter().enumerate() {
        if (c.location_m - centre).length() <= r_wall + 4.0 * r_max {
            member[k] = true;
            stack.push(k as u32);
        }
    }
    while let Some(k) = stack.pop() {
        let p = cracks[k as usize].location_m;
        let (cx, cy) = cell(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(list) = grid.get(&(cx + dx, cy + dy)) else {
                    continue;
                };
                for &m in list {
                    if !member[m as usize] && (cracks[m as usize].location_m - p).length() <= link {
                        member[m as usize] = true;
                        stack.push(m);
                    }
                }
            }
        }
    }
    member
}

/// The largest relative error of the wall stresses against `target`.
fn stress_error(state: &State, walls: &FrameWalls, size: DVec2, target: DVec2) -> f64 {
    let r = read_frame(state, walls, size).stress_pa;
    (r.x / target.x - 1.0)
        .abs()
        .max((r.y / target.y - 1.0).abs())
}

/// Runs blocks of 50 steps until the unbalanced force ratio is below `st`'s ratio and the wall
/// stresses are within its tolerance of `target` at two block ends in a row (at most its
/// `max_steps`);
/// returns the steps run, the last ratio and the last stress error, or `None` when the criteria
/// were not met.
fn equilibrate(
    pipe: &mut Pipeline,
    state: &mut State,
    walls: &FrameWalls,
    size: DVec2,
    target: DVec2,
    st: &hydrofrac::StartProtocol,
) -> Result<(u64, f64, f64, bool), ScenarioError> {
    let (ratio, tol, max_steps) = (
        st.unbalanced_force_ratio,
        st.wall_stress_tolerance,
        st.max_steps,
    );
    let first = state.clock.step;
    let mut met = 0;
    let (mut r, mut e) = (f64::NAN, f64::NAN);
    while state.clock.step - first < max_steps {
        run_block(pipe, state, 50)?;
        r = unbalanced_force_ratio(state);
        e = stress_error(state, walls, size, target);
        met = if r < ratio && e < tol { met + 1 } else { 0 };
        if met >= 2 {
            return Ok((state.clock.step - first, r, e, true));
        }
    }
    Ok((state.clock.step - first, r, e, false))
}

/// The pressure a loading starts from, Pa (a staged schedule: its first stage's, so that the
/// borehole eases to it instead of jumping from the pore pressure `p0`; `p0` for an empty one).
pub fn start_pressure(loading: &BoreholeLoading, p0: f64) -> f64 {
    match loading {
        BoreholeLoading::Rate {
            initial_pressure_pa,
            ..
        } => *initial_pressure_pa,
        BoreholeLoading::Ramp { start_pa, .. } => *start_pa,
        BoreholeLoading::Ease { from_pa, .. } => *from_pa,
        BoreholeLoading::Staged { stages } => stages.first().map_or(p0, |s| s.pressure_pa),
    }
}

/// Confines the bonded block with a borehole at its centre (`sigma_x`, `sigma_y` by servo
/// walls) until it is in equilibrium, eases the borehole from the pore pressure to the
/// loading's start pressure and holds it there until the block is in equilibrium again, then
/// injects fluid into the borehole until the fracture stops the run. `stop_after_cracks`: also
/// stop once the borehole fracture has that many cracks (the loading-rate sweep only needs the
/// initiation).
pub fn inject(
    sc: &Scenario,
    s: &Hydrofrac,
    stop_after_cracks: Option<usize>,
    ctx: &mut CaseContext,
) -> Result<Injection, ScenarioError> {
    let (Some(loading), Some(max_time_s)) = (s.injection.clone(), s.max_injection_time_s) else {
        return Err(ScenarioError::Setup(
            "inject: the hydrofrac needs injection and max_injection_time_s".into(),
        ));
    };
    let rock = &s.rock;
    let seed = s.specimen.seeds[0];
    let g = genesis_for(&s.specimen, seed);
    let path = specimen_path(ctx, &s.specimen, seed, None);
    let (packing, _) =
        load_or_generate(&path, &g, |_, _| {}).map_err(|e| ScenarioError::Setup(e.to_string()))?;
    let lo = packing.box_low_m;
    let size = packing.box_size_m;
    let centre = lo + 0.5 * size;
    let rb = s.borehole_radius_m;
    let keep = move |p: DVec2, r: f64| (p - centre).length() - r > rb;
    let mut sp = specimen(rock, &g, &path, Some(&keep)).map_err(lab_error)?;
    let state = &mut sp.state;
    let r_max = state.particles.max_radius();
    let r_wall = {
        let p = &state.particles;
        (0..p.len())
            .map(|i| (p.position[i] - centre).length() - p.radius[i])
            .fold(f64::INFINITY, f64::min)
    };
    let walls = FrameWalls::add_box(state, lo, lo + size, 0.25 * size.max_element(), 1);
    let mut stages = bonded_stages(rock, state);
    let frame = stages.add(LoadFrame::new(walls, size));
    let p0 = s.fluid.initial_pressure_pa;
    let p_start = start_pressure(&loading, p0);
    let eased = p_start != p0;
    let st = &s.start;
    let mut hp = HydroParams::new(s.fluid.clone());
    hp.update = s.update;
    hp.boundaries = Boundaries::sealed();
    hp.borehole = Some(Borehole {
        centre_m: centre,
        loading: if eased {
            BoreholeLoading::Ease {
                from_pa: p0,
                to_pa: p_start,
                duration_s: st.ease_s,
            }
        } else {
            loading.clone()
        },
    });
    let hydro = stages.add(PoreNetwork::new(hp));
    let mut pipe = build(sc, state, stages, ctx)?;
    // the fluid starts once the specimen is confined
    pipe.set_enabled(hydro, false);
    let dt = state.clock.dt_s;
    let max_speed = s.start.wall_speed_radii_per_step * state.particles.min_radius() / dt;
    let target = DVec2::new(s.sigma_x_pa, s.sigma_y_pa);
    for axis in 0..2 {
        pipe.get_mut(frame).set(
            axis,
            AxisControl::Servo {
                stress_pa: target[axis],
                max_speed_m_s: max_speed,
            },
        );
    }
    let not_met = |what: &str, steps: u64, ratio: f64, err: f64| {
        ScenarioError::Unstable(format!(
            "hydrofrac: {what} did not reach equilibrium in {steps} steps (unbalanced force ratio {ratio:.2e}, needed < {:.1e}; wall stress error {:.2} %, needed < {:.2} %) at sigma_x = {:.3} MPa, sigma_y = {:.3} MPa; raise setup.start.max_steps or setup.start.unbalanced_force_ratio, or lower the confinement",
            st.unbalanced_force_ratio,
            100.0 * err,
            100.0 * st.wall_stress_tolerance,
            target.x / 1e6,
            target.y / 1e6
        ))
    };
    let started = std::time::Instant::now();
    let (confine_steps, confine_ratio, confine_err, ok) =
        equilibrate(&mut pipe, state, &walls, size, target, st)?;
    if !ok {
        return Err(not_met(
            "the confinement",
            confine_steps,
            confine_ratio,
            confine_err,
        ));
    }
    let mut start = StartReport {
        confine_steps,
        confine_ratio,
        confine_stress_error: confine_err,
        confine_cracks: state.cracks.len(),
        start_pressure_pa: p_start,
        hold_ratio: confine_ratio,
        hold_stress_error: confine_err,
        ..Default::default()
    };
    pipe.set_enabled(hydro, true);
    if eased {
        // ease the borehole to its start pressure, then hold it until equilibrium
        let first = state.clock.step;
        let t_ease = state.clock.time_s;
        while state.clock.time_s - t_ease < st.ease_s {
            run_block(&mut pipe, state, 50)?;
        }
        let (steps, r, e, ok) = equilibrate(&mut pipe, state, &walls, size, target, st)?;
        if !ok {
            return Err(not_met("the hold at the start pressure", steps, r, e));
        }
        start.ease_steps = state.clock.step - first;
        start.hold_ratio = r;
        start.hold_stress_error = e;
        start.ease_cracks = state.cracks.len() - start.confine_cracks;
        pipe.get_mut(hydro).set_loading(state, loading.clone());
    }
    let injection_start = state.clock.step;
    let cracks_before = state.cracks.len();
    // injection: the servo keeps the confinement
    pipe.reset_timings();
    let t0 = state.clock.time_s;
    let half = 0.5 * size.min_element();
    let wet_pressure = s.sigma_min_pa();
    let mut samples = Vec::new();
    let mut growth = Vec::new();
    let mut peak = f64::NEG_INFINITY;
    let mut member: Vec<bool> = Vec::new();
    let mut fracture_count = 0usize;
    let mut tip = 0.0f64;
    let mut snapshot_due = false;
    let stop_reason;
    let mut k_sample = 0u64;
    loop {
        run_block(&mut pipe, state, s.sample_every_steps)?;
        let t = state.clock.time_s - t0;
        if snapshot_due {
            snapshot_due = false;
            if let Some(domains) = pipe.get_mut(hydro).take_snapshot() {
                let cracks = &state.cracks.all()[cracks_before..];
                growth.push(fracture_growth(
                    cracks,
                    &member,
                    centre,
                    &domains,
                    wet_pressure,
                    r_max,
                    t,
                ));
            }
        }
        let r = pipe.get(hydro).readout().clone();
        let new = &state.cracks.all()[cracks_before..];
        if new.len() != member.len() {
            member = borehole_fracture(new, centre, r_wall, r_max);
            fracture_count = member.iter().filter(|&&m| m).count();
            tip = new
                .iter()
                .zip(&member)
                .filter(|(_, &m)| m)
                .map(|(c, _)| (c.location_m - centre).length())
                .fold(0.0, f64::max);
        }
        let tensile = new.iter().filter(|c| c.kind == CrackKind::Tensile).count() as u64;
        let p = r.borehole_pressure_pa.unwrap_or(f64::NAN);
        samples.push(Sample {
            time_s: t,
            pressure_pa: p,
            tensile,
            shear: new.len() as u64 - tensile,
            fracture: fracture_count as u64,
            injected_m3: r.injected_m3,
            wall_s: started.elapsed().as_secs_f64(),
        });
        if p > peak {
            peak = p;
        }
        k_sample += 1;
        if k_sample.is_multiple_of(GROWTH_EVERY_SAMPLES) && fracture_count > 0 {
            pipe.get_mut(hydro).request_snapshot();
            snapshot_due = true;
        }
        ctx.progress((t / max_time_s).min(1.0));
        if r.borehole_pressure_pa.is_none() {
            stop_reason = "the fracture opened the borehole to the specimen's edge".to_string();
            break;
        }
        if fracture_count > 0 && p < (1.0 - s.stop_pressure_drop) * peak {
            stop_reason = format!(
                "the borehole pressure fell by {:.0} % of its peak",
                100.0 * s.stop_pressure_drop
            );
            break;
        }
        if tip >= s.stop_tip_fraction * half {
            stop_reason = format!(
                "the fracture tip reached {:.0} % of the half block",
                100.0 * s.stop_tip_fraction
            );
            break;
        }
        if stop_after_cracks.is_some_and(|n| fracture_count >= n) {
            stop_reason = format!("the borehole fracture has {fracture_count} cracks");
            break;
        }
        if t >= max_time_s {
            stop_reason = format!("the injection time limit ({max_time_s} s)");
            break;
        }
    }
    let stage_timings = pipe.stage_timings();
    let injection_steps = state.clock.step - injection_start;
    pipe.get_mut(hydro).request_snapshot();
    run_block(&mut pipe, state, 1)?;
    let domains = pipe.get_mut(hydro).take_snapshot().unwrap_or_default();
    let readout = pipe.get(hydro).readout().clone();
    {
        let cracks = &state.cracks.all()[cracks_before..];
        let member = borehole_fracture(cracks, centre, r_wall, r_max);
        growth.push(fracture_growth(
            cracks,
            &member,
            centre,
            &domains,
            wet_pressure,
            r_max,
            state.clock.time_s - t0,
        ));
    }
    Ok(Injection {
        samples,
        stop_reason,
        state: std::mem::take(&mut sp.state),
        cracks_before,
        start,
        centre,
        half_size_m: half,
        borehole_radius_m: r_wall,
        domains,
        readout,
        r_max_m: r_max,
        stage_timings,
        injection_steps,
        sigma_max_direction: s.sigma_max_direction(),
        wet_pressure_pa: wet_pressure,
        growth,
    })
}

/// The fracture's length and wetted length are measured every this many samples.
const GROWTH_EVERY_SAMPLES: u64 = 10;

/// The borehole fracture's tip-to-tip length along its axis, and the extent of its wet domains
/// (pressure at least `wet_pressure`, within `4 r_max` of the axis), at time `t`.
fn fracture_growth(
    cracks: &[Crack],
    member: &[bool],
    centre: DVec2,
    domains: &[DomainView],
    wet_pressure: f64,
    r_max: f64,
    t: f64,
) -> Growth {
    let frac: Vec<Crack> = cracks
        .iter()
        .zip(member)
        .filter(|(_, &m)| m)
        .map(|(c, _)| *c)
        .collect();
    let Some((axis, mean, _)) = crack_axis(&frac) else {
        return Growth {
            time_s: t,
            ..Default::default()
        };
    };
    let length = extent_along(frac.iter().map(|c| c.location_m), mean, axis, f64::INFINITY);
    let wetted = span_along(
        wet_domain_centroids(domains, wet_pressure),
        mean,
        axis,
        4.0 * r_max,
    );
    Growth {
        time_s: t,
        length_m: length,
        wetted_length_m: wetted,
        tips: tips_along(&frac, centre, axis),
    }
}

/// Centroids (vertex means) of the wet domains: not the borehole, pressure at least
/// `wet_pressure`.
pub fn wet_domain_centroids(
    domains: &[DomainView],
    wet_pressure: f64,
) -> impl Iterator<Item = DVec2> + '_ {
    domains
        .iter()
        .filter(move |d| !d.borehole && d.pressure_pa >= wet_pressure)
        .map(|d| d.polygon.iter().copied().sum::<DVec2>() / d.polygon.len() as f64)
}

fn run_block(pipe: &mut Pipeline, state: &mut State, n: u64) -> Result<(), ScenarioError> {
    pipe.run_steps(state, n).map_err(pipeline_error)
}

const GREY: Colour = [205, 205, 205];
const BLUE: Colour = [20, 60, 230];
const RED: Colour = [220, 30, 30];
const CYAN: Colour = [0, 215, 235];

fn disks(state: &State) -> Vec<((f64, f64, f64), Colour)> {
    let p = &state.particles;
    (0..p.len())
        .map(|i| ((p.position[i].x, p.position[i].y, p.radius[i]), GREY))
        .collect()
}

/// [`crack_map`] with the hydrofrac cases' title (the crack colours and the wet pressure).
pub fn fracture_map(name: &str, inj: &Injection) -> MapFigure {
    crack_map(
        name,
        format!(
            "cracks (tensile blue, shear red), wet domains P >= sigma_min = {} MPa (cyan)",
            inj.wet_pressure_pa / 1e6
        ),
        inj,
    )
}

/// The crack map: tensile cracks blue, shear red, the borehole and the wet domains (pressure
/// at least the closure stress sigma_min, `Injection::wet_pressure_pa`) cyan, disks grey.
pub fn crack_map(name: &str, title: String, inj: &Injection) -> MapFigure {
    let polygons = inj
        .domains
        .iter()
        .filter(|d| d.borehole || d.pressure_pa >= inj.wet_pressure_pa)
        .map(|d| (d.polygon.iter().map(|p| (p.x, p.y)).collect(), CYAN))
        .collect();
    let segments = inj
        .state
        .cracks
        .all()
        .iter()
        .map(|c| {
            let (a, b) = c.segment();
            let colour = if c.kind == CrackKind::Tensile {
                BLUE
            } else {
                RED
            };
            MapSegment {
                a: (a.x, a.y),
                b: (b.x, b.y),
                colour,
                width_px: 2,
            }
        })
        .collect();
    MapFigure {
        name: name.into(),
        title,
        disks: disks(&inj.state),
        polygons,
        segments,
        legend: vec![
            ("tensile crack".into(), BLUE),
            ("shear crack".into(), RED),
            ("wet domain (P >= sigma_min) or borehole".into(), CYAN),
        ],
    }
}

/// The map of each particle's most compressive principal stress direction: a tick across the
/// disk, dark for low and orange for high stress (relative to the 95th percentile).
pub fn stress_map(name: &str, title: String, state: &State) -> MapFigure {
    let st = particle_stresses(state);
    let pr: Vec<(f64, DVec2)> = st.iter().map(|&t| most_compressive(t)).collect();
    let mut mags: Vec<f64> = pr.iter().map(|p| p.0.abs()).collect();
    mags.sort_by(f64::total_cmp);
    let top = mags
        .get((mags.len() as f64 * 0.95) as usize)
        .copied()
        .unwrap_or(1.0)
        .max(1e-30);
    let p = &state.particles;
    let segments = (0..p.len())
        .map(|i| {
            let (m, dir) = pr[i];
            let f = (m.abs() / top).min(1.0);
            let colour = [
                (40.0 + 215.0 * f) as u8,
                (40.0 + 110.0 * f) as u8,
                (90.0 - 80.0 * f) as u8,
            ];
            let h = dir * (0.85 * p.radius[i]);
            let (a, b) = (p.position[i] - h, p.position[i] + h);
            MapSegment {
                a: (a.x, a.y),
                b: (b.x, b.y),
                colour,
                width_px: 2,
            }
        })
        .collect();
    MapFigure {
        name: name.into(),
        title,
        disks: disks(state),
        polygons: vec![],
        segments,
        legend: vec![
            ("low |sigma_1|".into(), [40, 40, 90]),
            ("high |sigma_1| (95th pct)".into(), [255, 150, 10]),
        ],
    }
}

/// Fingerprint of the final particle state.
pub fn final_fingerprint(inj: &Injection) -> String {
    state_fingerprint(&inj.state)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crack_at(x: f64, y: f64) -> Crack {
        Crack::tensile(DVec2::new(x, y), 1e-3, 0.0, [0, 1])
    }

    #[test]
    fn one_wing_has_one_tip_and_its_wet_span_excludes_the_centre() {
        let centre = DVec2::ZERO;
        let axis = DVec2::Y;
        let wing: Vec<Crack> = (1..=5).map(|k| crack_at(0.0, 0.01 * k as f64)).collect();
        assert_eq!(tips_along(&wing, centre, axis), 1);
        let mut both = wing.clone();
        both.push(crack_at(0.0, -0.02));
        assert_eq!(tips_along(&both, centre, axis), 2);
        assert_eq!(tips_along(&[], centre, axis), 0);
        // wet points from 0.01 to 0.025 below a crack mean at 0.03: a span of 0.015 (counting the
        // mean, as extent_along does, would give 0.02)
        let wet = [
            DVec2::new(0.0, 0.01),
            DVec2::new(0.0, 0.02),
            DVec2::new(0.0, 0.025),
        ];
        let mean = DVec2::new(0.0, 0.03);
        let span = span_along(wet.iter().copied(), mean, axis, 1e-3);
        assert!((span - 0.015).abs() < 1e-12, "span {span}");
        assert_eq!(span_along(std::iter::empty(), mean, axis, 1e-3), 0.0);
        let g = Growth {
            time_s: 0.0,
            length_m: 0.05,
            wetted_length_m: 0.03,
            tips: 1,
        };
        assert!((g.dry_tip_m() - 0.02).abs() < 1e-15);
    }
}
