//! Leapfrog (central-difference) integration with PFC local damping; moves prescribed walls.
//!
//! `v(t+dt/2) = v(t-dt/2) + dt (F + F_d) / m`, `x(t+dt) = x(t) + dt v(t+dt/2)`; when the step
//! changes, the kick spans the mean of the previous and the current drift,
//! `(dt_prev + dt) / 2` (variable-step Verlet), so a step change mid-contact does not bias the
//! velocity. The same holds for
//! the spin with the torque (thesis T2.1-T2.2; PFC2D). Gravity arrives as a force from the
//! [`crate::Gravity`] stage so that local damping sees the total force, as in PFC.
//!
//! Local (non-viscous) damping: `F_d = -alpha |F| sign(v)` per component (Cundall 1987; PFC2D),
//! with `v` the velocity before the kick; its work is booked with the step's mean velocity
//! `(v_old + v_new) / 2`, which is the exact discrete work of a leapfrog kick.
//!
//! Reads forces and torques; writes positions, velocities, spins, angles and wall positions.

use hfdem_core::{Access, DVec2, Field, Phase, Stage, StageError, State};
use rayon::prelude::*;

const CHUNK: usize = 4096;

/// The integrator stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leapfrog {
    /// PFC local damping coefficient alpha in [0, 1) (0.7 for quasi-static rock tests).
    pub local_damping: f64,
    /// A particle that moves more than this fraction of its radius in one step stops the run.
    pub max_step_fraction_of_radius: f64,
}

impl Default for Leapfrog {
    fn default() -> Self {
        Self {
            local_damping: 0.0,
            max_step_fraction_of_radius: 0.5,
        }
    }
}

/// A particle is bad when its position or spin is not finite or it moved more than `reach`.
#[inline(always)]
fn is_bad(x: DVec2, w: f64, dx: DVec2, reach: f64) -> bool {
    !x.x.is_finite() | !x.y.is_finite() | !w.is_finite() | (dx.length_squared() > reach.powi(2))
}

#[inline(always)]
fn damp(f: f64, v: f64, alpha: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else {
        -alpha * f.abs() * v.signum()
    }
}

impl Stage for Leapfrog {
    fn name(&self) -> &str {
        "leapfrog"
    }

    fn phase(&self) -> Phase {
        Phase::Integrate
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Forces),
            Access::Write(Field::Kinematics),
            Access::Write(Field::Walls),
            Access::Accumulate(Field::Ledger),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        state.ledger.register(crate::energy::LOCAL_DAMPING);
        if !(0.0..1.0).contains(&self.local_damping) {
            return Err(StageError::Setup {
                stage: self.name().into(),
                message: format!("local_damping = {}, valid range [0, 1)", self.local_damping),
            });
        }
        Ok(())
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let dt = state.clock.dt_s;
        // A kick between drifts of different length spans their mean (variable-step leapfrog).
        let prev = state.clock.previous_dt_s;
        let kick = if prev > 0.0 { 0.5 * (prev + dt) } else { dt };
        let alpha = self.local_damping;
        let limit = self.max_step_fraction_of_radius;
        let p = &mut state.particles;
        let (im_all, ii_all, f_all, t_all, r_all) =
            (&p.inv_mass, &p.inv_inertia, &p.force, &p.torque, &p.radius);
        // Per chunk: (local damping work, first particle that went unstable). The loops have no
        // branch per particle (so that they vectorise); a chunk that saw a bad particle is
        // scanned again to find the first one.
        let results: Vec<(f64, Option<usize>)> = p
            .position
            .par_chunks_mut(CHUNK)
            .zip(p.velocity.par_chunks_mut(CHUNK))
            .zip(p.spin.par_chunks_mut(CHUNK))
            .zip(p.angle.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(chunk, (((x, v), w), th))| {
                let base = chunk * CHUNK;
                let len = x.len();
                let (v, w, th) = (&mut v[..len], &mut w[..len], &mut th[..len]);
                let im = &im_all[base..base + len];
                let ii = &ii_all[base..base + len];
                let fa = &f_all[base..base + len];
                let ta = &t_all[base..base + len];
                let r = &r_all[base..base + len];
                let mut work = 0.0;
                let mut any_bad = false;
                if alpha > 0.0 {
                    for q in 0..len {
                        let mut f = fa[q];
                        let mut t = ta[q];
                        let v_old = v[q];
                        let w_old = w[q];
                        let fd = DVec2::new(damp(f.x, v_old.x, alpha), damp(f.y, v_old.y, alpha));
                        let td = damp(t, w_old, alpha);
                        f += fd;
                        t += td;
                        let v_new = v_old + f * (im[q] * kick);
                        let w_new = w_old + t * (ii[q] * kick);
                        work -= (fd.dot(v_old + v_new) * 0.5 + td * 0.5 * (w_old + w_new)) * kick;
                        v[q] = v_new;
                        w[q] = w_new;
                        let dx = v_new * dt;
                        x[q] += dx;
                        th[q] += w_new * dt;
                        any_bad |= is_bad(x[q], w_new, dx, limit * r[q]);
                    }
                } else {
                    for q in 0..len {
                        let v_new = v[q] + fa[q] * (im[q] * kick);
                        let w_new = w[q] + ta[q] * (ii[q] * kick);
                        v[q] = v_new;
                        w[q] = w_new;
                        let dx = v_new * dt;
                        x[q] += dx;
                        th[q] += w_new * dt;
                        any_bad |= is_bad(x[q], w_new, dx, limit * r[q]);
                    }
                }
                let bad = if any_bad {
                    (0..len)
                        .find(|&q| is_bad(x[q], w[q], v[q] * dt, limit * r[q]))
                        .map(|q| base + q)
                } else {
                    None
                };
                (work, bad)
            })
            .collect();
        for (work, _) in &results {
            state.ledger.add(crate::energy::LOCAL_DAMPING, *work);
        }
        if let Some(i) = results.iter().find_map(|r| r.1) {
            let p = &state.particles;
            return Err(StageError::Unstable {
                stage: self.name().into(),
                step: state.clock.step,
                time_s: state.clock.time_s,
                location: format!("particle {i} at ({:.4e}, {:.4e}) m", p.position[i].x, p.position[i].y),
                what: format!(
                    "it moved {:.3e} m in one step (radius {:.3e} m), velocity ({:.3e}, {:.3e}) m/s, force ({:.3e}, {:.3e}) N",
                    (p.velocity[i] * dt).length(),
                    p.radius[i],
                    p.velocity[i].x,
                    p.velocity[i].y,
                    p.force[i].x,
                    p.force[i].y
                ),
                advice: format!(
                    "the time step {dt:.3e} s is too large for the stiffness or the forces: lower time.safety_factor or time.dt_s, or check stiffnesses and overlaps in the initial state"
                ),
            });
        }
        for w in &mut state.walls.list {
            if w.velocity_m_s != DVec2::ZERO {
                w.translate(w.velocity_m_s * dt);
            }
        }
        Ok(())
    }
}

/// Gravity as a body force `m g` on every free particle (thesis T2.1).
/// Reads masses; accumulates forces.
#[derive(Debug, Clone, Copy, Default)]
pub struct Gravity;

impl Stage for Gravity {
    fn name(&self) -> &str {
        "gravity"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        vec![Access::Accumulate(Field::Forces)]
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let g = state.gravity_m_s2;
        if g == DVec2::ZERO {
            return Ok(());
        }
        let p = &mut state.particles;
        p.force
            .par_chunks_mut(CHUNK)
            .zip(p.mass.par_chunks(CHUNK))
            .zip(p.inv_mass.par_chunks(CHUNK))
            .for_each(|((f, m), im)| {
                for q in 0..f.len() {
                    if im[q] > 0.0 {
                        f[q] += m[q] * g;
                    }
                }
            });
        Ok(())
    }
}
