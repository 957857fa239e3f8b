//! `hydrofrac-viscosity`: the study's viscosity x aperture sweep of `hydrofrac`, every point a
//! whole injection run in parallel (`super::sweeps`).

use super::hydrofrac::hydrofrac_checks;
use super::hydrofrac::Hydrofrac;
use super::hydrofrac::MASS_BALANCE_TOLERANCE;
use super::hydrofrac::{haimson_fairhurst, hubbert_willis};
use super::hydrofrac::{refused, required, Field};
use super::sweeps::{outcome, prepare, push_crack_maps, run_points};
use crate::cases::{Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric, OutputFile};
use serde::{Deserialize, Serialize};

/// `hydrofrac-viscosity` parameters: every viscosity with every aperture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrofracViscosity {
    /// The case each point runs (`fluid.viscosity_pa_s` and `fluid.initial_aperture_m` are
    /// replaced by each point's and refused here, as is `breakdown_tolerance` and `orientation_tolerance_deg`).
    pub base: Hydrofrac,
    /// Viscosities, Pa s (at least one, each in 1e-12 ..= 1e4).
    pub viscosities_pa_s: Vec<f64>,
    /// Initial apertures w0, m (at least one, each in 0 ..= 1e-3).
    pub apertures_m: Vec<f64>,
}

impl Case for HydrofracViscosity {
    const KIND: &'static str = "hydrofrac-viscosity";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup.base")
    }
    fn validate(&self, sc: &Scenario, c: &mut Check) {
        super::sweeps::unrecorded_points(sc, &self.base, Self::KIND, c);
        hydrofrac_checks(c, "setup.base", &self.base);
        required(
            c,
            "setup.base",
            &self.base,
            &[
                Field::Injection,
                Field::MaxInjectionTime,
                Field::PoissonRatio,
                Field::BiotCoefficient,
            ],
        );
        refused(
            c,
            "setup.base",
            &self.base,
            Self::KIND,
            &[
                (
                    Field::BreakdownTolerance,
                    "it reports the breakdown pressures, not judged",
                ),
                (
                    Field::OrientationTolerance,
                    "it reports the angles, not judged",
                ),
            ],
        );
        let defaults = hfdem_hydro::FluidParams::default();
        if self.base.fluid.viscosity_pa_s != defaults.viscosity_pa_s {
            c.unused(
                "setup.base.fluid.viscosity_pa_s",
                format!("setup.base.fluid.viscosity_pa_s: the {} case replaces it by each of setup.viscosities_pa_s; remove it", Self::KIND),
            );
        }
        if self.base.fluid.initial_aperture_m != defaults.initial_aperture_m {
            c.unused(
                "setup.base.fluid.initial_aperture_m",
                format!("setup.base.fluid.initial_aperture_m: the {} case replaces it by each of setup.apertures_m; remove it", Self::KIND),
            );
        }
        c.list(
            "setup.viscosities_pa_s",
            &self.viscosities_pa_s,
            1,
            |m| (1e-12..=1e4).contains(&m),
            "in 1e-12 ..= 1e4 Pa s",
        );
        c.list(
            "setup.apertures_m",
            &self.apertures_m,
            1,
            |w| (0.0..=1e-3).contains(&w),
            "in 0 ..= 1e-3 m",
        );
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run_viscosity(sc, self, ctx)
    }
}

/// Runs `hydrofrac-viscosity`.
pub fn run_viscosity(
    sc: &Scenario,
    s: &HydrofracViscosity,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let (base, t) = prepare(sc, &s.base, ctx)?;
    let mut cases = Vec::new();
    for &w0 in &s.apertures_m {
        for &mu in &s.viscosities_pa_s {
            let mut h = base.clone();
            h.fluid.viscosity_pa_s = mu;
            h.fluid.initial_aperture_m = w0;
            cases.push((h, None));
        }
    }
    // a point that fails is reported (its row and a failed metric) and the others are kept
    let mut runs = run_points(sc, &cases, ctx)?;
    let mut out = outcome(
        &runs
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .collect::<Vec<_>>(),
    );
    let nmu = s.viscosities_pa_s.len();
    let completed = runs
        .iter_mut()
        .enumerate()
        .filter_map(|(k, r)| r.as_mut().ok().map(|p| (k, p)));
    push_crack_maps(&mut out, completed, |k| {
        let (w0, mu) = (s.apertures_m[k / nmu], s.viscosities_pa_s[k % nmu]);
        (
            format!("mu-{mu:e}-w0-{w0:e}"),
            format!("mu = {mu:e} Pa s, w0 = {w0:e} m"),
        )
    });
    let (hw, hf) = (hubbert_willis(&base, t), haimson_fairhurst(&base, t));
    out.metrics.push(Metric::info(
        "T (direct tension, same rock)",
        "MPa",
        t / 1e6,
    ));
    out.metrics
        .push(Metric::info("Hubbert-Willis breakdown", "MPa", hw / 1e6));
    out.metrics
        .push(Metric::info("Haimson-Fairhurst breakdown", "MPa", hf / 1e6));
    let mut table = String::from(
        "viscosity_pa_s,w0_m,breakdown_pa,initiation_pa,tensile_cracks,shear_cracks,arms,pressure_drop,angle_to_sigma_max_deg,length_m,wetted_length_m,speed_m_s,implicit_steps,mass_balance_error_over_injected,steps,wall_s,stopped\n",
    );
    let nmu = s.viscosities_pa_s.len();
    let mut figs = [
        Figure::new(
            "breakdown-vs-viscosity",
            "breakdown pressure against viscosity",
            ("viscosity", "Pa s"),
            ("breakdown pressure", "MPa"),
        )
        .log_x(),
        Figure::new(
            "cracks-vs-viscosity",
            "cracks at the end against viscosity",
            ("viscosity", "Pa s"),
            ("cracks", "-"),
        )
        .log_x(),
        Figure::new(
            "arms-vs-viscosity",
            "arms of the crack pattern against viscosity (2: one straight fracture)",
            ("viscosity", "Pa s"),
            ("arms", "-"),
        )
        .log_x(),
        Figure::new(
            "pressure-drop-vs-viscosity",
            "post-peak borehole pressure drop against viscosity",
            ("viscosity", "Pa s"),
            ("drop / peak", "-"),
        )
        .log_x(),
    ];
    for (a, &w0) in s.apertures_m.iter().enumerate() {
        let pts = &runs[a * nmu..(a + 1) * nmu];
        let mut curves: [Vec<(f64, f64)>; 4] = Default::default();
        for (k, run) in pts.iter().enumerate() {
            let mu = s.viscosities_pa_s[k];
            let tag = format!("mu = {mu:e} Pa s, w0 = {w0:e} m");
            let p = match run {
                Ok(p) => p,
                Err(e) => {
                    table += &format!(
                        "{mu:e},{w0:e},,,,,,,,,,,,,,,{}\n",
                        crate::report::csv_field(&format!("failed: {e}"))
                    );
                    // judged against 0 with no tolerance: a failed point fails the sweep
                    out.metrics.push(Metric::checked(
                        format!("point failed ({tag}; the error is in viscosity-sweep.csv)"),
                        "-",
                        1.0,
                        0.0,
                        0.0,
                    ));
                    continue;
                }
            };
            let f = &p.figures;
            table += &format!(
                "{mu:e},{w0:e},{:e},{:e},{},{},{},{:e},{:e},{:e},{:e},{:e},{},{:e},{},{:.1},{}\n",
                f.breakdown_pa,
                f.initiation_pa,
                f.tensile,
                f.shear,
                f.arms,
                f.pressure_drop,
                f.angle_to_sigma_max_deg,
                f.length_m,
                f.wetted_length_m,
                f.speed_m_s,
                p.implicit_steps,
                p.mass_error,
                p.steps,
                p.wall_s,
                crate::report::csv_field(&p.stop)
            );
            curves[0].push((mu, f.breakdown_pa / 1e6));
            curves[1].push((mu, (f.tensile + f.shear) as f64));
            curves[2].push((mu, f.arms as f64));
            curves[3].push((mu, f.pressure_drop));
            out.metrics.push(Metric::info(
                format!("breakdown ({tag})"),
                "MPa",
                f.breakdown_pa / 1e6,
            ));
            out.metrics.push(Metric::info(
                format!("cracks ({tag})"),
                "-",
                (f.tensile + f.shear) as f64,
            ));
            out.metrics
                .push(Metric::info(format!("arms ({tag})"), "-", f.arms as f64));
            out.metrics.push(Metric::info(
                format!("post-peak drop ({tag})"),
                "-",
                f.pressure_drop,
            ));
            out.metrics.push(Metric::info(
                format!("angle to sigma_max ({tag})"),
                "deg",
                f.angle_to_sigma_max_deg,
            ));
            out.metrics.push(Metric::checked(
                format!("mass balance error over the injected volume ({tag})"),
                "-",
                p.mass_error,
                0.0,
                MASS_BALANCE_TOLERANCE,
            ));
        }
        let bd: Vec<f64> = curves[0].iter().map(|p| p.1).collect();
        let (lo, hi) = bd.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
        if !bd.is_empty() {
            out.metrics.push(Metric::info(
                format!("breakdown spread over viscosities, max/min - 1 (w0 = {w0:e} m; study: nearly independent)"),
                "-",
                hi / lo - 1.0,
            ));
        }
        for (fig, c) in figs.iter_mut().zip(curves) {
            *fig = fig
                .clone()
                .curve(format!("w0 = {w0:e} m"), CurveStyle::Points, c);
        }
    }
    figs[0] = figs[0].clone().curve(
        "Hubbert-Willis",
        CurveStyle::Dashed,
        vec![
            (s.viscosities_pa_s[0], hw / 1e6),
            (s.viscosities_pa_s[nmu - 1], hw / 1e6),
        ],
    );
    out.figures.extend(figs);
    out.files.push(OutputFile {
        name: "viscosity-sweep.csv".into(),
        text: table,
    });
    Ok(out)
}
