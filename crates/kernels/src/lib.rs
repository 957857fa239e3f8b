//! # hfdem-kernels: the machinery of the pair kernels
//!
//! The contact kernel (`hfdem-particles`) and the bond kernel (`hfdem-bonds`) each evaluate
//! their scalar law (`hfdem_particles::law::linear_pair`, `hfdem_bonds::law::parallel_bond`) in
//! one of several *forms*: blocks of lanes through arrays (compiled for AVX-512F, for AVX2 or
//! portably) or two pairs at a time in two-lane vectors. Every form gives the bits of the
//! scalar law; only the speed differs. This crate holds what the two kernels share and nothing
//! of their physics:
//!
//! - [`PairKernel`]: the forms, which of them this CPU runs, and the one this process uses
//!   ([`pair_kernel`], overridden by [`PAIR_KERNEL_ENV`]). This is the only user-facing part: a
//!   stage can be given a form (`LinearContact::with_kernel`, `ParallelBonds::with_kernel`) for
//!   benchmarks. `hfdem-particles` and `hfdem-bonds` re-export it.
//! - internal helpers, `#[doc(hidden)]` (no API promise; used by the kernel drivers of the two
//!   crates): `x2` (the two-lane vector type and its loads and stores), `lanes` (fixed-size
//!   blocks of slices), `prefetch`, `slots` (slot arrays as `f64`), and on x86_64 `avx512`
//!   (gathers and interleaving permutes). They move values without arithmetic, so a kernel
//!   built on them keeps the bits of its scalar law. `test_support` gives the kernel tests the
//!   forms this CPU runs and reports the others as skipped (`skipped: no AVX-512`) where
//!   `cargo test` shows it.
//!
//! The law forms themselves stay next to their scalar laws, crate-private, with the tests that
//! check their bits against the law.
#![warn(missing_docs)]

mod form;

#[cfg(target_arch = "x86_64")]
#[doc(hidden)]
pub mod avx512;
#[doc(hidden)]
pub mod lanes;
#[doc(hidden)]
pub mod prefetch;
#[doc(hidden)]
pub mod slots;
#[doc(hidden)]
pub mod test_support;
#[doc(hidden)]
pub mod x2;

pub use form::{pair_kernel, PairKernel, UnsupportedKernel, PAIR_KERNEL_ENV};
