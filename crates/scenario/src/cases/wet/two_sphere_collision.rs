//! `two-sphere-collision`: two spheres colliding head on through a viscous fluid, with the
//! lubrication film of `hfdem-lubrication` (linear contact, film, leapfrog).
//!
//! **Set-up.** For every viscosity `mu` and binary Stokes number
//! `St = m* v / (6 pi mu R*^2)` (reduced mass `m* = m1 m2 / (m1 + m2)`, reduced radius
//! `R* = R1 R2 / (R1 + R2)`, relative approach speed `v`), the spheres start just outside the
//! shell (gap `delta (1 + 1e-3)`) approaching each other along the line of centres with zero
//! total momentum. Gravity acts on both alike and drops out of their relative motion, so the
//! scene leaves it out. The same collision is run dry (no film stage) at every relative speed.
//!
//! **With `fluid_drag`.** `hfdem_lubrication::QuiescentDrag` (Schiller-Naumann, fluid density
//! `fluid_density_kg_m3`; no buoyancy without gravity) acts on both spheres of the wet
//! collisions everywhere, besides the film. The start is the same; the film-theory metrics are
//! then shown, not judged (the theory leaves drag out), and the drag's share of the approach
//! energy is reported.
//!
//! **Measurements.** `e = u_out / u_in` from the relative normal velocity in the last free
//! state before the shell and the first free state after it (exact in free flight). No rebound
//! (`e = 0`, i.e. `e < 1e-3`): after contact the pair separates inside the shell at under 1e-3 of
//! the approach speed (or closes again), or the film stops the approach before contact (below
//! 1e-3 of the approach speed); the film only slows the pair further, so `e` would be below 1e-3. The critical Stokes
//! number of each viscosity is bisected in `log St` as in `restitution-wet`.
//!
//! **References.** Yang & Hunt (2006, Phys. Fluids 18:121506) found that head-on collisions of
//! two spheres follow the particle-wall correlation of `e/e_dry` when the Stokes number is built
//! on `m*` and `R*`. In the film model the relative motion of the pair obeys the particle-wall
//! equation with `m -> m*` and `a -> R*`, so the particle-wall theory
//! `e = e_dry (1 - L/St) - L/St`, `L = 1 + ln(delta / h_min)`, `St_c = L (1 + e_dry) / e_dry`
//! (validated against the particle-wall drops of `restitution-wet`) is the reference here, judged;
//! Legendre et al. (2006) `exp(-35/St)` is shown, not judged.
//!
//! **Series:** `pair-e-over-e-dry-mu-<mu>` for each viscosity and
//! `pair-e-over-e-dry-wall-theory`, against `log10 St`. **Figure** `pair-e-over-e-dry-vs-stokes`:
//! the binary points of every viscosity against St on a logarithmic axis with the particle-wall
//! theory, Legendre et al. (2006) and the simple fit `1 - 10/St`, as in `restitution-wet`.

use super::{
    default_fluid_density, default_true, e_st_figure, fluid_checks, sweep_checks,
    RESTITUTION_TOLERANCE,
};
use crate::cases::{build, new_state, pipeline_error, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric, Series};
use hfdem_core::ParticleShape;
use hfdem_core::{state_fingerprint_all, DVec2, ParticleSpec, Stage, State};
use hfdem_lubrication::film::{reduced_radius, rigid_sphere_log_factor};
use hfdem_lubrication::{
    DragLaw, Lubrication, LubricationParams, QuiescentDrag, QuiescentDragParams, FLUID_DRAG,
};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// `two-sphere-collision` parameters: head-on collisions of two spheres through a viscous fluid
/// with the lubrication film (`hfdem-lubrication`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoSphereCollision {
    /// Radii of the two spheres, m (> 0).
    pub radii_m: (f64, f64),
    /// Particle shape (the Stokes number and the film assume `Sphere`).
    pub shape: ParticleShape,
    /// Fluid viscosities mu to sweep, Pa s (at least one, each > 0).
    pub viscosities_pa_s: Vec<f64>,
    /// Binary Stokes numbers `St = m* v / (6 pi mu R*^2)` to collide at, with the reduced mass
    /// `m*` and radius `R*` and the relative approach speed `v` (at least one, each > 0).
    pub stokes_numbers: Vec<f64>,
    /// Largest relative approach speed run, m/s (> 0): a pair that needs more is skipped.
    pub max_relative_speed_m_s: f64,
    /// Fluid shell thickness delta, m (> 0).
    pub shell_thickness_m: f64,
    /// Minimum gap h_min, m, in (0, shell_thickness_m).
    pub min_gap_m: f64,
    /// Whether the film also resists separation.
    #[serde(default = "default_true")]
    pub film_on_separation: bool,
    /// Whether the fluid's drag (Schiller-Naumann) acts on both spheres everywhere, besides the
    /// film (`hfdem_lubrication::QuiescentDrag`; default `false`). The spheres still start just
    /// outside the shell at the relative speed of their Stokes number; the film-theory metrics
    /// are then shown, not judged (the theory leaves drag out).
    #[serde(default)]
    pub fluid_drag: bool,
    /// Fluid density `rho_f`, kg/m^3 (>= 0; default 1000): the Reynolds number of the drag. Used
    /// with `fluid_drag`.
    #[serde(default = "default_fluid_density")]
    pub fluid_density_kg_m3: f64,
    /// Bisection steps of the critical Stokes number per viscosity (0 to 40).
    pub critical_stokes_iterations: u32,
    /// Stokes numbers at which `e/e_dry` is reported (at least one, each one of
    /// `stokes_numbers`).
    pub compare_at_stokes: Vec<f64>,
    /// Relative tolerance of `e/e_dry` and of the critical Stokes number against the film
    /// theory of the particle-wall case, in (0, 1].
    pub theory_tolerance: f64,
    /// Largest spread `max - min` of `e/e_dry` between viscosities at one St, in (0, 1].
    pub collapse_tolerance: f64,
}

impl Case for TwoSphereCollision {
    const KIND: &'static str = "two-sphere-collision";
    const USES: &'static [TopLevel] = &[
        TopLevel::Material,
        TopLevel::Contact,
        TopLevel::Integrator,
        TopLevel::Time,
        TopLevel::RecordEverySteps,
    ];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block)
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        c.positive("setup.radii_m.0", self.radii_m.0, " m");
        c.positive("setup.radii_m.1", self.radii_m.1, " m");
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
            "setup.max_relative_speed_m_s",
            self.max_relative_speed_m_s,
            " m/s",
        );
        fluid_checks(c, self.fluid_drag, self.fluid_density_kg_m3, self.shape);
        c.relative_tolerance("setup.theory_tolerance", self.theory_tolerance);
        c.range(
            "setup.collapse_tolerance",
            self.collapse_tolerance,
            self.collapse_tolerance > 0.0 && self.collapse_tolerance <= 1.0,
            RESTITUTION_TOLERANCE,
        );
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

const ARREST_FRACTION: f64 = 1e-3;
const MAX_STEPS: u64 = 50_000_000;

#[derive(Debug, Clone, Copy)]
struct Collision {
    mu: f64,
    st: f64,
    v: f64,
    e: f64,
    /// Work of the fluid drag over the collision, over the kinetic energy of the relative
    /// approach `m* v^2 / 2` (0 without drag).
    drag_share: f64,
}

struct Pair {
    r: (f64, f64),
    m: (f64, f64),
    m_star: f64,
    r_star: f64,
}

impl Pair {
    fn speed(&self, st: f64, mu: f64) -> f64 {
        st * 6.0 * PI * mu * self.r_star * self.r_star / self.m_star
    }
}

#[derive(Default)]
struct Totals {
    out: CaseOutcome,
    finals: Vec<State>,
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &TwoSphereCollision,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let rho = sc.material.density_kg_m3;
    let m = (
        s.shape.mass_kg(s.radii_m.0, rho),
        s.shape.mass_kg(s.radii_m.1, rho),
    );
    let pair = Pair {
        r: s.radii_m,
        m,
        m_star: m.0 * m.1 / (m.0 + m.1),
        r_star: reduced_radius(s.radii_m.0, s.radii_m.1),
    };
    let film = |mu: f64| LubricationParams {
        viscosity_pa_s: mu,
        shell_thickness_m: s.shell_thickness_m,
        min_gap_m: s.min_gap_m,
        acts_on_separation: s.film_on_separation,
        margin_m: None,
    };
    let plan = super::restitution_wet::stokes_plan(
        &s.viscosities_pa_s,
        &s.stokes_numbers,
        s.max_relative_speed_m_s,
        |st, mu| pair.speed(st, mu),
    );
    if plan.is_empty() {
        return Err(ScenarioError::Setup(format!(
            "two-sphere-collision: no (viscosity, Stokes number) pair has a relative speed below setup.max_relative_speed_m_s = {} m/s",
            s.max_relative_speed_m_s
        )));
    }
    let mut speeds: Vec<f64> = plan.iter().map(|p| p.2).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let total = (plan.len()
        + speeds.len()
        + s.critical_stokes_iterations as usize * s.viscosities_pa_s.len()) as f64;
    let mut done = 0.0;
    let mut tot = Totals::default();
    let mut dry = vec![];
    for &v in &speeds {
        let c = collide(sc, s, &pair, None, 0.0, v, ctx, &mut tot)?;
        dry.push((v, c.e));
        done += 1.0;
        ctx.progress(done / total);
    }
    let e_dry_at = |v: f64| dry.iter().find(|d| d.0 == v).map(|d| d.1).expect("dry run");
    let e_dry = dry.iter().map(|d| d.1).sum::<f64>() / dry.len() as f64;
    let mut wet = vec![];
    for &(mu, st, v) in &plan {
        wet.push(collide(sc, s, &pair, Some(film(mu)), st, v, ctx, &mut tot)?);
        done += 1.0;
        ctx.progress(done / total);
    }
    let mut crit = vec![];
    for &mu in &s.viscosities_pa_s {
        let runs: Vec<&Collision> = wet.iter().filter(|c| c.mu == mu).collect();
        let hi = runs
            .iter()
            .filter(|c| c.e > 0.0)
            .map(|c| c.st)
            .reduce(f64::min);
        let lo = hi.and_then(|hi| {
            runs.iter()
                .filter(|c| c.e == 0.0 && c.st < hi)
                .map(|c| c.st)
                .reduce(f64::max)
        });
        if let (Some(mut lo), Some(mut hi)) = (lo, hi) {
            for _ in 0..s.critical_stokes_iterations {
                let mid = (lo * hi).sqrt();
                let c = collide(
                    sc,
                    s,
                    &pair,
                    Some(film(mu)),
                    mid,
                    pair.speed(mid, mu),
                    ctx,
                    &mut tot,
                )?;
                if c.e > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
                done += 1.0;
                ctx.progress(done / total);
            }
            crit.push((mu, (lo * hi).sqrt()));
        }
    }

    let l = rigid_sphere_log_factor(&film(1.0));
    let theory = |st: f64| ((e_dry * (1.0 - l / st) - l / st) / e_dry).max(0.0);
    let st_c_theory = l * (1.0 + e_dry) / e_dry;
    let ratio = |c: &Collision| c.e / e_dry_at(c.v);
    // The film theory leaves the drag out: with it, its comparisons are shown, not judged.
    let judged = |mut m: Metric| {
        if s.fluid_drag {
            m.tolerance = None;
            m.pass = None;
        }
        m
    };
    let mt = &mut tot.out.metrics;
    let beta = sc.contact.damping_ratio;
    mt.push(Metric::compared(
        "e_dry (mean over relative speeds)",
        "-",
        e_dry,
        (-PI * beta / (1.0 - beta * beta).sqrt()).exp(),
    ));
    mt.push(Metric::info("reduced radius R*", "m", pair.r_star));
    mt.push(Metric::info("reduced mass m*", "kg", pair.m_star));
    for &(mu, st_c) in &crit {
        mt.push(judged(Metric::checked(
            format!("binary St_c(mu={mu}) vs particle-wall theory L(1+e_dry)/e_dry"),
            "-",
            st_c,
            st_c_theory,
            s.theory_tolerance,
        )));
    }
    if crit.is_empty() {
        mt.push(Metric::info(
            "binary St_c (not bracketed by the sweep)",
            "-",
            f64::NAN,
        ));
    }
    for &st in &s.compare_at_stokes {
        let at: Vec<f64> = wet.iter().filter(|c| c.st == st).map(ratio).collect();
        if at.is_empty() {
            mt.push(Metric::info(
                format!("e/e_dry(St={st}) (not in the sweep)"),
                "-",
                f64::NAN,
            ));
            continue;
        }
        let mean = at.iter().sum::<f64>() / at.len() as f64;
        mt.push(judged(Metric::checked(
            format!("e/e_dry(St={st}) vs particle-wall theory"),
            "-",
            mean,
            theory(st),
            s.theory_tolerance,
        )));
        mt.push(Metric::compared(
            format!("e/e_dry(St={st}) vs Legendre 2006 exp(-35/St)"),
            "-",
            mean,
            (-35.0 / st).exp(),
        ));
    }
    let mut sts: Vec<f64> = wet.iter().map(|c| c.st).collect();
    sts.sort_by(f64::total_cmp);
    sts.dedup();
    let mut worst: Option<(f64, f64)> = None;
    for &st in &sts {
        let at: Vec<f64> = wet.iter().filter(|c| c.st == st).map(ratio).collect();
        if at.len() < 2 {
            continue;
        }
        let (lo, hi) = at.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &x| {
            (a.0.min(x), a.1.max(x))
        });
        // absolute: near St_c, e/e_dry -> 0 and a relative spread says nothing
        let spread = hi - lo;
        if worst.is_none_or(|w| spread > w.1) {
            worst = Some((st, spread));
        }
    }
    if let Some((st, spread)) = worst {
        mt.push(judged(Metric::checked(
            format!("largest e/e_dry spread max-min between viscosities (at St={st})"),
            "-",
            spread,
            0.0,
            s.collapse_tolerance,
        )));
    }
    if s.fluid_drag {
        mt.push(Metric::info(
            "largest drag work over a collision / approach kinetic energy m* v^2 / 2",
            "-",
            wet.iter().map(|c| c.drag_share).fold(0.0, f64::max),
        ));
    }
    let x = ("log10 St (binary)", "-");
    for &mu in &s.viscosities_pa_s {
        let pts: Vec<(f64, f64)> = wet
            .iter()
            .filter(|c| c.mu == mu)
            .map(|c| (c.st.log10(), ratio(c)))
            .collect();
        if !pts.is_empty() {
            tot.out.series.push(Series::new(
                format!("pair-e-over-e-dry-mu-{mu}"),
                format!("two-sphere-collision: e/e_dry against log10 St, mu = {mu} Pa s"),
                x,
                ("e/e_dry", "-"),
                pts,
            ));
        }
    }
    tot.out.series.push(Series::new(
        "pair-e-over-e-dry-wall-theory",
        format!("particle-wall film theory: e/e_dry = 1 - L/St - L/(e_dry St), L = {l:.3}"),
        x,
        ("e/e_dry", "-"),
        sts.iter().map(|&st| (st.log10(), theory(st))).collect(),
    ));
    let measured: Vec<(f64, Vec<(f64, f64)>)> = s
        .viscosities_pa_s
        .iter()
        .map(|&mu| {
            let pts = wet
                .iter()
                .filter(|c| c.mu == mu)
                .map(|c| (c.st, ratio(c)))
                .collect();
            (mu, pts)
        })
        .collect();
    tot.out.figures.push(e_st_figure(
        "pair-e-over-e-dry-vs-stokes",
        format!(
            "two-sphere-collision: head-on pair through {}, e_dry = {e_dry:.4}",
            if s.fluid_drag {
                "film and fluid drag"
            } else {
                "the film (no drag)"
            }
        ),
        "binary St = m* v / (6 pi mu R*^2)",
        &measured,
        format!("particle-wall film theory, L = {l:.2}"),
        theory,
    ));
    tot.out.particles = 2;
    tot.out.fingerprint = state_fingerprint_all(tot.finals.iter());
    Ok(tot.out)
}

/// One head-on collision at relative approach speed `v`, through the film when given (the edge
/// is the shell), dry otherwise (the edge is contact).
#[allow(clippy::too_many_arguments)]
fn collide(
    sc: &Scenario,
    s: &TwoSphereCollision,
    pair: &Pair,
    film: Option<LubricationParams>,
    st: f64,
    v: f64,
    ctx: &mut CaseContext,
    tot: &mut Totals,
) -> Result<Collision, ScenarioError> {
    let edge = film.map_or(0.0, |f| f.shell_thickness_m);
    let mu = film.map_or(0.0, |f| f.viscosity_pa_s);
    let gap0 = edge + 1e-3 * s.shell_thickness_m;
    let mut state = new_state(sc);
    state.gravity_m_s2 = DVec2::ZERO;
    let (m0, m1) = pair.m;
    let sphere = |x: f64, u: f64, r: f64| ParticleSpec {
        position: DVec2::new(x, 0.0),
        velocity: DVec2::new(u, 0.0),
        spin: 0.0,
        radius_m: r,
        material: 0,
        shape: s.shape,
        fixed: false,
    };
    state.particles.push(
        sphere(0.0, v * m1 / (m0 + m1), pair.r.0),
        sc.material.density_kg_m3,
    );
    state.particles.push(
        sphere(pair.r.0 + pair.r.1 + gap0, -v * m0 / (m0 + m1), pair.r.1),
        sc.material.density_kg_m3,
    );
    let contact = LinearContactParams {
        normal_damping_ratio: sc.contact.damping_ratio,
        shear_damping_ratio: sc.contact.shear_damping_ratio,
        skin_m: sc.contact.skin_m.unwrap_or(0.2 * pair.r.0.min(pair.r.1)),
    };
    let mut stages: Vec<Box<dyn Stage>> = vec![Box::new(LinearContact::new(contact))];
    if let Some(f) = film {
        stages.push(Box::new(Lubrication::new(f)));
    }
    // with the fluid's drag, after every other force stage (the implicit drag acts on the
    // end-of-step velocity); no gravity, so no buoyancy
    if let Some(f) = film.filter(|_| s.fluid_drag) {
        stages.push(Box::new(QuiescentDrag::new(QuiescentDragParams {
            viscosity_pa_s: f.viscosity_pa_s,
            fluid_density_kg_m3: s.fluid_density_kg_m3,
            law: DragLaw::SchillerNaumann,
            buoyancy: false,
        })));
    }
    stages.push(Box::new(Leapfrog {
        local_damping: sc.integrator.local_damping,
        ..Leapfrog::default()
    }));
    let mut pipe = build(sc, &mut state, stages, ctx)?;
    let approach_energy = 0.5 * pair.m_star * v * v;
    // the drag's work so far (0 without drag: nothing books the account)
    let drag_share = |st: &State| st.ledger.value(FLUID_DRAG) / approach_energy;
    let probe = |st: &State| {
        let p = &st.particles;
        (
            p.position[1].x - p.position[0].x - pair.r.0 - pair.r.1,
            p.velocity[1].x - p.velocity[0].x,
        )
    };
    let finish = |state: &State, tot: &mut Totals| {
        tot.out.steps += state.clock.step;
        tot.out.sim_time_s += state.clock.time_s;
        tot.out.dt_s = state.clock.dt_s;
        tot.out.dt_bound = state.clock.dt_bound.clone();
        tot.finals.push(state.clone());
    };
    let done = |now: &State, e: f64| Collision {
        mu,
        st,
        v,
        e,
        drag_share: drag_share(now),
    };
    let mut u_in: Option<f64> = None;
    let (mut inside, mut touched) = (false, false);
    for _ in 0..MAX_STEPS {
        let (g, u) = probe(&state);
        if !inside {
            if g >= edge {
                u_in = Some(-u);
            } else {
                inside = true;
            }
        }
        if inside {
            let u_in =
                u_in.ok_or_else(|| ScenarioError::Setup("the spheres started inside".into()))?;
            if g <= 0.0 {
                touched = true;
            }
            if touched && g >= edge && u > 0.0 {
                // one more (free) step gives the free relative velocity
                pipe.step(&mut state).map_err(pipeline_error)?;
                let u_out = probe(&state).1;
                finish(&state, tot);
                return Ok(done(&state, u_out / u_in));
            }
            // no rebound: closing again inside the shell, stopped by the film before contact, or
            // separating inside the shell at under 1e-3 of the approach speed (the film only slows
            // it further, so e < 1e-3)
            if (touched && g > 0.0 && g < edge && u < ARREST_FRACTION * u_in)
                || (!touched && -u < ARREST_FRACTION * u_in)
            {
                finish(&state, tot);
                return Ok(done(&state, 0.0));
            }
        }
        pipe.step(&mut state).map_err(pipeline_error)?;
    }
    Err(ScenarioError::Unstable(format!(
        "two-sphere-collision: the collision at mu = {mu} Pa s, v = {v:.4e} m/s did not finish within {MAX_STEPS} steps"
    )))
}
