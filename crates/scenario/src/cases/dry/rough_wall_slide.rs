//! `rough-wall-slide`: a particle on an inclined polyline wall, launched down-slope without spin.
//!
//! It first slides (the contact point slips): Coulomb friction `mu m g cos(t)` opposes the slip,
//! so the centre accelerates at `a_slide = g (sin t - mu cos t)` while the spin grows. Once the
//! contact point stops slipping it rolls without slip at `a_roll = g sin t / (1 + I / (m r^2))`,
//! which is `2/3 g sin t` for a disk and `5/7 g sin t` for a sphere (rigid-body mechanics; the
//! thesis's linear contact model, section 2.2). The wall is a parry2d polyline of many collinear
//! segments, so the contact crosses a vertex every `segment_length_m`.
//!
//! Series (subsampled to 2000 points): `down-slope-velocity`, the centre's velocity along the
//! incline, and `slip-velocity`, the velocity of the contact point along the incline (zero once
//! it rolls), both against time.
//!
//! Accelerations are least-squares slopes of the down-slope velocity against time, over the
//! middle 80 % of each phase (away from the launch transient and the stick transition).

use crate::cases::{dry, new_state, perp, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric, Series, MAX_SERIES_POINTS};
use hfdem_core::ParticleShape;
use hfdem_core::{spin_cross, state_fingerprint, DVec2, ParticleSpec, Wall};
use serde::{Deserialize, Serialize};

/// `rough-wall-slide` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughWallSlide {
    /// Incline angle, degrees in (0, 90).
    pub incline_deg: f64,
    /// Particle radius, m (> 0).
    pub radius_m: f64,
    /// Particle shape.
    pub shape: ParticleShape,
    /// Initial down-slope speed with zero spin (so it first slides), m/s (>= 0).
    pub initial_speed_m_s: f64,
    /// Length of each polyline segment, m (> 0, and long enough that the wall over the whole
    /// travel has at most [`MAX_WALL_SEGMENTS`] segments).
    pub segment_length_m: f64,
    /// Simulated time, s (> 0).
    pub duration_s: f64,
    /// Relative error allowed on each acceleration, in (0, 1].
    pub tolerance: f64,
}

impl Case for RoughWallSlide {
    const KIND: &'static str = "rough-wall-slide";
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
        c.range(
            "setup.incline_deg",
            self.incline_deg,
            self.incline_deg > 0.0 && self.incline_deg < 90.0,
            "(0, 90) degrees",
        );
        c.positive("setup.radius_m", self.radius_m, " m");
        c.range(
            "setup.initial_speed_m_s",
            self.initial_speed_m_s,
            self.initial_speed_m_s >= 0.0,
            ">= 0 m/s",
        );
        c.positive("setup.duration_s", self.duration_s, " s");
        // the wall is one polyline over the whole travel, so its vertex count is bounded
        let g = sc.gravity_m_s2.length();
        let wall_m = self.initial_speed_m_s * self.duration_s
            + 0.5 * g * self.duration_s.powi(2)
            + 20.0 * self.radius_m;
        let shortest = wall_m / MAX_WALL_SEGMENTS;
        c.range(
            "setup.segment_length_m",
            self.segment_length_m,
            self.segment_length_m > 0.0
                && (self.segment_length_m >= shortest || !shortest.is_finite()),
            &format!(
                "> 0 m, and >= {shortest:.4e} m: the wall covers the travel v0 T + g T^2 / 2 + 20 r = {wall_m:.4e} m in at most {MAX_WALL_SEGMENTS:e} segments (or shorten setup.duration_s)"
            ),
        );
        c.relative_tolerance("setup.tolerance", self.tolerance);
        c.range(
            "gravity_m_s2",
            sc.gravity_m_s2.length(),
            sc.gravity_m_s2.length() > 0.0,
            "non-zero (the particle runs down under gravity)",
        );
        // Rolling without slip needs mu >= tan(t) k / (1 + k), k = I / (m r^2).
        let k = self.shape.inertia_kg_m2(1.0, 1.0);
        let need = self.incline_deg.to_radians().tan() * k / (1.0 + k);
        c.range(
            "material.friction",
            sc.material.friction,
            sc.material.friction >= need,
            &format!(">= tan(incline) I/(I + m r^2) = {need:.4}, so that the particle can roll without slip"),
        );
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// The most segments of the inclined wall (a polyline of one segment per `segment_length_m`
/// over the whole travel): a million segments, some tens of MB with the wall's BVH.
pub const MAX_WALL_SEGMENTS: f64 = 1e6;

/// Runs the slide and the roll.
pub fn run(
    sc: &Scenario,
    s: &RoughWallSlide,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let g = sc.gravity_m_s2.length();
    let down = sc.gravity_m_s2 / g;
    let right = perp(down);
    let th = s.incline_deg.to_radians();
    let along = right * th.cos() + down * th.sin();
    let normal = -perp(along);
    let normal = if normal.dot(down) > 0.0 {
        -normal
    } else {
        normal
    };
    let mu = sc.material.friction;
    let m = s.shape.mass_kg(s.radius_m, sc.material.density_kg_m3);
    let k_inertia = s.shape.inertia_kg_m2(s.radius_m, m) / (m * s.radius_m * s.radius_m);
    let a_slide = g * (th.sin() - mu * th.cos());
    let a_roll = g * th.sin() / (1.0 + k_inertia);
    let travel =
        s.initial_speed_m_s * s.duration_s + 0.5 * g * s.duration_s.powi(2) + 10.0 * s.radius_m;
    let n_seg = ((travel + 10.0 * s.radius_m) / s.segment_length_m).ceil() as usize;
    let start = -along * (5.0 * s.radius_m);
    let verts: Vec<DVec2> = (0..=n_seg)
        .map(|k| start + along * (k as f64 * s.segment_length_m))
        .collect();
    let mut state = new_state(sc);
    state.walls.push(Wall::polyline(verts, 0));
    let (kn, _, _) = sc.material.mix(&sc.material);
    let overlap_eq = m * g * th.cos() / kn;
    let spec = ParticleSpec {
        position: normal * (s.radius_m - overlap_eq),
        velocity: along * s.initial_speed_m_s,
        spin: 0.0,
        radius_m: s.radius_m,
        material: 0,
        shape: s.shape,
        fixed: false,
    };
    state.particles.push(spec, sc.material.density_kg_m3);
    let mut pipe = dry(sc, &mut state, s.radius_m, ctx)?;
    // (time, down-slope speed, slip speed of the contact point)
    let mut samples: Vec<(f64, f64, f64)> = vec![];
    while state.clock.time_s < s.duration_s {
        pipe.step(&mut state)
            .map_err(crate::cases::pipeline_error)?;
        let p = &state.particles;
        let v = p.velocity[0];
        let contact_v = v + spin_cross(p.spin[0], -normal * s.radius_m);
        samples.push((state.clock.time_s, v.dot(along), contact_v.dot(along)));
        if state.clock.step.is_multiple_of(10_000) {
            ctx.progress(state.clock.time_s / s.duration_s);
        }
    }
    let v_scale = samples
        .iter()
        .map(|x| x.1.abs())
        .fold(0.0, f64::max)
        .max(1e-12);
    let rolling_from = samples.iter().position(|x| x.2.abs() < 1e-4 * v_scale);
    let (slide, roll) = match rolling_from {
        Some(k) => (&samples[..k], &samples[k..]),
        None => (&samples[..], &samples[samples.len()..]),
    };
    let fit = |part: &[(f64, f64, f64)]| -> f64 {
        let n = part.len();
        if n < 10 {
            return f64::NAN;
        }
        let mid = &part[n / 10..n - n / 10];
        let k = mid.len() as f64;
        let mt = mid.iter().map(|x| x.0).sum::<f64>() / k;
        let mv = mid.iter().map(|x| x.1).sum::<f64>() / k;
        let cov: f64 = mid.iter().map(|x| (x.0 - mt) * (x.1 - mv)).sum();
        let var: f64 = mid.iter().map(|x| (x.0 - mt).powi(2)).sum();
        cov / var
    };
    let t_transition = rolling_from.map_or(f64::NAN, |k| samples[k].0);
    // v(t) = v0 + a_slide t meets the contact-point rolling speed r w(t) = (mu g cos t / k) t.
    let t_expected = s.initial_speed_m_s / (mu * g * th.cos() / k_inertia - a_slide);
    Ok(CaseOutcome {
        steps: state.clock.step,
        sim_time_s: state.clock.time_s,
        particles: 1,
        dt_s: state.clock.dt_s,
        dt_bound: state.clock.dt_bound.clone(),
        fingerprint: state_fingerprint(&state),
        metrics: vec![
            Metric::checked(
                "sliding acceleration",
                "m/s2",
                fit(slide),
                a_slide,
                s.tolerance,
            ),
            Metric::checked(
                "rolling acceleration",
                "m/s2",
                fit(roll),
                a_roll,
                s.tolerance,
            ),
            Metric::compared("slide-to-roll time", "s", t_transition, t_expected),
        ],
        series: vec![
            Series::new(
                "down-slope-velocity",
                "rough-wall-slide: centre velocity along the incline",
                ("time", "s"),
                ("down-slope velocity", "m/s"),
                samples.iter().map(|x| (x.0, x.1)).collect(),
            )
            .subsampled(MAX_SERIES_POINTS),
            Series::new(
                "slip-velocity",
                "rough-wall-slide: contact-point velocity along the incline (0 when rolling)",
                ("time", "s"),
                ("slip velocity", "m/s"),
                samples.iter().map(|x| (x.0, x.2)).collect(),
            )
            .subsampled(MAX_SERIES_POINTS),
        ],
        figures: vec![],
        files: vec![],
        maps: vec![],
    })
}
