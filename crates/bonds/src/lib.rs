//! # hfdem-bonds: bonded-particle rock and micro-crack tracking
//!
//! Synthetic granite is an assembly of rigid disks cemented at their contacts by parallel bonds
//! (Potyondy & Cundall 2004, "A bonded-particle model for rock", IJRMMS 41:1329;
//! `docs/physics.md#5-parallel-bonds`). A bond carries a force and a moment, acts in parallel
//! with the linear contact of `hfdem-particles`, and breaks in tension or in shear; every break
//! is a micro-crack.
//!
//! | item | kind | model | source |
//! |---|---|---|---|
//! | [`ParallelBonds`] | stage, phase Force | incremental parallel-bond force and moment, tensile and shear failure | Potyondy & Cundall 2004 (2D, `t = 1 m`); [`law`] |
//! | [`law::parallel_bond`] | pure pair function | the whole bond law for one pair and one step; the stage runs it in vector forms (internal: 16 bonds through arrays, or 2 in registers; [`PairKernel`]) that give its bits | as above |
//! | [`install_bonds`] | set-up | bond every pair with surface gap `<=` a tolerance, seeded strength spread | PFC genesis, last step |
//! | [`CrackMonitor`] | stage, phase Monitor | new cracks to an event sink (`hfdem_core::EventSink`: the recording's `/events`) and to a CSV file | — |
//! | [`specimen::HexBlock`] | set-up | a hexagonal block of equal touching disks (tests, benchmarks) | — |
//!
//! ## Data
//!
//! The bonds and the cracks are data in the shared state, like the contact list:
//! `state.bonds` ([`hfdem_core::BondList`], structure of arrays sorted by `(i, j)`, persistent:
//! broken bonds stay with `intact = false`, so a bond index is stable for the whole run) and
//! `state.cracks` ([`hfdem_core::CrackLog`]). Later stages read them: the pore network opens a
//! channel where a bond broke, the thermal stage stops conducting through an open crack, and
//! either can follow the cracks as they form with a [`hfdem_core::CrackCursor`]:
//!
//! ```
//! # use hfdem_core::{CrackCursor, State};
//! # let state = State::default();
//! let mut cursor = CrackCursor::default(); // kept in the reading stage
//! for crack in cursor.next(&state.cracks) {
//!     // crack.bond, crack.particles, crack.location_m, crack.kind ...
//! }
//! ```
//!
//! ## Parameters
//!
//! [`ParallelBondParams`] (SI, units in the names): `bond_radius_multiplier` (lambda),
//! `bond_modulus_pa` (E_b), `stiffness_ratio` (kn/ks), `tensile_strength_pa` and
//! `shear_strength_pa` with their standard deviations, `moment_contribution` (PFC's beta). The
//! defaults are the thesis's granite (Table 2: 7 GPa, 2.5, 10 MPa, 30 MPa). They are copied into
//! each bond when it is installed, so genesis and calibration can give regions or single bonds
//! other values.
//!
//! ## Energy
//!
//! `state.stored_bond_energy_j()` is the elastic energy of the intact bonds,
//! `Fn^2/(2 kn A) + Fs^2/(2 ks A) + M^2/(2 kn I)`. A bond that breaks takes its energy with it:
//! the ledger account [`BOND_BROKEN`] (`bond_broken_j`) books it ([`released_energy_j`], in the mid-point form that
//! leapfrog's discrete energy needs) and counts it as dissipated, so
//! `E_kin + E_bonds + E_contacts + dissipated` closes the balance.
//!
//! ## Example
//!
//! ```
//! use hfdem_core::*;
//! use hfdem_bonds::*;
//! use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
//! let mut state = State::new(vec![Material::default()]);
//! for k in 0..2 {
//!     let spec = ParticleSpec { position: DVec2::new(k as f64 * 2e-3, 0.0),
//!         velocity: DVec2::new(0.0, 0.1 * k as f64), spin: 0.0, radius_m: 1e-3, material: 0,
//!         shape: ParticleShape::Disk, fixed: false };
//!     state.particles.push(spec, 2650.0);
//! }
//! state.gravity_m_s2 = DVec2::ZERO;
//! install_bonds(&mut state, &ParallelBondParams::default(), &InstallOptions::default()).unwrap();
//! let stages: Vec<Box<dyn Stage>> = vec![
//!     Box::new(LinearContact::new(LinearContactParams::default())),
//!     Box::new(ParallelBonds::new()),
//!     Box::new(Leapfrog::default()),
//! ];
//! let control = TimeStepControl::Auto { safety_factor: 0.2, every_steps: 100 };
//! let mut pipeline = Pipeline::build(stages, control, &mut state).unwrap();
//! pipeline.run_steps(&mut state, 100).unwrap();
//! assert!(state.stored_bond_energy_j() > 0.0);
//! assert!(state.clock.dt_bound.starts_with("parallel-bonds"));
//! ```
#![warn(missing_docs)]

mod install;
pub mod law;
mod output;
mod params;
pub mod specimen;
mod stage;

/// The choice of pair-kernel form (the same bits in every form; for benchmarks), shared with
/// the contact kernel of `hfdem-particles`: see [`hfdem_kernels`].
pub use hfdem_kernels::{pair_kernel, PairKernel, UnsupportedKernel, PAIR_KERNEL_ENV};
pub use install::{
    install_bonds, install_bonds_between, install_bonds_removing_loose, InstallOptions,
    InstallReport,
};
pub use output::{
    crack_event, write_count_csv, write_crack_csv, write_crack_row, CrackMonitor, COUNT_CSV_HEADER,
    CRACK_CSV_HEADER,
};
pub use params::{BondError, ParallelBondParams};
pub use stage::{max_stresses_pa, released_energy_j, ParallelBonds, BOND_BROKEN, CHUNK};
