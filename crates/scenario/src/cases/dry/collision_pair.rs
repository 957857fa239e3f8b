//! `collision-pair`: an oblique frictional, damped collision of two free particles.
//!
//! Checks: linear and angular momentum conserved to round-off (no external force; the contact
//! force pair is equal and opposite and its total moment is zero, thesis T2.3-T2.8), and the
//! energy balance `KE_0 - KE_end = W_damping + W_friction` once the particles have separated
//! (the strain energy is then zero). The energy ledger books dashpot work with the velocities the
//! forces were computed from (`v_(n-1/2)`), so the balance closes to `O(dt)`, not to round-off.

use crate::cases::{dry, new_state, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric};
use hfdem_core::ParticleShape;
use hfdem_core::{cross, state_fingerprint, DVec2, ParticleSpec};
use hfdem_particles::{DAMPING, FRICTION};
use serde::{Deserialize, Serialize};

/// `collision-pair` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionPair {
    /// Radii of the two particles, m (> 0).
    pub radii_m: (f64, f64),
    /// Particle shape.
    pub shape: ParticleShape,
    /// Relative approach speed, m/s (> 0).
    pub approach_speed_m_s: f64,
    /// Impact angle between the approach direction and the line of centres, degrees in [0, 90).
    pub impact_angle_deg: f64,
    /// Initial spins of the two particles, rad/s.
    pub spins_rad_s: (f64, f64),
    /// Allowed relative error of linear and angular momentum, in (0, 1].
    pub momentum_tolerance: f64,
    /// Allowed error of the energy balance, relative to the initial kinetic energy, in (0, 1].
    pub energy_tolerance: f64,
}

impl Case for CollisionPair {
    const KIND: &'static str = "collision-pair";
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
        c.positive("setup.approach_speed_m_s", self.approach_speed_m_s, " m/s");
        c.range(
            "setup.impact_angle_deg",
            self.impact_angle_deg,
            (0.0..90.0).contains(&self.impact_angle_deg),
            "[0, 90) degrees",
        );
        c.finite("setup.spins_rad_s.0", self.spins_rad_s.0, " rad/s");
        c.finite("setup.spins_rad_s.1", self.spins_rad_s.1, " rad/s");
        c.relative_tolerance("setup.momentum_tolerance", self.momentum_tolerance);
        c.relative_tolerance("setup.energy_tolerance", self.energy_tolerance);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Runs the collision.
pub fn run(
    sc: &Scenario,
    s: &CollisionPair,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let mut sc = sc.clone();
    sc.gravity_m_s2 = DVec2::ZERO;
    let mut state = new_state(&sc);
    let (r1, r2) = s.radii_m;
    let m1 = s.shape.mass_kg(r1, sc.material.density_kg_m3);
    let m2 = s.shape.mass_kg(r2, sc.material.density_kg_m3);
    let th = s.impact_angle_deg.to_radians();
    // Relative velocity of 2 w.r.t. 1, at angle th to the line of centres (the x axis) at contact.
    let vrel = -s.approach_speed_m_s * DVec2::new(th.cos(), th.sin());
    let drift = DVec2::new(0.1, -0.05) * s.approach_speed_m_s;
    let v1 = drift - vrel * (m2 / (m1 + m2));
    let v2 = drift + vrel * (m1 / (m1 + m2));
    let t0 = 0.2 * (r1 + r2) / s.approach_speed_m_s;
    let x1 = DVec2::new(0.3, 0.2) * (r1 + r2) - v1 * t0;
    let x2 = DVec2::new(0.3, 0.2) * (r1 + r2) + DVec2::new(r1 + r2, 0.0) - v2 * t0;
    for (x, v, w, r) in [(x1, v1, s.spins_rad_s.0, r1), (x2, v2, s.spins_rad_s.1, r2)] {
        let spec = ParticleSpec {
            position: x,
            velocity: v,
            spin: w,
            radius_m: r,
            material: 0,
            shape: s.shape,
            fixed: false,
        };
        state.particles.push(spec, sc.material.density_kg_m3);
    }
    let mut pipe = dry(&sc, &mut state, r1.min(r2), ctx)?;
    let p0 = state.linear_momentum();
    let l0 = state.angular_momentum();
    let ke0 = state.kinetic_energy_j();
    let p = &state.particles;
    let p_scale: f64 = (0..2).map(|i| p.mass[i] * p.velocity[i].length()).sum();
    let l_scale: f64 = (0..2)
        .map(|i| {
            p.mass[i] * cross(p.position[i], p.velocity[i]).abs() + p.inertia[i] * p.spin[i].abs()
        })
        .sum();
    let mut touched = false;
    let max_steps = 10_000_000u64;
    let mut separated_steps = 0;
    while state.clock.step < max_steps {
        pipe.step(&mut state)
            .map_err(crate::cases::pipeline_error)?;
        let d = state.particles.position[0].distance(state.particles.position[1]);
        if d < r1 + r2 {
            touched = true;
        } else if touched {
            separated_steps += 1;
            if separated_steps > 2 {
                break;
            }
        }
        if state.clock.step.is_multiple_of(1000) {
            ctx.progress((state.clock.time_s / (3.0 * t0)).min(0.99));
        }
    }
    if !touched || separated_steps <= 2 {
        return Err(ScenarioError::Setup(format!(
            "collision-pair: the particles {} within {max_steps} steps",
            if touched {
                "did not separate"
            } else {
                "never touched"
            }
        )));
    }
    let dp = (state.linear_momentum() - p0).length() / p_scale;
    let dl = (state.angular_momentum() - l0).abs() / l_scale;
    let ke1 = state.kinetic_energy_j();
    let led = state.ledger.clone();
    let balance = (ke0 - ke1 - led.value(DAMPING) - led.value(FRICTION)) / ke0;
    let out = CaseOutcome {
        steps: state.clock.step,
        sim_time_s: state.clock.time_s,
        particles: 2,
        dt_s: state.clock.dt_s,
        dt_bound: state.clock.dt_bound.clone(),
        fingerprint: state_fingerprint(&state),
        metrics: vec![
            Metric::checked(
                "linear momentum change / sum m|v|",
                "-",
                dp,
                0.0,
                s.momentum_tolerance,
            ),
            Metric::checked(
                "angular momentum change / sum |L_i|",
                "-",
                dl,
                0.0,
                s.momentum_tolerance,
            ),
            Metric::checked(
                "energy balance error / KE0",
                "-",
                balance,
                0.0,
                s.energy_tolerance,
            ),
            Metric::info("kinetic energy lost / KE0", "-", (ke0 - ke1) / ke0),
            Metric::info("damping work / KE0", "-", led.value(DAMPING) / ke0),
            Metric::info("friction work / KE0", "-", led.value(FRICTION) / ke0),
        ],
        series: vec![],
        figures: vec![],
        files: vec![],
        maps: vec![],
    };
    Ok(out)
}
