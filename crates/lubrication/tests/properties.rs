//! Properties of the lubrication film, as property tests over random scenes.
//!
//! - **Never adds energy.** One film kick (the film forces alone, applied over a leapfrog kick of
//!   any step from 1e-10 s to 1e-2 s) never raises the kinetic energy of a random cloud of
//!   particles in films with each other and with static walls, whatever the viscosity
//!   (1e-5..10 Pa s) and the speeds (up to 10 m/s); the ledger books exactly the energy removed.
//! - **Equal and opposite, central.** On an isolated pair the film forces are exact opposites and lie
//!   on the line of centres; over a cloud without walls they sum to zero and carry no moment.
//! - **No reversal.** An isolated pair (or a particle against a wall) never has its normal relative
//!   velocity reversed by the film in one step.
//! - **Thread count.** Two thread pools give the same bits.
//!
//! The dry limit (mu -> 0) and the extreme corners are in `dry_limit.rs` and `corners.rs`.

use hfdem_core::{cross, DVec2, Material, ParticleShape, ParticleSpec, Stage, State, Wall};
use hfdem_lubrication::{Lubrication, LubricationParams};
use proptest::prelude::*;

const A: f64 = 4e-4;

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

/// Runs the film stage once on `state` with step `dt` (forces cleared first); returns the stage.
fn film_kick(state: &mut State, params: LubricationParams, dt: f64) -> Lubrication {
    let mut stage = Lubrication::new(params);
    stage.setup(state).expect("valid set-up");
    state.clock.dt_s = dt;
    state.particles.clear_forces();
    state.walls.clear_reactions();
    stage.run(state).expect("film runs");
    stage
}

/// Kinetic energy after a kick of the accumulated forces over `dt` (translation only: the film
/// carries no torque).
fn kinetic_after_kick(state: &State, dt: f64) -> f64 {
    let p = &state.particles;
    (0..p.len())
        .filter(|&i| p.inv_mass[i] > 0.0)
        .map(|i| {
            let v = p.velocity[i] + p.force[i] * (p.inv_mass[i] * dt);
            0.5 * p.mass[i] * v.length_squared()
        })
        .sum()
}

fn kinetic(state: &State) -> f64 {
    let p = &state.particles;
    (0..p.len())
        .filter(|&i| p.inv_mass[i] > 0.0)
        .map(|i| 0.5 * p.mass[i] * p.velocity[i].length_squared())
        .sum()
}

#[derive(Debug, Clone)]
struct Scene {
    mu: f64,
    dt: f64,
    /// Shell thickness / A and minimum gap / shell thickness.
    delta_f: f64,
    hmin_f: f64,
    speed: f64,
    nx: usize,
    ny: usize,
    /// Per grain: radius factor, gap factor (of delta) to the right and above, velocity direction.
    grains: Vec<(f64, f64, f64, f64)>,
    walls: bool,
    polyline: bool,
    on_separation: bool,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        (-5.0f64..1.0).prop_map(|e| 10f64.powf(e)),
        (-10.0f64..-2.0).prop_map(|e| 10f64.powf(e)),
        0.02f64..0.3,
        1e-3f64..0.5,
        (-4.0f64..1.0).prop_map(|e| 10f64.powf(e)),
        1usize..6,
        1usize..5,
        prop::collection::vec(
            (
                0.9f64..1.0,
                -0.2f64..1.3,
                0.0f64..1.0,
                0.0f64..std::f64::consts::TAU,
            ),
            30,
        ),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(mu, dt, delta_f, hmin_f, speed, nx, ny, grains, walls, polyline, on_separation)| {
                Scene {
                    mu,
                    dt,
                    delta_f,
                    hmin_f,
                    speed,
                    nx,
                    ny,
                    grains,
                    walls,
                    polyline,
                    on_separation,
                }
            },
        )
}

impl Scene {
    fn params(&self) -> LubricationParams {
        let delta = self.delta_f * A;
        LubricationParams {
            viscosity_pa_s: self.mu,
            shell_thickness_m: delta,
            min_gap_m: self.hmin_f * delta,
            acts_on_separation: self.on_separation,
            margin_m: None,
        }
    }

    /// A jittered lattice whose neighbours sit at gaps of -0.2..1.3 delta (some overlap: the film
    /// must then stay off), inside a box of walls at gaps within the shell.
    fn build(&self) -> State {
        let delta = self.delta_f * A;
        let mut state = State::new(vec![Material::default()]);
        let pitch = 2.0 * A + 0.6 * delta;
        let mut k = 0;
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                let (rf, gap, vmag, dir) = self.grains[k % self.grains.len()];
                k += 1;
                let r = rf * A;
                // shrink or grow towards the lattice so that gaps vary around the shell
                let jitter = (gap - 0.3) * delta;
                let x = DVec2::new(ix as f64 * pitch + jitter, iy as f64 * pitch - 0.5 * jitter);
                let v = DVec2::new(dir.cos(), dir.sin()) * (vmag * self.speed);
                state.particles.push(sphere(x, v, r), 2650.0);
            }
        }
        if self.walls {
            let lo = DVec2::splat(-A - 0.5 * delta);
            let hi = DVec2::new(
                (self.nx - 1) as f64 * pitch + A + 0.5 * delta,
                (self.ny - 1) as f64 * pitch + A + 0.5 * delta,
            );
            let (x0, y0, x1, y1) = (lo.x - delta, lo.y - delta, hi.x + delta, hi.y + delta);
            if self.polyline {
                // the floor as a polyline with a vertex under every grain
                let verts: Vec<DVec2> = (0..=2 * self.nx)
                    .map(|q| DVec2::new(x0 + q as f64 * (x1 - x0) / (2 * self.nx) as f64, lo.y))
                    .collect();
                state.walls.push(Wall::polyline(verts, 0));
            } else {
                state
                    .walls
                    .push(Wall::segment(DVec2::new(x0, lo.y), DVec2::new(x1, lo.y), 0));
            }
            state
                .walls
                .push(Wall::segment(DVec2::new(x0, hi.y), DVec2::new(x1, hi.y), 0));
            state
                .walls
                .push(Wall::segment(DVec2::new(lo.x, y0), DVec2::new(lo.x, y1), 0));
            state
                .walls
                .push(Wall::segment(DVec2::new(hi.x, y0), DVec2::new(hi.x, y1), 0));
        }
        state
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// The film kick never raises the kinetic energy, for any step, and the ledger books the loss.
    #[test]
    fn film_never_adds_energy(sc in scene()) {
        let mut state = sc.build();
        let ke0 = kinetic(&state);
        let stage = film_kick(&mut state, sc.params(), sc.dt);
        let ke1 = kinetic_after_kick(&state, sc.dt);
        let booked = state.ledger.value(hfdem_lubrication::LUBRICATION);
        // round-off: the velocities are summed and squared in f64
        let eps = 1e-12 * ke0;
        prop_assert!(ke1 <= ke0 + eps, "KE {ke0:e} -> {ke1:e} ({} films)", stage.active_films());
        prop_assert!(booked >= -eps, "booked {booked:e}");
        let loss = ke0 - ke1;
        prop_assert!((booked - loss).abs() <= 1e-9 * ke0 + 1e-300,
            "booked {booked:e} vs kinetic-energy loss {loss:e} (KE0 {ke0:e})");
        prop_assert!(state.ledger.value(hfdem_particles::WALL_WORK) == 0.0);
    }

    /// Without walls the film forces sum to zero and carry no moment.
    #[test]
    fn film_forces_balance(sc in scene()) {
        let sc = Scene { walls: false, ..sc };
        let mut state = sc.build();
        let stage = film_kick(&mut state, sc.params(), sc.dt);
        let p = &state.particles;
        let fmax = p.force.iter().map(|f| f.length()).fold(0.0, f64::max);
        let sum: DVec2 = p.force.iter().copied().sum();
        let origin = p.position[0];
        let moment: f64 = (0..p.len()).map(|i| cross(p.position[i] - origin, p.force[i])).sum();
        let tol = 1e-12 * fmax * p.len() as f64;
        prop_assert!(sum.length() <= tol, "sum {sum:?} (max {fmax:e}, {} films)", stage.active_films());
        prop_assert!(moment.abs() <= tol * 100.0 * A, "moment {moment:e}");
        prop_assert!(p.torque.iter().all(|&t| t == 0.0));
    }

    /// An isolated pair: exact opposites on the line of centres, never a reversal of the normal
    /// relative velocity.
    #[test]
    fn isolated_pair(
        mu in (-5.0f64..1.0).prop_map(|e| 10f64.powf(e)),
        dt in (-10.0f64..-2.0).prop_map(|e| 10f64.powf(e)),
        gap_f in 1e-4f64..0.999,
        radii in (0.3f64..1.0, 0.3f64..1.0),
        va in (-10.0f64..10.0, -10.0f64..10.0),
        vb in (-10.0f64..10.0, -10.0f64..10.0),
        angle in 0.0f64..std::f64::consts::TAU,
        wall in any::<bool>(),
    ) {
        let params = LubricationParams { viscosity_pa_s: mu, ..Default::default() };
        let delta = params.shell_thickness_m;
        let n = DVec2::new(angle.cos(), angle.sin());
        let (ra, rb) = (radii.0 * A, radii.1 * A);
        let mut state = State::new(vec![Material::default()]);
        let xa = DVec2::new(1e-3, -2e-3);
        state.particles.push(sphere(xa, DVec2::from(va), ra), 2650.0);
        if wall {
            // a wall through the point at gap h from particle a, perpendicular to n
            let cp = xa + n * (ra + gap_f * delta);
            let t = DVec2::new(-n.y, n.x);
            state.walls.push(Wall::segment(cp - t * 1e-2, cp + t * 1e-2, 0));
        } else {
            let xb = xa + n * (ra + rb + gap_f * delta);
            state.particles.push(sphere(xb, DVec2::from(vb), rb), 1500.0);
        }
        let u0 = if wall {
            -DVec2::from(va).dot(n)
        } else {
            (DVec2::from(vb) - DVec2::from(va)).dot(n)
        };
        let stage = film_kick(&mut state, params, dt);
        prop_assert_eq!(stage.active_films(), 1);
        let p = &state.particles;
        let fa = p.force[0];
        prop_assert!(cross(fa, n).abs() <= 1e-12 * fa.length(), "not central: {fa:?}");
        let u1 = if wall {
            prop_assert_eq!(state.walls.list[0].reaction_n, -fa);
            -(p.velocity[0] + fa * (p.inv_mass[0] * dt)).dot(n)
        } else {
            prop_assert_eq!(p.force[1], -fa);
            let v0 = p.velocity[0] + fa * (p.inv_mass[0] * dt);
            let v1 = p.velocity[1] + p.force[1] * (p.inv_mass[1] * dt);
            (v1 - v0).dot(n)
        };
        prop_assert!(u1 * u0 >= -1e-12 * u0 * u0, "u {u0:e} -> {u1:e}");
        prop_assert!(u1.abs() <= u0.abs() * (1.0 + 1e-12), "u {u0:e} -> {u1:e}");
    }
}

/// The same scene on one and on two worker threads gives the same bits (a lattice large enough for
/// several chunks of pairs and particles).
#[test]
fn same_bits_for_any_thread_count() {
    let sc = Scene {
        mu: 0.01,
        dt: 1e-7,
        delta_f: 0.1,
        hmin_f: 0.01,
        speed: 0.5,
        nx: 80,
        ny: 70,
        grains: (0..97)
            .map(|k| {
                let s = (k as f64 * 0.618).fract();
                (
                    0.97 + 0.03 * s,
                    1.2 * (k as f64 * 0.381).fract(),
                    s,
                    6.0 * s,
                )
            })
            .collect(),
        walls: true,
        polyline: true,
        on_separation: true,
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut state = sc.build();
            let stage = film_kick(&mut state, sc.params(), sc.dt);
            assert!(stage.active_films() > 3000, "{}", stage.active_films());
            let bits: Vec<u64> = state
                .particles
                .force
                .iter()
                .flat_map(|f| [f.x.to_bits(), f.y.to_bits()])
                .collect();
            (
                bits,
                state.ledger.value(hfdem_lubrication::LUBRICATION).to_bits(),
            )
        })
    };
    assert_eq!(run(1), run(2));
}

/// A sphere above a vertex of a straight polyline feels one film, the same as above a segment.
#[test]
fn polyline_vertex_carries_one_film() {
    let params = LubricationParams::default();
    let gap = 0.3 * params.shell_thickness_m;
    let force_on = |wall: Wall, x: f64| {
        let mut state = State::new(vec![Material::default()]);
        state.walls.push(wall);
        state.particles.push(
            sphere(DVec2::new(x, A + gap), DVec2::new(0.0, -0.1), A),
            2650.0,
        );
        let stage = film_kick(&mut state, params, 1e-7);
        (stage.active_films(), state.particles.force[0])
    };
    let seg = force_on(
        Wall::segment(DVec2::new(-1e-2, 0.0), DVec2::new(1e-2, 0.0), 0),
        0.0,
    );
    let verts: Vec<DVec2> = (0..=20)
        .map(|k| DVec2::new(-1e-2 + k as f64 * 1e-3, 0.0))
        .collect();
    let at_vertex = force_on(Wall::polyline(verts.clone(), 0), 0.0);
    let mid = force_on(Wall::polyline(verts, 0), 0.5e-3);
    assert_eq!(seg.0, 1);
    assert_eq!(at_vertex.0, 1);
    assert_eq!(mid.0, 1);
    assert!((at_vertex.1 - seg.1).length() <= 1e-12 * seg.1.length());
    assert!((mid.1 - seg.1).length() <= 1e-12 * seg.1.length());
    assert!(seg.1.y > 0.0, "the film resists the approach: {:?}", seg.1);
    // a V-shaped valley: two faces, two films
    let valley = Wall::polyline(
        vec![
            DVec2::new(-1e-2, 1e-2),
            DVec2::new(0.0, 0.0),
            DVec2::new(1e-2, 1e-2),
        ],
        0,
    );
    let mut state = State::new(vec![Material::default()]);
    state.walls.push(valley);
    let y = (A + gap) * std::f64::consts::SQRT_2;
    state
        .particles
        .push(sphere(DVec2::new(0.0, y), DVec2::new(0.0, -0.1), A), 2650.0);
    let stage = film_kick(&mut state, params, 1e-7);
    assert_eq!(stage.active_films(), 2);
}

/// A bad parameter fails the set-up with its name and range.
#[test]
fn bad_parameters_fail_the_setup() {
    let mut state = State::new(vec![Material::default()]);
    for (params, field) in [
        (
            LubricationParams {
                viscosity_pa_s: -1e-3,
                ..Default::default()
            },
            "viscosity_pa_s",
        ),
        (
            LubricationParams {
                min_gap_m: 1.0,
                ..Default::default()
            },
            "min_gap_m",
        ),
        (
            LubricationParams {
                shell_thickness_m: 0.0,
                ..Default::default()
            },
            "shell_thickness_m",
        ),
        (
            LubricationParams {
                margin_m: Some(-1.0),
                ..Default::default()
            },
            "margin_m",
        ),
    ] {
        let err = Lubrication::new(params).setup(&mut state).unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
        assert!(err.to_string().contains("valid range"), "{err}");
    }
}

/// A sphere between two walls, both within its shell, moving towards one of them: with a stiff
/// film each wall's implicit damper alone would stop the motion, and the two together (were each
/// treated as if alone) would reverse it. The mass split keeps the kick dissipative: the normal
/// velocity keeps its sign and the kinetic energy drops, for any step.
#[test]
fn squeezed_between_two_walls_never_reverses() {
    let params = LubricationParams {
        viscosity_pa_s: 10.0,
        ..Default::default()
    };
    let delta = params.shell_thickness_m;
    for &dt in &[1e-9, 1e-7, 1e-5, 1e-3] {
        for &(below, above) in &[(0.5, 0.5), (0.01, 0.9), (0.9, 0.002)] {
            let mut state = State::new(vec![Material::default()]);
            let (y0, y1) = (0.0, 2.0 * A + (below + above) * delta);
            state.walls.push(Wall::segment(
                DVec2::new(-1e-2, y0),
                DVec2::new(1e-2, y0),
                0,
            ));
            state.walls.push(Wall::segment(
                DVec2::new(-1e-2, y1),
                DVec2::new(1e-2, y1),
                0,
            ));
            let v0 = DVec2::new(0.3, -2.0);
            state
                .particles
                .push(sphere(DVec2::new(0.0, A + below * delta), v0, A), 2650.0);
            let ke0 = kinetic(&state);
            let stage = film_kick(&mut state, params, dt);
            assert_eq!(stage.active_films(), 2);
            let v1 = state.particles.velocity[0]
                + state.particles.force[0] * (state.particles.inv_mass[0] * dt);
            assert!(
                v1.y <= 0.0 && v1.y >= v0.y,
                "dt {dt:e}: vy {} -> {}",
                v0.y,
                v1.y
            );
            assert_eq!(v1.x, v0.x, "the film is purely normal");
            let ke1 = kinetic_after_kick(&state, dt);
            assert!(ke1 <= ke0, "dt {dt:e}: KE {ke0:e} -> {ke1:e}");
            let booked = state.ledger.value(hfdem_lubrication::LUBRICATION);
            assert!(
                (booked - (ke0 - ke1)).abs() <= 1e-9 * ke0,
                "{booked:e} vs {:e}",
                ke0 - ke1
            );
        }
    }
}
