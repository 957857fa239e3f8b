//! `ucs`: unconfined compression of bonded specimens between smooth platens: the unconfined
//! compressive strength (peak axial stress), Young's modulus and Poisson's ratio (chord between
//! 25 % and 50 % of the peak; the lateral strain from the outer particle columns), and with
//! `with_tension` the direct tensile strength of the same specimens and `UCS / sigma_t`, against
//! the 2D parallel-bond range (about 4-8; Potyondy & Cundall 2004 discuss why 2D BPM cannot
//! reach the ~20 of granite).
//!
//! Reference rock for orientation (not judged: the thesis's macro table lost its numbers): Lac du
//! Bonnet granite E = 69 GPa, nu = 0.26, UCS = 200 MPa (Potyondy & Cundall 2004).

use super::{
    curve_series, genesis_for, lab_checks, outcome_from, specimen_path, LabSpecimens, Rock,
};
use crate::cases::{with_lab, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric, OutputFile};
use hfdem_lab::{compression, direct_tension, mean_std, specimen};
use serde::{Deserialize, Serialize};

/// `ucs` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ucs {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens.
    pub specimen: LabSpecimens,
    /// Axial strain rate of the platens, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Also pull each specimen apart (`direct-tension` with the grips below) and report
    /// `UCS / sigma_t`.
    pub with_tension: bool,
    /// Grip depth of that tension test, largest radii (> 0; default 3). Refused with
    /// `with_tension: false` unless left at its default (no tension test reads it).
    #[serde(default = "default_grip_depth_radii")]
    pub grip_depth_radii: f64,
    /// The 2D parallel-bond range of `UCS / sigma_t` (`docs/physics.md#bonded-rock-lab-tests`: about 4-8), (low, high),
    /// `0 < low < high <= 100`.
    /// Default (4, 8); refused with `with_tension: false` unless left at its default.
    #[serde(default = "default_ucs_over_tension_range")]
    pub ucs_over_tension_range: (f64, f64),
    /// Quasi-static check: the first seed is compressed again at this fraction of
    /// `strain_rate_1_s`, in (0, 1) (0: no check; default 0.5). Its UCS and E must agree with
    /// the first run within `rate_check_tolerance`, or the loading is too fast to be
    /// quasi-static.
    #[serde(default = "super::default_rate_check_fraction")]
    pub rate_check_fraction: f64,
    /// Relative tolerance of the quasi-static check, in (0, 1) (default 0.05).
    #[serde(default = "super::default_rate_check_tolerance")]
    pub rate_check_tolerance: f64,
}

fn default_ucs_over_tension_range() -> (f64, f64) {
    (4.0, 8.0)
}

fn default_grip_depth_radii() -> f64 {
    3.0
}

impl Case for Ucs {
    const KIND: &'static str = "ucs";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup")
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.rock_file, &self.specimen);
        c.positive("setup.strain_rate_1_s", self.strain_rate_1_s, " 1/s");
        c.positive("setup.grip_depth_radii", self.grip_depth_radii, "");
        if !self.with_tension && self.grip_depth_radii != default_grip_depth_radii() {
            c.unused(
                "setup.grip_depth_radii",
                "setup.grip_depth_radii: the ucs case runs no tension test with setup.with_tension false; remove it or set setup.with_tension=true".into(),
            );
        }
        if !self.with_tension && self.ucs_over_tension_range != default_ucs_over_tension_range() {
            c.unused(
                "setup.ucs_over_tension_range",
                "setup.ucs_over_tension_range: the ucs case measures no sigma_t with setup.with_tension false; remove it or set setup.with_tension=true".into(),
            );
        }
        c.interval(
            "setup.ucs_over_tension_range",
            self.ucs_over_tension_range,
            100.0,
            "0 < low < high <= 100 (2D parallel-bond models give about 4-8, granite about 20)",
        );
        super::rate_check_checks(c, self.rate_check_fraction, self.rate_check_tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Runs the case.
pub fn run(sc: &Scenario, s: &Ucs, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
    let resolved = Ucs {
        rock: super::resolve_rock(&s.rock, &s.rock_file, ctx)?,
        rock_file: None,
        ..s.clone()
    };
    let s = &resolved;
    let mut comp = Vec::new();
    let mut tens = Vec::new();
    for &seed in &s.specimen.seeds {
        let g = genesis_for(&s.specimen, seed);
        let path = specimen_path(ctx, &s.specimen, seed, None);
        comp.push(with_lab(sc, ctx, |run| {
            let sp = specimen(&s.rock, &g, &path, None)?;
            compression(&s.rock, sp, None, s.strain_rate_1_s, run)
        })?);
        if s.with_tension {
            tens.push(with_lab(sc, ctx, |run| {
                let sp = specimen(&s.rock, &g, &path, None)?;
                direct_tension(&s.rock, sp, s.grip_depth_radii, s.strain_rate_1_s, run)
            })?);
        }
    }
    // the quasi-static check: the first seed again, loaded more slowly
    let slow = super::slow_rerun(
        sc,
        ctx,
        &s.rock,
        &s.specimen,
        None,
        s.strain_rate_1_s,
        s.rate_check_fraction,
    )?;
    let refs: Vec<_> = comp.iter().chain(&tens).collect();
    let mut out = outcome_from(&refs);
    out.metrics.push(super::resolution_metric(&s.specimen));
    let n = comp.len();
    let ucs: Vec<f64> = comp.iter().map(|t| t.peak_pa).collect();
    let e: Vec<f64> = comp.iter().map(|t| t.young_pa).collect();
    let nu: Vec<f64> = comp.iter().map(|t| t.poisson).collect();
    let (mu, su) = mean_std(&ucs);
    let (me, se) = mean_std(&e);
    let (mn, sn) = mean_std(&nu);
    out.metrics
        .push(Metric::info("UCS (mean)", "MPa", mu / 1e6));
    out.metrics.push(Metric::info(
        format!("UCS scatter (std/mean, {n} seeds)"),
        "-",
        su / mu,
    ));
    out.metrics
        .push(Metric::compared("E (mean)", "GPa", me / 1e9, 69.0));
    out.metrics.push(Metric::info(
        format!("E scatter (std/mean, {n} seeds)"),
        "-",
        se / me,
    ));
    out.metrics
        .push(Metric::compared("Poisson's ratio (mean)", "-", mn, 0.26));
    out.metrics.push(Metric::info(
        format!("Poisson's ratio std ({n} seeds)"),
        "-",
        sn,
    ));
    if let Some((seed, t)) = &slow {
        let f = s.rate_check_fraction;
        out.metrics.push(Metric::checked(
            format!("UCS at {f} x the strain rate / UCS (seed {seed}, quasi-static check)"),
            "-",
            t.peak_pa / comp[0].peak_pa,
            1.0,
            s.rate_check_tolerance,
        ));
        out.metrics.push(Metric::checked(
            format!("E at {f} x the strain rate / E (seed {seed}, quasi-static check)"),
            "-",
            t.young_pa / comp[0].young_pa,
            1.0,
            s.rate_check_tolerance,
        ));
    }
    if !tens.is_empty() {
        let st: Vec<f64> = tens.iter().map(|t| t.peak_pa).collect();
        let (mt, stt) = mean_std(&st);
        let ratio: Vec<f64> = ucs.iter().zip(&st).map(|(u, t)| u / t).collect();
        let (mr, sr) = mean_std(&ratio);
        out.metrics
            .push(Metric::info("sigma_t (mean)", "MPa", mt / 1e6));
        out.metrics.push(Metric::info(
            format!("sigma_t scatter (std/mean, {n} seeds)"),
            "-",
            stt / mt,
        ));
        out.metrics.push(Metric::info(
            "sigma_t / sigma_c (mean)",
            "-",
            mt / s.rock.bonds.tensile_strength_pa,
        ));
        out.metrics.push(Metric::in_range(
            "UCS / sigma_t (mean)",
            "-",
            mr,
            s.ucs_over_tension_range,
        ));
        out.metrics.push(Metric::info(
            format!("UCS / sigma_t std ({n} seeds)"),
            "-",
            sr,
        ));
    }
    for (k, t) in comp.iter().enumerate() {
        let seed = s.specimen.seeds[k];
        out.metrics.push(Metric::info(
            format!("UCS (seed {seed})"),
            "MPa",
            t.peak_pa / 1e6,
        ));
        out.metrics.push(Metric::info(
            format!("E (seed {seed})"),
            "GPa",
            t.young_pa / 1e9,
        ));
        out.metrics.push(Metric::info(
            format!("cracks at the end (seed {seed})"),
            "-",
            (t.tensile_cracks + t.shear_cracks) as f64,
        ));
    }
    out.series.push(curve_series(
        "ucs-curve",
        format!("unconfined compression, seed {}", s.specimen.seeds[0]),
        &comp[0],
    ));
    out.files.push(OutputFile {
        name: "cracks.csv".into(),
        text: comp[0].cracks_csv.clone(),
    });
    Ok(out)
}
