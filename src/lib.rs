//! # hfdem
//!
//! A 2D Discrete Element Method engine for hydraulic fracturing of hot granite and for proppant
//! flow and settling in rough fractures. This crate only re-exports the module crates, so a
//! program can depend on one name; each module is also usable on its own:
//!
//! - [`core`] (`hfdem-core`): shared state, typed physics data, the energy ledger, the
//!   physics-stage trait, the pipeline;
//! - [`particles`] (`hfdem-particles`): neighbour grid, linear contacts, walls, gravity, leapfrog;
//! - [`bonds`] (`hfdem-bonds`): parallel bonds, their failure and the crack records;
//! - [`specimen`] (`hfdem-specimen`): specimen genesis, specimen files, the load frame;
//! - [`lubrication`] (`hfdem-lubrication`): squeeze films and the drag of a fluid at rest;
//! - [`hydro`] (`hfdem-hydro`): the pore-network fluid;
//! - [`sparse`] (`hfdem-sparse`): the sparse solvers of the fluid and heat stages;
//! - [`thermal`] (`hfdem-thermal`): heat conduction through the pipes of bonded rock, thermal
//!   expansion;
//! - [`lab`] (`hfdem-lab`): the lab tests of bonded rock (compression, tension, Brazilian) and
//!   the measurements on their curves and crack patterns;
//! - [`record`] (`hfdem-record`): MCAP recordings;
//! - [`viz`] (`hfdem-viz`): PNG pictures and plots;
//! - [`scenario`] (`hfdem-scenario`): RON scenario files, study cases, metrics and reports;
//! - [`bench`](mod@bench) (`hfdem-bench`): the benchmark workloads (`cargo xtask bench`).
#![warn(missing_docs)]

pub use hfdem_bench as bench;
pub use hfdem_bonds as bonds;
pub use hfdem_core as core;
pub use hfdem_hydro as hydro;
pub use hfdem_lab as lab;
pub use hfdem_lubrication as lubrication;
pub use hfdem_particles as particles;
pub use hfdem_record as record;
pub use hfdem_scenario as scenario;
pub use hfdem_sparse as sparse;
pub use hfdem_specimen as specimen;
pub use hfdem_thermal as thermal;
pub use hfdem_viz as viz;
