//! `restitution-wet`: a sand sphere dropped on a wall through a viscous fluid, with the
//! lubrication film of `hfdem-lubrication` (gravity, linear contact, film, leapfrog).
//!
//! **Set-up.** For every viscosity `mu` and impact Stokes number `St = m v / (6 pi mu a^2)` the
//! sphere starts just outside its fluid shell (gap `delta (1 + 1e-3)`) with the speed it would
//! have after falling from `h1 = v^2 / (2 g)` above the shell edge; fluid drag is off by default,
//! so the impact speed is `sqrt(2 g h1)`. A pair whose speed exceeds `max_impact_speed_m_s` is
//! skipped. The same drop is run dry (no film stage, no fluid) at every impact speed, for `e_dry`
//! and its (absent) speed dependence.
//!
//! **With `fluid_drag`.** `hfdem_lubrication::QuiescentDrag` (Schiller-Naumann drag and
//! buoyancy, fluid density `fluid_density_kg_m3`) acts on the wet drops everywhere, besides the
//! film. A sphere falling from rest would then arrive at most at its terminal velocity, not at
//! `sqrt(2 g h)`; the case keeps the impact speed as the control: the sphere starts at the same
//! gap with the impact speed itself. The rebound height is not measured (drag slows the flight,
//! so `sqrt(h2/h1)` is no restitution), the film-theory metrics are shown and not judged (the
//! theory leaves drag out), and the drag's share of the impact energy at the compared Stokes
//! numbers and each viscosity's terminal velocity (with the Stokes number of an impact at it)
//! are reported.
//!
//! **Measurements.**
//! - `e_v`, from the velocities: the speed at the shell edge on the way in and on the way out,
//!   recovered from the last free state before the shell and the first free state after it as in
//!   `restitution-dry` (`u(t_k) = u_(k-1/2) -+ g dt / 2` and the free-flight energy).
//! - `e_h = sqrt(h2 / h1)`, from the rebound height: after the exit the flight to the apex is run
//!   on its own (gravity and leapfrog, the step a 2000th of the rise time and at most a quarter
//!   radius of travel, restarted with the exact free-flight half-step velocity) and `h2` is the
//!   highest gap above the shell edge. The two agree to the leapfrog sampling of the apex.
//! - No rebound (`e = 0`, i.e. `e < 1e-3`): the sphere rises out of contact but falls back
//!   inside its shell or rises there at under 1e-3 of the impact speed, or it is stopped by the
//!   film before touching (approach speed below 1e-3 of the impact speed). Film and gravity only
//!   slow it further, so its rebound could then be at most 1e-3 of the impact speed.
//! - The critical Stokes number of each viscosity: bisection in `log St` between the largest
//!   Stokes number of the sweep without rebound and the smallest with one.
//!
//! **References.**
//! - Experiments: no rebound below `St_c ~ 10` (Joseph, Zenit, Hunt & Rosenwinkel 2001, J. Fluid
//!   Mech. 433:329; Gondret, Lance & Petit 2002, Phys. Fluids 14:643); the thesis's DEM gave
//!   `St_c ~ 4`. `e/e_dry = exp(-35/St)` (Legendre, Zenit, Daniel & Guiraud 2006, Chem. Eng. Sci.
//!   61:3543), a fit of those experiments. Shown next to the measured values, not judged: the
//!   experiments' approach includes the fluid drag, added mass and history forces that this
//!   scene leaves out, so the film alone is not expected to reproduce them.
//! - The model's own theory, judged: a rigid sphere crossing the film loses `L v / St`,
//!   `L = 1 + ln(delta / h_min)`, on the way in and again on the way out, so
//!   `e = e_dry (1 - L/St) - L/St` and `St_c = L (1 + e_dry) / e_dry`
//!   (`hfdem_lubrication::film::rigid_sphere_log_factor`). Gravity changes the speed in the
//!   shell by about `g delta / v`, so the comparison is judged from `judged_from_stokes` up and
//!   the critical Stokes number at the largest viscosity (the fastest impact near `St_c`).
//! - Collapse: at one St the viscosities should give one `e/e_dry`; judged from
//!   `judged_from_stokes` up, reported below.
//!
//! **Series** (written as CSV and PNG by `cargo xtask run`): `e-over-e-dry-mu-<mu>` for each
//! viscosity, `e-over-e-dry-legendre-2006` and `e-over-e-dry-model-theory`, each against
//! `log10 St`.
//!
//! **Figure** `e-over-e-dry-vs-stokes` (CSV in long form, `curve,St,e/e_dry`, and PNG):
//! `e/e_dry` against St on a logarithmic axis, every viscosity's points, and the references
//! drawn over the swept range: Legendre et al. (2006) `exp(-35/St)`, the simple fit
//! `1 - St_c/St` with `St_c = 10`, and the film theory above.

use super::{
    default_fluid_density, default_true, e_st_figure, fluid_checks, sweep_checks,
    RESTITUTION_TOLERANCE,
};
use crate::cases::{build, new_state, perp, pipeline_error, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric, Series};
use hfdem_core::ParticleShape;
use hfdem_core::{state_fingerprint_all, DVec2, ParticleSpec, Stage, State, Wall};
use hfdem_lubrication::drag::terminal_speed;
use hfdem_lubrication::film::rigid_sphere_log_factor;
use hfdem_lubrication::{
    DragLaw, Lubrication, LubricationParams, QuiescentDrag, QuiescentDragParams, FLUID_DRAG,
};
use hfdem_particles::{Gravity, Leapfrog, LinearContact, LinearContactParams};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// `restitution-wet` parameters: drops through a viscous fluid with the lubrication film
/// (`hfdem-lubrication`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestitutionWet {
    /// Particle radius a, m (> 0).
    pub radius_m: f64,
    /// Particle shape (the Stokes number and the film assume `Sphere`).
    pub shape: ParticleShape,
    /// Fluid viscosities mu to sweep, Pa s (at least one, each > 0).
    pub viscosities_pa_s: Vec<f64>,
    /// Impact Stokes numbers `St = m v / (6 pi mu a^2)` to drop at, for every viscosity (at least
    /// one, each > 0). The impact speed follows, and the drop height above the shell is
    /// `v^2 / (2 g)`.
    pub stokes_numbers: Vec<f64>,
    /// Largest impact speed run, m/s (> 0): a (viscosity, St) pair that needs more is skipped.
    pub max_impact_speed_m_s: f64,
    /// Fluid shell thickness delta, m (> 0): the film acts while the gap is below it.
    pub shell_thickness_m: f64,
    /// Minimum gap h_min (roughness scale), m, in (0, shell_thickness_m).
    pub min_gap_m: f64,
    /// Whether the film also resists separation.
    #[serde(default = "default_true")]
    pub film_on_separation: bool,
    /// Whether the fluid's drag (Schiller-Naumann) and buoyancy act on the sphere everywhere,
    /// besides the film (`hfdem_lubrication::QuiescentDrag`; default `false`: gravity and the film
    /// only). The sphere then still starts just outside its shell at the impact speed of its
    /// Stokes number, but that speed is no longer the `sqrt(2 g h)` of a drop from rest, the
    /// rebound height is not measured (drag slows the flight), and the film-theory metrics are
    /// shown, not judged (the theory leaves drag out).
    #[serde(default)]
    pub fluid_drag: bool,
    /// Fluid density `rho_f`, kg/m^3 (>= 0, below the particle density so that the sphere sinks;
    /// default 1000): the Reynolds number of the drag and the buoyancy. Used with `fluid_drag`.
    #[serde(default = "default_fluid_density")]
    pub fluid_density_kg_m3: f64,
    /// Bisection steps of the critical Stokes number per viscosity (0 to 40).
    pub critical_stokes_iterations: u32,
    /// Stokes numbers at which `e/e_dry` is reported against Legendre et al. (2006) (at least
    /// one, each one of `stokes_numbers`).
    pub compare_at_stokes: Vec<f64>,
    /// The collapse and the model-theory metrics are judged from this Stokes number up (> 0).
    pub judged_from_stokes: f64,
    /// Relative tolerance of `e/e_dry` and of the critical Stokes number against the model's
    /// rigid-sphere theory, in (0, 1].
    pub theory_tolerance: f64,
    /// Largest spread `(max - min) / mean` of `e/e_dry` between viscosities at one St, in (0, 1].
    pub collapse_tolerance: f64,
    /// Largest spread `(max - min) / mean` of the dry e over the impact speeds, in (0, 1].
    pub dry_tolerance: f64,
    /// Largest difference between e from the rebound height and e from the velocities, in
    /// (0, 1].
    pub height_velocity_tolerance: f64,
}

impl Case for RestitutionWet {
    const KIND: &'static str = "restitution-wet";
    const USES: &'static [TopLevel] = &[
        TopLevel::Gravity,
        TopLevel::Material,
        TopLevel::Contact,
        TopLevel::Integrator,
        TopLevel::Time,
        TopLevel::RecordEverySteps,
    ];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block)
    }
    fn validate(&self, sc: &Scenario, c: &mut Check) {
        c.positive("setup.radius_m", self.radius_m, " m");
        sweep_checks(
            c,
            &self.viscosities_pa_s,
            &self.stokes_numbers,
            &self.compare_at_stokes,
            self.shell_thickness_m,
            self.min_gap_m,
            self.critical_stokes_iterations,
        );
        c.positive(
            "setup.max_impact_speed_m_s",
            self.max_impact_speed_m_s,
            " m/s",
        );
        fluid_checks(c, self.fluid_drag, self.fluid_density_kg_m3, self.shape);
        if self.fluid_drag {
            c.range(
                "setup.fluid_density_kg_m3",
                self.fluid_density_kg_m3,
                self.fluid_density_kg_m3 < sc.material.density_kg_m3,
                &format!(
                    "below material.density_kg_m3 = {} kg/m^3 with fluid_drag (the sphere must sink back onto the wall)",
                    sc.material.density_kg_m3
                ),
            );
        }
        c.positive("setup.judged_from_stokes", self.judged_from_stokes, "");
        c.relative_tolerance("setup.theory_tolerance", self.theory_tolerance);
        c.relative_tolerance("setup.collapse_tolerance", self.collapse_tolerance);
        c.relative_tolerance("setup.dry_tolerance", self.dry_tolerance);
        c.range(
            "setup.height_velocity_tolerance",
            self.height_velocity_tolerance,
            self.height_velocity_tolerance > 0.0 && self.height_velocity_tolerance <= 1.0,
            RESTITUTION_TOLERANCE,
        );
        c.range(
            "gravity_m_s2",
            sc.gravity_m_s2.length(),
            sc.gravity_m_s2.length() > 0.0,
            "non-zero (the drop needs gravity)",
        );
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// A film-stopped approach below this fraction of the impact speed counts as no rebound.
const ARREST_FRACTION: f64 = 1e-3;
/// Steps allowed for one drop before the run is declared stuck.
const MAX_STEPS: u64 = 50_000_000;

/// One drop.
#[derive(Debug, Clone, Copy)]
struct Drop {
    /// Viscosity, Pa s (0 for a dry drop).
    mu: f64,
    /// Nominal impact Stokes number.
    st: f64,
    /// Nominal impact speed, m/s.
    v_imp: f64,
    /// Measured speed at the edge (shell edge, or contact plane when dry) on the way in, m/s.
    v_in: f64,
    /// e from the velocities.
    e_v: f64,
    /// e from the rebound height (NaN when not measured).
    e_h: f64,
    /// Work of the fluid drag over the drop, over the impact kinetic energy (0 without drag).
    drag_share: f64,
}

/// What the case accumulates over its sub-runs.
#[derive(Default)]
struct Totals {
    out: CaseOutcome,
    finals: Vec<State>,
}

struct Geometry {
    up: DVec2,
    g: f64,
    r: f64,
    m: f64,
    /// Particle density, kg/m^3.
    rho_p: f64,
}

impl Geometry {
    fn st_to_speed(&self, st: f64, mu: f64) -> f64 {
        st * 6.0 * PI * mu * self.r * self.r / self.m
    }
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &RestitutionWet,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let g = sc.gravity_m_s2.length();
    let geo = Geometry {
        up: -sc.gravity_m_s2 / g,
        g,
        r: s.radius_m,
        m: s.shape.mass_kg(s.radius_m, sc.material.density_kg_m3),
        rho_p: sc.material.density_kg_m3,
    };
    let film = |mu: f64| LubricationParams {
        viscosity_pa_s: mu,
        shell_thickness_m: s.shell_thickness_m,
        min_gap_m: s.min_gap_m,
        acts_on_separation: s.film_on_separation,
        margin_m: None,
    };
    // The runs: every (viscosity, St) within the speed limit.
    let plan = stokes_plan(
        &s.viscosities_pa_s,
        &s.stokes_numbers,
        s.max_impact_speed_m_s,
        |st, mu| geo.st_to_speed(st, mu),
    );
    if plan.is_empty() {
        return Err(ScenarioError::Setup(format!(
            "restitution-wet: no (viscosity, Stokes number) pair has an impact speed below setup.max_impact_speed_m_s = {} m/s",
            s.max_impact_speed_m_s
        )));
    }
    let mut speeds: Vec<f64> = plan.iter().map(|p| p.2).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let iterations = s.critical_stokes_iterations as usize * s.viscosities_pa_s.len();
    let total = (plan.len() + speeds.len() + iterations) as f64;
    let mut done = 0.0;
    let mut tot = Totals::default();
    // Dry drops: e_dry at each impact speed.
    let mut dry = vec![];
    for &v in &speeds {
        let d = drop(sc, s, &geo, None, 0.0, v, false, ctx, &mut tot)?;
        dry.push((v, d.e_v));
        done += 1.0;
        ctx.progress(done / total);
    }
    let e_dry_at = |v: f64| {
        dry.iter()
            .find(|d| d.0 == v)
            .map(|d| d.1)
            .expect("a dry drop at every speed")
    };
    let e_dry_mean = dry.iter().map(|d| d.1).sum::<f64>() / dry.len() as f64;
    let (dry_lo, dry_hi) = dry.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, d| {
        (a.0.min(d.1), a.1.max(d.1))
    });
    // Wet drops.
    let mut wet: Vec<Drop> = vec![];
    for &(mu, st, v) in &plan {
        let d = drop(sc, s, &geo, Some(film(mu)), st, v, true, ctx, &mut tot)?;
        wet.push(d);
        done += 1.0;
        ctx.progress(done / total);
    }
    // Critical Stokes number of each viscosity, by bisection.
    let mut crit: Vec<(f64, Option<(f64, f64)>)> = vec![];
    for &mu in &s.viscosities_pa_s {
        let runs: Vec<&Drop> = wet.iter().filter(|d| d.mu == mu).collect();
        let hi = runs
            .iter()
            .filter(|d| d.e_v > 0.0)
            .map(|d| d.st)
            .reduce(f64::min);
        let lo = hi.and_then(|hi| {
            runs.iter()
                .filter(|d| d.e_v == 0.0 && d.st < hi)
                .map(|d| d.st)
                .reduce(f64::max)
        });
        let bracket = match (lo, hi) {
            (Some(mut lo), Some(mut hi)) => {
                for _ in 0..s.critical_stokes_iterations {
                    let mid = (lo * hi).sqrt();
                    let v = geo.st_to_speed(mid, mu);
                    let d = drop(sc, s, &geo, Some(film(mu)), mid, v, false, ctx, &mut tot)?;
                    if d.e_v > 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                    done += 1.0;
                    ctx.progress(done / total);
                }
                Some((lo, hi))
            }
            _ => None,
        };
        crit.push((mu, bracket));
    }

    // ---------------------------------------------------------------------------------------
    // Metrics
    // ---------------------------------------------------------------------------------------
    let params = film(1.0);
    let l = rigid_sphere_log_factor(&params);
    let theory_ratio = |st: f64| {
        let e = e_dry_mean * (1.0 - l / st) - l / st;
        (e / e_dry_mean).max(0.0)
    };
    let st_c_theory = l * (1.0 + e_dry_mean) / e_dry_mean;
    let ratio = |d: &Drop| d.e_v / e_dry_at(d.v_imp);
    // The film theory leaves the drag out: with it, its comparisons are shown, not judged.
    let judged = |m: Metric| if s.fluid_drag { shown(m) } else { m };
    let m = &mut tot.out.metrics;
    let beta = sc.contact.damping_ratio;
    m.push(Metric::compared(
        "e_dry (mean over impact speeds)",
        "-",
        e_dry_mean,
        (-PI * beta / (1.0 - beta * beta).sqrt()).exp(),
    ));
    m.push(Metric::checked(
        "e_dry spread over impact speeds (max-min)/mean",
        "-",
        (dry_hi - dry_lo) / e_dry_mean,
        0.0,
        s.dry_tolerance,
    ));
    m.push(Metric::info(
        "film log factor L = 1 + ln(delta/h_min)",
        "-",
        l,
    ));
    let mut st_c_all = vec![];
    for (mu, bracket) in &crit {
        match bracket {
            Some((lo, hi)) => {
                let st_c = (lo * hi).sqrt();
                st_c_all.push(st_c);
                m.push(Metric::info(format!("St_c(mu={mu})"), "-", st_c));
            }
            None => m.push(Metric::info(
                format!("St_c(mu={mu}) (not bracketed by the sweep)"),
                "-",
                f64::NAN,
            )),
        }
    }
    if !st_c_all.is_empty() {
        let mean = st_c_all.iter().sum::<f64>() / st_c_all.len() as f64;
        m.push(Metric::compared(
            "St_c mean over viscosities vs experiments (Joseph 2001, Gondret 2002)",
            "-",
            mean,
            10.0,
        ));
        m.push(Metric::compared(
            "St_c mean over viscosities vs the thesis's DEM",
            "-",
            mean,
            4.0,
        ));
    }
    // the largest viscosity has the fastest impact near St_c, where gravity matters least
    if let Some((mu, Some((lo, hi)))) = crit
        .iter()
        .filter(|c| c.1.is_some())
        .max_by(|a, b| a.0.total_cmp(&b.0))
    {
        m.push(judged(Metric::checked(
            format!("St_c(mu={mu}) vs model theory L(1+e_dry)/e_dry"),
            "-",
            (lo * hi).sqrt(),
            st_c_theory,
            s.theory_tolerance,
        )));
    }
    for &st in &s.compare_at_stokes {
        let at: Vec<f64> = wet.iter().filter(|d| d.st == st).map(ratio).collect();
        if at.is_empty() {
            m.push(Metric::info(
                format!("e/e_dry(St={st}) (not in the sweep)"),
                "-",
                f64::NAN,
            ));
            continue;
        }
        let mean = at.iter().sum::<f64>() / at.len() as f64;
        m.push(Metric::compared(
            format!("e/e_dry(St={st}) vs Legendre 2006 exp(-35/St)"),
            "-",
            mean,
            (-35.0 / st).exp(),
        ));
        let theory = Metric::compared(
            format!("e/e_dry(St={st}) vs model theory"),
            "-",
            mean,
            theory_ratio(st),
        );
        m.push(if st >= s.judged_from_stokes {
            judged(Metric::checked(
                theory.name,
                "-",
                mean,
                theory_ratio(st),
                s.theory_tolerance,
            ))
        } else {
            theory
        });
    }
    // Collapse between viscosities at equal St.
    let mut sts: Vec<f64> = wet.iter().map(|d| d.st).collect();
    sts.sort_by(f64::total_cmp);
    sts.dedup();
    let mut worst_judged: Option<(f64, f64)> = None;
    for &st in &sts {
        let at: Vec<f64> = wet.iter().filter(|d| d.st == st).map(ratio).collect();
        if at.len() < 2 {
            continue;
        }
        let mean = at.iter().sum::<f64>() / at.len() as f64;
        let (lo, hi) = at.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &x| {
            (a.0.min(x), a.1.max(x))
        });
        // an absolute spread where the mean vanishes (no rebound at any viscosity)
        let spread = if mean > 0.0 {
            (hi - lo) / mean
        } else {
            hi - lo
        };
        if st >= s.judged_from_stokes {
            if worst_judged.is_none_or(|w| spread > w.1) {
                worst_judged = Some((st, spread));
            }
        } else {
            m.push(Metric::info(
                format!("e/e_dry spread between viscosities (St={st})"),
                "-",
                spread,
            ));
        }
    }
    if let Some((st, spread)) = worst_judged {
        m.push(judged(Metric::checked(
            format!(
                "largest e/e_dry spread between viscosities, St >= {} (at St={st})",
                s.judged_from_stokes
            ),
            "-",
            spread,
            0.0,
            s.collapse_tolerance,
        )));
    }
    let speed_dev = wet
        .iter()
        .map(|d| (d.v_in - d.v_imp).abs() / d.v_imp)
        .fold(0.0, f64::max);
    m.push(Metric::info(
        "largest |measured - nominal impact speed| / nominal",
        "-",
        speed_dev,
    ));
    if s.fluid_drag {
        m.push(Metric::info(
            "largest |e from rebound height - e from velocities| (not measured: drag slows the flight)",
            "-",
            f64::NAN,
        ));
        // (at the judged Stokes numbers: below, gravity drives the slow drops through the shell
        // and the drag takes a share of gravity's work, not of the impact energy)
        for &st in &s.compare_at_stokes {
            let at: Vec<f64> = wet
                .iter()
                .filter(|d| d.st == st)
                .map(|d| d.drag_share)
                .collect();
            if !at.is_empty() {
                m.push(Metric::info(
                    format!("drag work over a drop / impact kinetic energy (St={st}, mean)"),
                    "-",
                    at.iter().sum::<f64>() / at.len() as f64,
                ));
            }
        }
        for &mu in &s.viscosities_pa_s {
            let v_t = terminal_speed(&drag_params(s, mu), geo.r, geo.rho_p, geo.g);
            m.push(Metric::info(
                format!("terminal settling speed (Schiller-Naumann, mu={mu})"),
                "m/s",
                v_t,
            ));
            m.push(Metric::info(
                format!("St of an impact at the terminal speed (mu={mu})"),
                "-",
                geo.m * v_t / (6.0 * PI * mu * geo.r * geo.r),
            ));
        }
    } else {
        let hv = wet
            .iter()
            .filter(|d| d.e_h.is_finite())
            .map(|d| (d.e_h - d.e_v).abs())
            .fold(0.0, f64::max);
        m.push(Metric::checked(
            "largest |e from rebound height - e from velocities|",
            "-",
            hv,
            0.0,
            s.height_velocity_tolerance,
        ));
    }

    // ---------------------------------------------------------------------------------------
    // Series
    // ---------------------------------------------------------------------------------------
    let x = ("log10 St", "-");
    for &mu in &s.viscosities_pa_s {
        let pts: Vec<(f64, f64)> = wet
            .iter()
            .filter(|d| d.mu == mu)
            .map(|d| (d.st.log10(), ratio(d)))
            .collect();
        if !pts.is_empty() {
            tot.out.series.push(Series::new(
                format!("e-over-e-dry-mu-{mu}"),
                format!("restitution-wet: e/e_dry against log10 St, mu = {mu} Pa s"),
                x,
                ("e/e_dry", "-"),
                pts,
            ));
        }
    }
    let grid: Vec<f64> = sts.clone();
    tot.out.series.push(Series::new(
        "e-over-e-dry-legendre-2006",
        "Legendre et al. 2006: e/e_dry = exp(-35/St)",
        x,
        ("e/e_dry", "-"),
        grid.iter()
            .map(|&st| (st.log10(), (-35.0 / st).exp()))
            .collect(),
    ));
    tot.out.series.push(Series::new(
        "e-over-e-dry-model-theory",
        format!("film theory: e/e_dry = 1 - L/St - L/(e_dry St), L = {l:.3}"),
        x,
        ("e/e_dry", "-"),
        grid.iter()
            .map(|&st| (st.log10(), theory_ratio(st)))
            .collect(),
    ));
    // The e(St) plot: every viscosity's points and the references, against St on a log axis.
    let measured: Vec<(f64, Vec<(f64, f64)>)> = s
        .viscosities_pa_s
        .iter()
        .map(|&mu| {
            let pts = wet
                .iter()
                .filter(|d| d.mu == mu)
                .map(|d| (d.st, ratio(d)))
                .collect();
            (mu, pts)
        })
        .collect();
    tot.out.figures.push(e_st_figure(
        "e-over-e-dry-vs-stokes",
        format!(
            "restitution-wet: sphere on a wall through {}, e_dry = {e_dry_mean:.4}",
            if s.fluid_drag {
                "film and fluid drag"
            } else {
                "the film (no drag)"
            }
        ),
        "St = m v / (6 pi mu a^2)",
        &measured,
        format!("film theory: 1 - L/St - L/(e_dry St), L = {l:.2}"),
        theory_ratio,
    ));
    tot.out.particles = 1;
    tot.out.fingerprint = state_fingerprint_all(tot.finals.iter());
    Ok(tot.out)
}

/// The metric shown next to its reference, no longer judged.
fn shown(mut m: Metric) -> Metric {
    m.tolerance = None;
    m.pass = None;
    m
}

/// The fluid drag of a wet drop at viscosity `mu` (`fluid_drag`): Schiller-Naumann with buoyancy.
fn drag_params(s: &RestitutionWet, mu: f64) -> QuiescentDragParams {
    QuiescentDragParams {
        viscosity_pa_s: mu,
        fluid_density_kg_m3: s.fluid_density_kg_m3,
        law: DragLaw::SchillerNaumann,
        buoyancy: true,
    }
}

/// One drop at impact speed `v_imp`: through the film when `film` is given (the edge is the shell
/// edge), dry otherwise (the edge is the contact plane); with `fluid_drag`, wet drops feel the
/// drag too. With `flight` (and no drag), the rebound's flight to its apex is run too, for `e_h`.
#[allow(clippy::too_many_arguments)]
fn drop(
    sc: &Scenario,
    s: &RestitutionWet,
    geo: &Geometry,
    film: Option<LubricationParams>,
    st: f64,
    v_imp: f64,
    flight: bool,
    ctx: &mut CaseContext,
    tot: &mut Totals,
) -> Result<Drop, ScenarioError> {
    let (up, g, r) = (geo.up, geo.g, geo.r);
    let along = perp(up);
    let edge = film.map_or(0.0, |f| f.shell_thickness_m);
    let mu = film.map_or(0.0, |f| f.viscosity_pa_s);
    let drag = film
        .filter(|_| s.fluid_drag)
        .map(|f| drag_params(s, f.viscosity_pa_s));
    // The free-flight acceleration the edge speeds are recovered with (below): gravity, less the
    // buoyancy with the fluid. The drag's share of the acceleration over the step or so this
    // covers changes the speed by O(dt / tau), tau the drag relaxation time: below 1e-6 here.
    let g_free = if drag.is_some() {
        g * (1.0 - s.fluid_density_kg_m3 / geo.rho_p)
    } else {
        g
    };
    let h1 = v_imp * v_imp / (2.0 * g);
    let eps = if drag.is_some() {
        1e-3 * s.shell_thickness_m
    } else {
        (1e-3 * s.shell_thickness_m).min(0.5 * h1)
    };
    let mut state = new_state(sc);
    let span = 20.0 * r;
    state
        .walls
        .push(Wall::segment(-along * span, along * span, 0));
    // the speed after falling h1 - eps from rest; with drag, the impact speed itself
    let u0 = if drag.is_some() {
        v_imp
    } else {
        (2.0 * g * (h1 - eps)).sqrt()
    };
    state.particles.push(
        ParticleSpec {
            position: up * (r + edge + eps),
            velocity: -up * u0,
            spin: 0.0,
            radius_m: r,
            material: 0,
            shape: s.shape,
            fixed: false,
        },
        sc.material.density_kg_m3,
    );
    let contact = LinearContactParams {
        normal_damping_ratio: sc.contact.damping_ratio,
        shear_damping_ratio: sc.contact.shear_damping_ratio,
        skin_m: sc.contact.skin_m.unwrap_or(0.2 * r),
    };
    let mut stages: Vec<Box<dyn Stage>> =
        vec![Box::new(Gravity), Box::new(LinearContact::new(contact))];
    if let Some(f) = film {
        stages.push(Box::new(Lubrication::new(f)));
    }
    // after every other force stage: the implicit drag acts on the end-of-step velocity
    if let Some(d) = drag {
        stages.push(Box::new(QuiescentDrag::new(d)));
    }
    stages.push(Box::new(Leapfrog {
        local_damping: sc.integrator.local_damping,
        ..Leapfrog::default()
    }));
    let mut pipe = build(sc, &mut state, stages, ctx)?;
    let impact_energy = 0.5 * geo.m * v_imp * v_imp;
    // the drag's work so far (0 without drag: nothing books the account)
    let drag_share = |st: &State| st.ledger.value(FLUID_DRAG) / impact_energy;
    let gap = |st: &State| st.particles.position[0].dot(up) - r;
    let upward = |st: &State| st.particles.velocity[0].dot(up);
    let mut last_in: Option<f64> = None;
    let mut inside = false;
    let mut touched = false;
    let finish = |state: &State, tot: &mut Totals| {
        tot.out.steps += state.clock.step;
        tot.out.sim_time_s += state.clock.time_s;
        tot.out.dt_s = state.clock.dt_s;
        tot.out.dt_bound = state.clock.dt_bound.clone();
        tot.finals.push(state.clone());
    };
    let result = |now: &State, v_in: f64, e_v: f64, e_h: f64| Drop {
        mu,
        st,
        v_imp,
        v_in,
        e_v,
        e_h,
        drag_share: drag_share(now),
    };
    let flight = flight && drag.is_none();
    for _ in 0..MAX_STEPS {
        let y = gap(&state);
        let u = upward(&state);
        let dt = state.clock.dt_s;
        if !inside {
            if y >= edge {
                // u(t_k) = u_(k-1/2) - g dt / 2 (the kick at k-1 was free); speed at the edge
                let uk = u - 0.5 * g_free * dt;
                last_in = Some((uk * uk + 2.0 * g_free * (y - edge)).sqrt());
            } else {
                inside = true;
            }
        }
        if inside {
            let v_in = last_in
                .ok_or_else(|| ScenarioError::Setup("the particle started inside".into()))?;
            if y <= 0.0 {
                touched = true;
            }
            if touched && y >= edge && u > 0.0 {
                // First free position after the rebound: one more (free) kick gives u_(k+1/2).
                pipe.step(&mut state).map_err(pipeline_error)?;
                let u_next = upward(&state);
                let uk = u_next + 0.5 * g_free * dt;
                let v_out = (uk * uk + 2.0 * g_free * (y - edge)).sqrt();
                let e_v = v_out / v_in;
                // the velocity at t_(k+1), from which the flight restarts
                let u_now = u_next - 0.5 * g_free * dt;
                finish(&state, tot);
                let e_h = if flight {
                    let h2 = apex(sc, geo, &mut state, u_now, edge, ctx, tot)?;
                    (h2.max(0.0) / h1).sqrt()
                } else {
                    f64::NAN
                };
                return Ok(result(&state, v_in, e_v, e_h));
            }
            if touched && y > 0.0 && y < edge && u < ARREST_FRACTION * v_in {
                // rose out of contact but falls back inside the shell, or leaves it at under 1e-3
                // of the impact speed (film and gravity only slow it further): no rebound
                finish(&state, tot);
                return Ok(result(
                    &state,
                    v_in,
                    0.0,
                    if flight { 0.0 } else { f64::NAN },
                ));
            }
            if !touched && -u < ARREST_FRACTION * v_in {
                // stopped by the film before touching
                finish(&state, tot);
                return Ok(result(
                    &state,
                    v_in,
                    0.0,
                    if flight { 0.0 } else { f64::NAN },
                ));
            }
        }
        pipe.step(&mut state).map_err(pipeline_error)?;
    }
    Err(ScenarioError::Unstable(format!(
        "restitution-wet: the drop at mu = {mu} Pa s, v = {v_imp:.4e} m/s did not finish within {MAX_STEPS} steps"
    )))
}

/// Runs the rebound's free flight to its apex and returns the highest gap above the edge, m.
/// `u_now` is the exact upward velocity at the state's current time.
fn apex(
    sc: &Scenario,
    geo: &Geometry,
    state: &mut State,
    u_now: f64,
    edge: f64,
    ctx: &mut CaseContext,
    tot: &mut Totals,
) -> Result<f64, ScenarioError> {
    let (up, g, r) = (geo.up, geo.g, geo.r);
    let rise = u_now / g;
    let dt = (rise / 2000.0).min(0.25 * r / u_now);
    // restart leapfrog with the free-flight half-step velocity of the new step
    let along = state.particles.velocity[0] - up * state.particles.velocity[0].dot(up);
    state.particles.velocity[0] = along + up * (u_now + 0.5 * g * dt);
    let mut sc_f = sc.clone();
    sc_f.time.dt_s = Some(dt);
    let stages: Vec<Box<dyn Stage>> = vec![Box::new(Gravity), Box::new(Leapfrog::default())];
    let mut pipe = build(&sc_f, state, stages, ctx)?;
    let (step0, time0) = (state.clock.step, state.clock.time_s);
    let gap = |st: &State| st.particles.position[0].dot(up) - r - edge;
    let mut best = gap(state);
    while state.particles.velocity[0].dot(up) > 0.0 {
        pipe.step(state).map_err(pipeline_error)?;
        best = best.max(gap(state));
    }
    tot.out.steps += state.clock.step - step0;
    tot.out.sim_time_s += state.clock.time_s - time0;
    Ok(best)
}

/// The runs of an e(St) sweep: `(viscosity, St, speed)` for every viscosity and every distinct
/// Stokes number (ascending) whose speed `speed(st, mu)` is at most `max_speed_m_s`.
pub(crate) fn stokes_plan(
    viscosities_pa_s: &[f64],
    stokes_numbers: &[f64],
    max_speed_m_s: f64,
    speed: impl Fn(f64, f64) -> f64,
) -> Vec<(f64, f64, f64)> {
    let mut sts = stokes_numbers.to_vec();
    sts.sort_by(f64::total_cmp);
    sts.dedup();
    let mut plan = vec![];
    for &mu in viscosities_pa_s {
        for &st in &sts {
            let v = speed(st, mu);
            if v <= max_speed_m_s {
                plan.push((mu, st, v));
            }
        }
    }
    plan
}
