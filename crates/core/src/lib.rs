//! # hfdem-core: shared state and the physics-stage pipeline
//!
//! Every hfdem physics module is a [`Stage`]; a scene is an ordered list of stages run by a
//! [`Pipeline`] over one shared [`State`]. A stage the scene does not list is never built and costs
//! nothing. This crate holds no physics of its own beyond Newton's second law bookkeeping; it owns:
//!
//! | data | type | written by |
//! |---|---|---|
//! | particle positions, velocities, spins, forces, torques, radii, masses | [`Particles`] (structure of arrays) | force stages accumulate `force`/`torque`; the integrator writes kinematics |
//! | walls (segments, rough polylines) and their reactions | [`Walls`] | contact stages accumulate `reaction_n`; the integrator moves walls |
//! | the contact list (pairs, forces, shear history) | [`ContactList`] | the contact stage of `hfdem-particles` |
//! | parallel bonds (pairs, forces, moments, strengths) | [`BondList`] | the bond stage of `hfdem-bonds` |
//! | micro-cracks (one per broken bond) | [`CrackLog`] | the bond stage of `hfdem-bonds` |
//! | time, step count, time step and the bound that set it | [`Clock`] | the pipeline |
//! | energy ledger: named accounts of dissipated energy, work and heat | [`EnergyLedger`] | each stage books what it dissipates or injects under accounts its crate declares ([`EnergyAccount`]) |
//! | material table | [`Material`] | scenario set-up |
//! | physics data of other crates (fluid domains, temperatures, ...) | [`Resources`], typed | the crate's stages, declared as [`Field::Data`] |
//!
//! Units are SI throughout. Rock particles are disks of unit out-of-plane thickness (`t = 1 m`,
//! as in PFC2D); proppant particles are spheres whose centres move in the plane
//! (mass `4/3 pi r^3 rho`, inertia `2/5 m r^2`), see [`ParticleShape`].
//!
//! A stage added to a [`StageList`] gives back a typed [`StageKey`]; the built [`Pipeline`]
//! returns the stage through it ([`Pipeline::get`], [`Pipeline::get_mut`]) and switches it on
//! and off ([`Pipeline::set_enabled`]). The pipeline rejects, when it is built, two writers of
//! one field in one phase and a stage that reads a field which a stage listed after it in the
//! same phase writes or accumulates (unless it declares [`Access::ReadPrevious`]).
//!
//! ## Step anatomy
//! [`Pipeline::step`] clears forces and wall reactions, then runs the stages phase by phase
//! ([`Phase::Prepare`], [`Phase::Force`], [`Phase::Integrate`], [`Phase::Monitor`]), each phase in
//! the order the scene lists its stages. The time step is `safety_factor * min(stage bounds)` unless
//! the user fixes it; the bound that set it is kept in [`Clock::dt_bound`] so a run can report it.
#![warn(missing_docs)]

mod bonds;
mod contacts;
mod cracks;
mod events;
mod fingerprint;
mod ledger;
mod material;
mod ownership;
mod particles;
mod pipeline;
mod resources;
mod stage;
mod walls;

pub use bonds::{BondList, BondSpec, BOND_THICKNESS_M};
pub use contacts::ContactList;
pub use cracks::{Crack, CrackCountPoint, CrackCounts, CrackCursor, CrackKind, CrackLog};
pub use events::EventSink;
pub use fingerprint::{
    fingerprint, fingerprint_all, hash_f64s, state_fingerprint, state_fingerprint_all,
};
pub use glam::DVec2;
pub use ledger::{EnergyAccount, EnergyEntry, EnergyKind, EnergyLedger};
pub use material::{series, Material, MaterialId};
pub use ownership::ownership_table;
pub use particles::{ParticleShape, ParticleSpec, Particles};
pub use pipeline::{Pipeline, PipelineError, StageKey, StageList, TimeStepControl};
pub use resources::{DataId, ParticleData, Resource, Resources};
pub use stage::{Access, DtBound, Field, Phase, Stage, StageError};
pub use walls::{closest_on_segment, Wall, WallGeometry, WallId, Walls};

/// Re-export of the parry2d (f64) crate used for rough wall geometry.
pub use parry2d_f64 as parry;

/// 2D cross product (z component of `a x b`).
#[inline(always)]
pub fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Velocity of a point at offset `r` on a body spinning at `spin` rad/s: `w x r` in 2D.
#[inline(always)]
pub fn spin_cross(spin: f64, r: DVec2) -> DVec2 {
    DVec2::new(-spin * r.y, spin * r.x)
}

/// Clock and time-step bookkeeping of a run.
#[derive(Debug, Clone, Default)]
pub struct Clock {
    /// Simulated time in seconds.
    pub time_s: f64,
    /// Completed steps.
    pub step: u64,
    /// Current time step in seconds.
    pub dt_s: f64,
    /// Which stage or limit set the current time step.
    pub dt_bound: String,
    /// The step of the previous drift in seconds (equal to `dt_s` on the first step). A
    /// leapfrog kick between two drifts of different length spans their mean.
    pub previous_dt_s: f64,
}

/// The shared simulation state every stage reads and writes.
#[derive(Debug, Clone, Default)]
pub struct State {
    /// Particle arrays.
    pub particles: Particles,
    /// Walls.
    pub walls: Walls,
    /// Particle-particle contact list, owned and written by the contact stage.
    pub contacts: ContactList,
    /// Parallel bonds, written by the bond stage (empty in a scene without bonds).
    pub bonds: BondList,
    /// Micro-cracks (broken bonds) so far, appended by the bond stage.
    pub cracks: CrackLog,
    /// Materials referenced by particles and walls.
    pub materials: Vec<Material>,
    /// Gravitational acceleration in m/s^2.
    pub gravity_m_s2: DVec2,
    /// Time and step.
    pub clock: Clock,
    /// Energy ledger.
    pub ledger: EnergyLedger,
    /// Physics data of the crates outside the core (fluid domains, temperatures, cell fields),
    /// one value per type; see [`Resources`].
    pub resources: Resources,
}

impl State {
    /// Empty state with the given materials.
    pub fn new(materials: Vec<Material>) -> Self {
        Self {
            materials,
            ..Default::default()
        }
    }

    /// Removes the particles with `keep[i] == false` from the particle arrays and from every
    /// per-particle resource ([`ParticleData`]), keeping the order of the others. Contacts and
    /// bonds refer to particle indices: remove particles before they are built.
    pub fn retain_particles(&mut self, keep: &[bool]) {
        self.particles.retain(keep);
        self.resources.retain_particles(keep);
    }

    /// Total kinetic energy (translational + rotational) in joules.
    pub fn kinetic_energy_j(&self) -> f64 {
        self.particles.kinetic_energy_j()
    }

    /// Gravitational potential energy `-sum m g . x` of the free particles in J (zero at the origin).
    pub fn gravity_potential_j(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        for i in 0..p.len() {
            if p.inv_mass[i] > 0.0 {
                e -= p.mass[i] * self.gravity_m_s2.dot(p.position[i]);
            }
        }
        e
    }

    /// Elastic energy stored in the intact parallel bonds, J.
    pub fn stored_bond_energy_j(&self) -> f64 {
        self.bonds.total_strain_energy_j()
    }

    /// Total linear momentum in kg m/s.
    pub fn linear_momentum(&self) -> DVec2 {
        self.particles.linear_momentum()
    }

    /// Total angular momentum about the origin in kg m^2/s.
    ///
    /// Leapfrog keeps velocities at half steps. Between steps the state holds `x_n` and
    /// `v_(n-1/2)`, and `sum m x_n x v_(n-1/2) + I w_(n-1/2)` is exactly conserved by the scheme
    /// whenever the internal forces and torques have zero total moment (because
    /// `x_(n+1) x v_(n+1/2) = x_n x v_(n+1/2)`), so that is what this returns.
    pub fn angular_momentum(&self) -> f64 {
        self.particles.angular_momentum()
    }
}
