//! Two bonded disks: the vibration frequencies of the bond's three deformation modes against
//! their analytic values, energy conservation without damping, and the bond in parallel with the
//! linear contact.
//!
//! Model (crate docs, `law`): for two disks of mass m and inertia J = m R^2 / 2 bonded with the
//! thesis parameters (E_b = 7 GPa, kratio 2.5, lambda = 1), the linearised equations of motion
//! give three uncoupled modes:
//!
//! - axial: `u = |xB - xA| - d0`, `u'' = -kn_b A (1/mA + 1/mB) u`;
//! - bending (relative rotation, identical disks): `psi = thB - thA`, the contact point does not
//!   slide (`v_t = -(wA + wB) R = 0` when `wA = -wB`), so only the moment acts:
//!   `J psi'' = -2 kn_b I psi`, `omega^2 = 2 kn_b I / J`;
//! - shear (identical disks): `Us = (yB - yA) - R (thA + thB)`, `m (yB - yA)'' = -2 ks_b A Us`,
//!   `J (thA + thB)'' = 2 R ks_b A Us`, so `Us'' = -2 ks_b A (1/m + R^2/J) Us = -6 ks_b A Us / m`.
//!
//! Leapfrog integrates a linear oscillator exactly at the discrete frequency
//! `omega_d = (2/dt) asin(omega dt / 2)`; the measured period is compared with that (to 1e-6) and
//! with the analytic `2 pi / omega` (within the leapfrog error `(omega dt)^2 / 24`).

use hfdem_bonds::{install_bonds, InstallOptions, ParallelBondParams, ParallelBonds};
use hfdem_core::*;
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use std::f64::consts::TAU;

const R: f64 = 2.2e-3; // thesis coarse assembly, R_min
const RHO: f64 = 2650.0;

fn disk(x: f64, v: DVec2, w: f64) -> ParticleSpec {
    ParticleSpec {
        position: DVec2::new(x, 0.0),
        velocity: v,
        spin: w,
        radius_m: R,
        material: 0,
        shape: ParticleShape::Disk,
        fixed: false,
    }
}

/// Two identical disks at distance `d`, bonded, with the given velocities and spins.
fn pair(d: f64, va: DVec2, vb: DVec2, wa: f64, wb: f64, tol: f64) -> State {
    let mut s = State::new(vec![Material {
        density_kg_m3: RHO,
        normal_stiffness_n_m: 2e9,
        shear_stiffness_n_m: 2e9,
        friction: 0.5,
    }]);
    s.gravity_m_s2 = DVec2::ZERO;
    s.particles.push(disk(-0.5 * d, va, wa), RHO);
    s.particles.push(disk(0.5 * d, vb, wb), RHO);
    let opts = InstallOptions {
        gap_tolerance_m: tol,
        seed: 1,
    };
    let r = install_bonds(&mut s, &ParallelBondParams::default(), &opts).unwrap();
    assert_eq!(r.bonds, 1);
    s
}

fn pipeline(s: &mut State, dt: f64, with_contact: bool) -> Pipeline {
    let mut stages: Vec<Box<dyn Stage>> = vec![];
    if with_contact {
        stages.push(Box::new(LinearContact::new(LinearContactParams {
            skin_m: 0.1 * R,
            ..Default::default()
        })));
    }
    stages.push(Box::new(ParallelBonds::new()));
    stages.push(Box::new(Leapfrog::default()));
    Pipeline::build(stages, TimeStepControl::Fixed(dt), s).unwrap()
}

fn mass() -> f64 {
    ParticleShape::Disk.mass_kg(R, RHO)
}

/// Period from the zero crossings of `y` sampled every `dt` (linear interpolation between
/// samples; a sinusoid is straight at its zeros, so the error is third order in `omega dt`).
fn period(y: &[f64], dt: f64) -> f64 {
    let mut zeros = vec![];
    for n in 0..y.len() - 1 {
        if (y[n] < 0.0) != (y[n + 1] < 0.0) {
            zeros.push((n as f64 + y[n] / (y[n] - y[n + 1])) * dt);
        }
    }
    assert!(zeros.len() >= 20, "only {} zero crossings", zeros.len());
    2.0 * (zeros[zeros.len() - 1] - zeros[0]) / (zeros.len() - 1) as f64
}

fn check_period(what: &str, measured: f64, omega: f64, dt: f64) {
    let discrete = TAU / ((2.0 / dt) * (omega * dt / 2.0).asin());
    let analytic = TAU / omega;
    let e_disc = measured / discrete - 1.0;
    let e_an = measured / analytic - 1.0;
    println!(
        "{what}: measured T = {measured:.9e} s, analytic {analytic:.9e} s (rel. {e_an:+.3e}), \
         leapfrog {discrete:.9e} s (rel. {e_disc:+.3e}), omega dt = {:.4}",
        omega * dt
    );
    assert!(
        e_disc.abs() < 1e-6,
        "{what}: {e_disc:e} against the leapfrog period"
    );
    let lf = (omega * dt).powi(2) / 24.0;
    // Leapfrog's discrete frequency is higher: the period is shorter by (omega dt)^2 / 24.
    assert!(
        e_an < 0.0 && -e_an < 1.05 * lf,
        "{what}: {e_an:e} against the analytic period (leapfrog error {lf:e})"
    );
}

/// Runs `steps` steps and samples `f` after each one.
fn samples(s: &mut State, p: &mut Pipeline, steps: usize, f: impl Fn(&State) -> f64) -> Vec<f64> {
    (0..steps)
        .map(|_| {
            p.step(s).unwrap();
            f(s)
        })
        .collect()
}

#[test]
fn axial_vibration_at_sqrt_kn_a_over_reduced_mass() {
    let m = mass();
    let mut s = pair(
        2.0 * R,
        DVec2::new(-0.005, 0.0),
        DVec2::new(0.005, 0.0),
        0.0,
        0.0,
        0.0,
    );
    let k = s.bonds.normal_stiffness_pa_m[0] * s.bonds.area_m2(0);
    assert_eq!(k, 7e9); // kn_b A = E_b / (2R) * 2R * 1 m
    let omega = (k * 2.0 / m).sqrt();
    let dt = TAU / omega / 100.0;
    let mut p = pipeline(&mut s, dt, false);
    let y = samples(&mut s, &mut p, 3000, |s| s.bonds.normal_force_n[0]);
    check_period("axial", period(&y, dt), omega, dt);
}

#[test]
fn bending_vibration_at_sqrt_2_kn_i_over_j() {
    let m = mass();
    let j = 0.5 * m * R * R;
    let w0 = 0.1;
    let mut s = pair(2.0 * R, DVec2::ZERO, DVec2::ZERO, -w0, w0, 0.0);
    let kb = s.bonds.normal_stiffness_pa_m[0] * s.bonds.inertia_m4(0);
    let omega = (2.0 * kb / j).sqrt();
    let dt = TAU / omega / 100.0;
    let mut p = pipeline(&mut s, dt, false);
    let y = samples(&mut s, &mut p, 3000, |s| s.bonds.moment_n_m[0]);
    // Pure relative rotation: no shear, no normal force.
    let m_max = y.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let fs = s.bonds.shear_force_n[0].abs();
    assert!(
        fs <= 1e-12 * m_max / R,
        "shear {fs} N next to moments of {m_max} N m"
    );
    assert!(s.bonds.normal_force_n[0].abs() <= 1e-12 * m_max / R);
    check_period("bending", period(&y, dt), omega, dt);
}

#[test]
fn shear_vibration_at_sqrt_6_ks_a_over_m() {
    let m = mass();
    let sdot = 0.005; // d(yB - yA)/dt
    let w = -sdot / R; // both spins: m R s' + J (wA + wB) = 0 (no angular momentum)
    let mut s = pair(
        2.0 * R,
        DVec2::new(0.0, -0.5 * sdot),
        DVec2::new(0.0, 0.5 * sdot),
        w,
        w,
        0.0,
    );
    let ks = s.bonds.shear_stiffness_pa_m[0] * s.bonds.area_m2(0);
    assert!((ks - 7e9 / 2.5).abs() < 1e-6);
    let omega = (6.0 * ks / m).sqrt();
    let dt = TAU / omega / 100.0;
    let mut p = pipeline(&mut s, dt, false);
    let y = samples(&mut s, &mut p, 3000, |s| s.bonds.shear_force_n[0]);
    check_period("shear", period(&y, dt), omega, dt);
}

#[test]
fn bond_and_contact_springs_act_in_parallel() {
    // Installed with an initial overlap: the contact pushes, the bond (unloaded at d0) holds, and
    // the pair oscillates about the shifted equilibrium at omega^2 = (kn_b A + kn_c) (2 / m).
    let m = mass();
    let d0 = 2.0 * R - 2e-6;
    let mut s = pair(d0, DVec2::ZERO, DVec2::ZERO, 0.0, 0.0, 0.0);
    let kc = 2e9 * 2e9 / (2e9 + 2e9); // contact: the two materials' springs in series
    let kb = s.bonds.normal_stiffness_pa_m[0] * s.bonds.area_m2(0);
    let omega = ((kb + kc) * 2.0 / m).sqrt();
    let dt = TAU / omega / 100.0;
    let mut p = pipeline(&mut s, dt, true);
    let y = samples(&mut s, &mut p, 3000, |s| {
        (s.particles.velocity[1] - s.particles.velocity[0]).x
    });
    // The overlap stays positive (amplitude kc d_overlap / (kb + kc) < d_overlap).
    assert!(s.contacts.overlap_m.iter().all(|&o| o > 0.0));
    check_period("bond + contact (axial)", period(&y, dt), omega, dt);
}

/// `E_n = sum 1/2 m v_(n-1/2) . v_(n+1/2) + 1/2 J w_(n-1/2) w_(n+1/2) + E_bond(x_n)`: exactly
/// conserved by leapfrog for a linear system (the products of the half-step velocities are the
/// discrete kinetic energy at the full step).
fn energy_series(s: &mut State, p: &mut Pipeline, steps: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let v0 = s.particles.velocity.clone();
        let w0 = s.particles.spin.clone();
        p.step(s).unwrap();
        let pp = &s.particles;
        let mut e = s.stored_bond_energy_j();
        for q in 0..pp.len() {
            e += 0.5 * pp.mass[q] * v0[q].dot(pp.velocity[q]);
            e += 0.5 * pp.inertia[q] * w0[q] * pp.spin[q];
        }
        out.push(e);
    }
    out
}

fn spread(e: &[f64]) -> f64 {
    let (lo, hi) = e
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    (hi - lo) / e[0]
}

#[test]
fn energy_is_conserved_without_damping() {
    // The three pure modes are linear: conserved to round-off.
    let m = mass();
    let cases: [(&str, [DVec2; 2], [f64; 2]); 3] = [
        (
            "axial",
            [DVec2::new(-0.005, 0.0), DVec2::new(0.005, 0.0)],
            [0.0, 0.0],
        ),
        ("bending", [DVec2::ZERO, DVec2::ZERO], [-0.1, 0.1]),
        (
            "shear",
            [DVec2::new(0.0, -0.0025), DVec2::new(0.0, 0.0025)],
            [-0.005 / R, -0.005 / R],
        ),
    ];
    for (what, v, w) in cases {
        let mut s = pair(2.0 * R, v[0], v[1], w[0], w[1], 0.0);
        let omega = (7e9 * 2.0 / m).sqrt();
        let mut p = pipeline(&mut s, 0.05 * TAU / omega, false);
        let e = energy_series(&mut s, &mut p, 5000);
        let d = spread(&e);
        println!("{what}: relative energy spread over 5000 steps {d:.3e}");
        assert!(d < 1e-12, "{what}: {d:e}");
    }
    // A mixed motion: all three modes at once, the pair also translating and turning as a
    // whole. The coupling of stretching and shear (the lever arms change with the gap) makes it
    // nonlinear, so the discrete energy is conserved to second order in dt: a bounded
    // fluctuation that falls by 4 when dt is halved, and no drift (leapfrog is symplectic: a
    // modified energy is conserved, the discrete energy oscillates about it).
    let mixed = |frac: f64, periods: f64| {
        let w_rigid = 0.5; // rad/s, the pair as a whole
        let vr = spin_cross(w_rigid, DVec2::new(R, 0.0));
        let mut s = pair(
            2.0 * R,
            DVec2::new(0.3, 0.1) - vr + DVec2::new(-0.004, -0.005),
            DVec2::new(0.3, 0.1) + vr + DVec2::new(0.004, 0.005),
            w_rigid - 0.005 / R + 0.1,
            w_rigid - 0.005 / R - 0.1,
            0.0,
        );
        let omega = (7e9 * 2.0 / m).sqrt();
        let dt = frac * TAU / omega;
        let mut p = pipeline(&mut s, dt, false);
        let steps = (periods / frac) as usize;
        energy_series(&mut s, &mut p, steps)
    };
    // 1000 axial periods at dt = T/100 (the drift check below), of which the first 250 give the
    // fluctuation; 250 periods at T/200.
    let e1 = mixed(0.01, 1000.0);
    let e2 = mixed(0.005, 250.0);
    let d1 = spread(&e1[..e1.len() / 4]);
    let d2 = spread(&e2);
    let drift = EnergyDrift::of(&e1, 10);
    // The slowest oscillation the mode frequencies put into the energy error is the beat of the
    // shear and axial modes (omega_s / omega_a = sqrt(6 ks / (2 kn)) = sqrt(1.2)), period
    // P = 2 pi / (omega_s - omega_a) = 10.5 axial periods. The mean of an oscillation of
    // amplitude <= d over a stretch W differs from its long-time mean by at most d P / (pi W),
    // so without drift the two stretch means differ by at most 2 d P / (pi W) (0.067 d for
    // stretches of 100 axial periods). A drift adds its whole change between the stretches.
    let (omega_a, omega_s) = ((7e9 * 2.0 / m).sqrt(), (6.0 * 7e9 / 2.5 / m).sqrt());
    let beat_periods = omega_a / (omega_s - omega_a); // P in axial periods
    let stretch_periods = 1000.0 / 10.0;
    let drift_bound = 2.0 * d1 * beat_periods / (std::f64::consts::PI * stretch_periods);
    println!(
        "mixed, 250 axial periods: relative energy spread {d1:.3e} (dt = T/100), {d2:.3e} \
         (T/200), ratio {:.2}; over 1000 periods at T/100: first-to-last tenth mean change \
         {:.3e} (bound {drift_bound:.3e}, {:.3} of it)",
        d1 / d2,
        drift.stretch_change,
        drift.stretch_change.abs() / drift_bound,
    );
    assert!(d1 < 1e-10, "mixed: spread {d1:e}");
    assert!(
        (3.5..4.5).contains(&(d1 / d2)),
        "not second order: {d1:e} / {d2:e}"
    );
    assert!(
        drift.stretch_change.abs() <= drift_bound,
        "energy drift: the mean over the last tenth of 1000 axial periods differs from the \
         first tenth's by {:.3e} of E0, more than a bounded fluctuation of spread {d1:.3e} \
         allows ({drift_bound:.3e})",
        drift.stretch_change
    );
}

/// Secular change of an energy series: how far its mean moved over the run.
struct EnergyDrift {
    /// Mean over the last `1 / parts` of the series minus the mean over the first, relative to
    /// the first value.
    stretch_change: f64,
}

impl EnergyDrift {
    /// The drift of `e` between its first and its last `1 / parts`.
    fn of(e: &[f64], parts: usize) -> Self {
        let n = e.len();
        let w = n / parts;
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
        Self {
            stretch_change: (mean(&e[n - w..]) - mean(&e[..w])) / e[0],
        }
    }
}
