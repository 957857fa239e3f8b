//! Drag and buoyancy of a sphere in a fluid at rest: the [`QuiescentDrag`] stage and its law as
//! pure functions.
//!
//! ## The law
//!
//! A sphere of diameter `d = 2a` moving at velocity `v` through a Newtonian fluid at rest
//! (viscosity `mu`, density `rho_f`) feels
//!
//! ```text
//! F_d = -3 pi mu d v f(Re),   Re = rho_f |v| d / mu
//! f(Re) = 1                                          (Stokes 1851; law `Stokes`)
//! f(Re) = max(1 + 0.15 Re^0.687, 0.44 Re / 24)       (law `SchillerNaumann`)
//! ```
//!
//! `f = C_d Re / 24` with the drag coefficient `C_d = 24/Re (1 + 0.15 Re^0.687)` of Schiller &
//! Naumann (1933, Z. Ver. Dtsch. Ing. 77:318; Clift, Grace & Weber 1978, "Bubbles, drops and
//! particles", table 5.2), which fits the standard drag curve to a few per cent up to
//! `Re ~ 1000`, and `C_d = 0.44` beyond (the Newton regime; thesis T2.19; `docs/physics.md#drag-and-buoyancy`). The
//! `max` joins the two continuously (they cross at `Re = 989`, where the jump of a switch at
//! exactly 1000 would be 0.4 %), so `f` is continuous, at least 1 and increasing. With
//! buoyancy on, the fluid also pushes with `F_b = -rho_f V g` (`V = 4/3 pi a^3`), i.e.
//! `-(rho_f / rho_p) m g`.
//!
//! Terminal settling velocity (drag = apparent weight): Stokes `v0 = (rho_p - rho_f) g d^2 /
//! (18 mu)` (`docs/physics.md#drag-and-buoyancy`); with Schiller-Naumann the root of
//! `(rho_p - rho_f) V g = 3 pi mu d v f(rho_f v d / mu)`.
//!
//! Left out: added mass, the Basset history force, rotational drag (no torque is applied) and the
//! wall corrections of a sphere near a surface (the film of [`crate::Lubrication`] takes over in
//! the shell). The fluid is at rest: this is not DEM-CFD coupling.
//!
//! ## Integration: backward Euler at the end-of-step velocity
//!
//! The drag relaxes a velocity on the time `tau = m / (3 pi mu d f)`, which can be shorter than
//! the step (fine grains in a viscous fluid). The stage therefore applies the drag law at the
//! velocity the particle has *after* the kick. With `v` the half-step velocity before the kick,
//! `tau_k` the kick duration and `F_o` the forces accumulated by the stages listed before this
//! one (plus the buoyancy), the predicted velocity is `v* = v + tau_k F_o / m`, and the new one
//!
//! ```text
//! v' = v* s / |v*|,   s + tau_k k0 s f(Re(s)) = |v*|,   k0 = 3 pi mu d / m,   Re(s) = rho_f s d / mu
//! F_d = -3 pi mu d f(Re(s)) v'
//! ```
//!
//! so that the leapfrog kick with the total force `F_o + F_d` lands exactly on `v'`. The scalar
//! equation has one root in `(0, |v*|]` (its left side increases with `s`); it is convex in `s`,
//! so Newton's method started from the Stokes root `|v*| / (1 + tau_k k0)` (where the left side
//! is at least `|v*|`) decreases monotonically onto it. For the Stokes law it is the closed form
//! `s = |v*| / (1 + tau_k k0)`, the implicit form of the linear drag.
//!
//! Consequences, for any step and any viscosity:
//! - **No reversal.** `v'` is `v*` times a factor in `(0, 1]`: the drag never turns a velocity
//!   round, and never turns round the velocity the other forces give.
//! - **Dissipative.** `|v'| <= |v*|`: the drag's impulse lowers the kinetic energy of the kick by
//!   `m/2 (|v*|^2 - |v'|^2) >= 0`, the energy the stage books.
//! - **Exact steady states.** When the velocity no longer changes (`v' = v`), `F_d = -F_o`: the
//!   terminal velocity of the integrator is the law's own, whatever the step (L-stable; the
//!   transient towards it is first-order accurate in `tau_k / tau`).
//!
//! **Order in the scene.** The stage reads the forces accumulated so far, so it must be listed
//! after every other Force-phase stage (gravity, contacts, films, ...). It declares
//! `Access::Read(Field::Forces)`, so the pipeline refuses to build a scene that lists a force
//! stage after it (`PipelineError::ReadBeforeWrite`, naming both stages).
//!
//! **Kick duration.** `tau_k` is the kick the `Leapfrog` of `hfdem-particles` applies: the mean of
//! the previous and the current step, `(dt_prev + dt) / 2` (the current step on the first step).
//!
//! **Step bound.** None: the update is stable and never reverses a velocity at any step.
//! Transients (the approach to terminal velocity) are resolved when `dt << tau`, which the
//! contact bound of a DEM scene usually ensures by far (`tau = 9.4 us` for a 0.4 mm sand grain
//! in a 10 Pa s fluid, against a contact bound of about 0.8 us for `k = 1e6 N/m`).
//!
//! ## Energy
//!
//! The work the drag removes goes to the ledger account [`FLUID_DRAG`] (`fluid_drag_j`,
//! dissipated): the kinetic energy its impulses take from the kicks,
//! `sum m/2 (|v*|^2 - |v'|^2)`. Buoyancy is conservative: its potential `rho_f V g . x` summed
//! over the spheres is [`QuiescentDrag::buoyancy_potential_j`] (add it to
//! `State::gravity_potential_j`).
//!
//! ## Determinism
//!
//! Each particle is updated on its own, in fixed chunks; the chunks' energies are added in chunk
//! order, so the bits do not depend on the thread count.

use hfdem_core::{
    Access, DVec2, EnergyAccount, Field, ParticleShape, Phase, Stage, StageError, State,
};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Particles per parallel task (fixed, so results never depend on the thread count).
const CHUNK: usize = 4096;

/// Newton iterations of the implicit speed before giving up (convergence takes a handful).
const MAX_NEWTON: usize = 100;

/// The drag law `f(Re)` (the ratio of the drag to Stokes drag at the same speed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DragLaw {
    /// Stokes drag, `f = 1` (creeping flow, `Re << 1`).
    Stokes,
    /// Schiller & Naumann (1933), `f = max(1 + 0.15 Re^0.687, 0.44 Re / 24)`.
    #[default]
    SchillerNaumann,
}

/// Parameters of [`QuiescentDrag`] (checked when the pipeline is built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuiescentDragParams {
    /// Dynamic viscosity of the fluid `mu`, Pa s (> 0, finite).
    pub viscosity_pa_s: f64,
    /// Fluid density `rho_f`, kg/m^3 (>= 0, finite): in the Reynolds number and the buoyancy.
    pub fluid_density_kg_m3: f64,
    /// The drag law.
    pub law: DragLaw,
    /// Whether the buoyancy `-rho_f V g` acts too.
    pub buoyancy: bool,
}

impl Default for QuiescentDragParams {
    /// Water at 20 C: `mu = 1e-3 Pa s`, `rho_f = 1000 kg/m^3`, Schiller-Naumann, with buoyancy.
    fn default() -> Self {
        Self {
            viscosity_pa_s: 1e-3,
            fluid_density_kg_m3: 1000.0,
            law: DragLaw::SchillerNaumann,
            buoyancy: true,
        }
    }
}

impl QuiescentDragParams {
    /// The first parameter outside its valid range, as `name = value, valid range ...`.
    pub fn check(&self) -> Result<(), String> {
        let mu = self.viscosity_pa_s;
        if !(mu > 0.0 && mu.is_finite()) {
            return Err(format!(
                "viscosity_pa_s = {mu}, valid range > 0 Pa s (finite)"
            ));
        }
        let rho = self.fluid_density_kg_m3;
        if !(rho >= 0.0 && rho.is_finite()) {
            return Err(format!(
                "fluid_density_kg_m3 = {rho}, valid range >= 0 kg/m^3 (finite)"
            ));
        }
        Ok(())
    }
}

/// Stokes drag coefficient `3 pi mu d`, N s/m.
#[inline(always)]
pub fn stokes_coefficient(viscosity_pa_s: f64, diameter_m: f64) -> f64 {
    3.0 * PI * viscosity_pa_s * diameter_m
}

/// Particle Reynolds number `rho_f |v| d / mu`.
#[inline(always)]
pub fn reynolds(fluid_density_kg_m3: f64, speed_m_s: f64, diameter_m: f64, mu_pa_s: f64) -> f64 {
    fluid_density_kg_m3 * speed_m_s * diameter_m / mu_pa_s
}

/// The drag correction `f(Re)` of `law`: the drag over Stokes drag at the same speed (>= 1).
#[inline(always)]
pub fn drag_factor(law: DragLaw, re: f64) -> f64 {
    match law {
        DragLaw::Stokes => 1.0,
        DragLaw::SchillerNaumann => (1.0 + 0.15 * re.powf(0.687)).max(0.44 * re / 24.0),
    }
}

/// The drag force on a sphere of diameter `d` at velocity `v` in the fluid at rest, N:
/// `-3 pi mu d f(Re) v`.
pub fn drag_force(params: &QuiescentDragParams, diameter_m: f64, velocity_m_s: DVec2) -> DVec2 {
    let mu = params.viscosity_pa_s;
    let re = reynolds(
        params.fluid_density_kg_m3,
        velocity_m_s.length(),
        diameter_m,
        mu,
    );
    -stokes_coefficient(mu, diameter_m) * drag_factor(params.law, re) * velocity_m_s
}

/// Terminal settling speed of a sphere of radius `a` and density `rho_p` under gravity of
/// magnitude `g` in the fluid at rest, m/s: the root of `W = 3 pi mu d v f(rho_f v d / mu)` with
/// the apparent weight `W = (rho_p - rho_f) V g` (buoyancy on) or `rho_p V g` (off); Stokes:
/// `v0 = W / (3 pi mu d)`, i.e. `(rho_p - rho_f) g d^2 / (18 mu)`. Zero when the sphere does not
/// sink. Bisection between 0 and the Stokes value (`f >= 1`), to the last bit.
pub fn terminal_speed(
    params: &QuiescentDragParams,
    radius_m: f64,
    particle_density_kg_m3: f64,
    g_m_s2: f64,
) -> f64 {
    let rho_w = if params.buoyancy {
        particle_density_kg_m3 - params.fluid_density_kg_m3
    } else {
        particle_density_kg_m3
    };
    let d = 2.0 * radius_m;
    let weight = rho_w * sphere_volume(radius_m) * g_m_s2;
    if weight.is_nan() || weight <= 0.0 {
        return 0.0;
    }
    let c0 = stokes_coefficient(params.viscosity_pa_s, d);
    let v0 = weight / c0;
    if params.law == DragLaw::Stokes {
        return v0;
    }
    let beta = params.fluid_density_kg_m3 * d / params.viscosity_pa_s;
    let (mut lo, mut hi) = (0.0, v0);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return mid;
        }
        if c0 * mid * drag_factor(params.law, beta * mid) > weight {
            hi = mid;
        } else {
            lo = mid;
        }
    }
}

/// `s f(beta s)` and its derivative in `s`.
#[inline(always)]
fn s_f_and_slope(law: DragLaw, beta: f64, s: f64) -> (f64, f64) {
    match law {
        DragLaw::Stokes => (s, 1.0),
        DragLaw::SchillerNaumann => {
            let re = beta * s;
            let sn = 1.0 + 0.15 * re.powf(0.687);
            let newton = 0.44 * re / 24.0;
            if sn >= newton {
                (s * sn, sn + 0.15 * 0.687 * re.powf(0.687))
            } else {
                (s * newton, 2.0 * newton)
            }
        }
    }
}

/// The speed after an implicit drag kick: the root `s` in `[0, s_star]` of
/// `s + a s f(beta s) = s_star`, with `a = tau_k k0` (kick duration times `3 pi mu d / m`) and
/// `beta = rho_f d / mu` (so that `Re = beta s`).
///
/// Stokes: `s_star / (1 + a)`. Schiller-Naumann: Newton's method from the Stokes root, which
/// decreases monotonically onto the root (the left side is convex and increasing in `s`); it
/// stops when an iterate no longer decreases.
pub fn implicit_speed(law: DragLaw, a: f64, beta: f64, s_star: f64) -> f64 {
    let s0 = s_star / (1.0 + a);
    if law == DragLaw::Stokes || s_star.is_nan() || s_star <= 0.0 || beta == 0.0 {
        return s0;
    }
    let mut s = s0;
    for _ in 0..MAX_NEWTON {
        let (sf, slope) = s_f_and_slope(law, beta, s);
        let g = s + a * sf - s_star;
        if g <= 0.0 {
            break;
        }
        let next = s - g / (1.0 + a * slope);
        // a NaN or a step that no longer decreases ends the iteration
        if next.is_nan() || next >= s {
            break;
        }
        s = next.max(0.0);
    }
    s
}

/// The work the drag has dissipated, J (>= 0): the kinetic energy its impulses removed from the
/// kicks, `sum m/2 (|v*|^2 - |v'|^2)` ([`QuiescentDrag`]).
pub const FLUID_DRAG: EnergyAccount = EnergyAccount::dissipated("fluid_drag_j");

/// Drag (and optional buoyancy) of a sphere in a fluid at rest, phase `Force`: listed after the
/// other force stages (the pipeline checks it). See the [module documentation](self) for the law, its sources and the
/// implicit update.
///
/// Reads kinematics and the forces accumulated so far; accumulates forces. Every free particle
/// must be a `Sphere` (the law is a sphere's). Its work goes to the ledger account
/// [`FLUID_DRAG`].
///
/// A 0.8 mm sand grain settling in water reaches its Schiller-Naumann terminal speed:
///
/// ```
/// use hfdem_core::*;
/// use hfdem_lubrication::drag::terminal_speed;
/// use hfdem_lubrication::{QuiescentDrag, QuiescentDragParams};
/// use hfdem_particles::{Gravity, Leapfrog};
/// let mut state = State::new(vec![Material::default()]);
/// state.gravity_m_s2 = DVec2::new(0.0, -9.81);
/// let spec = ParticleSpec { position: DVec2::ZERO, velocity: DVec2::ZERO, spin: 0.0,
///     radius_m: 4e-4, material: 0, shape: ParticleShape::Sphere, fixed: false };
/// state.particles.push(spec, 2650.0);
/// let water = QuiescentDragParams::default(); // 1e-3 Pa s, 1000 kg/m^3, with buoyancy
/// let drag = QuiescentDrag::new(water);
/// let leapfrog = Leapfrog { max_step_fraction_of_radius: f64::INFINITY, ..Default::default() };
/// let stages: Vec<Box<dyn Stage>> = vec![Box::new(Gravity), Box::new(drag), Box::new(leapfrog)];
/// let mut pipeline = Pipeline::build(stages, TimeStepControl::Fixed(1e-4), &mut state).unwrap();
/// pipeline.run_steps(&mut state, 10_000).unwrap(); // 1 s: about 70 relaxation times
/// let v_t = terminal_speed(&water, 4e-4, 2650.0, 9.81); // 0.126 m/s
/// assert!((-state.particles.velocity[0].y / v_t - 1.0).abs() < 1e-9);
/// assert!(state.ledger.value(hfdem_lubrication::drag::FLUID_DRAG) > 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct QuiescentDrag {
    /// The fluid and the law.
    pub params: QuiescentDragParams,
}

impl QuiescentDrag {
    /// A new stage.
    pub fn new(params: QuiescentDragParams) -> Self {
        Self { params }
    }

    /// Potential energy of the buoyancy, `sum rho_f V g . x` over the free particles, J (zero at
    /// the origin; 0 with buoyancy off). Add it to `State::gravity_potential_j` to close an
    /// energy balance.
    pub fn buoyancy_potential_j(&self, state: &State) -> f64 {
        if !self.params.buoyancy {
            return 0.0;
        }
        let p = &state.particles;
        (0..p.len())
            .filter(|&i| p.inv_mass[i] > 0.0)
            .map(|i| {
                let v = sphere_volume(p.radius[i]);
                self.params.fluid_density_kg_m3 * v * state.gravity_m_s2.dot(p.position[i])
            })
            .sum()
    }
}

#[inline(always)]
fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

impl Stage for QuiescentDrag {
    fn name(&self) -> &str {
        "quiescent-drag"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Forces),
            Access::Accumulate(Field::Forces),
            Access::Accumulate(Field::Ledger),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        let err = |message: String| StageError::Setup {
            stage: "quiescent-drag".into(),
            message,
        };
        self.params.check().map_err(err)?;
        let p = &state.particles;
        for i in 0..p.len() {
            if p.inv_mass[i] == 0.0 {
                continue;
            }
            let r = p.radius[i];
            if !(r > 0.0 && r.is_finite()) {
                return Err(err(format!(
                    "particle {i} has radius {r} m, valid range > 0 m"
                )));
            }
            if p.shape[i] != ParticleShape::Sphere {
                return Err(err(format!(
                    "particle {i} is a {:?}; the drag law is a sphere's, valid shape: Sphere",
                    p.shape[i]
                )));
            }
        }
        state.ledger.register(FLUID_DRAG);
        Ok(())
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let dt = state.clock.dt_s;
        let prev = state.clock.previous_dt_s;
        let kick = if prev > 0.0 { 0.5 * (prev + dt) } else { dt };
        let g = state.gravity_m_s2;
        let params = self.params;
        let mu = params.viscosity_pa_s;
        let rho_f = params.fluid_density_kg_m3;
        let p = &mut state.particles;
        let (vel, rad, mass, im) = (&p.velocity, &p.radius, &p.mass, &p.inv_mass);
        let work: Vec<f64> = p
            .force
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(b, out)| {
                let mut work = 0.0;
                for (q, f) in out.iter_mut().enumerate() {
                    let i = b * CHUNK + q;
                    if im[i] == 0.0 {
                        continue;
                    }
                    let d = 2.0 * rad[i];
                    let buoy = if params.buoyancy {
                        -rho_f * sphere_volume(rad[i]) * g
                    } else {
                        DVec2::ZERO
                    };
                    let v_star = vel[i] + (*f + buoy) * (im[i] * kick);
                    let s_star = v_star.length();
                    let c0 = stokes_coefficient(mu, d);
                    let (v_new, fd) = if s_star > 0.0 && s_star.is_finite() {
                        let beta = rho_f * d / mu;
                        let s = implicit_speed(params.law, kick * c0 * im[i], beta, s_star);
                        let v_new = v_star * (s / s_star);
                        let fd = v_new * (-c0 * drag_factor(params.law, beta * s));
                        (v_new, fd)
                    } else {
                        (v_star, DVec2::ZERO)
                    };
                    work += 0.5 * mass[i] * (s_star * s_star - v_new.length_squared());
                    *f += buoy + fd;
                }
                work
            })
            .collect();
        state.ledger.add(FLUID_DRAG, work.iter().sum::<f64>());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_is_continuous_and_at_least_one() {
        assert_eq!(drag_factor(DragLaw::SchillerNaumann, 0.0), 1.0);
        assert_eq!(drag_factor(DragLaw::Stokes, 1e6), 1.0);
        // the crossing of the two branches, near Re = 989
        let mut prev = 1.0;
        for k in 0..4000 {
            let re = 10f64.powf(-4.0 + 8.0 * k as f64 / 4000.0);
            let f = drag_factor(DragLaw::SchillerNaumann, re);
            assert!(f >= prev && f >= 1.0, "Re = {re}: {f} < {prev}");
            assert!(f - prev < 0.01 * f, "jump at Re = {re}");
            prev = f;
        }
        let sn = |re: f64| 1.0 + 0.15 * f64::powf(re, 0.687);
        let cross = (900..1100)
            .map(|r| r as f64)
            .find(|&re| 0.44 * re / 24.0 > sn(re))
            .unwrap();
        assert_eq!(cross, 989.0);
    }

    #[test]
    fn implicit_speed_solves_its_equation() {
        for &a in &[1e-12, 1e-3, 1.0, 1e3, 1e9] {
            for &beta in &[0.0, 1e-3, 1.0, 1e4, 1e8] {
                for &s_star in &[1e-9, 1e-3, 1.0, 10.0] {
                    let s = implicit_speed(DragLaw::SchillerNaumann, a, beta, s_star);
                    assert!(s > 0.0 && s <= s_star, "{a} {beta} {s_star}: {s}");
                    let lhs = s + a * s * drag_factor(DragLaw::SchillerNaumann, beta * s);
                    assert!(
                        (lhs - s_star).abs() <= 1e-12 * s_star,
                        "a = {a}, beta = {beta}, s* = {s_star}: {lhs} vs {s_star}"
                    );
                }
            }
        }
        assert_eq!(implicit_speed(DragLaw::Stokes, 1.0, 5.0, 2.0), 1.0);
        assert_eq!(implicit_speed(DragLaw::SchillerNaumann, 1.0, 5.0, 0.0), 0.0);
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let p = QuiescentDragParams {
            viscosity_pa_s: 0.0,
            ..Default::default()
        };
        assert!(p.check().unwrap_err().starts_with("viscosity_pa_s"));
        let p = QuiescentDragParams {
            fluid_density_kg_m3: -1.0,
            ..Default::default()
        };
        assert!(p.check().unwrap_err().starts_with("fluid_density_kg_m3"));
        assert!(QuiescentDragParams::default().check().is_ok());
    }
}
