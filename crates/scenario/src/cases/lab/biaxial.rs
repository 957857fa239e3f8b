//! `biaxial`: confined compression at several confining stresses (side walls servo-controlled
//! to `sigma_3`, platens closing at a constant rate): the peak axial stress `sigma_1` at each,
//! and the Mohr-Coulomb envelope fitted to all peaks, `sigma_1 = C0 + q sigma_3` with
//! `q = (1 + sin phi) / (1 - sin phi)` and cohesion `c = C0 (1 - sin phi) / (2 cos phi)`.
//!
//! Judged: the envelope is a line (R^2 of the fit through every peak at least
//! `fit_r_squared_min`) and the loading is quasi-static (the first seed at the highest
//! confinement, compressed again at `rate_check_fraction` of the rate, peaks within
//! `rate_check_tolerance` of the first run). The friction angle and cohesion are shown: the
//! study gives no biaxial figures to compare with.

use super::{
    curve_series, genesis_for, lab_checks, outcome_from, specimen_path, LabSpecimens, Rock,
};
use crate::cases::{with_lab, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric, OutputFile};
pub use hfdem_lab::mohr_coulomb;
use hfdem_lab::{compression, fit_line, mean_std, r_squared, specimen};
use serde::{Deserialize, Serialize};

/// `biaxial` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Biaxial {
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
    /// Confining stresses, Pa (at least two, each > 0).
    pub confinements_pa: Vec<f64>,
    /// Smallest coefficient of determination R^2 of the Mohr-Coulomb line through every peak,
    /// in (0, 1): the peaks must lie on a straight envelope `sigma_1 = C0 + q sigma_3`.
    pub fit_r_squared_min: f64,
    /// Quasi-static check: the first seed at the highest confinement is compressed again at this
    /// fraction of `strain_rate_1_s`, in (0, 1) (0: no check; default 0.5). Its peak must agree
    /// with the first run's within `rate_check_tolerance`.
    #[serde(default = "super::default_rate_check_fraction")]
    pub rate_check_fraction: f64,
    /// Relative tolerance of the quasi-static check, in (0, 1) (default 0.05).
    #[serde(default = "super::default_rate_check_tolerance")]
    pub rate_check_tolerance: f64,
}

impl Case for Biaxial {
    const KIND: &'static str = "biaxial";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup")
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.rock_file, &self.specimen);
        c.positive("setup.strain_rate_1_s", self.strain_rate_1_s, " 1/s");
        c.list(
            "setup.confinements_pa",
            &self.confinements_pa,
            2,
            |p| p > 0.0,
            "> 0 Pa (the Mohr-Coulomb fit needs two)",
        );
        c.range(
            "setup.fit_r_squared_min",
            self.fit_r_squared_min,
            self.fit_r_squared_min > 0.0 && self.fit_r_squared_min < 1.0,
            "(0, 1)",
        );
        super::rate_check_checks(c, self.rate_check_fraction, self.rate_check_tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &Biaxial,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let resolved = Biaxial {
        rock: super::resolve_rock(&s.rock, &s.rock_file, ctx)?,
        rock_file: None,
        ..s.clone()
    };
    let s = &resolved;
    let mut tests = Vec::new();
    let mut points = Vec::new();
    for &seed in &s.specimen.seeds {
        let g = genesis_for(&s.specimen, seed);
        let path = specimen_path(ctx, &s.specimen, seed, None);
        for &s3 in &s.confinements_pa {
            let t = with_lab(sc, ctx, |run| {
                let sp = specimen(&s.rock, &g, &path, None)?;
                compression(&s.rock, sp, Some(s3), s.strain_rate_1_s, run)
            })?;
            points.push((seed, s3, t.peak_pa));
            tests.push(t);
        }
    }
    // the quasi-static check: the first seed at the highest confinement, loaded more slowly
    let s3_max = s.confinements_pa.iter().copied().fold(f64::MIN, f64::max);
    let slow = super::slow_rerun(
        sc,
        ctx,
        &s.rock,
        &s.specimen,
        Some(s3_max),
        s.strain_rate_1_s,
        s.rate_check_fraction,
    )?
    .map(|(seed, t)| {
        let first = points
            .iter()
            .position(|p| p.0 == seed && p.1 == s3_max)
            .map_or(f64::NAN, |k| points[k].2);
        (seed, t.peak_pa / first, t)
    });
    let mut refs: Vec<_> = tests.iter().collect();
    if let Some((_, _, t)) = &slow {
        refs.push(t);
    }
    let mut out = outcome_from(&refs);
    out.metrics.push(super::resolution_metric(&s.specimen));
    let n = s.specimen.seeds.len();
    for &s3 in &s.confinements_pa {
        let peaks: Vec<f64> = points.iter().filter(|p| p.1 == s3).map(|p| p.2).collect();
        let (m, sd) = mean_std(&peaks);
        out.metrics.push(Metric::info(
            format!("peak sigma_1 at sigma_3 = {} MPa (mean)", s3 / 1e6),
            "MPa",
            m / 1e6,
        ));
        out.metrics.push(Metric::info(
            format!(
                "peak scatter at sigma_3 = {} MPa (std/mean, {n} seeds)",
                s3 / 1e6
            ),
            "-",
            sd / m,
        ));
    }
    let x: Vec<f64> = points.iter().map(|p| p.1).collect();
    let y: Vec<f64> = points.iter().map(|p| p.2).collect();
    let (c0, q) = fit_line(&x, &y);
    let (phi, c) = mohr_coulomb(c0, q);
    out.metrics.push(Metric::checked(
        "Mohr-Coulomb fit R^2 (all seeds)",
        "-",
        r_squared(&x, &y, (c0, q)).min(1.0),
        1.0,
        1.0 - s.fit_r_squared_min,
    ));
    if let Some((seed, ratio, _)) = &slow {
        out.metrics.push(Metric::checked(
            format!(
                "peak at {} x the strain rate / peak (seed {seed}, sigma_3 = {} MPa, quasi-static check)",
                s.rate_check_fraction,
                s3_max / 1e6
            ),
            "-",
            *ratio,
            1.0,
            s.rate_check_tolerance,
        ));
    }
    out.metrics.push(Metric::info(
        "Mohr-Coulomb friction angle (all seeds)",
        "deg",
        phi,
    ));
    out.metrics.push(Metric::info(
        "Mohr-Coulomb cohesion (all seeds)",
        "MPa",
        c / 1e6,
    ));
    out.metrics.push(Metric::info(
        "fitted unconfined strength C0",
        "MPa",
        c0 / 1e6,
    ));
    // scatter of the envelope: one fit per seed
    let mut phis = Vec::new();
    let mut cs = Vec::new();
    for &seed in &s.specimen.seeds {
        let xs: Vec<f64> = points.iter().filter(|p| p.0 == seed).map(|p| p.1).collect();
        let ys: Vec<f64> = points.iter().filter(|p| p.0 == seed).map(|p| p.2).collect();
        let (c0s, qs) = fit_line(&xs, &ys);
        let (p, cc) = mohr_coulomb(c0s, qs);
        phis.push(p);
        cs.push(cc);
    }
    let (_, sphi) = mean_std(&phis);
    let (mc, sc_) = mean_std(&cs);
    out.metrics.push(Metric::info(
        format!("friction angle std over seeds ({n})"),
        "deg",
        sphi,
    ));
    out.metrics.push(Metric::info(
        format!("cohesion scatter (std/mean, {n} seeds)"),
        "-",
        sc_ / mc,
    ));
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    out.figures.push(
        Figure::new(
            "mohr-coulomb",
            "biaxial peaks and the Mohr-Coulomb fit",
            ("sigma_3", "MPa"),
            ("peak sigma_1", "MPa"),
        )
        .curve(
            format!("fit: phi = {phi:.1} deg, c = {:.2} MPa", c / 1e6),
            CurveStyle::Line,
            vec![
                (lo / 1e6, (c0 + q * lo) / 1e6),
                (hi / 1e6, (c0 + q * hi) / 1e6),
            ],
        )
        .curve(
            "peaks (every seed)",
            CurveStyle::Points,
            points.iter().map(|p| (p.1 / 1e6, p.2 / 1e6)).collect(),
        ),
    );
    let last = tests.len().min(s.confinements_pa.len()) - 1;
    out.series.push(curve_series(
        "biaxial-curve",
        format!(
            "biaxial, sigma_3 = {} MPa, seed {}",
            s.confinements_pa[last] / 1e6,
            s.specimen.seeds[0]
        ),
        &tests[last],
    ));
    out.files.push(OutputFile {
        name: "cracks.csv".into(),
        text: tests[last].cracks_csv.clone(),
    });
    Ok(out)
}
