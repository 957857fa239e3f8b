//! `brazilian`: a bonded disk cut from a square packing of side D, split between two rigid
//! loading jaws (rim arcs of half angle 10 degrees) closing at a constant rate.
//!
//! - Brazilian strength `sigma_B = 2 P / (pi D t)` (thesis TA.1), `P` the peak jaw force,
//!   `t = 1 m` (the point-load formula; for the 10-degree arcs Hondros's centre stress is
//!   [`hondros_factor`] = 0.960 of it);
//! - size effect: `sigma_B` against `D / R_mean` over the diameters, fitted as a power law
//!   `sigma_B ~ (D/R)^b`, shown next to the thesis's fit `b = -0.54` (Appendix A, approximate);
//! - fracture toughness from the energy released up to the peak (thesis Appendix A):
//!   `G_c = d(U_t - U_s) / dA_c`, the slope of the boundary work `U_t` (jaw force times
//!   displacement, integrated) minus the stored strain energy `U_s` (bonds and particle
//!   contacts) against the crack area `A_c` (the sum of the crack lengths, each the bond
//!   diameter, times `t`: the thesis's `A_c = N_c D t` with `D` read as the crack length),
//!   fitted from the first crack to the peak; `K_Ic = sqrt(E G_c)` with the `ucs` case's E.

use super::{
    bonded_stages, contact_energy_j, fit_line, genesis_for, lab_checks, mean_std, outcome_from,
    specimen, specimen_path, LabSpecimens, LoadPoint, Rock, TestResult, SAMPLE_EVERY,
};
use crate::cases::{build, pipeline_error, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric, OutputFile};
use hfdem_core::{DVec2, State, BOND_THICKNESS_M};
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
    /// Disk diameters D, m (each > 8 R_max); the size effect is fitted over D / R_mean.
    pub diameters_m: Vec<f64>,
    /// Platen closing rate over the diameter, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Young's modulus for `K_Ic = sqrt(E G_c)`, Pa (the `ucs` case's E of the same rock;
    /// null: K_Ic is not reported).
    pub young_modulus_pa: Option<f64>,
    /// Reference exponent of the size effect `sigma_B ~ (D/R)^b` (the thesis's fit: -0.54).
    pub reference_size_exponent: f64,
}

impl Case for Brazilian {
    const KIND: &'static str = "brazilian";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup")
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.specimen);
        c.positive("setup.strain_rate_1_s", self.strain_rate_1_s, " 1/s");
        let rmax = self.specimen.genesis.radii.max_radius_m();
        if self.diameters_m.is_empty() {
            c.error(
                "setup.diameters_m".into(),
                "[]".into(),
                "at least one diameter".into(),
            );
        }
        for (k, &d) in self.diameters_m.iter().enumerate() {
            c.range(
                &format!("setup.diameters_m[{k}]"),
                d,
                d > 8.0 * rmax,
                &format!("> 8 R_max = {:.4e} m", 8.0 * rmax),
            );
        }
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
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// One Brazilian test's figures.
#[derive(Debug, Clone, Default)]
pub struct BrazilianResult {
    /// The test (curve: jaw approach / D against the jaw force per D t, Pa).
    pub test: TestResult,
    /// Peak jaw force per unit thickness, N.
    pub peak_force_n: f64,
    /// `2 P / (pi D t)`, Pa.
    pub sigma_b_pa: f64,
    /// `G_c`, J/m^2 (NaN when fewer than 3 cracks before the peak).
    pub g_c_j_m2: f64,
    /// Mean radius of the disk's particles, m.
    pub mean_radius_m: f64,
}

/// Half angle of the loading arcs, rad (10 degrees: the contact arc of the ISRM curved jaws,
/// 2 alpha about 10-20 degrees).
pub const LOADING_ARC_HALF_ANGLE_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// Depth of the jaws below the rim, in largest radii: the particles whose centres lie within it
/// and within the loading arc are the jaw.
pub const JAW_DEPTH_RADII: f64 = 1.5;

/// The load has fallen when it stays below this fraction of the peak ...
pub const FAILED_FRACTION: f64 = 0.5;

/// ... over a further approach of this fraction of the approach at the peak.
pub const FAILED_OVER: f64 = 0.1;

/// Hondros (1959): the tensile stress at the centre of a disk loaded by a uniform pressure over
/// two opposite arcs of half angle `alpha`, as a fraction of `2 P / (pi D t)`:
/// `(sin 2 alpha - alpha) / alpha` (0.960 for 10 degrees; 1 for point loads).
pub fn hondros_factor(alpha_rad: f64) -> f64 {
    ((2.0 * alpha_rad).sin() - alpha_rad) / alpha_rad
}

/// Runs one Brazilian test on a disk of diameter `d` cut from the packing of `g`.
///
/// The disk is loaded through two rigid jaws, as the ISRM curved jaws load it: the particles
/// within [`JAW_DEPTH_RADII`] of the rim over the arcs of half angle
/// [`LOADING_ARC_HALF_ANGLE_RAD`] about the top and the bottom are held (no rotation, no lateral
/// motion; at least the two rim particles nearest the axis, for a coarse disk), then moved
/// towards each other at `strain_rate D / 2` each. Held jaws neither rattle
/// nor let the disk slide or roll as frictionless platens do, and they spread the load over an
/// arc instead of the one or two rim grains a flat platen touches. `P` is the mean vertical force
/// of the disk on the two jaws. The loading stops once `P` has stayed below [`FAILED_FRACTION`]
/// of its peak over a further approach of [`FAILED_OVER`] of the approach at the peak (a split
/// disk, not a local dip), or at the strain limit `MAX_STRAIN` of the lab module.
pub fn brazilian_test(
    sc: &Scenario,
    s: &Brazilian,
    g: &GenesisParams,
    path: &std::path::Path,
    d: f64,
    ctx: &mut CaseContext,
) -> Result<BrazilianResult, ScenarioError> {
    let centre = DVec2::splat(0.5 * d);
    let keep = move |x: DVec2, r: f64| x.distance(centre) + r <= 0.5 * d;
    let mut sp = specimen(&s.rock, g, path, Some(&keep))?;
    let state = &mut sp.state;
    let p = &state.particles;
    let n = p.len();
    let mean_r = p.radius.iter().sum::<f64>() / n as f64;
    let depth = JAW_DEPTH_RADII * p.max_radius();
    let cos_arc = LOADING_ARC_HALF_ANGLE_RAD.cos();
    // the rim particles of an arc; at least the two nearest the axis (a coarse disk may have
    // no centre inside the arc itself)
    let jaw = |up: bool| -> Vec<usize> {
        let mut rim: Vec<(f64, usize)> = (0..n)
            .filter_map(|i| {
                let r = p.position[i] - centre;
                let dist = r.length();
                let axial = if up { r.y } else { -r.y };
                (dist > 0.5 * d - depth && axial > 0.0).then_some((axial / dist, i))
            })
            .collect();
        // nearest the axis first (largest cosine), ties by index
        rim.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let inside = rim.iter().filter(|c| c.0 >= cos_arc).count();
        let mut out: Vec<usize> = rim.iter().take(inside.max(2)).map(|c| c.1).collect();
        out.sort_unstable();
        out
    };
    let (top, bottom) = (jaw(true), jaw(false));
    if top.is_empty() || bottom.is_empty() {
        return Err(ScenarioError::Setup(format!(
            "brazilian: the disk of D = {} mm has no particle in a loading arc \
             (the particles are too coarse for it); use a larger diameter",
            d * 1e3
        )));
    }
    for &i in top.iter().chain(&bottom) {
        state.particles.fix(i, DVec2::ZERO);
    }
    let stages = bonded_stages(&s.rock, state);
    let mut pipe = build(sc, state, stages, ctx)?;
    let v = 0.5 * s.strain_rate_1_s * d;
    for &i in &top {
        state.particles.velocity[i] = DVec2::new(0.0, -v);
    }
    for &i in &bottom {
        state.particles.velocity[i] = DVec2::new(0.0, v);
    }
    // compression positive: the disk pushes the top jaw up and the bottom jaw down
    let jaw_force = |st: &State| -> f64 {
        let f_top: f64 = top.iter().map(|&i| st.particles.force[i].y).sum();
        let f_bottom: f64 = bottom.iter().map(|&i| st.particles.force[i].y).sum();
        0.5 * (f_top - f_bottom)
    };
    let t0 = state.clock.time_s;
    let mut res = BrazilianResult {
        mean_radius_m: mean_r,
        ..Default::default()
    };
    let mut peak = f64::NEG_INFINITY;
    let mut peak_at = 0.0;
    let mut work = 0.0;
    let mut last = (0.0, 0.0); // (approach, force)
    let mut below_since: Option<f64> = None;
    // (A_c, U_t - U_s) up to the peak
    let mut energy: Vec<(f64, f64)> = Vec::new();
    let u0 = state.stored_bond_energy_j() + contact_energy_j(state, &s.rock);
    loop {
        pipe.run_steps(state, SAMPLE_EVERY)
            .map_err(pipeline_error)?;
        let approach = 2.0 * v * (state.clock.time_s - t0);
        let f = jaw_force(state);
        // both jaws do work: mean force times the total approach
        work += 0.5 * (f + last.1) * (approach - last.0);
        last = (approach, f);
        let a_c: f64 =
            state.cracks.all().iter().map(|c| c.length_m).sum::<f64>() * BOND_THICKNESS_M;
        let u_s = state.stored_bond_energy_j() + contact_energy_j(state, &s.rock) - u0;
        res.test.curve.push(LoadPoint {
            axial_strain: approach / d,
            axial_stress_pa: f / (d * BOND_THICKNESS_M),
            lateral_strain: 0.0,
            cracks: state.cracks.len() as u64,
        });
        if f > peak {
            peak = f;
            peak_at = approach;
            if a_c > 0.0 {
                energy.push((a_c, work - u_s));
            }
        }
        ctx.progress((approach / (2.0 * peak_at.max(1e-4 * d))).min(1.0));
        below_since = if f < FAILED_FRACTION * peak && !state.cracks.is_empty() {
            below_since.or(Some(approach))
        } else {
            None
        };
        let failed = below_since.is_some_and(|a0| approach - a0 >= FAILED_OVER * peak_at);
        if failed || approach > super::MAX_STRAIN * d {
            break;
        }
    }
    res.peak_force_n = peak;
    res.sigma_b_pa = 2.0 * peak / (std::f64::consts::PI * d * BOND_THICKNESS_M);
    res.g_c_j_m2 = if energy.len() >= 3 {
        let x: Vec<f64> = energy.iter().map(|e| e.0).collect();
        let y: Vec<f64> = energy.iter().map(|e| e.1).collect();
        fit_line(&x, &y).1
    } else {
        f64::NAN
    };
    res.test.peak_pa = peak / (d * BOND_THICKNESS_M);
    res.test.finish(state);
    Ok(res)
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
            let r = brazilian_test(sc, s, &g, &path, d, ctx)?;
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
        size_pts.push((dr, m));
        out.metrics.push(Metric::info(
            format!("sigma_B at D = {} mm, D/R = {dr:.0} (mean)", d * 1e3),
            "MPa",
            m / 1e6,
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
    // a 2D bonded-disk model splits at about its direct tensile strength or above it
    // (sigma_t / sigma_c about 0.36-0.44 here, Brazilian / direct about 1-1.5: Potyondy &
    // Cundall 2004; the thesis Appendix A): sigma_B / sigma_c in 0.3-0.7
    let largest = size_pts.last().expect("at least one diameter").1;
    out.metrics.push(Metric::in_range(
        "sigma_B / sigma_c (largest diameter)",
        "-",
        largest / s.rock.bonds.tensile_strength_pa,
        (0.3, 0.7),
    ));
    if size_pts.len() >= 2 {
        let x: Vec<f64> = size_pts.iter().map(|p| p.0.ln()).collect();
        let y: Vec<f64> = size_pts.iter().map(|p| p.1.ln()).collect();
        let (_, b) = fit_line(&x, &y);
        out.metrics.push(Metric::compared(
            "size-effect exponent b in sigma_B ~ (D/R)^b",
            "-",
            b,
            s.reference_size_exponent,
        ));
        out.figures.push(
            Figure::new(
                "size-effect",
                "Brazilian strength against specimen resolution",
                ("D/R", "-"),
                ("sigma_B", "MPa"),
            )
            .log_x()
            .log_y()
            .curve(
                format!("mean over {n} seeds (fit b = {b:.2})"),
                CurveStyle::Points,
                size_pts.iter().map(|p| (p.0, p.1 / 1e6)).collect(),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hondros_factor_tends_to_the_point_load_and_is_0_96_at_10_degrees() {
        assert!((hondros_factor(1e-4) - 1.0).abs() < 1e-7);
        let f = hondros_factor(LOADING_ARC_HALF_ANGLE_RAD);
        assert!((f - 0.9600).abs() < 5e-4, "{f}");
    }
}
