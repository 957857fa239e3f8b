//! `hydrofrac-loading-rate`: borehole pressure ramps at several strain rates, every rate a
//! whole injection run in parallel (`super::sweeps`).
//!
//! Loading rate: the borehole pressure ramps at `dP/dt = E eps_dot` (Hooke's law for the radial
//! stress at the wall, the study's ch. 3.3). The initiation pressure (first crack) is compared
//! with the quasi-static Kirsch value `3 sigma_min - sigma_max + T` and with the dynamic
//! strength of Kipp, Grady & Chen (1980), `sigma_f = [9 pi E K_Ic^2 eps_dot / (16 N^2 c)]^(1/3)`,
//! `c = sqrt(E / rho)`, `N = 1.12` (N is not yet checked against the paper, `docs/physics.md#hydraulic-cases`; it enters as N^(-2/3) only).
//!
//! Judged: the initiation at the quasi-static rates (up to `quasi_static_max_rate_1_s`) against
//! Kirsch within `kirsch_tolerance`, and the ratio `P_i / Kirsch` at the study's rates up to
//! `study_judged_max_rate_1_s` against the study's `P / study_kirsch_pa` within
//! `study_ratio_tolerance`. Kipp et al. and the faster rates are shown.

use super::hydrofrac::hubbert_willis;
use super::hydrofrac::hydrofrac_checks;
use super::hydrofrac::Hydrofrac;
use super::hydrofrac::MASS_BALANCE_TOLERANCE;
use super::hydrofrac::{refused, Field};
use super::sweeps::{all_points, outcome, prepare, push_crack_maps, run_points};
use crate::cases::{Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric};
use hfdem_hydro::BoreholeLoading;
use serde::{Deserialize, Serialize};

/// `hydrofrac-loading-rate` parameters: pressure ramps `dP/dt = E eps_dot`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrofracLoadingRate {
    /// The case each rate runs with a ramp of its own (`injection`, `max_injection_time_s`, the
    /// tolerances, `poisson_ratio` and `biot_coefficient` are refused here).
    pub base: Hydrofrac,
    /// Strain rates, 1/s (at least one, each > 0).
    pub strain_rates_1_s: Vec<f64>,
    /// Pressure at the start of each ramp, Pa (0 ..= 1e10).
    pub ramp_start_pa: f64,
    /// Pressure the ramps of the quasi-static rates (up to `quasi_static_max_rate_1_s`) start
    /// at, Pa (0 ..= 1e10; default `ramp_start_pa`). The borehole is eased to it and held to
    /// equilibrium first, so below the initiation it saves run time without moving the
    /// initiation (a quasi-static loading does not remember its path: `hydrofrac`'s constant
    /// rate broke down at 14.943 MPa from 8 MPa and 14.942 from 11 MPa). A start above the
    /// initiation cracks the rock before the ramp, which `start.max_start_cracks` reports.
    #[serde(default)]
    pub quasi_static_ramp_start_pa: Option<f64>,
    /// Young's modulus of the rock (the `ucs` case's), Pa (> 0): `dP/dt = E eps_dot`.
    pub young_modulus_pa: f64,
    /// Fracture toughness K_Ic for Kipp et al. (1980), Pa m^0.5 (> 0).
    pub fracture_toughness_pa_m05: f64,
    /// The study's initiation pressures `(rate, P)`, 1/s and Pa (at least one, each > 0; a rate
    /// that is not run is drawn, not compared).
    pub reference_pressures: Vec<(f64, f64)>,
    /// The study's quasi-static Kirsch value, Pa (> 0): its pressures are compared as ratios
    /// `P / Kirsch` with ours (the two rocks' T differ).
    pub study_kirsch_pa: f64,
    /// The ratios are judged at the study's rates up to this one, 1/s (> 0); faster ones are shown.
    pub study_judged_max_rate_1_s: f64,
    /// Relative tolerance of our `P_i / Kirsch` against the study's, in (0, 1].
    pub study_ratio_tolerance: f64,
    /// Rates up to this one are quasi-static, 1/s (>= 0; 0: none): their initiation is judged
    /// against Kirsch.
    pub quasi_static_max_rate_1_s: f64,
    /// Relative tolerance of the quasi-static initiation against Kirsch, in (0, 1].
    pub kirsch_tolerance: f64,
}

impl Case for HydrofracLoadingRate {
    const KIND: &'static str = "hydrofrac-loading-rate";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup.base")
    }
    fn validate(&self, sc: &Scenario, c: &mut Check) {
        super::sweeps::unrecorded_points(sc, &self.base, Self::KIND, c);
        hydrofrac_checks(c, "setup.base", &self.base);
        refused(
            c,
            "setup.base",
            &self.base,
            Self::KIND,
            &[
                (Field::Injection, "each rate's ramp replaces it: set setup.ramp_start_pa and setup.strain_rates_1_s"),
                (Field::MaxInjectionTime, "each ramp runs to 5 x the Kirsch pressure at the most"),
                (Field::BreakdownTolerance, "it judges the initiation pressures"),
                (Field::OrientationTolerance, "it stops each ramp at the first cracks"),
                (Field::PoissonRatio, "it compares with Kirsch and Kipp et al., not Haimson-Fairhurst"),
                (Field::BiotCoefficient, "it compares with Kirsch and Kipp et al., not Haimson-Fairhurst"),
            ],
        );
        c.positive_list("setup.strain_rates_1_s", &self.strain_rates_1_s, " 1/s");
        // each rate's ramp starts here: the borehole pressure range of the pore-network stage
        c.range(
            "setup.ramp_start_pa",
            self.ramp_start_pa,
            (0.0..=1e10).contains(&self.ramp_start_pa),
            "0 ..= 1e10 Pa",
        );
        if let Some(p) = self.quasi_static_ramp_start_pa {
            c.range(
                "setup.quasi_static_ramp_start_pa",
                p,
                (0.0..=1e10).contains(&p),
                "0 ..= 1e10 Pa",
            );
        }
        c.positive("setup.young_modulus_pa", self.young_modulus_pa, " Pa");
        c.positive(
            "setup.fracture_toughness_pa_m05",
            self.fracture_toughness_pa_m05,
            " Pa m^0.5",
        );
        c.non_empty(
            "setup.reference_pressures",
            self.reference_pressures.len(),
            "(rate, pressure) pair of the study's initiation pressures, each > 0",
        );
        for (k, &(rate, p)) in self.reference_pressures.iter().enumerate() {
            c.positive(&format!("setup.reference_pressures[{k}].0"), rate, " 1/s");
            c.positive(&format!("setup.reference_pressures[{k}].1"), p, " Pa");
        }
        c.positive("setup.study_kirsch_pa", self.study_kirsch_pa, " Pa");
        c.positive(
            "setup.study_judged_max_rate_1_s",
            self.study_judged_max_rate_1_s,
            " 1/s",
        );
        for (path, tol) in [
            ("setup.study_ratio_tolerance", self.study_ratio_tolerance),
            ("setup.kirsch_tolerance", self.kirsch_tolerance),
        ] {
            c.range(path, tol, tol > 0.0 && tol <= 1.0, "(0, 1]");
        }
        c.range(
            "setup.quasi_static_max_rate_1_s",
            self.quasi_static_max_rate_1_s,
            self.quasi_static_max_rate_1_s >= 0.0,
            ">= 0 1/s",
        );
        let judged = |r: f64| r <= self.quasi_static_max_rate_1_s;
        if !self.strain_rates_1_s.iter().any(|&r| judged(r))
            && !self.reference_pressures.iter().any(|r| {
                r.0 <= self.study_judged_max_rate_1_s
                    && self
                        .strain_rates_1_s
                        .iter()
                        .any(|&q| (r.0 / q - 1.0).abs() < 1e-9)
            })
        {
            c.error(
                "setup.quasi_static_max_rate_1_s".into(),
                format!("{}", self.quasi_static_max_rate_1_s),
                "a rate of setup.strain_rates_1_s at or below it, or a study rate at or below setup.study_judged_max_rate_1_s among them (else nothing is judged)".into(),
            );
        }
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run_loading_rate(sc, self, ctx)
    }
}

/// Kipp, Grady & Chen (1980) dynamic initiation stress, Pa.
pub fn kipp(e: f64, k_ic: f64, rate: f64, density: f64) -> f64 {
    let c = (e / density).sqrt();
    let n = 1.12f64;
    (9.0 * std::f64::consts::PI * e * k_ic * k_ic * rate / (16.0 * n * n * c)).cbrt()
}

/// The pressure the ramp at `rate` starts from, Pa: `quasi_static_ramp_start_pa` at the
/// quasi-static rates where it is given, else `ramp_start_pa`.
fn ramp_start(s: &HydrofracLoadingRate, rate: f64) -> f64 {
    match s.quasi_static_ramp_start_pa {
        Some(p) if rate <= s.quasi_static_max_rate_1_s => p,
        _ => s.ramp_start_pa,
    }
}

/// Runs `hydrofrac-loading-rate`.
pub fn run_loading_rate(
    sc: &Scenario,
    s: &HydrofracLoadingRate,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let (base, t) = prepare(sc, &s.base, ctx)?;
    let kirsch = hubbert_willis(&base, t);
    let mut cases = Vec::new();
    for &rate in &s.strain_rates_1_s {
        let mut h = base.clone();
        let dpdt = s.young_modulus_pa * rate;
        let start_pa = ramp_start(s, rate);
        h.injection = Some(BoreholeLoading::Ramp {
            start_pa,
            rate_pa_s: dpdt,
        });
        // time to ramp to 5 x the Kirsch value at the most
        h.max_injection_time_s = Some((5.0 * kirsch.max(start_pa) - start_pa).max(0.0) / dpdt);
        cases.push((h, Some(20)));
    }
    // every rate is needed for the slope and the figure: a failed point fails the sweep
    let mut points = all_points(run_points(sc, &cases, ctx)?)?;
    let mut out = outcome(&points.iter().collect::<Vec<_>>());
    push_crack_maps(&mut out, points.iter_mut().enumerate(), |k| {
        let rate = s.strain_rates_1_s[k];
        (format!("{rate}-1-s"), format!("{rate} 1/s"))
    });
    out.metrics.push(Metric::info(
        "T (direct tension, same rock)",
        "MPa",
        t / 1e6,
    ));
    out.metrics.push(Metric::info(
        "Kirsch initiation 3 s_min - s_max + T",
        "MPa",
        kirsch / 1e6,
    ));
    let mut measured = Vec::new();
    for (k, p) in points.iter().enumerate() {
        let rate = s.strain_rates_1_s[k];
        let pi = p.figures.initiation_pa;
        measured.push((rate, pi / 1e6));
        let vs_kirsch = format!("initiation at {rate} 1/s vs Kirsch");
        out.metrics.push(if rate <= s.quasi_static_max_rate_1_s {
            Metric::checked(vs_kirsch, "MPa", pi / 1e6, kirsch / 1e6, s.kirsch_tolerance)
        } else {
            Metric::compared(vs_kirsch, "MPa", pi / 1e6, kirsch / 1e6)
        });
        out.metrics.push(Metric::compared(
            format!("initiation at {rate} 1/s vs Kipp et al."),
            "MPa",
            pi / 1e6,
            kipp(
                s.young_modulus_pa,
                s.fracture_toughness_pa_m05,
                rate,
                base.rock.density_kg_m3,
            ) / 1e6,
        ));
        if let Some(r) = s
            .reference_pressures
            .iter()
            .find(|r| (r.0 / rate - 1.0).abs() < 1e-9)
        {
            out.metrics.push(Metric::compared(
                format!("initiation at {rate} 1/s vs the study's PFC2D"),
                "MPa",
                pi / 1e6,
                r.1 / 1e6,
            ));
            let name = format!("initiation / Kirsch at {rate} 1/s vs the study's");
            let (ours, theirs) = (pi / kirsch, r.1 / s.study_kirsch_pa);
            out.metrics.push(if rate <= s.study_judged_max_rate_1_s {
                Metric::checked(name, "-", ours, theirs, s.study_ratio_tolerance)
            } else {
                Metric::compared(name, "-", ours, theirs)
            });
            // the other reading of the study's "fracturing started at P": a grown fracture
            // (the stop's cracks), not the first crack; shown, not judged
            out.metrics.push(Metric::compared(
                format!("pressure at the stop / Kirsch at {rate} 1/s vs the study's"),
                "-",
                p.figures.breakdown_pa / kirsch,
                theirs,
            ));
        }
        // the ramp still rises at the stop: its last pressure is the peak. The study's
        // "fracturing started at P" may be a grown fracture rather than the first crack
        out.metrics.push(Metric::info(
            format!("borehole pressure at the stop at {rate} 1/s"),
            "MPa",
            p.figures.breakdown_pa / 1e6,
        ));
        out.metrics.push(Metric::checked(
            format!("mass balance error over the injected volume at {rate} 1/s"),
            "-",
            p.mass_error,
            0.0,
            MASS_BALANCE_TOLERANCE,
        ));
        out.metrics.push(Metric::info(
            format!("stopped at {rate} 1/s: {}", p.stop),
            "-",
            1.0,
        ));
    }
    // the slope of ln P_i against ln rate over the two fastest rates (Kipp: 1/3)
    if measured.len() >= 2 {
        let mut m = measured.clone();
        m.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (a, b) = (m[m.len() - 2], m[m.len() - 1]);
        out.metrics.push(Metric::compared(
            "d ln P_i / d ln rate over the two fastest rates (Kipp et al.: 1/3)",
            "-",
            (b.1 / a.1).ln() / (b.0 / a.0).ln(),
            1.0 / 3.0,
        ));
    }
    let (lo, hi) = s
        .strain_rates_1_s
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &r| {
            (a.0.min(r), a.1.max(r))
        });
    let grid = crate::report::log_grid(lo, hi, 60);
    let mut fig = Figure::new(
        "initiation-vs-rate",
        "fracture initiation pressure against strain rate",
        ("strain rate", "1/s"),
        ("initiation pressure", "MPa"),
    )
    .log_x()
    .log_y()
    .curve(
        "Kirsch (quasi-static)",
        CurveStyle::Dashed,
        vec![(lo, kirsch / 1e6), (hi, kirsch / 1e6)],
    )
    .curve(
        format!(
            "Kipp et al. 1980, K_Ic = {:.2} MPa m^0.5",
            s.fracture_toughness_pa_m05 / 1e6
        ),
        CurveStyle::Line,
        grid.iter()
            .map(|&r| {
                (
                    r,
                    kipp(
                        s.young_modulus_pa,
                        s.fracture_toughness_pa_m05,
                        r,
                        base.rock.density_kg_m3,
                    ) / 1e6,
                )
            })
            .collect(),
    );
    if !s.reference_pressures.is_empty() {
        fig = fig.curve(
            "study (PFC2D)",
            CurveStyle::Points,
            s.reference_pressures
                .iter()
                .map(|r| (r.0, r.1 / 1e6))
                .collect(),
        );
    }
    fig = fig.curve("hfdem", CurveStyle::Points, measured);
    out.figures.push(fig);
    Ok(out)
}
