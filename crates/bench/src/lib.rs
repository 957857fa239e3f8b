//! # hfdem-bench: the benchmark workloads
//!
//! The scenes that `cargo xtask bench` and the criterion benches of this crate time
//! (`docs/benchmarks.md#1-workloads`). They are set-ups only: the physics they run is that of
//! the module crates, unchanged.
//!
//! | module | workload | timed by |
//! |---|---|---|
//! | [`dry`] | the dense dry packing (`docs/benchmarks.md#2-dense-dry-packing`): a settled bed of 10^4 spheres, tiled to 10^5 and 10^6 | `cargo xtask bench` (dry rows), `cargo bench -p hfdem-bench --bench step` |
//! | [`specimen`] | the bonded specimen (`docs/benchmarks.md#3-bonded-specimen`): mirrored genesis tiles of granite, bonded, under servo walls | `cargo xtask bench` (bonded rows) |
//! | [`block`] | a bonded hexagonal lattice block, built at once (no genesis) | `cargo bench -p hfdem-bench --bench bonded_step` |
#![warn(missing_docs)]

pub mod block;
pub mod dry;
pub mod specimen;
