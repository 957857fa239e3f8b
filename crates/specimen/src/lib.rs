//! # hfdem-specimen: rock specimens and the walls that test them
//!
//! | item | kind | what | source |
//! |---|---|---|---|
//! | [`generate`] | set-up | PFC material genesis: fill, radius expansion to a target porosity, isotropic stress installed by servo walls (or by a uniform shrink of the radii, `StressInstall::Shrink`, or `ShrinkDirect`, whose servo walls finish after floater elimination), floater elimination | Potyondy & Cundall 2004, sec. 3.1; `docs/physics.md#genesis` |
//! | [`SpecimenFile`], [`load_or_generate`] | file | a packing saved once, versioned, checked against the genesis parameters that made it | — |
//! | [`LoadFrame`] | stage, phase Monitor | two pairs of walls: held, closing at a speed (platens), or servo-controlled to a stress | PFC2D wall servo (Itasca); Potyondy & Cundall 2004 |
//! | [`read_frame`] | measurement | wall stresses `sigma = F / L` (t = 1 m) and the frame size | — |
//! | [`RadiusDistribution`] | set-up | uniform or truncated-normal radii between `R_min` and `R_max` | thesis Table 2 |
//! | [`tile_mirrored`], [`sort_into_strips`] | set-up | a larger specimen from mirrored copies of one genesis tile; disks sorted into strips (memory order) | — |
//!
//! ## Data
//!
//! Genesis builds its own [`hfdem_core::State`] and returns a [`Packing`] (disks and the box
//! that held them under the isotropic stress); [`Packing::push_into`] puts it into a test's
//! state, where `hfdem_bonds::install_bonds` bonds it. The load frame reads
//! `state.walls[..].reaction_n` (the particles' force on each wall in the step just taken) and
//! writes `state.walls[..].velocity_m_s`, which the integrator applies in the next step.
//!
//! ## Example: a specimen, bonded, under a strain-controlled platen
//!
//! ```no_run
//! use hfdem_specimen::*;
//! let genesis = GenesisParams { width_m: 0.02, height_m: 0.04, ..Default::default() };
//! let (packing, source) = load_or_generate(
//!     std::path::Path::new("specimens/example.json"), &genesis, |_, _| {}).unwrap();
//! println!("{} disks, porosity {:.3} ({source:?})", packing.disks.len(), packing.porosity);
//! ```
#![warn(missing_docs)]

pub mod file;
pub mod frame;
pub mod genesis;
pub mod radii;
pub mod tiling;

pub use file::{
    load_or_generate, reads_version, SpecimenError, SpecimenFile, SpecimenSource, SPECIMEN_FORMAT,
    SPECIMEN_VERSION,
};
pub use frame::{read_frame, AxisControl, FrameReading, FrameWalls, LoadFrame, WallPair};
pub use genesis::{
    contact_counts, generate, unbalanced_force_ratio, GenesisError, GenesisParams, GenesisPhase,
    PackedDisk, Packing, StressInstall, SHRINK_SAFETY_FACTOR,
};
pub use radii::{RadiusDistribution, RadiusLaw};
pub use tiling::{sort_into_strips, tile_mirrored};
