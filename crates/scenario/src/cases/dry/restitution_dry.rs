//! `restitution-dry`: a particle dropped on a wall with the linear spring-dashpot.
//!
//! Reference (exact for a linear spring-dashpot with a full dashpot, thesis section 2.2):
//! `e = exp(-pi beta / sqrt(1 - beta^2))`.
//!
//! Series (subsampled to 2000 points): `height-beta-<b>` for each damping ratio b, the gap
//! between the particle and the wall (centre height minus radius; negative is the overlap)
//! against time, from the start of the drop to the first free position after the rebound.
//!
//! Measurement: the particle starts `0.05 r` above contact with the speed it would have after
//! falling `drop_height_m`. Outside contact leapfrog integrates the free parabola exactly, so the
//! impact and rebound speeds at the instant of contact are recovered from the last free state
//! before impact and the first free state after rebound with `u(t_k) = u_(k-1/2) -+ g dt / 2` and
//! the free-flight energy `u^2 + 2 g y`; the remaining error is the contact's discretisation (and
//! gravity acting during the contact, `O(g / (omega v))`, kept small by a stiff contact).

use crate::cases::{dry, new_state, perp, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, ContactSettings, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric, Series, MAX_SERIES_POINTS};
use hfdem_core::ParticleShape;
use hfdem_core::{state_fingerprint_all, ParticleSpec, State, Wall};
use serde::{Deserialize, Serialize};

/// `restitution-dry` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestitutionDry {
    /// Damping ratios to sweep (at least one), each in [0, 1).
    pub damping_ratios: Vec<f64>,
    /// Particle radius, m (> 0).
    pub radius_m: f64,
    /// Particle shape.
    pub shape: ParticleShape,
    /// Drop height above the wall, m (> 0): impact speed sqrt(2 g h).
    pub drop_height_m: f64,
    /// Relative error allowed on e for each damping ratio, in (0, 1].
    pub tolerance: f64,
}

impl Case for RestitutionDry {
    const KIND: &'static str = "restitution-dry";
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
        if sc.contact.damping_ratio != ContactSettings::default().damping_ratio {
            c.unused(
                "contact.damping_ratio",
                format!(
                    "contact.damping_ratio: the {} case does not use the top-level contact.damping_ratio (each run replaces it with one of setup.damping_ratios); remove it or set setup.damping_ratios",
                    Self::KIND
                ),
            );
        }
        c.list(
            "setup.damping_ratios",
            &self.damping_ratios,
            1,
            |b| (0.0..1.0).contains(&b),
            "in [0, 1)",
        );
        c.positive("setup.radius_m", self.radius_m, " m");
        c.positive("setup.drop_height_m", self.drop_height_m, " m");
        c.relative_tolerance("setup.tolerance", self.tolerance);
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

/// Runs the sweep over damping ratios.
pub fn run(
    sc: &Scenario,
    s: &RestitutionDry,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let mut out = CaseOutcome::default();
    let mut finals: Vec<State> = vec![];
    for (k, &beta) in s.damping_ratios.iter().enumerate() {
        let mut sc_b = sc.clone();
        sc_b.contact.damping_ratio = beta;
        let e = drop_once(&sc_b, s, &mut out, &mut finals, ctx)?;
        let exact = (-std::f64::consts::PI * beta / (1.0 - beta * beta).sqrt()).exp();
        out.metrics.push(Metric::checked(
            format!("e(beta={beta})"),
            "-",
            e,
            exact,
            s.tolerance,
        ));
        ctx.progress((k + 1) as f64 / s.damping_ratios.len() as f64);
    }
    out.fingerprint = state_fingerprint_all(finals.iter());
    out.particles = 1;
    Ok(out)
}

fn drop_once(
    sc: &Scenario,
    s: &RestitutionDry,
    out: &mut CaseOutcome,
    finals: &mut Vec<State>,
    ctx: &mut CaseContext,
) -> Result<f64, ScenarioError> {
    let g = sc.gravity_m_s2.length();
    let up = -sc.gravity_m_s2 / g;
    let along = perp(up);
    let r = s.radius_m;
    let mut state = new_state(sc);
    let span = 20.0 * r;
    state
        .walls
        .push(Wall::segment(-along * span, along * span, 0));
    let gap0 = (0.05 * r).min(0.5 * s.drop_height_m);
    let speed0 = (2.0 * g * (s.drop_height_m - gap0)).sqrt();
    let spec = ParticleSpec {
        position: up * (r + gap0),
        velocity: -up * speed0,
        spin: 0.0,
        radius_m: r,
        material: 0,
        shape: s.shape,
        fixed: false,
    };
    state.particles.push(spec, sc.material.density_kg_m3);
    let mut pipe = dry(sc, &mut state, r, ctx)?;
    let height = |st: &hfdem_core::State| st.particles.position[0].dot(up);
    let upward = |st: &hfdem_core::State| st.particles.velocity[0].dot(up);
    // Free-flight speed at the contact plane from a free state (position x_k, velocity v_(k-1/2)).
    // `ahead` = +1: the next kick is free too (u(t_k) = u_(k+1/2) + g dt/2 after one more step).
    let mut gap = vec![(state.clock.time_s, height(&state) - r)];
    let mut last_free_in: Option<f64> = None;
    let mut touched = false;
    let max_steps = 50_000_000u64;
    for _ in 0..max_steps {
        let y = height(&state);
        let u = upward(&state);
        let dt = state.clock.dt_s;
        if !touched {
            if y >= r {
                // u(t_k) = u_(k-1/2) - g dt / 2 (the kick at k-1 was free)
                let uk = u - 0.5 * g * dt;
                last_free_in = Some(-(uk * uk + 2.0 * g * (y - r)).sqrt());
            } else {
                touched = true;
            }
        } else if y >= r {
            // First free position after the rebound: one more (free) kick gives u_(k+1/2).
            pipe.step(&mut state)
                .map_err(crate::cases::pipeline_error)?;
            let u_next = upward(&state);
            let uk = u_next + 0.5 * g * dt;
            let u_out = (uk * uk + 2.0 * g * (y - r)).sqrt();
            gap.push((state.clock.time_s, height(&state) - r));
            let beta = sc.contact.damping_ratio;
            out.series.push(
                Series::new(
                    format!("height-beta-{beta}"),
                    format!("restitution-dry: drop with damping ratio {beta}"),
                    ("time", "s"),
                    ("gap (centre height - radius)", "m"),
                    gap,
                )
                .subsampled(MAX_SERIES_POINTS),
            );
            out.steps += state.clock.step;
            out.sim_time_s += state.clock.time_s;
            out.dt_s = state.clock.dt_s;
            out.dt_bound = state.clock.dt_bound.clone();
            finals.push(state.clone());
            let u_in = last_free_in
                .ok_or_else(|| ScenarioError::Setup("the particle started in contact".into()))?;
            return Ok(if uk > 0.0 { u_out / -u_in } else { 0.0 });
        }
        pipe.step(&mut state)
            .map_err(crate::cases::pipeline_error)?;
        gap.push((state.clock.time_s, height(&state) - r));
        if touched && state.clock.time_s > 1e3 {
            break;
        }
    }
    Err(ScenarioError::Unstable(format!(
        "restitution-dry: the particle did not leave the wall within {max_steps} steps (damping ratio {})",
        sc.contact.damping_ratio
    )))
}
