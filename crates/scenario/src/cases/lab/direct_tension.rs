//! `direct-tension`: bonded specimens pulled apart by grips; the direct tensile strength
//! `sigma_t` (peak grip force over the width, t = 1 m) and its ratio to the bond tensile
//! strength, against the thesis's PFC2D value (4.37 MPa from `sigma_c` = 10 MPa, Table B.2 and
//! Appendix A: `sigma_t / sigma_c` = 0.437).
//!
//! Metrics: `sigma_t` mean and coefficient of variation over the seeds, `sigma_t / sigma_c`
//! (checked), crack counts. Series: the stress-strain curve of the first seed. Files:
//! `cracks.csv` of the first seed.

use super::{
    curve_series, genesis_for, lab_checks, outcome_from, specimen_path, LabSpecimens, Rock,
};
use crate::cases::{lab_error, with_lab, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric, OutputFile};
use hfdem_lab::{direct_tension, mean_std, specimen};
use serde::{Deserialize, Serialize};

/// `direct-tension` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectTension {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens.
    pub specimen: LabSpecimens,
    /// Axial strain rate of the grips, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Depth of each grip (the particles within it of the top and bottom faces), in units of
    /// the largest radius (> 0).
    pub grip_depth_radii: f64,
    /// The reference ratio `sigma_t / sigma_c` (the thesis: 4.37 MPa from 10 MPa, 0.437).
    pub reference_ratio: f64,
    /// Relative tolerance of the mean ratio against the reference, in (0, 1].
    pub tolerance: f64,
}

impl Case for DirectTension {
    const KIND: &'static str = "direct-tension";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup")
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.rock_file, &self.specimen);
        c.positive("setup.strain_rate_1_s", self.strain_rate_1_s, " 1/s");
        c.positive("setup.grip_depth_radii", self.grip_depth_radii, "");
        c.positive("setup.reference_ratio", self.reference_ratio, "");
        c.relative_tolerance("setup.tolerance", self.tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &DirectTension,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let resolved = DirectTension {
        rock: super::resolve_rock(&s.rock, &s.rock_file, ctx)?,
        rock_file: None,
        ..s.clone()
    };
    let s = &resolved;
    let mut tests = Vec::new();
    let mut specimens = Vec::new();
    for &seed in &s.specimen.seeds {
        let g = genesis_for(&s.specimen, seed);
        let path = specimen_path(ctx, &s.specimen, seed, None);
        let sp = specimen(&s.rock, &g, &path, None).map_err(lab_error)?;
        specimens.push((sp.packing.porosity, sp.bonds, sp.source));
        tests.push(with_lab(sc, ctx, |run| {
            direct_tension(&s.rock, sp, s.grip_depth_radii, s.strain_rate_1_s, run)
        })?);
    }
    let refs: Vec<_> = tests.iter().collect();
    let mut out = outcome_from(&refs);
    out.metrics.push(super::resolution_metric(&s.specimen));
    let st: Vec<f64> = tests.iter().map(|t| t.peak_pa).collect();
    let (m, sd) = mean_std(&st);
    let sigma_c = s.rock.bonds.tensile_strength_pa;
    out.metrics
        .push(Metric::info("sigma_t (mean)", "MPa", m / 1e6));
    out.metrics.push(Metric::info(
        format!("sigma_t scatter (std/mean, {} seeds)", st.len()),
        "-",
        sd / m,
    ));
    out.metrics.push(Metric::checked(
        "sigma_t / sigma_c",
        "-",
        m / sigma_c,
        s.reference_ratio,
        s.tolerance,
    ));
    for (k, t) in tests.iter().enumerate() {
        out.metrics.push(Metric::info(
            format!("sigma_t (seed {})", s.specimen.seeds[k]),
            "MPa",
            t.peak_pa / 1e6,
        ));
        let seed = s.specimen.seeds[k];
        out.metrics.push(Metric::info(
            format!("tensile cracks (seed {seed})"),
            "-",
            t.tensile_cracks as f64,
        ));
        out.metrics.push(Metric::info(
            format!("shear cracks (seed {seed})"),
            "-",
            t.shear_cracks as f64,
        ));
    }
    let (por, bonds, src) = specimens[0];
    out.metrics
        .push(Metric::info("specimen porosity (first seed)", "-", por));
    out.metrics
        .push(Metric::info("bonds (first seed)", "-", bonds as f64));
    out.metrics.push(Metric::info(
        "specimen loaded from file (1) or generated (0)",
        "-",
        (src == hfdem_specimen::SpecimenSource::Loaded) as u8 as f64,
    ));
    out.series.push(curve_series(
        "tension-curve",
        format!("direct tension, seed {}", s.specimen.seeds[0]),
        &tests[0],
    ));
    out.files.push(OutputFile {
        name: "cracks.csv".into(),
        text: tests[0].cracks_csv.clone(),
    });
    Ok(out)
}
