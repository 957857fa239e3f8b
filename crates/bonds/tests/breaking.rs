//! A bond breaks exactly when its stress reaches its strength: in tension (pulled apart), in
//! tension from the moment (one disk turned), and in shear (one disk slid sideways).
//!
//! Both disks are fixed particles (infinite mass), so the motion is prescribed: leapfrog moves a
//! fixed particle at its initial velocity and spin. The stress history is first recorded with
//! unbreakable bonds; the same run then repeats with a finite strength. Because the strength does
//! not change the motion, the stresses are the same bits until the bond breaks, and:
//! - with the default strength, the bond breaks in the first step whose stress is `>=` it;
//! - with the strength set to the stress `s_K` of step `K`, it breaks exactly in step `K`;
//! - with the strength one ulp above `s_K`, it holds in step `K` and breaks in step `K + 1`.

use hfdem_bonds::{
    install_bonds, write_crack_csv, CrackMonitor, InstallOptions, ParallelBondParams,
    ParallelBonds, CRACK_CSV_HEADER,
};
use hfdem_core::*;
use hfdem_particles::Leapfrog;
use std::sync::{Arc, Mutex};

const R: f64 = 2.2e-3;
const DT: f64 = 1e-7;

fn fixed(x: f64, v: DVec2, w: f64) -> ParticleSpec {
    ParticleSpec {
        position: DVec2::new(x, 0.0),
        velocity: v,
        spin: w,
        radius_m: R,
        material: 0,
        shape: ParticleShape::Disk,
        fixed: true,
    }
}

/// Disk A at rest at the origin, disk B touching it on the right, moving at `vb` and turning at
/// `wb`, bonded with `params`.
fn scene(vb: DVec2, wb: f64, params: &ParallelBondParams) -> State {
    let mut s = State::new(vec![Material::default()]);
    s.gravity_m_s2 = DVec2::ZERO;
    s.particles.push(fixed(0.0, DVec2::ZERO, 0.0), 2650.0);
    s.particles.push(fixed(2.0 * R, vb, wb), 2650.0);
    install_bonds(&mut s, params, &InstallOptions::default()).unwrap();
    s
}

fn pipeline(s: &mut State) -> Pipeline {
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(ParallelBonds::new()),
        Box::new(Leapfrog::default()),
        Box::new(CrackMonitor::new()),
    ];
    Pipeline::build(stages, TimeStepControl::Fixed(DT), s).unwrap()
}

/// (sigma_max, tau_max) in each of the first `steps` steps, with unbreakable bonds.
fn history(vb: DVec2, wb: f64, beta: f64, steps: usize) -> Vec<(f64, f64)> {
    let params = ParallelBondParams {
        tensile_strength_pa: f64::INFINITY,
        shear_strength_pa: f64::INFINITY,
        moment_contribution: beta,
        ..Default::default()
    };
    let mut s = scene(vb, wb, &params);
    let mut p = pipeline(&mut s);
    (0..steps)
        .map(|_| {
            p.step(&mut s).unwrap();
            hfdem_bonds::max_stresses_pa(&s.bonds, 0)
        })
        .collect()
}

/// Runs until the bond breaks (at most `steps` steps); returns the crack and the state.
fn break_run(
    vb: DVec2,
    wb: f64,
    params: &ParallelBondParams,
    steps: usize,
) -> (Option<Crack>, State) {
    let mut s = scene(vb, wb, params);
    let mut p = pipeline(&mut s);
    for _ in 0..steps {
        let (before, t_before) = (s.clock.step, s.clock.time_s);
        p.step(&mut s).unwrap();
        if let Some(c) = s.cracks.all().first() {
            assert_eq!(
                c.step, before,
                "the crack carries the step count it broke from"
            );
            assert_eq!(c.time_s, t_before);
            // Removed in the step it broke: no force on either disk in that step.
            assert_eq!(s.particles.force, vec![DVec2::ZERO; 2]);
            assert_eq!(s.particles.torque, vec![0.0; 2]);
            return (Some(*c), s);
        }
        assert!(s.bonds.intact[0]);
        assert_ne!(s.particles.force[1], DVec2::ZERO);
    }
    (None, s)
}

/// One prescribed loading and the stress that governs its failure.
struct Loading {
    what: &'static str,
    vb: DVec2,
    wb: f64,
    beta: f64,
    kind: CrackKind,
    /// Picks the governing stress from (sigma_max, tau_max).
    pick: fn((f64, f64)) -> f64,
    default_strength: f64,
}

/// The exactness checks for one loading; `with_strength` builds the parameters with the
/// governing strength set.
fn check_exact(l: &Loading, with_strength: &dyn Fn(f64) -> ParallelBondParams) {
    let Loading {
        what,
        vb,
        wb,
        beta,
        kind,
        pick,
        default_strength,
    } = *l;
    let h = history(vb, wb, beta, 4000);
    let k = h
        .iter()
        .position(|&x| pick(x) >= default_strength)
        .unwrap_or_else(|| panic!("{what}: the stress never reaches {default_strength} Pa"));
    assert!(k > 10, "{what}: breaks too early to tell ({k})");
    println!(
        "{what}: stress reaches {default_strength:e} Pa in step {k}: {:.6e} -> {:.6e} Pa",
        pick(h[k - 1]),
        pick(h[k])
    );
    // The default strength: the first step at or above it.
    let (c, s) = break_run(vb, wb, &with_strength(default_strength), 4000);
    let c = c.unwrap_or_else(|| panic!("{what}: no crack"));
    assert_eq!(c.step as usize, k, "{what}");
    assert_eq!(c.kind, kind, "{what}");
    assert_eq!(
        (c.sigma_max_pa, c.tau_max_pa),
        h[k],
        "{what}: stresses at failure"
    );
    assert!(!s.bonds.intact[0]);
    assert_eq!(s.stored_bond_energy_j(), 0.0);
    assert!(s.ledger.value(hfdem_bonds::BOND_BROKEN) > 0.0);
    // Exactly at the stress of step k: breaks in step k.
    let at = pick(h[k]);
    let (c, _) = break_run(vb, wb, &with_strength(at), 4000);
    assert_eq!(c.expect("crack").step as usize, k, "{what}: at the stress");
    // A hair (one ulp) above it: holds in step k, breaks in step k + 1.
    let hair = f64::from_bits(at.to_bits() + 1);
    assert!(pick(h[k + 1]) >= hair);
    let (c, _) = break_run(vb, wb, &with_strength(hair), 4000);
    assert_eq!(
        c.expect("crack").step as usize,
        k + 1,
        "{what}: a hair above"
    );
    // And with the strength one ulp above the previous step's stress, it breaks in step k.
    let below = f64::from_bits(pick(h[k - 1]).to_bits() + 1);
    let (c, _) = break_run(vb, wb, &with_strength(below), 4000);
    assert_eq!(
        c.expect("crack").step as usize,
        k,
        "{what}: just above step k - 1"
    );
}

#[test]
fn tension_breaks_exactly_at_the_tensile_strength() {
    let with = |s: f64| ParallelBondParams {
        tensile_strength_pa: s,
        ..Default::default()
    };
    let vb = DVec2::new(0.05, 0.0);
    check_exact(
        &Loading {
            what: "tension",
            vb,
            wb: 0.0,
            beta: 1.0,
            kind: CrackKind::Tensile,
            pick: |x| x.0,
            default_strength: 10e6,
        },
        &with,
    );
    // The energy booked at the break is the bond's strain energy in the mid-point form
    // Fn_(K-1) Fn_K / (2 kn_b A), Fn = -sigma A (no shear, no moment): within one step's
    // increment (1/K) of the strain energy at failure Fn_K^2 / (2 kn_b A).
    let (c, s) = break_run(vb, 0.0, &with(10e6), 4000);
    let c = c.unwrap();
    let h = history(vb, 0.0, 1.0, c.step as usize + 1);
    let (a, kn) = (2.0 * R, 7e9 / (2.0 * R));
    let k = c.step as usize;
    let e = h[k - 1].0 * h[k].0 * a * a / (2.0 * kn * a);
    assert!((s.ledger.value(hfdem_bonds::BOND_BROKEN) - e).abs() <= 1e-12 * e);
    let at_failure = (c.sigma_max_pa * a).powi(2) / (2.0 * kn * a);
    assert!((at_failure - e) / at_failure <= 1.0 / k as f64 + 1e-9);
    assert_eq!(
        s.ledger.dissipated_j(),
        s.ledger.value(hfdem_bonds::BOND_BROKEN)
    );
    // The stress is kn_b * (opening): sigma_k = kn_b v dt (k + 1) up to rounding.
    let h = history(vb, 0.0, 1.0, 100);
    let kn = 7e9 / (2.0 * R);
    for (k, &(sigma, tau)) in h.iter().enumerate() {
        let expect = kn * 0.05 * DT * (k + 1) as f64;
        assert!(
            (sigma - expect).abs() <= 1e-9 * expect,
            "step {k}: {sigma} vs {expect}"
        );
        assert_eq!(tau, 0.0);
    }
}

#[test]
fn bending_breaks_in_tension_with_the_moment_contribution() {
    let with = |s: f64| ParallelBondParams {
        tensile_strength_pa: s,
        ..Default::default()
    };
    let wb = 20.0; // rad/s
    check_exact(
        &Loading {
            what: "moment",
            vb: DVec2::ZERO,
            wb,
            beta: 1.0,
            kind: CrackKind::Tensile,
            pick: |x| x.0,
            default_strength: 10e6,
        },
        &with,
    );
    // sigma = beta |M| Rb / I, |M| = kn_b I w dt (k + 1): half the tension with beta = 0.5.
    let full = history(DVec2::ZERO, wb, 1.0, 50);
    let half = history(DVec2::ZERO, wb, 0.5, 50);
    let kn = 7e9 / (2.0 * R);
    for k in 0..50 {
        let expect = kn * R * wb * DT * (k + 1) as f64;
        assert!((full[k].0 - expect).abs() <= 1e-9 * expect);
        assert!((half[k].0 - 0.5 * expect).abs() <= 1e-9 * expect);
    }
    // With beta = 0 the moment adds no tension: the same turning fails in shear instead (the
    // contact point of B slides at wb R).
    let params = ParallelBondParams {
        moment_contribution: 0.0,
        ..Default::default()
    };
    // tau = ks_b R wb dt (k + 1) = 2.8 kPa per step: 30 MPa after about 1.07e4 steps.
    let (c, _) = break_run(DVec2::ZERO, wb, &params, 12000);
    let c = c.expect("a crack");
    assert_eq!(c.kind, CrackKind::Shear);
    assert!(c.sigma_max_pa.abs() < 1e3, "{c:?}");
}

#[test]
fn sliding_breaks_exactly_at_the_shear_strength() {
    let with = |s: f64| ParallelBondParams {
        shear_strength_pa: s,
        ..Default::default()
    };
    // B slides along +y; the tensile strength stays at its default (10 MPa) and is not reached.
    check_exact(
        &Loading {
            what: "shear",
            vb: DVec2::new(0.0, 0.2),
            wb: 0.0,
            beta: 1.0,
            kind: CrackKind::Shear,
            pick: |x| x.1,
            default_strength: 30e6,
        },
        &with,
    );
}

#[test]
fn crack_record_geometry_csv_and_recorder_events() {
    // B pulled along the diagonal: the crack is perpendicular to it, at the contact point.
    let dir = DVec2::new(1.0, 1.0).normalize();
    let mut s = State::new(vec![Material::default()]);
    s.gravity_m_s2 = DVec2::ZERO;
    let mut spec = fixed(0.0, DVec2::ZERO, 0.0);
    spec.position = DVec2::new(0.1, 0.2);
    s.particles.push(spec, 2650.0);
    spec.position = DVec2::new(0.1, 0.2) + 2.0 * R * dir;
    spec.velocity = 0.05 * dir;
    s.particles.push(spec, 2650.0);
    // The second centre is 2R away only up to rounding: bond within a picometre.
    let opts = InstallOptions {
        gap_tolerance_m: 1e-12,
        seed: 1,
    };
    let r = install_bonds(&mut s, &ParallelBondParams::default(), &opts).unwrap();
    assert_eq!(r.bonds, 1);
    let tmp = std::env::temp_dir().join(format!("hfdem-bonds-test-{}", std::process::id()));
    let csv = tmp.join("cracks.csv");
    let mcap = tmp.join("run.mcap");
    let rec = Arc::new(Mutex::new(
        hfdem_record::Recorder::create(&mcap, &serde_json::json!({})).unwrap(),
    ));
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(ParallelBonds::new()),
        Box::new(Leapfrog::default()),
        Box::new(CrackMonitor::new().events(rec.clone()).csv(&csv)),
    ];
    let mut p = Pipeline::build(stages, TimeStepControl::Fixed(DT), &mut s).unwrap();
    while s.cracks.is_empty() {
        p.step(&mut s).unwrap();
        assert!(s.clock.step < 4000);
    }
    p.run_steps(&mut s, 5).unwrap();
    let c = s.cracks.all()[0];
    assert_eq!(s.cracks.len(), 1);
    assert_eq!(c.particles, [0, 1]);
    assert_eq!(c.bond, 0);
    assert_eq!(c.length_m, 2.0 * R);
    // The normal is at 45 degrees. B's position is summed step by step (x += v dt near 0.2 m,
    // one ulp = 2.8e-17 m per step, 1.3e3 steps): up to 3.5e-14 m off the exact line, so the
    // angle within 2 x 3.5e-14 / 4.4e-3 = 1.6e-11 rad and the point within 3.5e-14 m.
    let expect = 3.0 * std::f64::consts::FRAC_PI_4;
    assert!(
        (c.orientation_rad - expect).abs() < 2e-11,
        "{}",
        c.orientation_rad
    );
    // The contact point is mid-way across the opened gap, on the line of centres, at the time
    // of the crack: both disks' positions at that step.
    let xa = DVec2::new(0.1, 0.2);
    let xb = xa + 2.0 * R * dir + 0.05 * dir * c.time_s;
    let mid = 0.5 * (xa + xb);
    assert!(
        (c.location_m - mid).length() < 5e-14,
        "{:?} vs {mid:?}",
        c.location_m
    );
    // CSV: header and one row that reads back.
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], CRACK_CSV_HEADER);
    assert_eq!(lines.len(), 2, "{text}");
    let f: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(f[0].parse::<f64>().unwrap(), c.time_s);
    assert_eq!(f[1].parse::<u64>().unwrap(), c.step);
    assert_eq!(f[2].parse::<f64>().unwrap(), c.location_m.x);
    assert_eq!(f[6], "tensile");
    assert_eq!(f[9].parse::<f64>().unwrap(), c.sigma_max_pa);
    let mut buf = Vec::new();
    write_crack_csv(&mut buf, s.cracks.all()).unwrap();
    assert_eq!(String::from_utf8(buf).unwrap(), text);
    // The recorder got one /events message with the crack.
    rec.lock().unwrap().finish().unwrap();
    let r = hfdem_record::read(&mcap).unwrap();
    assert_eq!(r.events.len(), 1);
    let e = &r.events[0];
    assert_eq!(e["event"], "crack");
    assert_eq!(e["kind"], "tensile");
    assert_eq!(e["step"], c.step);
    assert_eq!(e["sigma_max_pa"].as_f64().unwrap(), c.sigma_max_pa);
    assert_eq!(e["tensile_total"], 1);
    assert_eq!(
        r.topics["/events"].first_ns,
        (c.time_s * 1e9).round() as u64
    );
    let _ = std::fs::remove_dir_all(&tmp);
}
