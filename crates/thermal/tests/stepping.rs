//! The stepping modes of the conduction stage: sub-cycling (an update every n pipeline steps
//! over n dt) against the every-step explicit update, and backward Euler on a bonded chain of
//! disks with held ends against the transient of a finite bar.
//!
//! The chain: `M + 1` disks of radius `r` in a row, neighbours bonded (pipe length `L = 2 r`,
//! conductance `G = 1 / (eta L)`), each of heat capacity `C = m c`; the end disks 0 and `M` held
//! at `T_h`, the others starting at `T_0`. The chain of reservoirs is the semi-discrete bar
//! `C du_j/dt = G (u_(j-1) - 2 u_j + u_(j+1))`, `u = T - T_h`, `u_0 = u_M = 0`, whose exact
//! solution is the discrete Fourier series
//!
//! ```text
//! u_j(t) = sum_(k=1)^(M-1) b_k exp(-lambda_k t) sin(k pi j / M),
//! lambda_k = (4 G / C) sin^2(k pi / (2 M)),   b_k = (2 / M) sum_(j=1)^(M-1) u_j(0) sin(k pi j / M);
//! ```
//!
//! backward Euler replaces `exp(-lambda_k t)` by `(1 + lambda_k dt)^(-t / dt)`. Its continuum
//! limit is the bar of length `l = M L` with held ends and diffusivity `D = G L^2 / C`:
//!
//! ```text
//! u(x, t) = sum_(k odd) (4 u_0 / (k pi)) sin(k pi x / l) exp(-D (k pi / l)^2 t).
//! ```

mod common;

use hfdem_core::{Pipeline, StageList, State, TimeStepControl};
use hfdem_thermal::{
    Conduction, ConductionParams, ParticleSet, PipeResistance, Scheme, ThermalBoundary,
    ThermalState,
};
use std::f64::consts::PI;

const R: f64 = 1e-3;
/// `eta = sqrt(3) / (k L)` at k = 3 W/(m K), the hexagonal lattice's value.
fn eta() -> f64 {
    3f64.sqrt() / (3.0 * 2.0 * R)
}

/// A hexagonal lattice of `nx` by `ny` disks, touching neighbours bonded (`ny = 1`: a chain).
fn lattice(nx: usize, ny: usize) -> State {
    common::hex_lattice(nx, ny, R, 1e7, |_, _| false)
}

fn params(scheme: Scheme, every_steps: u32, boundaries: Vec<ThermalBoundary>) -> ConductionParams {
    ConductionParams {
        resistance: PipeResistance::Uniform {
            eta_k_per_w_m: eta(),
        },
        initial_kelvin: 300.0,
        boundaries,
        scheme,
        every_steps,
        ..Default::default()
    }
}

/// Temperatures after `steps` fixed steps `dt`.
fn run(mut state: State, p: ConductionParams, dt: f64, steps: u64) -> (Vec<f64>, u64, u64) {
    let mut stages = StageList::new();
    let key = stages.add(Conduction::new(p));
    let mut pipe = Pipeline::build(stages, TimeStepControl::Fixed(dt), &mut state).unwrap();
    pipe.run_steps(&mut state, steps).unwrap();
    let s = pipe.get(key);
    (
        state
            .resources
            .get::<ThermalState>()
            .unwrap()
            .kelvin
            .clone(),
        s.updates(),
        s.symbolic_analyses(),
    )
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// 5 x 4 block, bottom row held at 400 K, a flux out of the top row.
fn block_boundaries() -> Vec<ThermalBoundary> {
    vec![
        ThermalBoundary::held(ParticleSet::List((0..5).collect()), 400.0),
        ThermalBoundary::flux(ParticleSet::List((15..20).collect()), -20.0),
    ]
}

#[test]
fn the_sub_cycled_bound_is_the_explicit_bound_over_n() {
    let control = TimeStepControl::Auto {
        safety_factor: 1.0,
        every_steps: 10,
    };
    let mut bounds = Vec::new();
    for n in [1u32, 8] {
        let mut state = lattice(5, 4);
        let mut stages = StageList::new();
        stages.add(Conduction::new(params(
            Scheme::ForwardEuler,
            n,
            block_boundaries(),
        )));
        Pipeline::build(stages, control, &mut state).unwrap();
        bounds.push((state.clock.dt_s, state.clock.dt_bound.clone()));
    }
    assert!(
        (bounds[1].0 * 8.0 / bounds[0].0 - 1.0).abs() < 1e-15,
        "{bounds:?}"
    );
    assert!(
        bounds[1].1.contains("over 8 sub-cycled steps"),
        "{}",
        bounds[1].1
    );
    // backward Euler bounds nothing: a pipeline of it alone needs a given step
    let mut state = lattice(5, 4);
    let mut stages = StageList::new();
    stages.add(Conduction::new(params(
        Scheme::BackwardEuler,
        1,
        Vec::new(),
    )));
    assert!(Pipeline::build(stages, control, &mut state).is_err());
}

#[test]
fn sub_cycled_and_every_step_explicit_agree_to_first_order_in_dt() {
    // explicit bound of the block: an interior disk, m c / (6 G)
    let mass = common::DENSITY_KG_M3 * PI * R * R;
    let bound = mass * 1050.0 / (6.0 / (eta() * 2.0 * R));
    let n = 8u32;
    let t_end = 24.0 * bound;
    let mut diffs = Vec::new();
    for refine in [1u64, 2, 4] {
        let dt = 0.9 * bound / n as f64 / refine as f64;
        // a whole number of sub-cycles
        let steps = n as u64 * (t_end / (n as f64 * dt)).round() as u64;
        let b = block_boundaries();
        let (every, u1, _) = run(
            lattice(5, 4),
            params(Scheme::ForwardEuler, 1, b.clone()),
            dt,
            steps,
        );
        let (sub, un, _) = run(lattice(5, 4), params(Scheme::ForwardEuler, n, b), dt, steps);
        assert_eq!((u1, un), (steps, steps / n as u64));
        diffs.push(max_diff(&every, &sub));
    }
    // the field moves by up to 100 K; the two differ by O((n - 1) dt): within 1 % of that at
    // the coarsest step (measured 0.50, 0.27, 0.13 K), halving with the step
    eprintln!("sub-cycled (n = 8) vs every step, max |dT| at dt, dt/2, dt/4: {diffs:?} K");
    assert!(diffs[0] < 1.0, "{diffs:?}");
    for w in diffs.windows(2) {
        let ratio = w[0] / w[1];
        assert!((1.8..2.2).contains(&ratio), "ratio {ratio}: {diffs:?}");
    }
}

/// The chain's exact semi-discrete solution (or backward Euler's, `be_dt`), at the disks.
fn chain_modal(m: usize, c: f64, g: f64, u0: f64, t: f64, be_dt: Option<f64>) -> Vec<f64> {
    let mut u = vec![0.0; m + 1];
    for k in 1..m {
        let s = |j: usize| (k as f64 * PI * j as f64 / m as f64).sin();
        let b: f64 = (1..m).map(|j| u0 * s(j)).sum::<f64>() * 2.0 / m as f64;
        let lambda = 4.0 * g / c * (k as f64 * PI / (2.0 * m as f64)).sin().powi(2);
        let decay = match be_dt {
            None => (-lambda * t).exp(),
            Some(dt) => (1.0 + lambda * dt).powf(-(t / dt).round()),
        };
        for (j, uj) in u.iter_mut().enumerate() {
            *uj += b * decay * s(j);
        }
    }
    u
}

fn chain_run(m: usize, dt: f64, t: f64) -> (Vec<f64>, u64) {
    let ends = vec![
        ThermalBoundary::held(ParticleSet::List(vec![0]), 400.0),
        ThermalBoundary::held(ParticleSet::List(vec![m as u32]), 400.0),
    ];
    let (kelvin, _, analyses) = run(
        lattice(m + 1, 1),
        params(Scheme::BackwardEuler, 1, ends),
        dt,
        (t / dt).round() as u64,
    );
    (kelvin.iter().map(|k| k - 400.0).collect(), analyses)
}

#[test]
fn backward_euler_on_a_chain_is_its_modal_form_and_first_order_in_dt() {
    let m = 20usize;
    let c = common::DENSITY_KG_M3 * PI * R * R * 1050.0;
    let g = 1.0 / (eta() * 2.0 * R);
    let explicit_bound = c / (2.0 * g);
    let t = 40.0 * explicit_bound;
    let exact = chain_modal(m, c, g, -100.0, t, None);
    let mut errors = Vec::new();
    // steps of 4 down to 0.5 explicit bounds: backward Euler is stable at any of them
    for dt in [4.0, 2.0, 1.0, 0.5].map(|f| f * explicit_bound) {
        let (u, analyses) = chain_run(m, dt, t);
        assert_eq!(analyses, 1, "the pattern does not change: one analysis");
        // the solve reproduces backward Euler's own modal form to round-off
        let be = chain_modal(m, c, g, -100.0, t, Some(dt));
        assert!(max_diff(&u, &be) < 1e-9, "{}", max_diff(&u, &be));
        // no overshoot past the held temperature, no new extremum
        assert!(u.iter().all(|&x| (-100.0..=0.0).contains(&x)));
        errors.push(max_diff(&u, &exact));
    }
    eprintln!("backward Euler vs exact chain at dt = 4, 2, 1, 0.5 x m c / 2G: {errors:?} K");
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!((1.8..2.3).contains(&ratio), "ratio {ratio}: {errors:?}");
    }
}

#[test]
fn backward_euler_on_a_chain_follows_the_finite_bar_fourier_series() {
    // the continuum bar: D = G L^2 / C, l = M L, u_0 = -100 K
    let m = 20usize;
    let l = 2.0 * R;
    let c = common::DENSITY_KG_M3 * PI * R * R * 1050.0;
    let g = 1.0 / (eta() * 2.0 * R);
    let d = g * l * l / c;
    let len = m as f64 * l;
    let bar = |x: f64, t: f64| -> f64 {
        (0..2000)
            .map(|q| {
                let k = (2 * q + 1) as f64;
                -400.0 / (k * PI)
                    * (k * PI * x / len).sin()
                    * (-d * (k * PI / len).powi(2) * t).exp()
            })
            .sum()
    };
    let t_diff = len * len / d;
    let mut worst = Vec::new();
    for frac in [0.02, 0.05, 0.1] {
        let t = frac * t_diff;
        let dt = t / 400.0;
        let (u, _) = chain_run(m, dt, t);
        let e = (0..=m)
            .map(|j| (u[j] - bar(j as f64 * l, t)).abs())
            .fold(0.0, f64::max);
        worst.push(e);
    }
    eprintln!("backward Euler chain (M = 20) vs the bar's Fourier series at t = 0.02, 0.05, 0.1 l^2/D: {worst:?} K of 100");
    assert!(worst.iter().all(|&e| e < 1.0), "{worst:?}");
}
