//! # hfdem-thermal
//!
//! Heat conduction in bonded rock: the PFC2D thermal scheme (Cundall; the study's ch. 2.5,
//! Eqs. 2.24-2.39) as a stage of the pipeline, outside `hfdem-core`.
//!
//! ## What it models
//!
//! - **Heat reservoirs** at the particle centres: each particle has a temperature `T_i` and a
//!   specific heat `c_v,i`, so it holds the heat `m_i c_v,i T_i` ([`ThermalState`], a
//!   per-particle resource of the state). Disks are 1 m deep, as their masses are: heats are J
//!   and powers W per metre of depth.
//! - **Thermal pipes** on every touching pair (a contact with `overlap_m > 0`) and every intact
//!   bond, none across an open crack (a broken bond whose particles do not touch); optionally
//!   none across any broken pair ([`ConductionParams::cracks_insulate`]). Pipe law
//!   `Q_p = dT / (eta L_p)` (Eq. 2.29), [`pipes::pipe_power_w`].
//! - **Reservoir update** `m c_v dT/dt = -sum_p Q_p + Q_v` (Eq. 2.28), advanced by forward
//!   Euler (Eqs. 2.30-2.31) at the pipeline's step, with the stable bound
//!   `dt <= min_i m_i c_i / sum_p G_p`, `G = 1 / (eta L)` ([`pipes::reservoir_step_bound_s`]),
//!   which the stage reports to the pipeline (`Stage::stable_dt`; the pipeline's `dt_bound`
//!   then names `thermal-conduction` when it sets the step).
//! - **Pipe resistance from a conductivity**: the user gives `k`, W/(m K); one `eta` for the
//!   whole specimen from Eq. 2.39, `k = (1 / (2 V)) sum_p L_p / eta_p`, that is
//!   `eta = sum_p L_p / (2 V k)` over the pipes present when the pipeline is built
//!   ([`PipeResistance::FromConductivity`], [`pipes::uniform_eta_k_per_w_m`], where the
//!   check of Eq. 2.39 against the seed text and its dimensions is stated).
//! - **Boundary conditions** ([`ThermalBoundary`]): insulated (the default), a held
//!   temperature on a set of particles (a list, a region, or a band along a segment wall), a
//!   given power into a set (W per metre of depth, shared equally: the source `Q_v`).
//!
//! ## What it reads and writes
//!
//! The [`Conduction`] stage (phase Force, listed after the contact and bond stages) reads the
//! positions, the contact list, the bond list (and the crack log when cracks insulate), writes
//! [`ThermalState`], and books into two heat accounts of the ledger: [`HELD`] (heat the held
//! temperatures put in) and [`SUPPLIED`] (heat the given fluxes put in). In every system
//! `sum_i m_i c_i (T_i - T_i,0) = HELD + SUPPLIED` to round-off: the pipes only move heat
//! (each pipe's power is taken from one end and given to the other).
//!
//! ## Not done yet (issue 19, section 1 onwards)
//!
//! - thermal expansion of the radii and the bond force change (Eqs. 2.40-2.41);
//! - backward Euler, thermal-only stepping with mechanics frozen as a mode of its own (a
//!   pipeline of this stage alone does it explicitly today), sub-cycling (running every n
//!   mechanical steps) and the coupled mode for fast events;
//! - the convective-conductive model of fluid in fractures (ch. 2.6), the cases, the benchmark
//!   row and temperatures in recordings.
//!
//! Parameters of the thesis (Table 3, granite at 200 C): `c_v = 1050 J/(kg K)`,
//! `k = 3 W/(m K)`.
#![warn(missing_docs)]

pub mod boundary;
pub mod data;
pub mod pipes;
pub mod stage;

pub use boundary::{BoundaryKind, ParticleSet, ThermalBoundary};
pub use data::ThermalState;
pub use pipes::PipeList;
pub use stage::{Conduction, ConductionParams, PipeResistance, SpecimenArea};

use hfdem_core::EnergyAccount;

/// Heat the held-temperature boundaries put into the particles, J per metre of depth
/// (negative where they drew heat out).
pub const HELD: EnergyAccount = EnergyAccount::heat("thermal_held_j");

/// Heat the given-flux boundaries put into the particles, J per metre of depth.
pub const SUPPLIED: EnergyAccount = EnergyAccount::heat("thermal_flux_j");
