//! `notched-tension`: the thesis's notched direct tension test for the mode I fracture
//! toughness (Table 3.1: "the fracture toughness from the notched direct tensile test"; its
//! value was lost in the text's extraction), compared with the Brazilian energy estimate of the
//! same rock (Appendix A).
//!
//! - Notched test (`hfdem_lab::notched_tension`): the `direct-tension` specimen with an edge
//!   notch of depth `a` at mid-height, cut by removing the bonds that cross it, pulled by its
//!   grips; `K_Ic = Y(a/W) sigma_peak sqrt(pi a)`, `sigma_peak = F_peak / (W t)`, with Tada's
//!   single-edge-notched tension factor `Y` (Tada, Paris & Irwin, The Stress Analysis of Cracks
//!   Handbook, 3rd ed., 2000, p. 52; `hfdem_lab::sent_factor`). Tada's `Y` is for ends free to
//!   rotate; the grips are held, so this is an upper estimate, and `sigma sqrt(pi a)` (`Y = 1`)
//!   is shown next to it.
//! - Brazilian estimate (`hfdem_lab::brazilian_test`, thesis Appendix A, Eqs. A.6-A.8): one disk of
//!   diameter `brazilian_diameter_m` per seed, `G_c = d(U_t - U_s) / dA_c`, `K_Ic = sqrt(E G_c)`
//!   with `E` the `ucs` case's modulus of the rock (`young_modulus_pa`).
//!
//! Judged: the notched `K_Ic` (mean over the seeds, with Tada's factor) against the Brazilian
//! `sqrt(E mean(G_c))` within `tolerance`.

use super::{genesis_for, lab_checks, outcome_from, specimen_path, LabSpecimens, Rock};
use crate::cases::{with_lab, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel, MAX_PARTICLES};
use crate::report::{CaseOutcome, Metric, OutputFile};
use hfdem_lab::{brazilian_test, mean_std, notched_tension, specimen, NotchedResult};
use hfdem_specimen::GenesisParams;
use serde::{Deserialize, Serialize};

/// `notched-tension` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NotchedTension {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens of the notched test (as `direct-tension`'s).
    pub specimen: LabSpecimens,
    /// Axial strain rate of the grips, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Depth of each grip, largest radii (> 0).
    pub grip_depth_radii: f64,
    /// Notch depth `a` from the left face at mid-height, m, in `(0, W/2]` (`W` the genesis
    /// width).
    pub notch_depth_m: f64,
    /// Diameter of the Brazilian disk of each seed for `G_c`, m, in `(8 R_max, D_max]` (as the
    /// `brazilian` case).
    pub brazilian_diameter_m: f64,
    /// Specimen file of each Brazilian disk, relative to the scenario file (`{seed}` and `{d}`,
    /// the diameter in mm, are replaced); the genesis is `specimen.genesis` in a `D x D` box.
    pub brazilian_file: String,
    /// Platen closing rate of the Brazilian test over D, 1/s (> 0).
    pub brazilian_strain_rate_1_s: f64,
    /// Young's modulus for `K_Ic = sqrt(E G_c)`, Pa (> 0; the `ucs` case's E of the rock).
    pub young_modulus_pa: f64,
    /// Relative tolerance of the notched `K_Ic` against the Brazilian one, in (0, 1].
    pub tolerance: f64,
}

impl Case for NotchedTension {
    const KIND: &'static str = "notched-tension";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup")
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.rock_file, &self.specimen);
        c.positive("setup.strain_rate_1_s", self.strain_rate_1_s, " 1/s");
        c.positive("setup.grip_depth_radii", self.grip_depth_radii, "");
        let w = self.specimen.genesis.width_m;
        c.range(
            "setup.notch_depth_m",
            self.notch_depth_m,
            self.notch_depth_m > 0.0 && self.notch_depth_m <= 0.5 * w,
            &format!(
                "(0, W/2] = (0, {}] m: an edge notch at most half the specimen width \
                 W = setup.specimen.genesis.width_m",
                0.5 * w
            ),
        );
        let g = &self.specimen.genesis;
        let rmax = g.radii.max_radius_m();
        let d_max = super::max_box_area_m2(g).sqrt();
        let d = self.brazilian_diameter_m;
        c.range(
            "setup.brazilian_diameter_m",
            d,
            d > 8.0 * rmax && d <= d_max,
            &format!(
                "in (8 R_max, D_max] = ({:.4e}, {d_max:.4e}] m (a square of side D_max holds at least {MAX_PARTICLES} disks)",
                8.0 * rmax
            ),
        );
        if self.brazilian_file.trim().is_empty() {
            c.error(
                "setup.brazilian_file".into(),
                "\"\"".into(),
                "a file path, e.g. \"specimens/brazilian-{d}mm-normal-{seed}.json\"".into(),
            );
        }
        if self.specimen.seeds.len() > 1 && !self.brazilian_file.contains("{seed}") {
            c.error(
                "setup.brazilian_file".into(),
                format!("{:?}", self.brazilian_file),
                "a path with {seed} when there are several seeds".into(),
            );
        }
        c.positive(
            "setup.brazilian_strain_rate_1_s",
            self.brazilian_strain_rate_1_s,
            " 1/s",
        );
        c.positive("setup.young_modulus_pa", self.young_modulus_pa, " Pa");
        c.relative_tolerance("setup.tolerance", self.tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &NotchedTension,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let resolved = NotchedTension {
        rock: super::resolve_rock(&s.rock, &s.rock_file, ctx)?,
        rock_file: None,
        ..s.clone()
    };
    let s = &resolved;
    let d = s.brazilian_diameter_m;
    let bz_files = LabSpecimens {
        file: s.brazilian_file.clone(),
        ..s.specimen.clone()
    };
    let mut notched: Vec<NotchedResult> = Vec::new();
    let mut gc = Vec::new();
    let mut brazilian_tests = Vec::new();
    for &seed in &s.specimen.seeds {
        let g = genesis_for(&s.specimen, seed);
        let path = specimen_path(ctx, &s.specimen, seed, None);
        notched.push(with_lab(sc, ctx, |run| {
            let sp = specimen(&s.rock, &g, &path, None)?;
            notched_tension(
                &s.rock,
                sp,
                s.notch_depth_m,
                s.grip_depth_radii,
                s.strain_rate_1_s,
                run,
            )
        })?);
        let gb = GenesisParams {
            width_m: d,
            height_m: d,
            ..g
        };
        let bpath = specimen_path(ctx, &bz_files, seed, Some(d * 1e3));
        let b = with_lab(sc, ctx, |run| {
            brazilian_test(&s.rock, &gb, &bpath, d, s.brazilian_strain_rate_1_s, run)
        })?;
        gc.push(b.g_c_j_m2);
        brazilian_tests.push(b.test);
    }
    let refs: Vec<_> = notched
        .iter()
        .map(|n| &n.test)
        .chain(&brazilian_tests)
        .collect();
    let mut out = outcome_from(&refs);
    out.metrics.push(super::resolution_metric(&s.specimen));
    let n0 = &notched[0];
    let n = notched.len();
    out.metrics.push(Metric::info(
        "notch depth a / width W",
        "-",
        n0.notch_depth_m / n0.width_m,
    ));
    out.metrics.push(Metric::info(
        "Tada factor Y(a/W) (single edge notch, tension)",
        "-",
        n0.geometry_factor,
    ));
    let peaks: Vec<f64> = notched.iter().map(|r| r.test.peak_pa).collect();
    let (mp, _) = mean_std(&peaks);
    out.metrics
        .push(Metric::info("notched sigma_peak (mean)", "MPa", mp / 1e6));
    let k0: Vec<f64> = notched.iter().map(|r| r.k_ic_uncorrected_pa_m05).collect();
    let (mk0, _) = mean_std(&k0);
    out.metrics.push(Metric::info(
        "K_Ic = sigma_peak sqrt(pi a) (Y = 1, mean)",
        "MPa m^0.5",
        mk0 / 1e6,
    ));
    let k: Vec<f64> = notched.iter().map(|r| r.k_ic_pa_m05).collect();
    let (mk, sk) = mean_std(&k);
    out.metrics.push(Metric::info(
        format!("K_Ic notched scatter (std/mean, {n} seeds)"),
        "-",
        sk / mk,
    ));
    let gc_ok: Vec<f64> = gc.iter().copied().filter(|g| g.is_finite()).collect();
    let (mg, sg) = if gc_ok.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        mean_std(&gc_ok)
    };
    out.metrics.push(Metric::info(
        format!(
            "Brazilian G_c at D = {} mm (mean of {} seeds)",
            d * 1e3,
            gc_ok.len()
        ),
        "J/m^2",
        mg,
    ));
    out.metrics.push(Metric::info(
        "Brazilian G_c scatter (std/mean)",
        "-",
        sg / mg,
    ));
    let k_b = (s.young_modulus_pa * mg).sqrt();
    out.metrics.push(Metric::info(
        "Brazilian K_Ic = sqrt(E G_c)",
        "MPa m^0.5",
        k_b / 1e6,
    ));
    // NaN when no Brazilian test gave G_c: the comparison then fails with that figure
    out.metrics.push(Metric::checked(
        "K_Ic = Y sigma_peak sqrt(pi a) (mean) against the Brazilian sqrt(E G_c)",
        "MPa m^0.5",
        mk / 1e6,
        k_b / 1e6,
        s.tolerance,
    ));
    for (k, r) in notched.iter().enumerate() {
        let seed = s.specimen.seeds[k];
        out.metrics.push(Metric::info(
            format!("K_Ic notched (seed {seed})"),
            "MPa m^0.5",
            r.k_ic_pa_m05 / 1e6,
        ));
        out.metrics.push(Metric::info(
            format!("bonds cut along the notch (seed {seed})"),
            "-",
            r.bonds_cut as f64,
        ));
        out.metrics.push(Metric::info(
            format!("tensile cracks (seed {seed})"),
            "-",
            r.test.tensile_cracks as f64,
        ));
    }
    out.series.push(super::curve_series(
        "notched-tension-curve",
        format!(
            "notched direct tension, a = {} mm, seed {}",
            s.notch_depth_m * 1e3,
            s.specimen.seeds[0]
        ),
        &notched[0].test,
    ));
    out.files.push(OutputFile {
        name: "cracks.csv".into(),
        text: notched[0].test.cracks_csv.clone(),
    });
    Ok(out)
}
