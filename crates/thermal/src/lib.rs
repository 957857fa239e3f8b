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
//!   Euler (Eqs. 2.30-2.31, [`Scheme::ForwardEuler`]) with the stable bound
//!   `dt <= min_i m_i c_i / sum_p G_p`, `G = 1 / (eta L)` ([`pipes::reservoir_step_bound_s`]),
//!   which the stage reports to the pipeline (`Stage::stable_dt`; the pipeline's `dt_bound`
//!   then names `thermal-conduction` when it sets the step), or by backward Euler
//!   ([`Scheme::BackwardEuler`]), `(m c / dt) T' + sum_p G_p (T_i' - T_j') = (m c / dt) T + Q_v`,
//!   a symmetric positive definite system (held temperatures as Dirichlet rows, assembled in
//!   [`stage`]) solved by the sparse Cholesky of `hfdem-sparse` (faer, AMD ordering, sequential:
//!   the solver the fluid pressure of `hfdem-hydro` uses too), unconditionally stable, first
//!   order in the step, reporting no bound.
//! - **Sub-cycling** ([`ConductionParams::every_steps`] = n): the reservoirs are updated every
//!   n pipeline steps over the n steps' summed duration; the explicit bound is reported divided
//!   by n, so that the thermal step n dt stays stable.
//! - **Pipe resistance from a conductivity**: the user gives `k`, W/(m K); one `eta` for the
//!   whole specimen from Eq. 2.39, `k = (1 / (2 V)) sum_p L_p / eta_p`, that is
//!   `eta = sum_p L_p / (2 V k)` over the pipes present when the pipeline is built
//!   ([`PipeResistance::FromConductivity`], [`pipes::uniform_eta_k_per_w_m`], where the
//!   check of Eq. 2.39 against the seed text and its dimensions is stated).
//! - **Thermal expansion** ([`ThermalExpansion`], a stage of its own, phase Prepare): each
//!   particle's radius grows by `dR = alpha_t R dT` (Eq. 2.40, the mass unchanged) and each
//!   intact bond's normal force by `kn_b A alpha_b L dT_avg`, compression positive (Eq. 2.41,
//!   whose printed minus sign belongs to a tension-positive force; the sign is argued and
//!   tested in [`expansion`]), for the temperature change since it last ran; a free specimen
//!   then strains by `alpha dT` without bond stress and a restrained one builds `E alpha dT`.
//! - **Convective-conductive exchange with the fracture fluid** ([`FractureHeat`], the study's
//!   novel model, ch. 2.6, T2.42-T2.56): along every channel of the pore network that moves
//!   fluid (`hfdem-hydro` with fluid heat on), fully developed laminar flow between isothermal
//!   walls, `h = 7.541 k_f / (2 a)`, the outlet temperature
//!   `T_s - T_out = (T_s - T_in) exp(-2 h L / (rho c_p |q|))`, each wall's power
//!   `h L (T_k - mean fluid temperature)` ([`convection`]); the walls' heat goes to the particles
//!   ([`HeatSources`], applied by the conduction stage), the fluid's gain to the domain it flows
//!   into (two-way coupling) or nowhere (one-way: fluid held at a temperature, Fig. 4.1); or,
//!   for thermal steps far longer than the fluid's transit time, the fluid's steady
//!   temperatures solved each step by a march through the domains in decreasing pressure
//!   (quasi-steady coupling: the fluid stores no heat).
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
//! (each pipe's power is taken from one end and given to the other, also by backward Euler,
//! whose solution's pipe powers update the reservoirs in flux form).
//!
//! The [`ThermalExpansion`] stage (phase Prepare) reads [`ThermalState`] and writes the radii
//! (`Field::Kinematics`) and the bond list's normal forces.
//!
//! The [`FractureHeat`] stage (phase Force, after the pore-network stage and before
//! [`Conduction`]) reads the pore network's `PoreFluid` (its fluid-heat view) and the
//! [`ThermalState`] of the step's start, accumulates [`HeatSources`] (which [`Conduction`]
//! takes, zeroes and books in [`FROM_FLUID`] at its next update), and writes the pore
//! network's `FluidHeatInput` (heat for its domains, added at its next step). Its explicit bound
//! `m c / sum h L` is reported like the conduction's; a step above it stops with a diagnostic.
//!
//! ## Threads
//!
//! The stages run on one thread, so their bits do not depend on the thread count
//! (`tests/threads.rs`). A chunked parallel pipe gather and explicit update (bit-identical) was
//! tried and measured slower: the 1 x 1 m block's thermal-only steps fell from 3,108 to 1,411
//! per second on 2 threads, and the bonded specimen's conduction / contact ratio did not improve
//! (`docs/benchmarks.md`, section 10).
//!
//! ## Stepping modes: which one when
//!
//! Heat crosses a 1 mm grain in about `R^2 / kappa ~ 1 s` (granite `kappa = k / (rho c) ~
//! 1.1e-6 m^2/s`; the explicit bound `m c / sum G` of an interior disk of radius 1 mm in a
//! hexagonal lattice at k = 3 W/(m K) is 0.84 s), while the mechanical step of the bonded rock is about 1e-7 s: some 1e6 to 1e7
//! mechanical steps per thermal time scale, and the 1 x 1 m block of ch. 4.2 needs ~1e6 s to
//! reach its steady state.
//!
//! - **Thermal only, mechanics frozen** (a pipeline of this stage alone: conduction in a
//!   specimen whose motion does not matter, steady states, the long transients of ch. 4.2):
//!   forward Euler at its own bound (`TimeStepControl::Auto`), or backward Euler at a step the
//!   user gives (`TimeStepControl::Fixed(dt)`), as long as the time accuracy needs (backward
//!   Euler is first order: its error at a step of 4 explicit bounds is 1.1 K of a 100 K
//!   transient on the test chain, `tests/stepping.rs`), with no stability limit; its cost per
//!   step is one sparse Cholesky factorisation (the symbolic analysis kept while the pipes do
//!   not change).
//! - **Coupled, sub-cycled** (`every_steps` = n with the mechanical stages): heat moves at its
//!   physical rate while the mechanics run at their own step; n up to the ratio of the two
//!   bounds (some 1e6) keeps forward Euler stable, and the thermal update costs 1/n of its
//!   every-step cost. The temperatures then lag by up to n dt, and sub-cycled and every-step
//!   runs differ by O((n - 1) dt) (`tests/stepping.rs`).
//! - **Coupled, every step** (`every_steps` = 1): the thermal update at the mechanical step, for
//!   fast events (fracturing) where a crack's opening must cut its pipe at once; the thermal
//!   bound is then far above the mechanical one and never sets the step.
//!
//! Backward Euler with the mechanical stages is allowed (no bound; the pipe pattern changes as
//! contacts come and go, and each change redoes the symbolic analysis), but sub-cycled forward
//! Euler is the cheaper choice there.
//!
//! ## Cases and what is not done yet (issue 19)
//!
//! The scenario cases `conduction-1d` (a bonded strip against the slab's Fourier series and
//! `erfc`, second order in the grain size), `thermal-expansion` (free strain against
//! `alpha dT`, the stress in a rigid box, and the temperature rise of the first bond break)
//! `channel-heat` (fluid along a chain of channels between isothermal walls against the
//! exponential of T2.45, to 2e-11) and `lauwerier` (cold fluid into a fracture between hot
//! rock, within 3 % of Lauwerier 1955 at 1 mm grains) run these stages
//! (`crates/scenario/src/cases/thermal/`). Not done yet: the cases `fracture-heat-exchange`
//! and `hot-rock-hydrofrac` and the benchmark row; recorded frames carry the temperatures.
//!
//! Parameters of the thesis (Table 3, granite at 200 C): `c_v = 1050 J/(kg K)`,
//! `k = 3 W/(m K)`, `alpha_t = 1e-5 1/K`.
#![warn(missing_docs)]

pub mod boundary;
pub mod convection;
pub mod data;
pub mod expansion;
pub mod fracture;
pub mod pipes;
pub mod stage;

/// The integration tests' set-up (`tests/common`), shared with the unit tests.
#[cfg(test)]
#[path = "../tests/common/mod.rs"]
mod test_common;

pub use boundary::{BoundaryKind, ParticleSet, ThermalBoundary};
pub use data::{HeatSources, ThermalState};
pub use expansion::{ExpansionParams, ThermalExpansion};
pub use fracture::{Coupling, FractureHeat, FractureHeatParams, FractureHeatReadout};
pub use pipes::PipeList;
pub use stage::{Conduction, ConductionParams, PipeResistance, Scheme, SpecimenArea};

use hfdem_core::EnergyAccount;

/// Heat the held-temperature boundaries put into the particles, J per metre of depth
/// (negative where they drew heat out).
pub const HELD: EnergyAccount = EnergyAccount::heat("thermal_held_j");

/// Heat the given-flux boundaries put into the particles, J per metre of depth.
pub const SUPPLIED: EnergyAccount = EnergyAccount::heat("thermal_flux_j");

/// Heat other stages left for the particles ([`HeatSources`]: the convective exchange with the
/// fracture fluid, [`FractureHeat`]), J per metre of depth (negative: taken out).
pub const FROM_FLUID: EnergyAccount = EnergyAccount::heat("thermal_from_fluid_j");
