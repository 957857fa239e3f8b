//! The study cases, one module each, grouped by family (`dry`, `wet`, `lab`, `hydro`,
//! `thermal`; the `proppant` cases will go to a folder of their own), the one table that
//! registers them ([`Setup`]) and the set-up they share (pipeline builders, time control).
//!
//! A case is a parameter struct (its `setup` block) that implements [`Case`]: its kebab name,
//! the top-level settings it uses, its validation and its run. Adding a case is one module and
//! one line of the `cases!` table below; the table generates the [`Setup`] enum (the `setup:
//! Variant((...))` of the files), its validation and its run dispatch.

use crate::error::ScenarioError;
use crate::format::Scenario;
pub use crate::format::{Check, TopLevel};
use crate::report::CaseOutcome;
use hfdem_core::{
    Access, Phase, Pipeline, PipelineError, Stage, StageError, StageList, State, TimeStepControl,
};
use hfdem_particles::{Gravity, Leapfrog, LinearContact, LinearContactParams};
use hfdem_record::{RecordStage, SharedRecorder};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

pub mod dry;
pub mod hydro;
pub mod lab;
pub mod thermal;
pub mod wet;

/// One study case: the parameter struct of its `setup` block, with what the runner needs to
/// know of it. Implemented once per case module and registered by one line of the `cases!`
/// table in this module.
pub trait Case {
    /// The case's name in reports and errors (kebab case, as its file name: `ucs`,
    /// `restitution-dry`).
    const KIND: &'static str;
    /// The top-level settings of the [`Scenario`] the case uses. A scenario that sets any other
    /// (gives it a value other than its default) is rejected with a message naming the setting,
    /// the case and [`Case::instead`].
    const USES: &'static [TopLevel];
    /// Why the case does not use `block` (one it does not list in [`Case::USES`]) and what to
    /// set instead, e.g. `(its contacts follow setup.rock); remove it or set setup.rock.*`.
    fn instead(block: TopLevel) -> String;
    /// Adds every field of the case's block that is out of range (or a setting it refuses) to
    /// `c`, with the dotted path a user would write in `--set` (`setup.x`, `setup.pair.0`,
    /// `setup.list[k]`). `sc` is the whole scenario (gravity, material, ...).
    fn validate(&self, sc: &Scenario, c: &mut Check);
    /// Runs the case on a validated scenario `sc` (whose `setup` is `self`).
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError>;
}

/// Refuses every top-level setting that `C` does not use but `sc` sets.
fn check_unused<C: Case>(sc: &Scenario, c: &mut Check) {
    for block in TopLevel::ALL {
        if !C::USES.contains(&block) && block.is_set(sc) {
            c.unused(
                block.path(),
                format!(
                    "{}: the {} case does not use the top-level {} {}",
                    block.path(),
                    C::KIND,
                    block.label(),
                    C::instead(block)
                ),
            );
        }
    }
}

/// The table of cases: `Variant => Type`, one line each (with its doc comment). `Variant` is
/// the name written in the files (`setup: Variant((...))`), `Type` the parameter struct, which
/// implements [`Case`]. Generates [`Setup`] and its dispatch.
macro_rules! cases {
    ($($(#[$doc:meta])* $variant:ident => $ty:ty,)*) => {
        /// The study cases and their parameters: the `setup` block of a scenario.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub enum Setup {
            $($(#[$doc])* $variant($ty),)*
        }

        impl Setup {
            /// The variant name, as written in the file (`Ucs`).
            pub fn kind(&self) -> &'static str {
                match self {
                    $(Setup::$variant(_) => stringify!($variant),)*
                }
            }

            /// The case's name in reports ([`Case::KIND`]: `ucs`).
            pub fn case_name(&self) -> &'static str {
                match self {
                    $(Setup::$variant(_) => <$ty as Case>::KIND,)*
                }
            }

            /// The top-level settings the case uses ([`Case::USES`]).
            pub fn uses(&self) -> &'static [TopLevel] {
                match self {
                    $(Setup::$variant(_) => <$ty as Case>::USES,)*
                }
            }

            /// The case's checks: the top-level settings it does not use but `sc` sets, then
            /// its own fields.
            pub(crate) fn validate(&self, sc: &Scenario, c: &mut Check) {
                match self {
                    $(Setup::$variant(s) => {
                        check_unused::<$ty>(sc, c);
                        s.validate(sc, c);
                    })*
                }
            }

            /// Runs the case.
            pub fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
                match self {
                    $(Setup::$variant(s) => s.run(sc, ctx),)*
                }
            }
        }
    };
}

cases! {
    /// A particle dropped on a wall; restitution against `exp(-pi b / sqrt(1 - b^2))`.
    RestitutionDry => dry::restitution_dry::RestitutionDry,
    /// An oblique frictional collision of two particles; momentum and energy balance.
    CollisionPair => dry::collision_pair::CollisionPair,
    /// Particles poured into a box and settled; packing fraction and coordination.
    GravityPacking => dry::gravity_packing::GravityPacking,
    /// A particle sliding, then rolling, down an inclined polyline wall.
    RoughWallSlide => dry::rough_wall_slide::RoughWallSlide,
    /// A sand sphere dropped on a wall through a viscous fluid; e(St) against the literature.
    RestitutionWet => wet::restitution_wet::RestitutionWet,
    /// Two spheres colliding head on in a viscous fluid; e against the binary Stokes number.
    TwoSphereCollision => wet::two_sphere_collision::TwoSphereCollision,
    /// A bonded specimen pulled apart by its grips: the direct tensile strength.
    DirectTension => lab::direct_tension::DirectTension,
    /// A bonded specimen compressed between platens: UCS, Young's modulus, Poisson's ratio.
    Ucs => lab::ucs::Ucs,
    /// Confined compression at several confinements: peak strengths and Mohr-Coulomb fit.
    Biaxial => lab::biaxial::Biaxial,
    /// A bonded disk split between platens: Brazilian strength, size effect, toughness.
    Brazilian => lab::brazilian::Brazilian,
    /// A bonded specimen with an edge notch pulled apart: K_Ic against the Brazilian estimate.
    NotchedTension => lab::notched_tension::NotchedTension,
    /// Steady flow through a bonded specimen: network permeability (Darcy), and the exact check
    /// on a hexagonal packing.
    DarcyPermeability => hydro::darcy::DarcyPermeability,
    /// Fluid injected into a borehole in confined bonded granite: breakdown and the fracture.
    Hydrofrac => hydro::hydrofrac::Hydrofrac,
    /// The study's viscosity x aperture sweep of `Hydrofrac`, run in parallel.
    HydrofracViscosity => hydro::viscosity::HydrofracViscosity,
    /// Borehole pressure ramps at several strain rates: initiation pressure against rate.
    HydrofracLoadingRate => hydro::loading_rate::HydrofracLoadingRate,
    /// Heat conduction across a bonded strip held at two temperatures: the Fourier series of a
    /// slab, and erfc for one end held.
    Conduction1d => thermal::conduction_1d::Conduction1d,
    /// A bonded specimen heated free and in a rigid box: strain against alpha dT, stress
    /// against the walls closing by alpha dT, and the rise at which the first bond breaks.
    ThermalExpansion => thermal::expansion::ThermalExpansion,
    /// Fluid along a chain of channels between isothermal walls: the exponential outlet
    /// temperature of the convective model (T2.45).
    ChannelHeat => thermal::channel_heat::ChannelHeat,
    /// Cold fluid injected into a fracture between hot rock blocks: the fluid temperature along
    /// it against Lauwerier (1955).
    Lauwerier => thermal::lauwerier::Lauwerier,
}

/// What a case gets from the runner besides its scenario: progress reporting, the recorder and
/// the interrupt flag. Cases build their pipelines with [`dry()`] or [`build`], which add the
/// recording and interrupt stages.
pub struct CaseContext<'a> {
    /// Receives the fraction done (0..1).
    pub progress: &'a mut dyn FnMut(f64),
    /// The run's recorder, when recording.
    pub recorder: Option<SharedRecorder>,
    /// Set (by a Ctrl-C handler) to stop the run cleanly at the end of the current step.
    pub interrupt: Arc<AtomicBool>,
    /// Directory that relative paths of the scenario (specimen files) are resolved against: the
    /// scenario file's directory.
    pub base_dir: std::path::PathBuf,
    runs: u32,
}

impl<'a> CaseContext<'a> {
    /// A context without recording.
    pub fn new(progress: &'a mut dyn FnMut(f64)) -> Self {
        Self {
            progress,
            recorder: None,
            interrupt: Arc::new(AtomicBool::new(false)),
            base_dir: std::path::PathBuf::from("."),
            runs: 0,
        }
    }

    /// Reports progress.
    pub fn progress(&mut self, fraction: f64) {
        (self.progress)(fraction)
    }
}

/// Runs the case named by the scenario's `setup`.
pub fn run(sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
    sc.setup.run(sc, ctx)
}

/// Stops the run at the end of a step once the interrupt flag is set. Phase `Monitor`.
struct WatchInterrupt(Arc<AtomicBool>);

impl Stage for WatchInterrupt {
    fn name(&self) -> &str {
        "interrupt"
    }
    fn phase(&self) -> Phase {
        Phase::Monitor
    }
    fn access(&self) -> Vec<Access> {
        vec![]
    }
    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        if self.0.load(Ordering::Relaxed) {
            return Err(StageError::Interrupted {
                step: state.clock.step,
                time_s: state.clock.time_s,
            });
        }
        Ok(())
    }
}

/// Time-step control from the scenario's `time` block.
pub fn time_control(sc: &Scenario) -> TimeStepControl {
    match sc.time.dt_s {
        Some(dt) => TimeStepControl::Fixed(dt),
        None => TimeStepControl::Auto {
            safety_factor: sc.time.safety_factor,
            every_steps: sc.time.recompute_every_steps,
        },
    }
}

/// The dry pipeline (gravity, linear contact, leapfrog) with the scenario's settings, plus the
/// recording stage when recording and the interrupt watch. Each call is one sub-run of the case.
/// `min_radius_m` sets the default skin (0.2 x the smallest radius).
pub fn dry(
    sc: &Scenario,
    state: &mut State,
    min_radius_m: f64,
    ctx: &mut CaseContext,
) -> Result<Pipeline, ScenarioError> {
    let contact = LinearContactParams {
        normal_damping_ratio: sc.contact.damping_ratio,
        shear_damping_ratio: sc.contact.shear_damping_ratio,
        skin_m: sc.contact.skin_m.unwrap_or(0.2 * min_radius_m),
    };
    let integrator = Leapfrog {
        local_damping: sc.integrator.local_damping,
        ..Leapfrog::default()
    };
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(Gravity),
        Box::new(LinearContact::new(contact)),
        Box::new(integrator),
    ];
    build(sc, state, stages, ctx)
}

/// Builds one sub-run's pipeline from the case's physics `stages`, adding the recording stage
/// (when recording) and the Ctrl-C watch. Cases with other physics call this instead of [`dry()`].
pub fn build(
    sc: &Scenario,
    state: &mut State,
    stages: impl Into<StageList>,
    ctx: &mut CaseContext,
) -> Result<Pipeline, ScenarioError> {
    let mut stages: StageList = stages.into();
    for m in monitor_stages(
        sc.record_every_steps,
        &ctx.recorder,
        &mut ctx.runs,
        &ctx.interrupt,
    ) {
        stages.push(m);
    }
    Pipeline::build(stages, time_control(sc), state).map_err(pipeline_error)
}

/// The runner's stages after the physics of one sub-run: the recording stage when recording
/// (starting the recorder's next run after the first) and the Ctrl-C watch.
fn monitor_stages(
    record_every_steps: u64,
    recorder: &Option<SharedRecorder>,
    runs: &mut u32,
    interrupt: &Arc<AtomicBool>,
) -> Vec<Box<dyn Stage>> {
    let mut stages: Vec<Box<dyn Stage>> = Vec::new();
    if let Some(rec) = recorder {
        if *runs > 0 {
            rec.lock().unwrap_or_else(|e| e.into_inner()).next_run();
        }
        stages.push(Box::new(RecordStage::new(rec.clone(), record_every_steps)));
    }
    *runs += 1;
    stages.push(Box::new(WatchInterrupt(interrupt.clone())));
    stages
}

/// Runs `f`, a call into the lab library (`hfdem-lab`), with the scenario's time control, the
/// context's progress, and the runner's recording and interrupt stages appended to each
/// pipeline it builds (as [`build`] does); its error becomes the runner's ([`lab_error`]).
pub fn with_lab<T>(
    sc: &Scenario,
    ctx: &mut CaseContext,
    f: impl FnOnce(&mut hfdem_lab::LabRun) -> Result<T, hfdem_lab::LabError>,
) -> Result<T, ScenarioError> {
    let every = sc.record_every_steps;
    let CaseContext {
        progress,
        recorder,
        interrupt,
        runs,
        ..
    } = ctx;
    let mut monitors = || monitor_stages(every, recorder, runs, interrupt);
    let mut run = hfdem_lab::LabRun {
        control: time_control(sc),
        progress: &mut **progress,
        monitors: &mut monitors,
    };
    f(&mut run).map_err(lab_error)
}

/// Maps a lab-library error to the runner's: a set-up error to [`ScenarioError::Setup`], a
/// pipeline error as [`pipeline_error`] does (same variants and messages as before the move).
pub fn lab_error(e: hfdem_lab::LabError) -> ScenarioError {
    match e {
        hfdem_lab::LabError::Setup(m) => ScenarioError::Setup(m),
        hfdem_lab::LabError::Pipeline(p) => pipeline_error(p),
    }
}

/// Maps a pipeline error to the runner's error (bad set-up or instability).
pub fn pipeline_error(e: PipelineError) -> ScenarioError {
    match e {
        PipelineError::Stage(StageError::Unstable { .. }) => ScenarioError::Unstable(e.to_string()),
        PipelineError::Stage(StageError::Output { .. }) => ScenarioError::Record(e.to_string()),
        PipelineError::Stage(StageError::Interrupted { .. }) => {
            ScenarioError::Interrupted(e.to_string())
        }
        other => ScenarioError::Setup(other.to_string()),
    }
}

/// A fresh state with the scenario's material and gravity.
pub fn new_state(sc: &Scenario) -> State {
    let mut s = State::new(vec![sc.material]);
    s.gravity_m_s2 = sc.gravity_m_s2;
    s
}

/// Unit vector perpendicular to `v`, rotated +90 degrees.
pub fn perp(v: hfdem_core::DVec2) -> hfdem_core::DVec2 {
    hfdem_core::DVec2::new(-v.y, v.x)
}
