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
    arms, crack_axis, extent_along, most_compressive, particle_stresses, tip_speed,
};
use hfdem_lab::{bonded_stages, servo_speed_cap, specimen};
use hfdem_specimen::{load_or_generate, read_frame, AxisControl, FrameWalls, LoadFrame};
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
    /// Fluid injected, m^3 (t = 1 m).
    pub injected_m3: f64,
}

impl Sample {
    /// All cracks since injection started.
    pub fn cracks(&self) -> u64 {
        self.tensile + self.shear
    }
}

/// What one injection run left.
pub struct Injection {
    /// Borehole samples.
    pub samples: Vec<Sample>,
    /// Peak borehole pressure (breakdown), Pa, and its time, s.
    pub peak: (f64, f64),
    /// Borehole pressure at the first crack of the injection, Pa, and its time (NaN: none).
    pub initiation: (f64, f64),
    /// Why the run stopped.
    pub stop_reason: String,
    /// The final state.
    pub state: State,
    /// Cracks formed before injection (during confinement).
    pub cracks_before: usize,
    /// Borehole centre, m.
    pub centre: DVec2,
    /// Half the block side (the smaller), m.
    pub half_size_m: f64,
    /// The network at the end.
    pub domains: Vec<DomainView>,
    /// The fluid readout at the end.
    pub readout: HydroReadout,
    /// Steps of the confinement.
    pub confine_steps: u64,
    /// Largest disk radius, m.
    pub r_max_m: f64,
    /// Wall time of each stage during the injection, `(name, s)`.
    pub stage_timings: Vec<(String, f64)>,
    /// Steps of the injection.
    pub injection_steps: u64,
}

impl Injection {
    /// Cracks formed during injection.
    pub fn injection_cracks(&self) -> &[Crack] {
        &self.state.cracks.all()[self.cracks_before..]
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

/// Confines the bonded block with a borehole at its centre (`sigma_min` on x, `sigma_max` on
/// y by servo walls), then injects fluid into the borehole until the fracture stops the run.
/// `stop_after_cracks`: also stop once the injection has made that many cracks (the
/// loading-rate sweep only needs the initiation).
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
    let walls = FrameWalls::add_box(state, lo, lo + size, 0.25 * size.max_element(), 1);
    let mut stages = bonded_stages(rock, state);
    let frame = stages.add(LoadFrame::new(walls, size));
    let mut hp = HydroParams::new(s.fluid.clone());
    hp.update = s.update;
    hp.boundaries = Boundaries::sealed();
    hp.borehole = Some(Borehole {
        centre_m: centre,
        loading,
    });
    let hydro = stages.add(PoreNetwork::new(hp));
    let mut pipe = build(sc, state, stages, ctx)?;
    // the fluid starts once the specimen is confined
    pipe.set_enabled(hydro, false);
    let dt = state.clock.dt_s;
    let max_speed = servo_speed_cap(state.particles.min_radius(), dt);
    let target = DVec2::new(s.sigma_min_pa, s.sigma_max_pa);
    for axis in 0..2 {
        pipe.get_mut(frame).set(
            axis,
            AxisControl::Servo {
                stress_pa: target[axis],
                max_speed_m_s: max_speed,
            },
        );
    }
    let mut settled = 0;
    for _ in 0..600 {
        run_block(&mut pipe, state, 50)?;
        let r = read_frame(state, &walls, size).stress_pa;
        let ok = (r.x / target.x - 1.0).abs() < 0.02 && (r.y / target.y - 1.0).abs() < 0.02;
        settled = if ok { settled + 1 } else { 0 };
        if settled >= 3 {
            break;
        }
    }
    if settled < 3 {
        let r = read_frame(state, &walls, size).stress_pa;
        return Err(ScenarioError::Unstable(format!(
            "hydrofrac: the servo walls did not reach sigma_min = {:.3} MPa, sigma_max = {:.3} MPa in 30000 steps (at {:.3}, {:.3} MPa); lower the confinement or check the rock",
            target.x / 1e6,
            target.y / 1e6,
            r.x / 1e6,
            r.y / 1e6
        )));
    }
    let confine_steps = state.clock.step;
    let cracks_before = state.cracks.len();
    // injection: the servo keeps the confinement
    pipe.set_enabled(hydro, true);
    pipe.reset_timings();
    let t0 = state.clock.time_s;
    let half = 0.5 * size.min_element();
    let mut samples = Vec::new();
    let mut peak = (f64::NEG_INFINITY, 0.0);
    let mut initiation = (f64::NAN, f64::NAN);
    let stop_reason;
    loop {
        run_block(&mut pipe, state, s.sample_every_steps)?;
        let r = pipe.get(hydro).readout();
        let t = state.clock.time_s - t0;
        let new = &state.cracks.all()[cracks_before..];
        let tensile = new.iter().filter(|c| c.kind == CrackKind::Tensile).count() as u64;
        let p = r.borehole_pressure_pa.unwrap_or(f64::NAN);
        samples.push(Sample {
            time_s: t,
            pressure_pa: p,
            tensile,
            shear: new.len() as u64 - tensile,
            injected_m3: r.injected_m3,
        });
        if initiation.0.is_nan() && !new.is_empty() {
            initiation = (p, t);
        }
        if p > peak.0 {
            peak = (p, t);
        }
        ctx.progress((t / max_time_s).min(1.0));
        let tip = new
            .iter()
            .map(|c| (c.location_m - centre).length())
            .fold(0.0, f64::max);
        if r.borehole_pressure_pa.is_none() {
            stop_reason = "the fracture opened the borehole to the specimen's edge".to_string();
            break;
        }
        if !new.is_empty() && p < (1.0 - s.stop_pressure_drop) * peak.0 {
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
        if stop_after_cracks.is_some_and(|n| new.len() >= n) {
            stop_reason = format!("{} cracks formed", new.len());
            break;
        }
        if t >= max_time_s {
            stop_reason = format!("the injection time limit ({max_time_s} s)");
            break;
        }
    }
    let stage_timings = pipe.stage_timings();
    let injection_steps = state.clock.step - confine_steps;
    pipe.get_mut(hydro).request_snapshot();
    run_block(&mut pipe, state, 1)?;
    let domains = pipe.get_mut(hydro).take_snapshot().unwrap_or_default();
    let readout = pipe.get(hydro).readout().clone();
    Ok(Injection {
        samples,
        peak,
        initiation,
        stop_reason,
        state: std::mem::take(&mut sp.state),
        cracks_before,
        centre,
        half_size_m: half,
        domains,
        readout,
        confine_steps,
        r_max_m: r_max,
        stage_timings,
        injection_steps,
    })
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

/// The crack map: tensile cracks blue, shear red, domains holding at least `wet_fraction`
/// injected fluid cyan, disks grey.
pub fn crack_map(name: &str, title: String, inj: &Injection, wet_fraction: f64) -> MapFigure {
    let polygons = inj
        .domains
        .iter()
        .filter(|d| d.borehole || d.injected_fraction >= wet_fraction)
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
            ("fluid-filled domain".into(), CYAN),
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
