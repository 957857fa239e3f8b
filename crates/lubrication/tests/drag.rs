//! The quiescent-fluid drag: terminal settling velocities against Stokes and Schiller-Naumann,
//! for any step; never adding energy, never reversing a velocity; the same bits for any thread
//! count; bad set-ups named.

use hfdem_core::{
    DVec2, Material, ParticleShape, ParticleSpec, Pipeline, Stage, State, TimeStepControl,
};
use hfdem_lubrication::drag::drag_factor;
use hfdem_lubrication::{DragLaw, QuiescentDrag, QuiescentDragParams};
use hfdem_particles::{Gravity, Leapfrog};
use proptest::prelude::*;
use std::f64::consts::PI;

const G: f64 = 9.81;
const RHO_P: f64 = 2650.0;
const RHO_F: f64 = 1000.0;

fn sphere(x: DVec2, v: DVec2, r: f64) -> ParticleSpec {
    ParticleSpec {
        position: x,
        velocity: v,
        spin: 0.0,
        radius_m: r,
        material: 0,
        shape: ParticleShape::Sphere,
        fixed: false,
    }
}

fn one_sphere(r: f64, v: DVec2) -> State {
    let mut s = State::new(vec![Material::default()]);
    s.gravity_m_s2 = DVec2::new(0.0, -G);
    s.particles.push(sphere(DVec2::ZERO, v, r), RHO_P);
    s
}

/// Stokes settling velocity `(rho_p - rho_f) g d^2 / (18 mu)`, m/s.
fn stokes_v0(r: f64, mu: f64) -> f64 {
    (RHO_P - RHO_F) * G * (2.0 * r).powi(2) / (18.0 * mu)
}

/// The Schiller-Naumann terminal velocity, solved here on its own by bisection on
/// `(rho_p - rho_f) V g = 3 pi mu d v (1 + 0.15 Re^0.687)` (valid below Re = 989, asserted).
fn schiller_naumann_terminal(r: f64, mu: f64) -> f64 {
    let d = 2.0 * r;
    let weight = (RHO_P - RHO_F) * 4.0 / 3.0 * PI * r.powi(3) * G;
    let excess = |v: f64| {
        let re = RHO_F * v * d / mu;
        3.0 * PI * mu * d * v * (1.0 + 0.15 * re.powf(0.687)) - weight
    };
    let (mut lo, mut hi) = (0.0, stokes_v0(r, mu));
    assert!(excess(hi) >= 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let v = 0.5 * (lo + hi);
    assert!(RHO_F * v * d / mu < 989.0);
    v
}

/// Drops a sphere from rest under gravity with drag (and buoyancy), at a fixed step of
/// `dt_over_tau` Stokes relaxation times, for `n` steps; returns the downward velocity after each.
fn settle(r: f64, mu: f64, law: DragLaw, dt_over_tau: f64, n: usize) -> Vec<f64> {
    let mut state = one_sphere(r, DVec2::ZERO);
    let tau = RHO_P * (2.0 * r).powi(2) / (18.0 * mu);
    let drag = QuiescentDrag::new(QuiescentDragParams {
        viscosity_pa_s: mu,
        fluid_density_kg_m3: RHO_F,
        law,
        buoyancy: true,
    });
    // a lone sphere in open fluid: steps of several relaxation times may move it many radii
    let leapfrog = Leapfrog {
        max_step_fraction_of_radius: f64::INFINITY,
        ..Leapfrog::default()
    };
    let stages: Vec<Box<dyn Stage>> = vec![Box::new(Gravity), Box::new(drag), Box::new(leapfrog)];
    let mut pipe = Pipeline::build(
        stages,
        TimeStepControl::Fixed(dt_over_tau * tau),
        &mut state,
    )
    .unwrap();
    (0..n)
        .map(|_| {
            pipe.step(&mut state).unwrap();
            assert_eq!(state.particles.velocity[0].x, 0.0);
            -state.particles.velocity[0].y
        })
        .collect()
}

#[test]
fn stokes_settling_velocity_at_low_reynolds_number() {
    // A 0.1 mm sand grain in an oil of 0.1 Pa s: v0 = 9.0e-5 m/s, Re = 9.0e-5.
    let (r, mu) = (5e-5, 0.1);
    let v0 = stokes_v0(r, mu);
    let re0 = RHO_F * v0 * 2.0 * r / mu;
    assert!(re0 < 1e-4, "Re = {re0}");
    // Stokes law: the integrator's steady state is the law's own, to round-off. 1600 steps of
    // tau/20 leave (1 + 1/20)^-1600 = 1e-34 of the transient; a steady state reached through the
    // contraction 1/(1 + dt/tau) keeps about 20 rounding errors of 1e-16.
    let v = settle(r, mu, DragLaw::Stokes, 0.05, 1600);
    let vt = *v.last().unwrap();
    assert!((vt / v0 - 1.0).abs() < 1e-12, "{vt} vs {v0}");
    // Schiller-Naumann at Re << 1: below Stokes by the law's own correction, 1 - 1/(1 + 0.15
    // Re^0.687) < 0.15 Re^0.687 = 2.5e-4, and equal to the root of its implicit equation.
    let v = settle(r, mu, DragLaw::SchillerNaumann, 0.05, 1600);
    let vt = *v.last().unwrap();
    let correction = 0.15 * re0.powf(0.687);
    assert!(vt < v0 && 1.0 - vt / v0 < correction, "{vt} vs {v0}");
    let v_sn = schiller_naumann_terminal(r, mu);
    assert!((vt / v_sn - 1.0).abs() < 1e-12, "{vt} vs {v_sn}");
    // and the transient approaches it from below without overshoot
    assert!(v
        .windows(2)
        .all(|w| w[1] >= w[0] && w[1] <= v_sn * (1.0 + 1e-12)));
}

#[test]
fn stokes_transient_is_first_order_in_the_step() {
    // v(t) = v0 (1 - exp(-t/tau)); backward Euler gives v0 (1 - (1 + h)^-n), an error of about
    // (h/2) (t/tau) exp(-t/tau) v0 at t: at t = tau and h = 1e-3, 1.8e-4 v0.
    let (r, mu) = (5e-5, 0.1);
    let v0 = stokes_v0(r, mu);
    let err = |h: f64| {
        let n = (1.0 / h).round() as usize;
        let v = settle(r, mu, DragLaw::Stokes, h, n);
        (v[n - 1] / v0 - (1.0 - (-1.0f64).exp())).abs()
    };
    let (e1, e2) = (err(2e-3), err(1e-3));
    assert!(e1 < 0.5 * 2e-3 * (-1.0f64).exp() * 1.05, "{e1}");
    let order = (e1 / e2).log2();
    assert!((order - 1.0).abs() < 0.05, "order {order} ({e1}, {e2})");
}

#[test]
fn schiller_naumann_terminal_velocity_at_reynolds_ten() {
    // A 0.8 mm sand grain in a 5 mPa s fluid: Re = 10.5 at terminal velocity, which is 57 % of
    // the Stokes value (0.0656 vs 0.115 m/s): the test tells the laws apart.
    let (r, mu) = (4e-4, 5e-3);
    let v_sn = schiller_naumann_terminal(r, mu);
    let re = RHO_F * v_sn * 2.0 * r / mu;
    assert!((5.0..20.0).contains(&re), "Re = {re}");
    let params = QuiescentDragParams {
        viscosity_pa_s: mu,
        ..Default::default()
    };
    let lib = hfdem_lubrication::drag::terminal_speed(&params, r, RHO_P, G);
    assert!((lib / v_sn - 1.0).abs() < 1e-14, "{lib} vs {v_sn}");
    assert!(v_sn < 0.6 * stokes_v0(r, mu));
    // The steady state of the implicit update is exact whatever the step: tau/20 and 5 tau. The
    // transient decays at least as fast as in Stokes flow (f >= 1); 2000 steps of tau/20 leave
    // exp(-100) of it. The tolerance is round-off: about 20 rounding errors of 1e-16 through the
    // contraction, and the bisection of the reference to 1e-16.
    for (h, n) in [(0.05, 2000), (5.0, 200)] {
        let v = settle(r, mu, DragLaw::SchillerNaumann, h, n);
        let vt = *v.last().unwrap();
        assert!(
            (vt / v_sn - 1.0).abs() < 1e-12,
            "dt = {h} tau: {vt} vs {v_sn}"
        );
        assert!(
            v.windows(2).all(|w| w[1] >= w[0]) && v.iter().all(|&x| x <= v_sn * (1.0 + 1e-12)),
            "dt = {h} tau: the approach overshoots or turns back"
        );
    }
}

#[test]
fn drag_work_is_booked_and_buoyancy_is_conservative() {
    // Settling from rest under gravity and buoyancy (a constant force F_g = m a): the potential
    // lost, the kinetic energy and the drag work close leapfrog's own discrete energy identity,
    //   lost - KE - W_d = F_g . v_(N-1/2) dt - N dt^2 |F_g|^2 / (2 m),
    // exactly (to round-off): the kicks see F_g . v_(n-1/2) dt + dt^2 |F_g|^2 / (2 m) each, the
    // drifts F_g . v_(n+1/2) dt, and the drag removes what it books.
    let (r, mu) = (4e-4, 5e-3);
    let mut state = one_sphere(r, DVec2::ZERO);
    let drag = QuiescentDrag::new(QuiescentDragParams {
        viscosity_pa_s: mu,
        ..Default::default()
    });
    let probe = drag.clone();
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(Gravity),
        Box::new(drag),
        Box::new(Leapfrog::default()),
    ];
    let tau = RHO_P * (2.0 * r).powi(2) / (18.0 * mu);
    let dt = 1e-3 * tau;
    let n = 5000;
    let mut pipe = Pipeline::build(stages, TimeStepControl::Fixed(dt), &mut state).unwrap();
    let pot = |s: &State| s.gravity_potential_j() + probe.buoyancy_potential_j(s);
    let e0 = pot(&state);
    pipe.run_steps(&mut state, n).unwrap();
    let w = state.ledger.value(hfdem_lubrication::FLUID_DRAG);
    let lost = e0 - pot(&state);
    let ke = state.kinetic_energy_j();
    let m = state.particles.mass[0];
    let f_g = (m - RHO_F * 4.0 / 3.0 * PI * r.powi(3)) * state.gravity_m_s2;
    let identity = f_g.dot(state.particles.velocity[0]) * dt
        - n as f64 * dt * dt * f_g.length_squared() / (2.0 * m);
    assert!(
        (lost - ke - w - identity).abs() < 1e-10 * lost,
        "lost {lost}, KE {ke}, drag {w}, identity {identity}"
    );
    // by 5 tau the sphere is near its terminal velocity and most of the energy went to the drag
    assert!(w > 0.5 * lost, "drag {w} of {lost}");
}

#[test]
fn a_disk_or_a_bad_viscosity_is_rejected_by_name() {
    let mut state = State::new(vec![Material::default()]);
    state.particles.push(
        ParticleSpec {
            shape: ParticleShape::Disk,
            ..sphere(DVec2::ZERO, DVec2::ZERO, 1e-3)
        },
        RHO_P,
    );
    let mut drag = QuiescentDrag::new(QuiescentDragParams::default());
    let e = drag.setup(&mut state).unwrap_err().to_string();
    assert!(
        e.contains("particle 0 is a Disk") && e.contains("Sphere"),
        "{e}"
    );
    let mut state = one_sphere(1e-3, DVec2::ZERO);
    let mut drag = QuiescentDrag::new(QuiescentDragParams {
        viscosity_pa_s: -1.0,
        ..Default::default()
    });
    let e = drag.setup(&mut state).unwrap_err().to_string();
    assert!(
        e.contains("viscosity_pa_s = -1") && e.contains("> 0 Pa s"),
        "{e}"
    );
}

/// One kick of random forces: the accumulated forces before the stage (`other`), after it, and
/// the booked work.
fn kick(
    state: &mut State,
    params: QuiescentDragParams,
    other: &[DVec2],
    dt: f64,
) -> (Vec<DVec2>, f64) {
    let mut drag = QuiescentDrag::new(params);
    drag.setup(state).unwrap();
    state.clock.dt_s = dt;
    state.clock.previous_dt_s = dt;
    state.particles.force.copy_from_slice(other);
    // this kick's work alone
    state.ledger.set(hfdem_lubrication::FLUID_DRAG, 0.0);
    drag.run(state).unwrap();
    (
        state.particles.force.clone(),
        state.ledger.value(hfdem_lubrication::FLUID_DRAG),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Over random spheres, velocities, other forces, steps (1e-10..1 s), viscosities (1e-5..10
    /// Pa s) and fluid densities, one kick with the drag never ends faster than the same kick
    /// without it, never turns that velocity round, and books exactly the energy it removed.
    #[test]
    fn drag_never_adds_energy_nor_reverses(
        mu in (-5.0f64..1.0).prop_map(|e| 10f64.powf(e)),
        rho_f in 0.0f64..3000.0,
        dt in (-10.0f64..0.0).prop_map(|e| 10f64.powf(e)),
        stokes in any::<bool>(),
        buoyancy in any::<bool>(),
        grains in prop::collection::vec(
            (
                (-5.0f64..-2.0).prop_map(|e| 10f64.powf(e)),
                (-4.0f64..1.0).prop_map(|e| 10f64.powf(e)),
                0.0f64..std::f64::consts::TAU,
                (-8.0f64..2.0).prop_map(|e| 10f64.powf(e)),
                0.0f64..std::f64::consts::TAU,
            ),
            1..20,
        ),
    ) {
        let params = QuiescentDragParams {
            viscosity_pa_s: mu,
            fluid_density_kg_m3: rho_f,
            law: if stokes { DragLaw::Stokes } else { DragLaw::SchillerNaumann },
            buoyancy,
        };
        let mut state = State::new(vec![Material::default()]);
        state.gravity_m_s2 = DVec2::new(0.3, -G);
        let mut other = vec![];
        for (k, &(r, v, th, f, phi)) in grains.iter().enumerate() {
            let spec = sphere(
                DVec2::new(k as f64 * 0.1, 0.0),
                v * DVec2::from_angle(th),
                r,
            );
            let i = state.particles.push(spec, RHO_P);
            // a force of up to 100 times the weight
            other.push(f * state.particles.mass[i] * G * DVec2::from_angle(phi));
        }
        let (after, work) = kick(&mut state, params, &other, dt);
        let p = &state.particles;
        let mut removed = 0.0;
        for i in 0..p.len() {
            let buoy = if buoyancy {
                -rho_f * 4.0 / 3.0 * PI * p.radius[i].powi(3) * state.gravity_m_s2
            } else {
                DVec2::ZERO
            };
            let v_star = p.velocity[i] + (other[i] + buoy) * (p.inv_mass[i] * dt);
            let v_new = p.velocity[i] + after[i] * (p.inv_mass[i] * dt);
            // not faster (to the round-off of the kick), same direction
            let eps = 8.0 * f64::EPSILON * v_star.length_squared();
            prop_assert!(v_new.length_squared() <= v_star.length_squared() + eps,
                "particle {i}: |v'| = {} > |v*| = {}", v_new.length(), v_star.length());
            prop_assert!(v_new.dot(v_star) >= 0.0, "particle {i} reversed");
            let cross = (v_new.perp_dot(v_star)).abs();
            prop_assert!(cross <= 1e-12 * v_star.length_squared().max(1e-300), "particle {i} turned");
            removed += 0.5 * p.mass[i] * (v_star.length_squared() - v_new.length_squared());
        }
        prop_assert!(work >= 0.0);
        let scale = (0..p.len())
            .map(|i| 0.5 * p.mass[i] * (p.velocity[i] + (other[i]) * (p.inv_mass[i] * dt)).length_squared())
            .sum::<f64>()
            .max(work);
        prop_assert!((work - removed).abs() <= 1e-9 * scale + 1e-300,
            "booked {work}, removed {removed}");
    }

    /// Alone (no other force, no gravity), the drag only slows a particle down, along its
    /// velocity.
    #[test]
    fn alone_it_only_slows(
        mu in (-5.0f64..1.0).prop_map(|e| 10f64.powf(e)),
        dt in (-10.0f64..0.0).prop_map(|e| 10f64.powf(e)),
        speed in (-4.0f64..1.0).prop_map(|e| 10f64.powf(e)),
        r in (-5.0f64..-2.0).prop_map(|e| 10f64.powf(e)),
        th in 0.0f64..std::f64::consts::TAU,
    ) {
        let mut state = one_sphere(r, speed * DVec2::from_angle(th));
        state.gravity_m_s2 = DVec2::ZERO;
        let (after, _) = kick(&mut state, QuiescentDragParams { viscosity_pa_s: mu, ..Default::default() }, &[DVec2::ZERO], dt);
        let p = &state.particles;
        let v_new = p.velocity[0] + after[0] * (p.inv_mass[0] * dt);
        prop_assert!(v_new.length() <= p.velocity[0].length() * (1.0 + 4.0 * f64::EPSILON));
        prop_assert!(v_new.dot(p.velocity[0]) >= 0.0);
        // the force is the law at the new velocity
        let d = 2.0 * r;
        let re = RHO_F * v_new.length() * d / mu;
        let c = 3.0 * PI * mu * d * drag_factor(DragLaw::SchillerNaumann, re);
        let law = -c * v_new;
        // v' is recovered here as v + dt F / m, which carries the rounding of v (a few eps |v|)
        // however small v' is; the law's slope in v is at most 2c (d(s f)/ds <= 2 f)
        let rounding = 2.0 * c * 4.0 * f64::EPSILON * p.velocity[0].length();
        prop_assert!((after[0] - law).length() <= 1e-12 * law.length() + rounding,
            "{:?} vs {:?}", after[0], law);
    }
}

#[test]
fn same_bits_for_any_thread_count() {
    let build = || {
        let mut state = State::new(vec![Material::default()]);
        state.gravity_m_s2 = DVec2::new(0.0, -G);
        for k in 0..20_000 {
            let t = k as f64;
            let spec = sphere(
                DVec2::new(t * 1e-3, (t * 0.37).sin()),
                DVec2::new((t * 0.11).cos(), (t * 0.73).sin()) * (1.0 + (t * 0.05).sin()),
                1e-4 * (1.0 + 0.5 * (t * 0.3).cos()),
            );
            state.particles.push(spec, RHO_P);
        }
        state
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut state = build();
            let other: Vec<DVec2> = (0..state.particles.len())
                .map(|k| DVec2::new((k as f64).sin(), 0.0) * 1e-6)
                .collect();
            kick(&mut state, QuiescentDragParams::default(), &other, 1e-3)
        })
    };
    let (f1, w1) = run(1);
    let (f3, w3) = run(3);
    assert_eq!(w1.to_bits(), w3.to_bits());
    assert!(f1
        .iter()
        .zip(&f3)
        .all(|(a, b)| a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits()));
}

#[test]
fn a_force_stage_listed_after_the_drag_is_refused() {
    let mut state = one_sphere(4e-4, DVec2::ZERO);
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(QuiescentDrag::new(QuiescentDragParams::default())),
        Box::new(Gravity),
        Box::new(Leapfrog::default()),
    ];
    let e = Pipeline::build(stages, TimeStepControl::Fixed(1e-5), &mut state).unwrap_err();
    assert!(
        matches!(
            &e,
            hfdem_core::PipelineError::ReadBeforeWrite { reader, writer, .. }
                if reader == "quiescent-drag" && writer == "gravity"
        ),
        "{e}"
    );
}
