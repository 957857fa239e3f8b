//! Test support: which pair-kernel forms a test can run on this CPU, with a visible notice for
//! the ones it has to skip.
//!
//! A test that returns early because the CPU lacks a feature reads as a pass in `cargo test`.
//! These helpers say so instead: they write `<test>: skipped: no AVX-512 (...)` straight to the
//! process's standard error. libtest captures what `print!`, `println!`, `eprint!` and
//! `eprintln!` write (it swaps the macros' output sink), not writes to [`std::io::stderr`]
//! itself, so the notice shows in the output of a plain `cargo test` (checked on Rust 1.95).
//! Used by the kernel tests of `hfdem-kernels`, `hfdem-particles` and `hfdem-bonds`; no API
//! promise.

use crate::PairKernel;
use std::io::Write;

/// The CPU feature a form needs beyond the baseline, as the skip notice names it.
fn feature(kernel: PairKernel) -> &'static str {
    match kernel {
        PairKernel::LanesAvx512 => "AVX-512",
        PairKernel::LanesAvx2 => "AVX2",
        PairKernel::TwoLane | PairKernel::LanesPortable => "baseline",
    }
}

/// Writes `<test>: skipped: <what>` to standard error past libtest's output capture.
pub fn report_skip(test: &str, what: &str) {
    // One write of the whole line (standard error is unbuffered, and `writeln!` would write
    // each piece separately, letting libtest's lines on standard output land between them).
    let line = format!("{test}: skipped: {what}\n");
    // A failed write to stderr has nowhere to be reported; the test goes on either way.
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
}

/// Whether `kernel` runs on this CPU; when it does not, reports `<test>: skipped: no AVX-512
/// (this CPU cannot run the avx512f pair kernels)` (or the form's feature) with
/// [`report_skip`].
pub fn runs_or_report_skip(test: &str, kernel: PairKernel) -> bool {
    let runs = kernel.supported();
    if !runs {
        report_skip(
            test,
            &format!(
                "no {} (this CPU cannot run the {} pair kernels)",
                feature(kernel),
                kernel.name()
            ),
        );
    }
    runs
}

/// Every form of [`PairKernel::ALL`] this CPU runs, in that order; each one it cannot run is
/// reported skipped ([`runs_or_report_skip`]).
pub fn forms_or_report_skips(test: &str) -> Vec<PairKernel> {
    PairKernel::ALL
        .into_iter()
        .filter(|&k| runs_or_report_skip(test, k))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_portable_forms_always_run() {
        // (a form this CPU cannot run would print its skip notice here)
        for k in [PairKernel::TwoLane, PairKernel::LanesPortable] {
            assert!(runs_or_report_skip("the_portable_forms_always_run", k));
        }
    }
}
