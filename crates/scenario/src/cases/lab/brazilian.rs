//! `brazilian`: a bonded disk cut from a square packing of side D, split between two rigid
//! loading jaws (rim arcs of half angle 10 degrees) closing at a constant rate.
//!
//! - Brazilian strength `sigma_B = 2 P / (pi D t)` (thesis TA.1), `P` the peak jaw force,
//!   `t = 1 m` (the point-load formula; for the 10-degree arcs Hondros's centre stress is
//!   `hfdem_lab::hondros_factor` = 0.960 of it);
//! - size effect against the thesis's own law (Appendix A, Eq. A.2):
//!   `sigma_B / sigma_N = C (D/R)^-0.54`, `sigma_N` the nominal strength (the direct tensile
//!   strength of the same rock, `nominal_tensile_strength_pa`), `R` the mean particle radius.
//!   The constant `C` did not survive the text's extraction and the thesis gives no points, so
//!   only the exponent is a reference: `sigma_B / sigma_N = C (D/R)^b` is fitted (least squares
//!   in log-log) over the diameters and `b` is judged against -0.54 within
//!   `size_exponent_tolerance`; `C` of the free fit and `C` with the exponent held at -0.54 are
//!   reported (not judged);
//! - fracture toughness from the energy released up to the peak (thesis Appendix A):
//!   `G_c = d(U_t - U_s) / dA_c`, the slope of the boundary work `U_t` (jaw force times
//!   displacement, integrated) minus the stored strain energy `U_s` (bonds and particle
//!   contacts) against the crack area `A_c` (the sum of the crack lengths, each the bond
//!   diameter, times `t`: the thesis's `A_c = N_c D t` with `D` read as the crack length),
//!   fitted from the first crack to the peak; `K_Ic = sqrt(E G_c)` with the `ucs` case's E.
//!
//! The test itself is the lab library's ([`brazilian_test`]); this module reads the setup,
//! runs it per diameter and seed, and fits the size effect.

use super::{genesis_for, lab_checks, outcome_from, specimen_path, LabSpecimens, Rock};
use crate::cases::{with_lab, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel, MAX_PARTICLES};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric, OutputFile};
pub use hfdem_lab::{
    brazilian_test, hondros_factor, BrazilianResult, FAILED_FRACTION, FAILED_OVER, JAW_DEPTH_RADII,
    LOADING_ARC_HALF_ANGLE_RAD,
};
use hfdem_lab::{fit_line, mean_std};
use hfdem_specimen::GenesisParams;
use serde::{Deserialize, Serialize};

/// `brazilian` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Brazilian {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens (the genesis box is replaced by a square of each diameter).
    pub specimen: LabSpecimens,
    /// Disk diameters D, m (at least one, each in (8 R_max, D_max], D_max the side of a square
    /// that holds `format::MAX_PARTICLES` disks); the size effect is fitted over D / R_mean.
    pub diameters_m: Vec<f64>,
    /// Platen closing rate over the diameter, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Young's modulus for `K_Ic = sqrt(E G_c)`, Pa (the `ucs` case's E of the same rock;
    /// null: K_Ic is not reported).
    pub young_modulus_pa: Option<f64>,
    /// The nominal tensile strength `sigma_N` of the rock, Pa (> 0): the direct tensile
    /// strength (`cargo xtask run direct-tension` on the same rock), as the thesis's Eq. A.2.
    pub nominal_tensile_strength_pa: f64,
    /// Reference exponent `b` of the size law `sigma_B / sigma_N = C (D/R)^b` (the thesis's
    /// Eq. A.2: -0.54; finite, non-zero).
    pub reference_size_exponent: f64,
    /// Relative tolerance of the fitted exponent against the reference, in (0, 1] (judged with
    /// two diameters or more).
    pub size_exponent_tolerance: f64,
}

impl Case for Brazilian {
    const KIND: &'static str = "brazilian";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup")
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.rock_file, &self.specimen);
        c.positive("setup.strain_rate_1_s", self.strain_rate_1_s, " 1/s");
        let rmax = self.specimen.genesis.radii.max_radius_m();
        // each disk is cut from a square genesis box of side D, which holds at most
        // MAX_PARTICLES disks
        let d_max = super::max_box_area_m2(&self.specimen.genesis).sqrt();
        c.list(
            "setup.diameters_m",
            &self.diameters_m,
            1,
            |d| d > 8.0 * rmax && d <= d_max,
            &format!(
                "in (8 R_max, D_max] = ({:.4e}, {d_max:.4e}] m (a square of side D_max holds at least {MAX_PARTICLES} disks)",
                8.0 * rmax
            ),
        );
        if self.diameters_m.len() > 1 && !self.specimen.file.contains("{d}") {
            c.error(
                "setup.specimen.file".into(),
                format!("{:?}", self.specimen.file),
                "a path with {d} when there are several diameters".into(),
            );
        }
        if let Some(e) = self.young_modulus_pa {
            c.positive("setup.young_modulus_pa", e, " Pa");
        }
        c.range(
            "setup.reference_size_exponent",
            self.reference_size_exponent,
            self.reference_size_exponent != 0.0,
            "finite, non-zero (the thesis's Eq. A.2: -0.54)",
        );
        c.positive(
            "setup.nominal_tensile_strength_pa",
            self.nominal_tensile_strength_pa,
            " Pa (the direct tensile strength of the rock)",
        );
        c.relative_tolerance(
            "setup.size_exponent_tolerance",
            self.size_exponent_tolerance,
        );
        // each disk is made in a D x D box: the genesis box must not say otherwise
        let g = &self.specimen.genesis;
        let d_max = self.diameters_m.iter().copied().fold(0.0, f64::max);
        let valid = d_max > 0.0 && d_max <= super::max_box_area_m2(g).sqrt();
        for (name, v) in [("width_m", g.width_m), ("height_m", g.height_m)] {
            if valid && v != d_max {
                c.unused(
                    &format!("setup.specimen.genesis.{name}"),
                    format!("setup.specimen.genesis.{name}: the brazilian case makes each disk in a D x D box of setup.diameters_m; set it to the largest diameter, {d_max} m"),
                );
            }
        }
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &Brazilian,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let resolved = Brazilian {
        rock: super::resolve_rock(&s.rock, &s.rock_file, ctx)?,
        rock_file: None,
        ..s.clone()
    };
    let s = &resolved;
    let mut all: Vec<(f64, u64, BrazilianResult)> = Vec::new();
    for &d in &s.diameters_m {
        for &seed in &s.specimen.seeds {
            let g = GenesisParams {
                width_m: d,
                height_m: d,
                ..genesis_for(&s.specimen, seed)
            };
            let path = specimen_path(ctx, &s.specimen, seed, Some(d * 1e3));
            let r = with_lab(sc, ctx, |run| {
                brazilian_test(&s.rock, &g, &path, d, s.strain_rate_1_s, run)
            })?;
            all.push((d, seed, r));
        }
    }
    let refs: Vec<_> = all.iter().map(|a| &a.2.test).collect();
    let mut out = outcome_from(&refs);
    let n = s.specimen.seeds.len();
    let mut size_pts = Vec::new();
    for &d in &s.diameters_m {
        let these: Vec<&BrazilianResult> = all.iter().filter(|a| a.0 == d).map(|a| &a.2).collect();
        let sb: Vec<f64> = these.iter().map(|r| r.sigma_b_pa).collect();
        let (m, sd) = mean_std(&sb);
        let dr = d / these[0].mean_radius_m;
        let ratio = m / s.nominal_tensile_strength_pa;
        size_pts.push((dr, ratio));
        out.metrics.push(Metric::info(
            format!("sigma_B at D = {} mm, D/R = {dr:.0} (mean)", d * 1e3),
            "MPa",
            m / 1e6,
        ));
        out.metrics.push(Metric::info(
            format!("sigma_B / sigma_N at D/R = {dr:.0}"),
            "-",
            ratio,
        ));
        out.metrics.push(Metric::info(
            format!(
                "sigma_B scatter at D = {} mm (std/mean, {n} seeds)",
                d * 1e3
            ),
            "-",
            sd / m,
        ));
        let gc: Vec<f64> = these
            .iter()
            .map(|r| r.g_c_j_m2)
            .filter(|g| g.is_finite())
            .collect();
        if !gc.is_empty() {
            let (mg, sg) = mean_std(&gc);
            out.metrics.push(Metric::info(
                format!("G_c at D = {} mm (mean)", d * 1e3),
                "J/m^2",
                mg,
            ));
            out.metrics.push(Metric::info(
                format!("G_c scatter at D = {} mm (std/mean)", d * 1e3),
                "-",
                sg / mg,
            ));
            if let Some(e) = s.young_modulus_pa {
                out.metrics.push(Metric::info(
                    format!("K_Ic = sqrt(E G_c) at D = {} mm", d * 1e3),
                    "MPa m^0.5",
                    (e * mg).sqrt() / 1e6,
                ));
            }
        }
    }
    // the thesis's size law, Eq. A.2: sigma_B / sigma_N = C (D/R)^-0.54, C lost in the text
    let b_ref = s.reference_size_exponent;
    let x: Vec<f64> = size_pts.iter().map(|p| p.0.ln()).collect();
    let y: Vec<f64> = size_pts.iter().map(|p| p.1.ln()).collect();
    // C with the exponent held at the reference: the geometric mean of ratio (D/R)^-b_ref
    let c_ref = (x.iter().zip(&y).map(|(x, y)| y - b_ref * x).sum::<f64>() / x.len() as f64).exp();
    out.metrics.push(Metric::info(
        format!("C of sigma_B / sigma_N = C (D/R)^{b_ref} (exponent held)"),
        "-",
        c_ref,
    ));
    let worst = size_pts
        .iter()
        .map(|p| (p.1 / (c_ref * p.0.powf(b_ref)) - 1.0).abs())
        .fold(0.0, f64::max);
    out.metrics.push(Metric::info(
        "largest |sigma_B / law - 1| over the diameters (exponent held)",
        "-",
        worst,
    ));
    if size_pts.len() >= 2 {
        let (ln_c, b) = fit_line(&x, &y);
        out.metrics.push(Metric::info(
            "C of the fit sigma_B / sigma_N = C (D/R)^b",
            "-",
            ln_c.exp(),
        ));
        out.metrics.push(Metric::checked(
            "size-law exponent b in sigma_B / sigma_N = C (D/R)^b",
            "-",
            b,
            b_ref,
            s.size_exponent_tolerance,
        ));
        let (lo, hi) = (size_pts[0].0, size_pts[size_pts.len() - 1].0);
        let grid = crate::report::log_grid(lo.min(hi), lo.max(hi), 20);
        out.figures.push(
            Figure::new(
                "size-effect",
                "Brazilian strength over the nominal strength against D/R (thesis Eq. A.2)",
                ("D/R", "-"),
                ("sigma_B / sigma_N", "-"),
            )
            .log_x()
            .log_y()
            .curve(
                format!("mean over {n} seeds"),
                CurveStyle::Points,
                size_pts.clone(),
            )
            .curve(
                format!("fit {:.3} (D/R)^{b:.2}", ln_c.exp()),
                CurveStyle::Line,
                grid.iter().map(|&r| (r, ln_c.exp() * r.powf(b))).collect(),
            )
            .curve(
                format!("Eq. A.2 with C = {c_ref:.3}: C (D/R)^{b_ref}"),
                CurveStyle::Dashed,
                grid.iter().map(|&r| (r, c_ref * r.powf(b_ref))).collect(),
            ),
        );
    }
    let first = &all[0].2.test;
    out.series.push(
        crate::report::Series::new(
            "brazilian-curve",
            format!(
                "Brazilian test, D = {} mm, seed {}",
                all[0].0 * 1e3,
                all[0].1
            ),
            ("jaw approach / D", "-"),
            ("P / (D t)", "MPa"),
            first
                .curve
                .iter()
                .map(|p| (p.axial_strain, p.axial_stress_pa / 1e6))
                .collect(),
        )
        .subsampled(crate::report::MAX_SERIES_POINTS),
    );
    out.files.push(OutputFile {
        name: "cracks.csv".into(),
        text: first.cracks_csv.clone(),
    });
    Ok(out)
}
