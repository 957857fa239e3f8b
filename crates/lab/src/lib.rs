//! The PFC-style lab tests of bonded rock, and the measurements made on them, as a library:
//! callable from a user's own program, from the scenario runner's lab and hydraulic cases, and
//! from `cargo xtask calibrate`, without the runner.
//!
//! What it holds:
//!
//! - the rock: [`Rock`], the micro-parameters of the bonded rock (contact modulus `E_c` with
//!   `k_n = 2 E_c t`, stiffness ratio, friction, density, the parallel bonds of `hfdem-bonds`,
//!   the bonding gap, the local damping), with [`rock_material`] and [`wall_material`];
//! - the specimen set-up: [`specimen`] loads (or makes, by genesis) a packing of
//!   `hfdem-specimen`, optionally cuts it ([`Specimen`]), puts it into a fresh state with the
//!   rock's material and bonds it (`hfdem_bonds::install_bonds_removing_loose`);
//!   [`bonded_stages`] are the mechanics of every test (linear contact, parallel bonds,
//!   leapfrog with the rock's local damping);
//! - the procedures, quasi-static with local damping (PFC practice): [`compression`]
//!   (unconfined between smooth platens, or confined/biaxial with servo-controlled side walls),
//!   [`direct_tension`] (fixed grips pulled apart), [`brazilian_test`] (a disk split between two
//!   rigid curved jaws), [`notched_tension`] (direct tension of a specimen with an edge notch
//!   cut by removing bonds, `K_Ic = Y(a/W) sigma sqrt(pi a)` with Tada's [`sent_factor`]), each returning a [`TestResult`] (the load curve of [`LoadPoint`]s,
//!   peak strength, crack counts, fingerprint, crack CSV);
//! - the measurements on the load curve: the elastic modulus and Poisson's ratio from the chord
//!   between 25 % and 50 % of the peak ([`chord`]), the statistics over seeds ([`mean_std`]),
//!   the least-squares line ([`fit_line`]) with its [`r_squared`] and the Mohr-Coulomb envelope ([`mohr_coulomb`]);
//! - the measurements on the crack pattern and the stresses ([`measure`]): the crack cloud's
//!   principal axis ([`crack_axis`]), extents along it ([`extent_along`], [`span_along`]), the arms around a
//!   borehole ([`arms`]), the tip speed ([`tip_speed`]), the per-particle stress tensors
//!   ([`particle_stresses`]) and their most compressive principal stress ([`most_compressive`]).
//!
//! Equations and sources (`docs/physics.md` sections 6, bonded-rock lab tests, and 9, the
//! fracture analysis): stresses are per unit thickness `t = 1 m` (PFC2D,
//! [`hfdem_core::BOND_THICKNESS_M`]); the Brazilian strength is `sigma_B = 2 P / (pi D t)`
//! (point-load formula; [`hondros_factor`] gives Hondros's 1959 centre stress for the loading
//! arcs), the fracture energy `G_c = d(U_t - U_s) / dA_c` (the thesis's Appendix A); the
//! Mohr-Coulomb fit `sigma_1 = C0 + q sigma_3`, `q = (1 + sin phi) / (1 - sin phi)`; the
//! particle stress `sigma = (1 / A) sum_c (x_c - x_p) (x) f_c` (Potyondy & Cundall 2004).
//!
//! What it reads and writes: a procedure reads the specimen file at the path it is given
//! (writing it after genesis when it does not exist, `hfdem_specimen::load_or_generate`) and
//! nothing else; it writes no other file. A driver passes a [`LabRun`]: the time-step control,
//! a progress callback and the stages it wants appended to each pipeline (the runner's recorder
//! and Ctrl-C watch). Errors are [`LabError`]s: the set-up's, or the pipeline's (an unstable
//! step, an interrupt, an output failure of a driver's stage), kept whole so that a driver can
//! map them onto its own.

pub mod brazilian;
pub mod measure;
pub mod notch;
pub mod procedures;
pub mod rock;

pub use brazilian::{
    brazilian_test, hondros_factor, BrazilianResult, FAILED_FRACTION, FAILED_OVER, JAW_DEPTH_RADII,
    LOADING_ARC_HALF_ANGLE_RAD,
};
pub use measure::{
    arms, chord, crack_axis, extent_along, fit_line, mean_std, mohr_coulomb, most_compressive,
    particle_stresses, r_squared, span_along, tip_speed,
};
pub use notch::{cut_bonds_along, notched_tension, sent_factor, NotchedResult};
pub use procedures::{
    bonded_stages, compression, contact_energy_j, direct_tension, servo_speed_cap, specimen,
    LoadPoint, Specimen, TestResult, MAX_STRAIN, POST_PEAK_FRACTION, SAMPLE_EVERY,
};
pub use rock::{rock_material, wall_material, Rock};

use hfdem_core::{Pipeline, PipelineError, Stage, StageList, State, TimeStepControl};

/// What a driver gives a procedure: how the time step is chosen, where progress goes, and the
/// stages appended to each pipeline the procedure builds (one call per pipeline).
pub struct LabRun<'a> {
    /// Time-step control of every pipeline.
    pub control: TimeStepControl,
    /// Receives the fraction done of the current test (0..1).
    pub progress: &'a mut dyn FnMut(f64),
    /// The stages a driver wants after the physics of each pipeline (recording, interrupt
    /// watch); called once per pipeline built.
    pub monitors: &'a mut dyn FnMut() -> Vec<Box<dyn Stage>>,
}

impl LabRun<'_> {
    /// Builds one test's pipeline: `stages`, then the driver's monitors.
    pub fn pipeline(
        &mut self,
        state: &mut State,
        stages: impl Into<StageList>,
    ) -> Result<Pipeline, LabError> {
        let mut stages: StageList = stages.into();
        for m in (self.monitors)() {
            stages.push(m);
        }
        Ok(Pipeline::build(stages, self.control, state)?)
    }
}

/// Why a lab test could not be run or did not finish.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// The set-up is unusable (specimen file, genesis, bonding, a disk too coarse for its
    /// jaws).
    #[error("{0}")]
    Setup(String),
    /// Building or stepping the pipeline failed: a stage's `Unstable`, `Interrupted` or
    /// `Output` error, or a bad pipeline.
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
}
