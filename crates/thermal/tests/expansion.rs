//! Thermal expansion (thesis Eqs. 2.40-2.41) of a bonded hexagonal lattice of disks, with the
//! parallel-bond stage and the leapfrog integrator (local damping 0.7), the temperatures raised
//! uniformly by the test (no conduction: the expansion stage alone is under test).
//!
//! The lattice: disks of radius `r` = 1 mm, spacing `L = 2 r`, every touching pair bonded
//! (`Rb = r`, `kn_b = ks_b` = 1e12 Pa/m, so per bond `K = kn_b A = kn_b 2 Rb t` = 2e9 N/m for
//! `t` = 1 m). The affine (homogeneous) field is the exact equilibrium of this lattice (every
//! node is a centre of symmetry, and a symmetric strain puts no torque on a node), and its
//! elastic constants are `mu = (sqrt(3) / 4) (K_n + K_s)`, `lambda = (sqrt(3) / 4) (K_n - K_s)`:
//! with `K_n = K_s = K`, `lambda = 0`, so `nu = 0` and `E = 2 mu = sqrt(3) K` (2D, per metre of
//! depth), the same for plane stress and plane strain.
//!
//! - Free heating by `dT`: the radii grow by `alpha R dT` and every bond's rest length by
//!   `alpha L dT`, so the specimen must strain by `alpha dT` in each direction with no bond force.
//! - Heating between held particles (both end columns fixed, the strip free in y): with
//!   `nu = 0`, `sigma_xx = -E alpha dT` whatever the lateral condition. On the strip of `ny` rows
//!   that is a total force `E alpha dT (ny - 1/3) h` (`h = sqrt(3) / 2 L` the row spacing; the
//!   `1/3` because the top and bottom rows have half their diagonal bonds), i.e.
//!   `K alpha dT L (3 ny - 1) / 2`: `ny` in-row bonds each `K alpha dT L` and `ny - 1` diagonal
//!   ones each `K alpha dT L / 2` along x.

mod common;

use hfdem_bonds::ParallelBonds;
use hfdem_core::{DVec2, Pipeline, StageList, State, TimeStepControl};
use hfdem_particles::Leapfrog;
use hfdem_thermal::{ExpansionParams, ThermalExpansion, ThermalState};

const R: f64 = 1e-3;
const KN_PA_M: f64 = common::BOND_STIFFNESS_PA_M;
const ALPHA: f64 = 1e-5;
const DT_K: f64 = 100.0;

/// `nx` by `ny` lattice (bond strength 1e9 Pa) at 300 K; `fixed(column, row)` particles do
/// not move.
fn lattice(nx: usize, ny: usize, fixed: impl Fn(usize, usize) -> bool) -> State {
    let mut state = common::hex_lattice(nx, ny, R, 1e9, fixed);
    let n = state.particles.len();
    state
        .resources
        .insert_particle_data(ThermalState::uniform(n, 300.0, 1050.0));
    state
}

/// Raises every temperature by `DT_K` in 100 equal increments, `steps` mechanical steps after
/// each, then `settle` more steps.
fn heat(state: &mut State, steps: u64, settle: u64) {
    let mut stages = StageList::new();
    stages.add(ThermalExpansion::new(ExpansionParams {
        particle_alpha_per_k: ALPHA,
        bond_alpha_per_k: ALPHA,
    }));
    stages.add(ParallelBonds::new());
    stages.add(Leapfrog {
        local_damping: 0.7,
        ..Default::default()
    });
    let control = TimeStepControl::Auto {
        safety_factor: 0.5,
        every_steps: 1000,
    };
    let mut pipe = Pipeline::build(stages, control, state).unwrap();
    pipe.run_steps(state, 1).unwrap(); // the expansion takes its reference temperatures
    for _ in 0..100 {
        for t in &mut state.resources.get_mut::<ThermalState>().unwrap().kelvin {
            *t += DT_K / 100.0;
        }
        pipe.run_steps(state, steps).unwrap();
    }
    pipe.run_steps(state, settle).unwrap();
}

/// Least-squares affine fit of the displacements, `u = a + G X`: returns `G` as
/// `[[G_xx, G_xy], [G_yx, G_yy]]`. Its symmetric part is the mean strain; the antisymmetric
/// part a rigid rotation.
fn affine_fit(before: &[DVec2], after: &[DVec2]) -> [[f64; 2]; 2] {
    let n = before.len() as f64;
    let xm = before.iter().fold(DVec2::ZERO, |a, b| a + *b) / n;
    let um = after
        .iter()
        .zip(before)
        .fold(DVec2::ZERO, |a, (x, y)| a + (*x - *y))
        / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    let (mut uxx, mut uyy, mut uxy, mut uyx) = (0.0, 0.0, 0.0, 0.0);
    for (x, y) in after.iter().zip(before) {
        let d = *y - xm;
        let u = (*x - *y) - um;
        sxx += d.x * d.x;
        syy += d.y * d.y;
        sxy += d.x * d.y;
        uxx += u.x * d.x;
        uyy += u.y * d.y;
        uxy += u.x * d.y;
        uyx += u.y * d.x;
    }
    let det = sxx * syy - sxy * sxy;
    [
        [(uxx * syy - uxy * sxy) / det, (uxy * sxx - uxx * sxy) / det],
        [(uyx * syy - uyy * sxy) / det, (uyy * sxx - uyx * sxy) / det],
    ]
}

#[test]
fn a_free_bonded_specimen_strains_by_alpha_dt_without_bond_stress() {
    let mut state = lattice(10, 10, |_, _| false);
    let x0 = state.particles.position.clone();
    let (r0, m0) = (state.particles.radius[0], state.particles.mass[0]);
    heat(&mut state, 50, 5000);
    // the mean strain, rigid rotation removed: PFC local damping does not conserve angular
    // momentum, and the specimen turns a little (measured 2.6e-5 rad) while it expands, which
    // the extreme coordinates would mistake for strain
    let g = affine_fit(&x0, &state.particles.position);
    let expected = ALPHA * DT_K;
    eprintln!(
        "free heating by {DT_K} K: strain xx {:e}, yy {:e}, xy {:e}, rotation {:e} rad \
         (alpha dT = {expected:e}, exp(alpha dT) - 1 = {:e})",
        g[0][0],
        g[1][1],
        0.5 * (g[0][1] + g[1][0]),
        0.5 * (g[1][0] - g[0][1]),
        expected.exp_m1()
    );
    for e in [g[0][0], g[1][1]] {
        assert!((e / expected - 1.0).abs() < 0.01, "{g:?}");
    }
    assert!((0.5 * (g[0][1] + g[1][0])).abs() < 0.01 * expected, "{g:?}");
    // Eq. 2.40, the mass unchanged
    let r_growth = state.particles.radius[0] / r0 - 1.0;
    assert!((r_growth / expected - 1.0).abs() < 1e-3, "{r_growth}");
    assert_eq!(state.particles.mass[0], m0);
    // no bond stress: against the force of a fully restrained bond, K alpha L dT
    let restrained = KN_PA_M * 2.0 * R * ALPHA * 2.0 * R * DT_K;
    let worst = state
        .bonds
        .normal_force_n
        .iter()
        .chain(&state.bonds.shear_force_n)
        .fold(0.0f64, |m, f| m.max(f.abs()));
    eprintln!("largest bond force {worst:e} N (restrained: {restrained:e} N)");
    assert!(worst < 1e-3 * restrained, "{worst} N");
}

#[test]
fn heating_between_held_particles_builds_e_alpha_dt() {
    let (nx, ny) = (24, 6);
    let mut state = lattice(nx, ny, |c, _| c == 0 || c == nx - 1);
    heat(&mut state, 50, 10000);
    let right: Vec<usize> = (0..ny).map(|row| row * nx + nx - 1).collect();
    // the fixed right column's reaction: the force across any vertical cut (the bonds among
    // the fixed particles cancel)
    let push: f64 = right.iter().map(|&i| state.particles.force[i].x).sum();
    let k = KN_PA_M * 2.0 * R;
    let l = 2.0 * R;
    let h = 3f64.sqrt() / 2.0 * l;
    let e = 3f64.sqrt() * k;
    let estimate = e * ALPHA * DT_K * (ny as f64 - 1.0 / 3.0) * h;
    let stress = push / ((ny as f64 - 1.0 / 3.0) * h);
    eprintln!(
        "held ends, heated by {DT_K} K: push {push:e} N on the right column, sigma_xx {:e} Pa \
         against E alpha dT = {:e} Pa (E = {e:e} Pa)",
        -stress,
        e * ALPHA * DT_K
    );
    // compression: the specimen pushes the held column outwards (+x)
    assert!(push > 0.0, "{push}");
    assert!((push / estimate - 1.0).abs() < 0.02, "{push} vs {estimate}");
}

#[test]
fn conduction_and_expansion_run_in_one_mechanical_pipeline() {
    // a hot bottom row heats a free block through its pipes; the expansion follows each
    // (sub-cycled) conduction update and the heated part swells
    use hfdem_particles::{LinearContact, LinearContactParams};
    use hfdem_thermal::{
        Conduction, ConductionParams, ParticleSet, PipeResistance, ThermalBoundary,
    };
    let (nx, ny) = (6, 6);
    let mut state = lattice(nx, ny, |_, _| false);
    let r_top = state.particles.radius[nx * ny - 1];
    let mut stages = StageList::new();
    stages.add(ThermalExpansion::new(ExpansionParams::default()));
    stages.add(LinearContact::new(LinearContactParams::default()));
    stages.add(ParallelBonds::new());
    let key = stages.add(Conduction::new(ConductionParams {
        resistance: PipeResistance::Uniform {
            eta_k_per_w_m: 3f64.sqrt() / (3.0 * 2.0 * R),
        },
        boundaries: vec![ThermalBoundary::held(
            ParticleSet::List((0..nx as u32).collect()),
            400.0,
        )],
        every_steps: 1000,
        ..Default::default()
    }));
    stages.add(Leapfrog {
        local_damping: 0.7,
        ..Default::default()
    });
    let control = TimeStepControl::Auto {
        safety_factor: 0.5,
        every_steps: 100,
    };
    let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
    // the mechanical bound sets the step, far below the thermal one even over 1000 steps
    assert!(
        !state.clock.dt_bound.contains("thermal"),
        "{}",
        state.clock.dt_bound
    );
    pipe.run_steps(&mut state, 5000).unwrap();
    assert_eq!(pipe.get(key).updates(), 5);
    let t = &state.resources.get::<ThermalState>().unwrap().kelvin;
    let (bottom, top) = (
        state.particles.radius[0],
        state.particles.radius[nx * ny - 1],
    );
    // the held row swelled by alpha R (400 - 300) K; the top row barely warmed
    assert!((bottom / R - 1.0 - 1e-5 * 100.0).abs() < 1e-6, "{bottom}");
    assert!(top - r_top < bottom - R, "{top} {bottom}");
    assert!(t[nx * ny - 1] < 301.0, "{}", t[nx * ny - 1]);
}
