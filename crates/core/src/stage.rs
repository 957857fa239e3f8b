//! The physics-stage trait: the one dynamic seam of the engine.

use crate::resources::DataId;
use crate::State;

/// When in the step a stage runs. Phases run in this order; within a phase, stages run in the
/// order the scene lists them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phase {
    /// Before forces: neighbour-list upkeep, fluid-domain topology, prescribed boundary motion.
    Prepare,
    /// Force accumulation: contacts, bonds, gravity, fluid pressure, drag.
    Force,
    /// Time integration of particles and walls.
    Integrate,
    /// After the step (the clock already shows the new time and step): monitors, crack
    /// bookkeeping, recorders.
    Monitor,
}

/// A field of the shared state, for declared data access.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    /// Particle positions and velocities, spins and angles.
    Kinematics,
    /// Particle force and torque accumulators.
    Forces,
    /// Wall geometry and motion.
    Walls,
    /// Wall reaction accumulators.
    WallReactions,
    /// The particle-particle contact list.
    Contacts,
    /// The parallel-bond list.
    Bonds,
    /// The crack log.
    Cracks,
    /// The energy ledger.
    Ledger,
    /// A physics crate's own data in [`State::resources`](crate::State::resources), by type
    /// ([`DataId::of`]).
    Data(DataId),
}

impl Field {
    /// Name for messages and the ownership table (`Data` fields by their type's short name).
    pub fn name(&self) -> String {
        match self {
            Field::Data(id) => id.short_name().to_string(),
            other => format!("{other:?}"),
        }
    }
}

/// How a stage touches a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Access {
    /// Reads the field.
    Read(Field),
    /// Adds to the field (commutes with other accumulators in order-fixed sums).
    Accumulate(Field),
    /// Overwrites the field; two writers in one phase are rejected by the pipeline.
    Write(Field),
    /// Reads the field as the previous step (or an earlier phase) left it, although a stage
    /// listed after this one in the same phase writes or accumulates it: the explicit order
    /// constraint that exempts this read from the pipeline's read-before-write check.
    ReadPrevious(Field),
}

impl Access {
    /// The field accessed.
    pub fn field(&self) -> Field {
        match *self {
            Access::Read(f)
            | Access::Accumulate(f)
            | Access::Write(f)
            | Access::ReadPrevious(f) => f,
        }
    }

    /// Whether the access changes the field (`Write` or `Accumulate`).
    pub fn changes(&self) -> bool {
        matches!(self, Access::Write(_) | Access::Accumulate(_))
    }
}

/// A stable-time-step bound reported by a stage.
#[derive(Debug, Clone, PartialEq)]
pub struct DtBound {
    /// Largest stable step in s (before the safety factor).
    pub dt_s: f64,
    /// What sets it, e.g. `"linear-contact: translational sqrt(m/k) at particle 17"`.
    pub reason: String,
}

/// An error raised by a stage: bad set-up or a run that went unstable.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum StageError {
    /// Invalid parameters or missing prerequisites found when the pipeline is built.
    #[error("stage `{stage}`: invalid set-up: {message}")]
    Setup {
        /// Stage name.
        stage: String,
        /// What is wrong and the valid range.
        message: String,
    },
    /// A stage could not write its output (a recording, a report file).
    #[error("stage `{stage}`: cannot write output: {message}")]
    Output {
        /// Stage name.
        stage: String,
        /// What failed.
        message: String,
    },
    /// The run was interrupted by the user (Ctrl-C) and stopped cleanly.
    #[error("interrupted at step {step} (t = {time_s:.6e} s)")]
    Interrupted {
        /// Step number.
        step: u64,
        /// Simulated time.
        time_s: f64,
    },
    /// The run went unstable.
    #[error(
        "stage `{stage}` went unstable at step {step} (t = {time_s:.6e} s), {location}: {what}. {advice}"
    )]
    Unstable {
        /// Stage name.
        stage: String,
        /// Step number.
        step: u64,
        /// Simulated time.
        time_s: f64,
        /// Which particle, contact or domain.
        location: String,
        /// What was observed.
        what: String,
        /// What to change.
        advice: String,
    },
}

/// A physics module's entry point into the step.
///
/// Implementors own their private data (history, caches) and read and write the shared [`State`];
/// they declare which fields they touch with [`Stage::access`] so the pipeline can reject
/// conflicting writers and readers listed before the writers they depend on, and the docs can
/// show the data flow. A stage in a [`Pipeline`](crate::Pipeline) is reached again by its type,
/// through the [`StageKey`](crate::StageKey) that adding it returned.
pub trait Stage: std::any::Any + Send {
    /// Short unique name, used in diagnostics and reports.
    fn name(&self) -> &str;
    /// The phase of the step the stage runs in.
    fn phase(&self) -> Phase;
    /// The fields the stage reads, accumulates into or writes.
    fn access(&self) -> Vec<Access>;
    /// Called once when the pipeline is built: validate parameters against the state, allocate.
    fn setup(&mut self, _state: &mut State) -> Result<(), StageError> {
        Ok(())
    }
    /// The largest stable time step this stage allows in the current state, if it limits it.
    fn stable_dt(&self, _state: &State) -> Option<DtBound> {
        None
    }
    /// Advance the stage by one step of `state.clock.dt_s`.
    fn run(&mut self, state: &mut State) -> Result<(), StageError>;
}
