//! Conservation laws of the dry DEM engine, as property tests over random particle clouds and as
//! focused wall tests.
//!
//! - Isolated clouds (no walls, gravity or damping; friction on) conserve linear momentum and the
//!   discretely conserved angular momentum of [`State::angular_momentum`] to round-off.
//! - Elastic frictionless clouds conserve energy with an error that shrinks with the step at the
//!   second order of the leapfrog scheme.
//! - The pair law obeys Newton's third law, including the moment balance about any origin, and the
//!   contact stage's forces sum to zero.
//! - A disk bouncing on a segment keeps its energy within the leapfrog bound, a disk sliding on a
//!   finely segmented straight polyline feels no vertex bumps, and a disk in a V-shaped valley has
//!   two contacts; a disk right above a vertex of a turned wall gets one (regression test).
//!
//! Each property test prints its worst observed margin (error / tolerance); run with
//! `cargo test -p hfdem-particles --test conservation -- --nocapture` to see them.

use hfdem_core::{
    cross, DVec2, Material, ParticleShape, ParticleSpec, Pipeline, Stage, State, TimeStepControl,
    Wall,
};
use hfdem_particles::law::{linear_pair, Body, MixedLaw};
use hfdem_particles::{Gravity, Leapfrog, LinearContact, LinearContactParams};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{TestCaseError, TestRunner};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::f64::consts::PI;

const EPS: f64 = f64::EPSILON;
/// Reference radius, m.
const R0: f64 = 1e-3;

// ---------------------------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------------------------

/// Runs `test` on `cases` random values of `strategy` (`PROPTEST_CASES` overrides the count; a
/// failure is shrunk and reported with its input) and prints, per named metric, the largest value
/// the test returned over all cases: the observed margins (error / tolerance and the like).
fn property<S: Strategy>(
    name: &str,
    cases: u32,
    strategy: S,
    test: impl Fn(S::Value) -> Result<Vec<(&'static str, f64)>, TestCaseError>,
) -> BTreeMap<&'static str, f64> {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    let worst = RefCell::new(BTreeMap::<&'static str, f64>::new());
    let config = ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let mut runner = TestRunner::new(config);
    let result = runner.run(&strategy, |value| {
        for (metric, v) in test(value)? {
            let mut w = worst.borrow_mut();
            let e = w.entry(metric).or_insert(f64::NEG_INFINITY);
            *e = e.max(v);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    let worst = worst.into_inner();
    for (metric, v) in &worst {
        eprintln!("{name}: max over {cases} cases of {metric} = {v:.3e}");
    }
    worst
}

fn materials(friction: bool) -> Vec<Material> {
    vec![
        Material {
            density_kg_m3: 2650.0,
            normal_stiffness_n_m: 1e6,
            shear_stiffness_n_m: 0.7e6,
            friction: if friction { 0.5 } else { 0.0 },
        },
        Material {
            density_kg_m3: 1500.0,
            normal_stiffness_n_m: 2e6,
            shear_stiffness_n_m: 1.5e6,
            friction: if friction { 0.3 } else { 0.0 },
        },
    ]
}

/// Contact and leapfrog only: no gravity stage, no damping unless `params` asks for it.
fn pipeline(state: &mut State, params: LinearContactParams, dt: f64) -> Pipeline {
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(LinearContact::new(params)),
        Box::new(Leapfrog::default()),
    ];
    Pipeline::build(stages, TimeStepControl::Fixed(dt), state).unwrap()
}

fn gravity_pipeline(state: &mut State, dt: f64) -> Pipeline {
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(Gravity),
        Box::new(LinearContact::new(LinearContactParams::default())),
        Box::new(Leapfrog::default()),
    ];
    Pipeline::build(stages, TimeStepControl::Fixed(dt), state).unwrap()
}

fn one_disk(mat: Material, x: DVec2, v: DVec2) -> State {
    let mut state = State::new(vec![mat]);
    state.particles.push(
        ParticleSpec {
            position: x,
            velocity: v,
            spin: 0.0,
            radius_m: R0,
            material: 0,
            shape: ParticleShape::Disk,
            fixed: false,
        },
        mat.density_kg_m3,
    );
    state
}

// ---------------------------------------------------------------------------------------------
// Random clouds
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
struct Grain {
    /// Radius / R0.
    rf: f64,
    /// Offset from the lattice site, in units of the jitter amplitude.
    jitter: (f64, f64),
    /// Velocity in units of the cloud's velocity scale.
    vel: (f64, f64),
    /// Rim speed `w r` in units of the velocity scale.
    spin: f64,
    material: u16,
}

fn grain() -> impl Strategy<Value = Grain> {
    (
        0.5f64..1.0,
        (-1.0f64..1.0, -1.0f64..1.0),
        (-1.0f64..1.0, -1.0f64..1.0),
        -1.0f64..1.0,
        0u16..2,
    )
        .prop_map(|(rf, jitter, vel, spin, material)| Grain {
            rf,
            jitter,
            vel,
            spin,
            material,
        })
}

#[derive(Debug, Clone)]
struct Cloud {
    grains: Vec<Grain>,
    /// Spheres (proppant) or disks (rock) for the whole cloud.
    sphere: bool,
    /// Corner of the lattice, m: the cloud sits away from the origin the momenta are taken about.
    origin: (f64, f64),
    /// Inward velocity: each grain would cover this fraction of its distance to the centre.
    converge: f64,
}

fn cloud(n: std::ops::Range<usize>) -> impl Strategy<Value = Cloud> {
    (
        prop::collection::vec(grain(), n),
        any::<bool>(),
        (-0.2f64..0.2, -0.2f64..0.2),
        0.0f64..1.0,
    )
        .prop_map(|(grains, sphere, origin, converge)| Cloud {
            grains,
            sphere,
            origin,
            converge,
        })
}

/// How a cloud is laid out and run.
#[derive(Debug, Clone, Copy)]
struct Layout {
    friction: bool,
    /// Lattice pitch / R0 (radii are 0.5..1 R0, so a pitch under 2 makes initial overlaps).
    pitch: f64,
    /// Jitter amplitude / R0.
    jitter: f64,
    /// Time step as a fraction of `sqrt(m_min / k_max)`.
    dt_factor: f64,
    /// Steps of the run; velocities are scaled so that a grain crosses about one pitch in it.
    steps: usize,
}

/// Lays the cloud on a jittered square lattice. Returns the state and the time step.
fn build(c: &Cloud, l: Layout) -> (State, f64) {
    let mats = materials(l.friction);
    let mut state = State::new(mats.clone());
    let shape = if c.sphere {
        ParticleShape::Sphere
    } else {
        ParticleShape::Disk
    };
    let cols = (c.grains.len() as f64).sqrt().ceil() as usize;
    let pitch = l.pitch * R0;
    let origin = DVec2::new(c.origin.0, c.origin.1);
    let centre = origin + DVec2::splat(0.5 * (cols as f64 - 1.0) * pitch);
    let m_min = c
        .grains
        .iter()
        .map(|g| shape.mass_kg(g.rf * R0, mats[g.material as usize].density_kg_m3))
        .fold(f64::INFINITY, f64::min);
    let k_max = mats
        .iter()
        .flat_map(|a| mats.iter().map(move |b| a.mix(b)))
        .map(|(kn, ks, _)| kn.max(ks))
        .fold(0.0, f64::max);
    let dt = l.dt_factor * (m_min / k_max).sqrt();
    let span = l.steps as f64 * dt;
    let u = pitch / span;
    for (k, g) in c.grains.iter().enumerate() {
        let site = DVec2::new((k % cols) as f64, (k / cols) as f64) * pitch;
        let x = origin + site + DVec2::new(g.jitter.0, g.jitter.1) * (l.jitter * R0);
        let v = DVec2::new(g.vel.0, g.vel.1) * u - (x - centre) * (c.converge / span);
        let r = g.rf * R0;
        state.particles.push(
            ParticleSpec {
                position: x,
                velocity: v,
                spin: g.spin * u / r,
                radius_m: r,
                material: g.material,
                shape,
                fixed: false,
            },
            mats[g.material as usize].density_kg_m3,
        );
    }
    (state, dt)
}

/// The forces and moments of the step just taken (`x`: positions at its start) sum to zero
/// within `FORCE_SUM_TOL_EPS` machine epsilons of their scale (the sum of the contact forces'
/// magnitudes, and of their moment arms and torques); `f_worst` and `m_worst` keep the largest
/// sums as fractions of those tolerances.
fn balance(
    state: &State,
    x: &[DVec2],
    f_worst: &mut f64,
    m_worst: &mut f64,
) -> Result<(), TestCaseError> {
    let p = &state.particles;
    let (mut sum, mut moment) = (DVec2::ZERO, 0.0);
    for ((f, t), x) in p.force.iter().zip(&p.torque).zip(x) {
        sum += *f;
        moment += cross(*x, *f) + t;
    }
    let cl = &state.contacts;
    let (mut f_scale, mut m_scale) = (0.0, 0.0);
    for k in 0..cl.len() {
        let (i, j) = (cl.i[k] as usize, cl.j[k] as usize);
        let f = cl.force_on_j_n[k].length();
        f_scale += 2.0 * f;
        m_scale += f * (x[i].length() + x[j].length())
            + cl.torque_n_m[k][0].abs()
            + cl.torque_n_m[k][1].abs();
    }
    let f_tol = FORCE_SUM_TOL_EPS * EPS * f_scale;
    let m_tol = FORCE_SUM_TOL_EPS * EPS * m_scale;
    prop_assert!(
        sum.length() <= f_tol,
        "sum of forces {sum:?} N, tolerance {f_tol:.3e}"
    );
    prop_assert!(
        moment.abs() <= m_tol,
        "sum of moments {moment:.3e} N m, tolerance {m_tol:.3e}"
    );
    if f_scale > 0.0 {
        *f_worst = f_worst.max(sum.length() / f_tol);
        *m_worst = m_worst.max(moment.abs() / m_tol);
    }
    Ok(())
}

/// Round-off scales of the momenta: `sum m |v|` and `sum m |x| |v| + I |w|`.
fn momentum_scales(s: &State) -> (f64, f64) {
    let p = &s.particles;
    let mut lin = 0.0;
    let mut ang = 0.0;
    for i in 0..p.len() {
        lin += p.mass[i] * p.velocity[i].length();
        ang += p.mass[i] * p.position[i].length() * p.velocity[i].length()
            + p.inertia[i] * p.spin[i].abs();
    }
    (lin, ang)
}

// ---------------------------------------------------------------------------------------------
// Momentum
// ---------------------------------------------------------------------------------------------

/// Relative momentum error allowed after `MOMENTUM_STEPS` steps. Each step rounds every position
/// and velocity (relative error ~eps), so the momenta drift like a random walk of ~eps per step and
/// particle: ~sqrt(2000) eps ~ 1e-14 expected, 2000 eps ~ 4e-13 at worst.
const MOMENTUM_TOL: f64 = 1e-12;
const MOMENTUM_STEPS: usize = 2000;

#[test]
fn isolated_frictional_clouds_conserve_linear_and_angular_momentum() {
    let layout = Layout {
        friction: true,
        pitch: 2.2,
        jitter: 0.15,
        // k_max bounds kn and ks; the rotational mode of a frictional contact is stiffer by
        // 1 + m r^2 / I <= 3.5 and a grain may have several contacts: stay far below 2 / omega.
        dt_factor: 0.026,
        steps: MOMENTUM_STEPS,
    };
    let slipping = RefCell::new((0usize, 0usize, 0usize));
    let worst = property("momentum", 128, cloud(6..40), |c| {
        let (mut state, dt) = build(&c, layout);
        let mut pipe = pipeline(&mut state, LinearContactParams::default(), dt);
        let p0 = state.linear_momentum();
        let l0 = state.angular_momentum();
        let (mut p_scale, mut l_scale) = momentum_scales(&state);
        let (mut p_err, mut l_err) = (0.0f64, 0.0f64);
        let mut touched = false;
        for _ in 0..layout.steps {
            pipe.step(&mut state).unwrap();
            let (a, b) = momentum_scales(&state);
            p_scale = p_scale.max(a);
            l_scale = l_scale.max(b);
            p_err = p_err.max((state.linear_momentum() - p0).length());
            l_err = l_err.max((state.angular_momentum() - l0).abs());
            touched |= state.contacts.active_count() > 0;
        }
        prop_assert!(
            p_err <= MOMENTUM_TOL * p_scale,
            "linear momentum drifted by {p_err:.3e} kg m/s, sum m|v| = {p_scale:.3e}"
        );
        prop_assert!(
            l_err <= MOMENTUM_TOL * l_scale,
            "angular momentum drifted by {l_err:.3e} kg m^2/s, sum m|x||v| + I|w| = {l_scale:.3e}"
        );
        let rel = |err: f64, scale: f64| if scale > 0.0 { err / scale } else { 0.0 };
        let (p_rel, l_rel) = (rel(p_err, p_scale), rel(l_err, l_scale));
        let mut s = slipping.borrow_mut();
        s.0 += 1;
        s.1 += touched as usize;
        s.2 += (state.ledger.value(hfdem_particles::FRICTION) > 0.0) as usize;
        Ok(vec![
            ("linear error / tolerance", p_rel / MOMENTUM_TOL),
            ("angular error / tolerance", l_rel / MOMENTUM_TOL),
            ("linear error / eps", p_rel / EPS),
            ("angular error / eps", l_rel / EPS),
        ])
    });
    let (cases, touched, slipped) = slipping.into_inner();
    eprintln!("momentum: {touched} of {cases} clouds had contacts, {slipped} had Coulomb slip");
    assert!(worst.len() == 4);
    // The property must have been exercised: contacts and slip in most clouds.
    assert!(
        2 * touched > cases && 2 * slipped > cases,
        "{touched} / {slipped} of {cases}"
    );
}

// ---------------------------------------------------------------------------------------------
// Energy
// ---------------------------------------------------------------------------------------------

/// Elastic energy `kn d^2 / 2` of the active particle-particle contacts (overlaps at `x_n`, as the
/// contact stage left them in the last step).
fn strain_energy(s: &State) -> f64 {
    let c = &s.contacts;
    let (m, mat) = (&s.materials, &s.particles.material);
    (0..c.len())
        .filter(|&k| c.overlap_m[k] > 0.0)
        .map(|k| {
            let kn = m[mat[c.i[k] as usize] as usize]
                .mix(&m[mat[c.j[k] as usize] as usize])
                .0;
            0.5 * kn * c.overlap_m[k].powi(2)
        })
        .sum()
}

/// Kinetic energy at the integer step `n`, from the half-step velocities `v_(n-1/2)` (`prev`) and
/// `v_(n+1/2)` (in the state): `v_n = (v_(n-1/2) + v_(n+1/2)) / 2`.
fn synchronous_kinetic(s: &State, v_prev: &[DVec2], w_prev: &[f64]) -> f64 {
    let p = &s.particles;
    (0..p.len())
        .map(|i| {
            let v = 0.5 * (v_prev[i] + p.velocity[i]);
            let w = 0.5 * (w_prev[i] + p.spin[i]);
            0.5 * p.mass[i] * v.length_squared() + 0.5 * p.inertia[i] * w * w
        })
        .sum()
}

const ENERGY_LAYOUT: Layout = Layout {
    friction: false,
    // Radii <= R0, pitch 2.2 R0 and jitter 0.05 R0: no overlap at the start, so the initial
    // energy is exactly kinetic.
    pitch: 2.2,
    jitter: 0.05,
    dt_factor: 0.1,
    steps: 1500,
};

/// Runs the frictionless cloud over the same span of time with `dt / refine`; returns the largest
/// relative energy error `|E_n - E_0| / E_0` over the run, `(omega h)^2` with `omega^2` the largest
/// `kn (1/m_i + 1/m_j)` of the cloud, and whether any contact happened.
fn energy_error(c: &Cloud, refine: usize) -> (f64, f64, bool) {
    let (mut state, dt) = build(c, ENERGY_LAYOUT);
    let h = dt / refine as f64;
    let p = &state.particles;
    let mut omega2: f64 = 0.0;
    for i in 0..p.len() {
        for j in 0..p.len() {
            let kn = state.materials[p.material[i] as usize]
                .mix(&state.materials[p.material[j] as usize])
                .0;
            omega2 = omega2.max(kn * (p.inv_mass[i] + p.inv_mass[j]));
        }
    }
    let mut pipe = pipeline(&mut state, LinearContactParams::default(), h);
    let e0 = state.kinetic_energy_j();
    if e0 == 0.0 {
        return (0.0, omega2 * h * h, false);
    }
    let mut worst: f64 = 0.0;
    let mut touched = false;
    for _ in 0..ENERGY_LAYOUT.steps * refine {
        let v_prev = state.particles.velocity.clone();
        let w_prev = state.particles.spin.clone();
        pipe.step(&mut state).unwrap();
        let e = synchronous_kinetic(&state, &v_prev, &w_prev) + strain_energy(&state);
        worst = worst.max((e - e0).abs() / e0);
        touched |= state.contacts.active_count() > 0;
    }
    assert_eq!(state.ledger.value(hfdem_particles::FRICTION), 0.0);
    assert_eq!(state.ledger.value(hfdem_particles::DAMPING), 0.0);
    (worst, omega2 * h * h, touched)
}

/// Energy error envelope, in units of `(omega h)^2`. Leapfrog exactly conserves
/// `v_(n-1/2) M v_(n+1/2) / 2 + U(x_n)` while a fixed set of linear springs is engaged (up to the
/// turning of the contact normals); it jumps by at most `(omega h)^2 / 4` of the pair's normal
/// kinetic energy when a contact closes or opens (closing loses, opening gains), and the
/// synchronous energy measured here exceeds it by `(omega h)^2 / 4` of the strain energy at most.
/// One event can cost `(omega h)^2 / 4` of the total energy; this envelope allows the same for a
/// whole run of a few dozen collisions whose errors partly cancel (observed: up to 0.52 of it over
/// 1500 clouds). A first-order or inconsistent scheme exceeds it at the finer steps.
const ENERGY_BOUND_PER_OMEGA_H2: f64 = 0.25;

#[test]
fn elastic_frictionless_clouds_conserve_energy_to_second_order() {
    let layout = ENERGY_LAYOUT;
    assert!(layout.dt_factor <= 0.1);
    property("energy", 64, cloud(4..25), |c| {
        let runs = [1usize, 2, 4].map(|refine| energy_error(&c, refine));
        prop_assume!(runs[0].2, "no collision");
        let mut margins = vec![];
        for (k, &(err, omega_h2, _)) in runs.iter().enumerate() {
            let bound = ENERGY_BOUND_PER_OMEGA_H2 * omega_h2;
            prop_assert!(
                err <= bound,
                "dt/{}: energy error {err:.3e} above (omega h)^2 / 4 = {bound:.3e}",
                1 << k
            );
            margins.push(("energy error / bound (any dt)", err / bound));
        }
        // Quartering the step must shrink the error. Second order gives ~16 on average, but one
        // cloud's ratio is noisy (see the ensemble test below, which checks the order itself).
        let shrink = runs[0].0 / runs[2].0;
        prop_assert!(
            shrink >= 2.0,
            "quartering dt shrank the energy error only {shrink:.2}x: {:.3e} {:.3e} {:.3e}",
            runs[0].0,
            runs[1].0,
            runs[2].0
        );
        margins.push(("2 / shrink(dt -> dt/4)", 2.0 / shrink));
        margins.push(("energy error at dt", runs[0].0));
        Ok(margins)
    });
}

/// The observed order of the energy error, averaged over a fixed ensemble of clouds. One cloud's
/// error ratio is noisy (where in a step each contact opens and closes changes with `dt`), but the
/// mean of `log2(err(h) / err(h/2))` over 16 clouds and two halvings is 2 for a second-order scheme
/// (its spread per sample is ~0.55, so ~0.1 for the mean) and 1 for a first-order one.
#[test]
fn energy_error_is_second_order_on_average() {
    let mut runner = TestRunner::deterministic();
    let strategy = cloud(4..25);
    let mut orders = vec![];
    while orders.len() < 32 {
        let c = strategy.new_tree(&mut runner).unwrap().current();
        let e = [1usize, 2, 4].map(|refine| energy_error(&c, refine));
        if !e[0].2 {
            continue;
        }
        orders.push((e[0].0 / e[1].0).log2());
        orders.push((e[1].0 / e[2].0).log2());
    }
    let n = orders.len() as f64;
    let mean = orders.iter().sum::<f64>() / n;
    let sd = (orders.iter().map(|o| (o - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    eprintln!(
        "energy order over {} halvings: mean {mean:.3}, sd {sd:.3}, min {:.3}, max {:.3}",
        orders.len(),
        orders.iter().copied().fold(f64::INFINITY, f64::min),
        orders.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    );
    assert!(
        (1.6..=2.4).contains(&mean),
        "mean observed order {mean:.3} (sd {sd:.3}), expected 2"
    );
}

// ---------------------------------------------------------------------------------------------
// Newton's third law
// ---------------------------------------------------------------------------------------------

fn body() -> impl Strategy<Value = Body> {
    (
        (-0.5f64..0.5, -0.5f64..0.5),
        (-2.0f64..2.0, -2.0f64..2.0),
        -500.0f64..500.0,
        0.2e-3f64..3e-3,
        prop_oneof![Just(0.0), 10.0f64..1e6],
    )
        .prop_map(|(x, v, w, r, inv_m)| Body {
            x: DVec2::new(x.0, x.1),
            v: DVec2::new(v.0, v.1),
            w,
            r,
            inv_m,
        })
}

#[derive(Debug, Clone)]
struct PairCase {
    a: Body,
    b: Body,
    /// Direction from a to b, rad.
    dir: f64,
    /// Centre distance / (ra + rb).
    gap: f64,
    /// Contact kn, ks (N/m), friction, normal and shear damping ratios.
    law: (f64, f64, f64, f64, f64),
    /// Shear history in units of `kn * 1e-4 m`.
    history: (f64, f64),
    dt: f64,
    /// `b` is a wall point (radius 0, infinite mass).
    wall: bool,
}

fn pair_case() -> impl Strategy<Value = PairCase> {
    (
        body(),
        body(),
        0.0f64..std::f64::consts::TAU,
        0.3f64..1.1,
        (
            1e4f64..1e8,
            1e4f64..1e8,
            0.0f64..1.0,
            0.0f64..0.9,
            0.0f64..0.9,
        ),
        (-1.0f64..1.0, -1.0f64..1.0),
        1e-8f64..1e-5,
        any::<bool>(),
    )
        .prop_map(|(a, b, dir, gap, law, history, dt, wall)| PairCase {
            a,
            b,
            dir,
            gap,
            law,
            history,
            dt,
            wall,
        })
}

/// Moment balance of one evaluation, to this many eps of `|F| (|xa| + |xb|) + |ta| + |tb|`: the
/// two cross products cancel to ~eps |x| |F| each, and `ta + tb = -(ra + rb - d) m` equals the
/// moment of the pair of forces up to the rounding of `d` and of `cross(n, Fn n)`.
const MOMENT_TOL_EPS: f64 = 8.0;

#[test]
fn linear_pair_obeys_newtons_third_law_with_zero_total_moment() {
    property("pair moment", 20_000, pair_case(), |c| {
        let mut a = c.a;
        let mut b = c.b;
        if c.wall {
            b.r = 0.0;
            b.inv_m = 0.0;
            b.w = 0.0;
        }
        b.x = a.x + DVec2::from_angle(c.dir) * (c.gap * (a.r + b.r));
        if a.inv_m == 0.0 && b.inv_m == 0.0 {
            a.inv_m = 1.0;
        }
        let (kn, ks, mu, bn, bs) = c.law;
        // Two equal materials of twice the stiffness mix to kn, ks in series.
        let mat = Material {
            density_kg_m3: 1.0,
            normal_stiffness_n_m: 2.0 * kn,
            shear_stiffness_n_m: 2.0 * ks,
            friction: mu,
        };
        let law = MixedLaw::new(&mat, &mat, bn, bs);
        // A shear history lies in the previous tangent plane, close to the current one.
        let n = (b.x - a.x).normalize();
        let mut shear = DVec2::new(c.history.0, c.history.1) * (kn * 1e-4);
        shear -= n * shear.dot(n);
        shear += n * (1e-3 * shear.length());
        let h0 = shear.length();
        let f = linear_pair(&law, &a, &b, &mut shear, c.dt);
        if f.overlap <= 0.0 {
            prop_assert_eq!(f.on_b, DVec2::ZERO);
            prop_assert_eq!((f.torque_a, f.torque_b), (0.0, 0.0));
            return Ok(vec![]);
        }
        prop_assert!(f.on_b.is_finite() && f.on_b != DVec2::ZERO);
        // The force on a is -on_b by construction; the moment of the pair (-F at xa, F at xb)
        // plus both torques must vanish about the origin (so about any point).
        let total = cross(a.x, -f.on_b) + cross(b.x, f.on_b) + f.torque_a + f.torque_b;
        let scale =
            f.on_b.length() * (a.x.length() + b.x.length()) + f.torque_a.abs() + f.torque_b.abs();
        let tol = MOMENT_TOL_EPS * EPS * scale;
        prop_assert!(
            total.abs() <= tol,
            "total moment {total:.3e} N m, tolerance {tol:.3e}"
        );
        // The shear force obeys Coulomb and is turned into the tangent plane (to the rounding of
        // the projections of the history and of the relative velocity).
        let limit = law.mu * law.kn * f.overlap;
        prop_assert!(shear.length() <= limit * (1.0 + 4.0 * EPS));
        let vrel = (b.v - a.v).length() + a.w.abs() * a.r + b.w.abs() * b.r;
        let normal_tol = 8.0 * EPS * (h0 + law.ks * vrel * c.dt);
        prop_assert!(
            shear.dot(n).abs() <= normal_tol,
            "shear {shear:?} has a normal part {:.3e}, tolerance {normal_tol:.3e}",
            shear.dot(n)
        );
        Ok(vec![
            ("moment / tolerance", total.abs() / tol),
            ("moment / (eps scale)", total.abs() / (EPS * scale)),
        ])
    });
}

/// Sum of particle forces, and of moments about the origin, to this many eps of the sum of
/// `|F|` (resp. `|F| (|xi| + |xj|) + |ti| + |tj|`) over the contacts: each particle adds its
/// contacts' forces one by one, rounding each partial sum.
const FORCE_SUM_TOL_EPS: f64 = 16.0;

#[test]
fn contact_stage_forces_sum_to_zero() {
    let layout = Layout {
        friction: true,
        pitch: 1.8,
        jitter: 0.15,
        dt_factor: 0.02,
        steps: 400,
    };
    let strategy = (cloud(2..60), 0.0f64..0.9, 0.0f64..0.9);
    property(
        "force sum",
        64,
        strategy,
        |(c, normal_damping_ratio, shear_damping_ratio)| {
            let (mut state, dt) = build(&c, layout);
            let params = LinearContactParams {
                normal_damping_ratio,
                shear_damping_ratio,
                ..Default::default()
            };
            let mut pipe = pipeline(&mut state, params, dt);
            let (mut f_worst, mut m_worst) = (0.0f64, 0.0f64);
            for _ in 0..100 {
                let x = state.particles.position.clone();
                pipe.step(&mut state).unwrap();
                balance(&state, &x, &mut f_worst, &mut m_worst)?;
            }
            Ok(vec![
                ("force sum / tolerance", f_worst),
                ("moment sum / tolerance", m_worst),
            ])
        },
    );
}

/// Particles per parallel task of the contact stage (and per chunk of the neighbour build):
/// the clouds above stay inside one.
fn block() -> usize {
    hfdem_particles::PAIR_BLOCK_PARTICLES.max(hfdem_particles::neighbors::CHUNK)
}

/// The sums of [`contact_stage_forces_sum_to_zero`] and the momenta of
/// [`isolated_frictional_clouds_conserve_linear_and_angular_momentum`], on clouds of 2 to 3
/// blocks of particles: the pair list is split into tasks at block boundaries, the pairs whose
/// particles lie in different blocks are gathered in a second pass, and a lost or doubled pair
/// there would unbalance the forces. Each case must have such pairs in contact.
#[test]
fn clouds_spanning_several_pair_blocks_balance_forces_and_momentum() {
    // As in contact_stage_forces_sum_to_zero: velocities scaled to 400 steps, 40 of them run.
    let layout = Layout {
        friction: true,
        pitch: 1.8,
        jitter: 0.15,
        dt_factor: 0.02,
        steps: 400,
    };
    let b = block();
    // The inward velocity grows with the distance from the centre: over ~35 pitches here, so it
    // is scaled down to a grain at the edge covering at most one pitch in the 400 steps.
    let strategy = (cloud(2 * b + b / 8..3 * b), 0.0f64..0.9).prop_map(|(mut c, beta)| {
        c.converge /= 0.5 * (c.grains.len() as f64).sqrt();
        (c, beta)
    });
    let crossing = RefCell::new(Vec::new());
    property(
        "several blocks",
        12,
        strategy,
        |(c, normal_damping_ratio)| {
            let (mut state, dt) = build(&c, layout);
            let params = LinearContactParams {
                normal_damping_ratio,
                ..Default::default()
            };
            let mut pipe = pipeline(&mut state, params, dt);
            let (p0, l0) = (state.linear_momentum(), state.angular_momentum());
            let (mut p_scale, mut l_scale) = momentum_scales(&state);
            let (mut f_worst, mut m_worst) = (0.0f64, 0.0f64);
            let mut across = 0usize;
            for _ in 0..layout.steps / 10 {
                let x = state.particles.position.clone();
                pipe.step(&mut state).unwrap();
                balance(&state, &x, &mut f_worst, &mut m_worst)?;
                let cl = &state.contacts;
                for k in 0..cl.len() {
                    let (i, j) = (cl.i[k] as usize, cl.j[k] as usize);
                    across += (i / b != j / b && cl.overlap_m[k] > 0.0) as usize;
                }
                let (a, b) = momentum_scales(&state);
                p_scale = p_scale.max(a);
                l_scale = l_scale.max(b);
            }
            let p_err = (state.linear_momentum() - p0).length();
            let l_err = (state.angular_momentum() - l0).abs();
            prop_assert!(
                p_err <= MOMENTUM_TOL * p_scale,
                "linear momentum drifted by {p_err:.3e} kg m/s, sum m|v| = {p_scale:.3e}"
            );
            prop_assert!(
                l_err <= MOMENTUM_TOL * l_scale,
                "angular momentum drifted by {l_err:.3e} kg m^2/s, sum m|x||v| + I|w| = {l_scale:.3e}"
            );
            crossing
                .borrow_mut()
                .push((state.particles.len().div_ceil(b), across));
            Ok(vec![
                ("force sum / tolerance", f_worst),
                ("moment sum / tolerance", m_worst),
                (
                    "linear momentum error / tolerance",
                    p_err / (MOMENTUM_TOL * p_scale),
                ),
                (
                    "angular momentum error / tolerance",
                    l_err / (MOMENTUM_TOL * l_scale),
                ),
            ])
        },
    );
    let crossing = crossing.into_inner();
    eprintln!("several blocks: (blocks, touching pair-steps across blocks) per cloud {crossing:?}");
    assert!(
        crossing
            .iter()
            .all(|&(blocks, across)| blocks >= 3 && across > 0),
        "every cloud must span 3 blocks and touch across them: {crossing:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// Walls
// ---------------------------------------------------------------------------------------------

/// A frictionless disk bounces off a long straight segment: normal to it, the contact is a linear
/// spring. Leapfrog conserves `m v_(n-1/2) v_(n+1/2) / 2 + k d_n^2 / 2` exactly while it is engaged;
/// closing it at a fraction `s` of a step changes that by `-(omega h)^2 s (1 - s)` of the incoming
/// normal kinetic energy, opening it by `+(omega h)^2 s' (1 - s')` of the outgoing one. So with
/// `B = (omega h)^2 / 4` the rebound energy error is at most `B / (1 - B)` of the normal kinetic
/// energy, for every step size (second order). Tangentially nothing acts.
#[test]
fn disk_bouncing_on_a_segment_keeps_its_energy() {
    let strategy = (-1.4f64..1.4, 0.1f64..2.0, 0.02f64..0.3);
    property("segment bounce", 192, strategy, |(angle, speed, frac)| {
        let mat = Material {
            friction: 0.0,
            ..Material::default()
        };
        let kn = mat.mix(&mat).0;
        let m = ParticleShape::Disk.mass_kg(R0, mat.density_kg_m3);
        let omega = (kn / m).sqrt();
        let dir = DVec2::new(angle.sin(), -angle.cos());
        let v0 = dir * speed;
        let x0 = DVec2::new(0.0, R0) - dir * (3.0 * R0);
        let mut margins = vec![];
        for refine in [1.0, 2.0, 4.0] {
            let mut state = one_disk(mat, x0, v0);
            state.walls.push(Wall::segment(
                DVec2::new(-0.1, 0.0),
                DVec2::new(0.1, 0.0),
                0,
            ));
            let dt = frac / omega / refine;
            let mut pipe = pipeline(&mut state, LinearContactParams::default(), dt);
            let e0 = state.kinetic_energy_j();
            let steps = (8.0 * R0 / speed / dt) as usize;
            let mut touched = false;
            for _ in 0..steps {
                pipe.step(&mut state).unwrap();
                touched |= state.walls.list[0].reaction_n != DVec2::ZERO;
            }
            let x = state.particles.position[0];
            let v = state.particles.velocity[0];
            prop_assert!(touched && x.y > R0 && v.y > 0.0, "no rebound: {x:?} {v:?}");
            prop_assert!(
                (v.x - v0.x).abs() <= 1e-12 * speed,
                "tangential {v:?} {v0:?}"
            );
            let normal_ke = 0.5 * m * v0.y * v0.y;
            let err = (state.kinetic_energy_j() - e0).abs() / normal_ke;
            let b = (omega * dt).powi(2) / 4.0;
            let bound = b / (1.0 - b);
            prop_assert!(
                err <= bound,
                "dt = {dt:.3e}: rebound energy error {err:.3e} of the normal kinetic energy, bound {bound:.3e}"
            );
            margins.push(("energy error / bound", err / bound));
        }
        Ok(margins)
    });
}

/// Hitting the end cap of a segment: a central force about the end point, whose normal turns
/// during the impact, so the one-dimensional bound above is no longer exact. The two kinks cost
/// at most `(omega h)^2 / 4` each of the (radial part of the) kinetic energy; the envelope allows
/// `(omega h)^2 / 2` of the whole kinetic energy (observed: up to 0.49 of it over 1500 impacts).
#[test]
fn disk_hitting_a_segment_end_keeps_its_energy() {
    let strategy = (-1.4f64..1.4, 0.9f64..1.3, 0.1f64..2.0, 0.02f64..0.3);
    property(
        "segment end",
        192,
        strategy,
        |(angle, xoff, speed, frac)| {
            let mat = Material {
                friction: 0.0,
                ..Material::default()
            };
            let kn = mat.mix(&mat).0;
            let m = ParticleShape::Disk.mass_kg(R0, mat.density_kg_m3);
            let omega = (kn / m).sqrt();
            let half = 5.0 * R0;
            let dir = DVec2::new(angle.sin(), -angle.cos());
            let x0 = DVec2::new(xoff * half, R0) - dir * (3.0 * R0);
            let mut margins = vec![];
            for refine in [1.0, 2.0, 4.0] {
                let mut state = one_disk(mat, x0, dir * speed);
                state.walls.push(Wall::segment(
                    DVec2::new(-half, 0.0),
                    DVec2::new(half, 0.0),
                    0,
                ));
                let dt = frac / omega / refine;
                let mut pipe = pipeline(&mut state, LinearContactParams::default(), dt);
                let e0 = state.kinetic_energy_j();
                let steps = (8.0 * R0 / speed / dt) as usize;
                for _ in 0..steps {
                    pipe.step(&mut state).unwrap();
                }
                let x = state.particles.position[0];
                let gap = x.distance(DVec2::new(x.x.clamp(-half, half), 0.0));
                prop_assert!(gap > R0, "still in contact: {x:?}");
                let err = (state.kinetic_energy_j() - e0).abs() / e0;
                let bound = (omega * dt).powi(2) / 2.0;
                prop_assert!(
                    err <= bound,
                    "dt = {dt:.3e}: energy error {err:.3e}, bound (omega dt)^2/2 = {bound:.3e}"
                );
                margins.push(("energy error / (omega dt)^2/2", err / bound));
            }
            Ok(margins)
        },
    );
}

/// Frictionless sliding at the exact equilibrium overlap, under a gravity normal to a straight
/// polyline of `seg`-long collinear segments, the whole set-up turned by `angle` (so that, unless
/// `angle` is 0, the vertices are rounded off the line by ~eps |x|). The disk starts above the
/// point `start * seg` past a vertex. Returns the largest `|N - mg| / mg`, `|Ft| / mg` and
/// `|vt - vt0| / vt0` over `steps` steps (all of the travel if `None`), and the normal-force
/// round-off scale `eps L / overlap` (positions of size `L` are rounded to eps L).
fn slide(
    seg: f64,
    overlap_frac: f64,
    angle: f64,
    start: f64,
    steps: Option<usize>,
) -> (f64, f64, f64, f64) {
    let mat = Material {
        friction: 0.0,
        ..Material::default()
    };
    let kn = mat.mix(&mat).0;
    let m = ParticleShape::Disk.mass_kg(R0, mat.density_kg_m3);
    let overlap = overlap_frac * R0;
    let g = kn * overlap / m;
    let (along, up) = (
        DVec2::from_angle(angle),
        DVec2::from_angle(angle + 0.5 * PI),
    );
    let vt = 0.3;
    let travel = 3.0 * R0;
    let nseg = ((travel + 4.0 * R0) / seg).ceil() as usize;
    let verts = (0..=nseg)
        .map(|k| along * (-2.0 * R0 + k as f64 * seg))
        .collect();
    let x0 = along * (start * seg) + up * (R0 - overlap);
    let mut state = one_disk(mat, x0, along * vt);
    state.gravity_m_s2 = -up * g;
    state.walls.push(Wall::polyline(verts, 0));
    let dt = 0.05 * (m / kn).sqrt();
    let mut pipe = gravity_pipeline(&mut state, dt);
    let steps = steps.unwrap_or((travel / vt / dt) as usize);
    assert!(travel > seg && vt * dt < seg);
    let (mut normal, mut tangential, mut speed) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..steps {
        pipe.step(&mut state).unwrap();
        // The reaction is the force of the disk on the wall: m g at equilibrium.
        let r = state.walls.list[0].reaction_n;
        normal = normal.max((-r.dot(up) - m * g).abs() / (m * g));
        tangential = tangential.max(r.dot(along).abs() / (m * g));
        speed = speed.max((state.particles.velocity[0].dot(along) - vt).abs() / vt);
    }
    let size = if angle == 0.0 { R0 } else { 5.0 * R0 };
    (normal, tangential, speed, EPS * size / overlap)
}

/// Segment lengths (in R0) and overlaps (in R0) of the sliding tests. The contact patch's half
/// width is `sqrt(2 r overlap)`: 0.014 to 0.14 R0, so the finer walls have several vertices under
/// the disk at once.
const SLIDE_SEGMENTS: [f64; 6] = [2.0, 0.5, 0.1, 0.05, 0.02, 0.01];
const SLIDE_OVERLAPS: [f64; 3] = [1e-4, 1e-3, 1e-2];

#[test]
fn frictionless_sliding_on_a_segmented_straight_wall_has_no_vertex_bumps() {
    let mut worst = [0.0f64; 3];
    for angle_deg in [0.0, 17.0, -121.0] {
        for seg in SLIDE_SEGMENTS {
            for overlap in SLIDE_OVERLAPS {
                let angle = angle_deg * PI / 180.0;
                let (normal, tangential, speed, roundoff) =
                    slide(seg * R0, overlap, angle, 0.37, None);
                let what =
                    format!("wall at {angle_deg} deg, segments {seg} R0, overlap {overlap} R0");
                // The normal force is constant to the rounding of the overlap, nothing acts along
                // the wall and the sliding speed does not change.
                let n_tol = 8.0 * roundoff;
                assert!(
                    normal <= n_tol,
                    "{what}: normal force off by {normal:.3e} of mg (tolerance {n_tol:.1e})"
                );
                assert!(
                    tangential <= 1e-12,
                    "{what}: tangential force {tangential:.3e} of mg"
                );
                assert!(
                    speed <= 1e-12,
                    "{what}: sliding speed changed by {speed:.3e}"
                );
                worst[0] = worst[0].max(normal / n_tol);
                worst[1] = worst[1].max(tangential / 1e-12);
                worst[2] = worst[2].max(speed / 1e-12);
            }
        }
    }
    eprintln!(
        "sliding: max normal error / tol {:.3e}, tangential force / tol {:.3e}, speed change / tol {:.3e}",
        worst[0], worst[1], worst[2]
    );
}

/// Drives the stages by hand (as `Pipeline::step` does) so that the contact stage's wall contacts
/// stay readable.
struct Driver {
    gravity: Gravity,
    contact: LinearContact,
    leapfrog: Leapfrog,
}

impl Driver {
    fn new(state: &mut State, params: LinearContactParams, leapfrog: Leapfrog, dt: f64) -> Self {
        let mut d = Self {
            gravity: Gravity,
            contact: LinearContact::new(params),
            leapfrog,
        };
        d.contact.setup(state).unwrap();
        d.leapfrog.setup(state).unwrap();
        state.clock.dt_s = dt;
        d
    }

    fn step(&mut self, state: &mut State) {
        state.particles.clear_forces();
        state.walls.clear_reactions();
        self.gravity.run(state).unwrap();
        self.contact.run(state).unwrap();
        self.leapfrog.run(state).unwrap();
        state.clock.step += 1;
        state.clock.time_s += state.clock.dt_s;
    }

    /// (feature, force on the particle) of the active wall contacts.
    fn wall_contacts(&self) -> Vec<(u32, DVec2)> {
        let w = &self.contact.walls;
        (0..w.particle.len())
            .filter(|&a| w.active[a])
            .map(|a| (w.feature[a], w.force_on_particle[a]))
            .collect()
    }
}

/// V-shaped valley of half-angle `90 deg - theta` (flanks rising at `theta`), vertex at the origin.
fn valley(theta: f64, mat: u16) -> Wall {
    let l = 10.0 * R0;
    Wall::polyline(
        vec![
            DVec2::new(-l * theta.cos(), l * theta.sin()),
            DVec2::ZERO,
            DVec2::new(l * theta.cos(), l * theta.sin()),
        ],
        mat,
    )
}

#[test]
fn disk_resting_in_a_v_valley_has_two_contacts() {
    for theta_deg in [5.0, 20.0, 45.0, 70.0] {
        let theta: f64 = theta_deg * PI / 180.0;
        let mat = Material {
            friction: 0.0,
            ..Material::default()
        };
        let kn = mat.mix(&mat).0;
        let m = ParticleShape::Disk.mass_kg(R0, mat.density_kg_m3);
        let g = 9.81;
        // Each flank pushes kn d along its normal (-sin, cos) / (sin, cos): 2 kn d cos = m g.
        let overlap = m * g / (2.0 * kn * theta.cos());
        let y0 = (R0 - overlap) / theta.cos();
        let mut state = one_disk(mat, DVec2::new(0.0, y0), DVec2::ZERO);
        state.gravity_m_s2 = DVec2::new(0.0, -g);
        state.walls.push(valley(theta, 0));
        let dt = 0.05 * (m / kn).sqrt();
        let mut d = Driver::new(
            &mut state,
            LinearContactParams::default(),
            Leapfrog::default(),
            dt,
        );
        for step in 0..200 {
            d.step(&mut state);
            let c = d.wall_contacts();
            assert_eq!(
                c.iter().map(|c| c.0).collect::<Vec<_>>(),
                vec![0, 1],
                "theta {theta_deg} deg, step {step}: contacts {c:?}"
            );
            let expected = [
                DVec2::new(theta.sin(), theta.cos()) * (kn * overlap),
                DVec2::new(-theta.sin(), theta.cos()) * (kn * overlap),
            ];
            for (k, &(_, f)) in c.iter().enumerate() {
                let tol = 1e-9 * m * g;
                assert!(
                    f.distance(expected[k]) <= tol,
                    "theta {theta_deg} deg, step {step}: flank {k} force {f:?}, expected {:?}",
                    expected[k]
                );
            }
        }
        let x = state.particles.position[0];
        assert!(
            x.distance(DVec2::new(0.0, y0)) <= 1e-9 * R0,
            "moved to {x:?}"
        );
    }
}

/// A disk dropped off-centre into a frictional valley with damping settles on both flanks.
#[test]
fn disk_dropped_into_a_v_valley_settles_on_both_flanks() {
    let theta: f64 = 30.0 * PI / 180.0;
    let mat = Material::default();
    let kn = mat.mix(&mat).0;
    let m = ParticleShape::Disk.mass_kg(R0, mat.density_kg_m3);
    let mut state = one_disk(mat, DVec2::new(0.4 * R0, 3.0 * R0), DVec2::new(-0.05, 0.0));
    state.gravity_m_s2 = DVec2::new(0.0, -9.81);
    state.walls.push(valley(theta, 0));
    let dt = 0.05 * (m / kn).sqrt();
    let params = LinearContactParams {
        normal_damping_ratio: 0.3,
        shear_damping_ratio: 0.3,
        ..Default::default()
    };
    let leapfrog = Leapfrog {
        local_damping: 0.3,
        ..Default::default()
    };
    let mut d = Driver::new(&mut state, params, leapfrog, dt);
    for _ in 0..40_000 {
        d.step(&mut state);
    }
    let c = d.wall_contacts();
    assert_eq!(
        c.iter().map(|c| c.0).collect::<Vec<_>>(),
        vec![0, 1],
        "contacts {c:?}"
    );
    // At rest the two flank forces carry the weight.
    let total: DVec2 = c.iter().map(|c| c.1).sum();
    let weight = m * 9.81;
    assert!(
        total.distance(DVec2::new(0.0, weight)) <= 1e-6 * weight,
        "flank forces {c:?} sum to {total:?}, weight {weight:.6e} N"
    );
    assert!(state.particles.velocity[0].length() < 1e-6);
}

/// Regression: a disk whose centre projects onto a vertex of a turned straight polyline (here:
/// placed right above it) got the same contact twice. The projection parameters on the two
/// segments round to `1 - eps` and `+eps` rather than to exactly 1 and 0, so both counted as
/// interior contacts and the `t == 0` / `t == 1` de-duplication did not apply: the normal force
/// doubled for that step (`|N - mg| = 1.000 mg`). `wall_pairs` now merges coinciding contact
/// points of neighbouring features.
#[test]
fn disk_right_above_a_vertex_of_a_turned_wall_has_one_contact() {
    let angle = -121.0 * PI / 180.0;
    for seg in [0.02, 0.1, 0.5] {
        let (normal, _, _, roundoff) = slide(seg * R0, 1e-3, angle, 0.0, Some(1));
        assert!(
            normal <= 8.0 * roundoff,
            "segments {seg} R0: normal force off by {normal:.3e} of mg"
        );
    }
}
