//! Bond forces and moments are equal and opposite; random small bonded clusters, each hit by a
//! free disk, conserve linear and angular momentum to round-off (bonds, contacts and breaks
//! together, each seen to happen); the bits do not depend on the number of threads, nor on the
//! form the pair kernels run in.

use hfdem_bonds::specimen::HexBlock;
use hfdem_bonds::{install_bonds, InstallOptions, ParallelBondParams, ParallelBonds};
use hfdem_bonds::{pair_kernel, PairKernel};
use hfdem_core::*;
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, TestCaseError};

fn material() -> Material {
    Material {
        density_kg_m3: 2650.0,
        normal_stiffness_n_m: 1e9,
        shear_stiffness_n_m: 4e8,
        friction: 0.5,
    }
}

fn stages(skin_m: f64) -> Vec<Box<dyn Stage>> {
    vec![
        Box::new(LinearContact::new(LinearContactParams {
            skin_m,
            ..Default::default()
        })),
        Box::new(ParallelBonds::new()),
        Box::new(Leapfrog::default()),
    ]
}

/// A cluster grown disk by disk, each new disk touching a random earlier one (`parent`, angle,
/// radius) and possibly overlapping or nearly touching others; velocities and spins random. A
/// free disk is shot at it, so that every case forms a contact between unbonded disks.
#[derive(Debug, Clone)]
struct Cluster {
    disks: Vec<(usize, f64, f64)>,
    motion: Vec<(f64, f64, f64)>,
    tensile_pa: f64,
    shear_pa: f64,
    spread: f64,
    projectile: Projectile,
}

/// A free disk placed `gap_m` from a disk of the cluster (`target`, in the direction `angle`,
/// turned until it clears every disk by more than the bond installation's gap tolerance, so it
/// gets no bond) and moving at `speed_m_s` towards that disk's centre, relative to it.
#[derive(Debug, Clone)]
struct Projectile {
    target: usize,
    angle: f64,
    gap_m: f64,
    speed_m_s: f64,
    radius_m: f64,
}

/// Gap below which `build` bonds two disks, m.
const GAP_TOLERANCE_M: f64 = 0.05e-3;

fn cluster() -> impl Strategy<Value = Cluster> {
    (2usize..8).prop_flat_map(|n| {
        (
            proptest::collection::vec((0usize..8, 0.0..std::f64::consts::TAU, 0.8e-3..1.2e-3), n),
            proptest::collection::vec((-0.5..0.5, -0.5..0.5, -300.0..300.0), n),
            1e5..2e7,
            1e5..6e7,
            0.0..0.5,
            (
                0usize..8,
                0.0..std::f64::consts::TAU,
                1.2 * GAP_TOLERANCE_M..2.0 * GAP_TOLERANCE_M,
                3.0..6.0,
                0.8e-3..1.2e-3,
            ),
        )
            .prop_map(
                |(
                    disks,
                    motion,
                    tensile_pa,
                    shear_pa,
                    spread,
                    (target, angle, gap_m, speed_m_s, radius_m),
                )| {
                    Cluster {
                        disks,
                        motion,
                        tensile_pa,
                        shear_pa,
                        spread,
                        projectile: Projectile {
                            target,
                            angle,
                            gap_m,
                            speed_m_s,
                            radius_m,
                        },
                    }
                },
            )
    })
}

/// The bonded cluster of `c` with its projectile last (`None`: no free place for it).
fn build(c: &Cluster) -> Option<State> {
    let mut s = State::new(vec![material()]);
    s.gravity_m_s2 = DVec2::ZERO;
    let mut pos: Vec<(DVec2, f64)> = vec![];
    let mut vel: Vec<DVec2> = vec![];
    for (k, &(parent, angle, r)) in c.disks.iter().enumerate() {
        // Touching its parent; turned until it overlaps no other disk by more than 2 % of the
        // smaller radius (deep overlaps are not a bonded rock, and they blow up).
        let x = if k == 0 {
            Some(DVec2::new(0.01, -0.02))
        } else {
            let (px, pr) = pos[parent % pos.len()];
            (0..21).map(|t| angle + 0.3 * t as f64).find_map(|a| {
                let x = px + DVec2::new(a.cos(), a.sin()) * (pr + r);
                pos.iter()
                    .all(|&(y, ry)| x.distance(y) >= r + ry - 0.02 * r.min(ry))
                    .then_some(x)
            })
        };
        let Some(x) = x else { continue };
        pos.push((x, r));
        let (vx, vy, w) = c.motion[k];
        vel.push(DVec2::new(vx, vy));
        s.particles.push(
            ParticleSpec {
                position: x,
                velocity: DVec2::new(vx, vy),
                spin: w,
                radius_m: r,
                material: 0,
                shape: ParticleShape::Disk,
                fixed: false,
            },
            2650.0,
        );
    }
    // The projectile: at its target (or the next disk with room), turned until it is clear of
    // every disk by more than the gap tolerance.
    let pr = &c.projectile;
    let (r, clear) = (pr.radius_m, 1.2 * GAP_TOLERANCE_M);
    let (t, x, dir) = (0..pos.len())
        .map(|k| (pr.target + k) % pos.len())
        .find_map(|t| {
            let (y0, r0) = pos[t];
            (0..63).map(|q| pr.angle + 0.1 * q as f64).find_map(|a| {
                let dir = DVec2::new(a.cos(), a.sin());
                let x = y0 + dir * (r0 + r + pr.gap_m);
                pos.iter()
                    .all(|&(y, ry)| x.distance(y) >= r + ry + clear.min(pr.gap_m))
                    .then_some((t, x, dir))
            })
        })?;
    s.particles.push(
        ParticleSpec {
            position: x,
            velocity: vel[t] - dir * pr.speed_m_s,
            spin: 0.0,
            radius_m: r,
            material: 0,
            shape: ParticleShape::Disk,
            fixed: false,
        },
        2650.0,
    );
    let params = ParallelBondParams {
        tensile_strength_pa: c.tensile_pa,
        tensile_strength_std_pa: c.spread * c.tensile_pa,
        shear_strength_pa: c.shear_pa,
        shear_strength_std_pa: c.spread * c.shear_pa,
        ..Default::default()
    };
    let opts = InstallOptions {
        gap_tolerance_m: GAP_TOLERANCE_M,
        seed: 7,
    };
    install_bonds(&mut s, &params, &opts).unwrap();
    Some(s)
}

/// What one random cluster run exercised.
#[derive(Debug, Clone, Copy, Default)]
struct Exercised {
    /// Bonds broken during the run.
    breaks: usize,
    /// Particle pairs without an intact bond that came into contact during the run (not
    /// touching after the first step): collisions, and contacts of broken bonds.
    new_contacts: usize,
}

/// Runs a random bonded cluster for 400 steps and checks that linear and angular momentum are
/// conserved to round-off; returns what the run exercised (`None`: no bond to test).
fn cluster_run(c: &Cluster) -> Result<Option<Exercised>, TestCaseError> {
    let Some(mut s) = build(c) else {
        return Ok(None);
    };
    if s.bonds.is_empty() {
        return Ok(None);
    }
    let bonds = s.bonds.len();
    let projectile = (s.particles.len() - 1) as u32;
    prop_assert!(
        (0..bonds).all(|k| s.bonds.i[k] != projectile && s.bonds.j[k] != projectile),
        "the projectile got a bond"
    );
    let control = TimeStepControl::Auto {
        safety_factor: 0.3,
        every_steps: 10,
    };
    let mut p = Pipeline::build(stages(0.1e-3), control, &mut s).unwrap();
    let (p0, l0) = (s.linear_momentum(), s.angular_momentum());
    // Round-off budget: every step rounds each kick (F dt, and x x F dt + torque dt, whose
    // internal parts cancel up to a few ulps of each term) and each updated velocity, spin
    // and position (an ulp of m v, m x x v and I w); the sums of those magnitudes over the
    // steps bound the drift of exactly conserved momenta.
    let (mut p_scale, mut l_scale) = (0.0, 0.0);
    // The touching pairs that no intact bond holds.
    let touching = |s: &State| -> std::collections::BTreeSet<(u32, u32)> {
        let (c, b) = (&s.contacts, &s.bonds);
        let bonded: std::collections::BTreeSet<(u32, u32)> = (0..b.len())
            .filter(|&k| b.intact[k])
            .map(|k| (b.i[k].min(b.j[k]), b.i[k].max(b.j[k])))
            .collect();
        (0..c.len())
            .filter(|&k| c.overlap_m[k] > 0.0)
            .map(|k| (c.i[k].min(c.j[k]), c.i[k].max(c.j[k])))
            .filter(|ij| !bonded.contains(ij))
            .collect()
    };
    let mut initial = None;
    let mut formed = std::collections::BTreeSet::new();
    for _ in 0..400 {
        p.step(&mut s).unwrap();
        let (pp, dt) = (&s.particles, s.clock.dt_s);
        for q in 0..pp.len() {
            let (f, x, v) = (
                pp.force[q].length(),
                pp.position[q].length(),
                pp.velocity[q].length(),
            );
            p_scale += f * dt + pp.mass[q] * v;
            l_scale += (x * f + pp.torque[q].abs()) * dt
                + pp.mass[q] * x * v
                + pp.inertia[q] * pp.spin[q].abs();
        }
        let now = touching(&s);
        match &initial {
            None => initial = Some(now),
            Some(first) => formed.extend(now.difference(first).copied()),
        }
    }
    let dp = (s.linear_momentum() - p0).length();
    let dl = (s.angular_momentum() - l0).abs();
    let eps = f64::EPSILON;
    prop_assert!(
        dp <= 16.0 * eps * p_scale,
        "dP = {dp:e}, budget {:e}",
        16.0 * eps * p_scale
    );
    prop_assert!(
        dl <= 16.0 * eps * l_scale,
        "dL = {dl:e}, budget {:e}",
        16.0 * eps * l_scale
    );
    prop_assert!(
        formed
            .iter()
            .any(|&(i, j)| j == projectile || i == projectile),
        "the projectile never touched the cluster"
    );
    Ok(Some(Exercised {
        breaks: s.cracks.len(),
        new_contacts: formed.len(),
    }))
}

#[test]
fn random_bonded_clusters_conserve_momentum() {
    let config = ProptestConfig {
        cases: 64,
        // the regressions file next to this one, as the proptest! macro finds it
        source_file: Some(file!()),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    };
    let seen = std::cell::RefCell::new(Vec::new());
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let result = runner.run(&cluster(), |c| {
        if let Some(e) = cluster_run(&c)? {
            seen.borrow_mut().push(e);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let seen = seen.into_inner();
    let n = seen.len();
    let broke = seen.iter().filter(|e| e.breaks > 0).count();
    eprintln!(
        "bonded clusters: {n} with bonds, {broke} broke bonds, all formed new contacts \
         ({} in all, {} breaks in all)",
        seen.iter().map(|e| e.new_contacts).sum::<usize>(),
        seen.iter().map(|e| e.breaks).sum::<usize>()
    );
    // Every case forms a contact (cluster_run asserts the projectile's). Breaks depend on the
    // strengths drawn: 22 to 35 of 65 clusters broke bonds over 13 runs (mean 28, binomial
    // spread 4), so fewer than an eighth is a 4.7-sigma event of the generator, or a sign that
    // breaks stopped happening.
    assert!(4 * n >= 3 * 64, "only {n} of 64 cases had bonds");
    assert!(
        8 * broke >= n,
        "only {broke} of {n} clusters broke a bond: the momentum checks barely saw breaks"
    );
}

#[test]
fn bond_forces_and_moments_are_equal_and_opposite() {
    // A small lattice, loaded and shaken: every bond's force on i is minus its force on j, and
    // its torques balance the moment of the force about any origin (to round-off).
    let mut s = State::new(vec![material()]);
    s.gravity_m_s2 = DVec2::ZERO;
    let block = HexBlock {
        columns: 6,
        rows: 5,
        radius_m: 1e-3,
        origin: DVec2::new(0.3, -0.7),
        material: 0,
    };
    block.push(&mut s, 2650.0);
    for q in 0..s.particles.len() {
        let a = q as f64;
        s.particles.velocity[q] = DVec2::new((a * 1.3).sin(), (a * 0.7).cos()) * 0.2;
        s.particles.spin[q] = (a * 2.1).sin() * 100.0;
    }
    let opts = InstallOptions {
        gap_tolerance_m: 1e-12,
        seed: 1,
    };
    let params = ParallelBondParams {
        tensile_strength_pa: f64::INFINITY,
        shear_strength_pa: f64::INFINITY,
        ..Default::default()
    };
    let r = install_bonds(&mut s, &params, &opts).unwrap();
    assert_eq!(r.bonds, 5 * (6 - 1) + (5 - 1) * (2 * 6 - 1)); // along rows + between rows
    let control = TimeStepControl::Auto {
        safety_factor: 0.3,
        every_steps: 10,
    };
    let mut p = Pipeline::build(stages(0.1e-3), control, &mut s).unwrap();
    p.run_steps(&mut s, 199).unwrap();
    // The forces of a step belong to the positions at its start.
    let at = s.particles.position.clone();
    p.step(&mut s).unwrap();
    let b = &s.bonds;
    let pp = &s.particles;
    let mut checked = 0;
    for k in 0..b.len() {
        let (i, j) = (b.i[k] as usize, b.j[k] as usize);
        let f = b.force_on_j_n[k];
        let [ti, tj] = b.torque_n_m[k];
        assert!(f.length() > 0.0);
        for origin in [DVec2::ZERO, DVec2::new(0.3, -0.7), DVec2::new(-50.0, 20.0)] {
            let (ri, rj) = (at[i] - origin, at[j] - origin);
            let m = cross(ri, -f) + cross(rj, f) + ti + tj;
            let scale = f.length() * (ri.length() + rj.length()) + ti.abs() + tj.abs();
            assert!(
                m.abs() <= 8.0 * f64::EPSILON * scale,
                "bond {k}: {m:e} / {scale:e}"
            );
        }
        checked += 1;
    }
    assert_eq!(checked, b.len());
    // Summed over the particles, the bond forces (with the contacts) vanish to round-off.
    let (sum, scale) = (0..pp.len()).fold((DVec2::ZERO, 0.0), |(s, a), q| {
        (s + pp.force[q], a + pp.force[q].length())
    });
    assert!(sum.length() <= 16.0 * f64::EPSILON * scale);
}

/// A bonded lattice larger than one chunk of the bond and gather loops, shaken hard enough to
/// break bonds, run in a pool of `threads` threads with the contact and bond kernels in the form
/// `kernel`: the particle fingerprint and the cracks.
fn shaken_lattice(threads: usize, kernel: PairKernel) -> (String, Vec<Crack>, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut s = State::new(vec![material()]);
        s.gravity_m_s2 = DVec2::ZERO;
        let block = HexBlock {
            columns: 90,
            rows: 60,
            radius_m: 1e-3,
            origin: DVec2::ZERO,
            material: 0,
        };
        block.push(&mut s, 2650.0);
        for q in 0..s.particles.len() {
            let a = q as f64;
            s.particles.velocity[q] = DVec2::new((a * 1.3).sin(), (a * 0.7).cos()) * 0.5;
            s.particles.spin[q] = (a * 2.1).sin() * 300.0;
        }
        let params = ParallelBondParams {
            tensile_strength_pa: 5e6,
            tensile_strength_std_pa: 1e6,
            shear_strength_pa: 15e6,
            shear_strength_std_pa: 3e6,
            ..Default::default()
        };
        let opts = InstallOptions {
            gap_tolerance_m: 1e-12,
            seed: 3,
        };
        let r = install_bonds(&mut s, &params, &opts).unwrap();
        assert!(r.bonds > 2 * hfdem_bonds::CHUNK);
        let control = TimeStepControl::Auto {
            safety_factor: 0.3,
            every_steps: 10,
        };
        let stages: Vec<Box<dyn Stage>> = vec![
            Box::new(
                LinearContact::new(LinearContactParams {
                    skin_m: 0.1e-3,
                    ..Default::default()
                })
                .with_kernel(kernel)
                .unwrap(),
            ),
            Box::new(ParallelBonds::new().with_kernel(kernel).unwrap()),
            Box::new(Leapfrog::default()),
        ];
        let mut p = Pipeline::build(stages, control, &mut s).unwrap();
        p.run_steps(&mut s, 60).unwrap();
        (
            fingerprint(&s.particles),
            s.cracks.all().to_vec(),
            s.ledger.value(hfdem_bonds::BOND_BROKEN),
        )
    })
}

#[test]
fn same_bits_on_one_and_two_threads() {
    let one = shaken_lattice(1, pair_kernel());
    let two = shaken_lattice(2, pair_kernel());
    assert!(!one.1.is_empty(), "the shaking should break bonds");
    println!("{} cracks, {:.3e} J released", one.1.len(), one.2);
    assert_eq!(one.0, two.0);
    assert_eq!(one.1, two.1);
    assert_eq!(one.2.to_bits(), two.2.to_bits());
}

/// Every pair-kernel form this CPU runs (lane kernels: AVX-512F, AVX2, portable; two-lane
/// vectors) gives the bits of the default form, breaks included.
#[test]
fn same_bits_with_every_kernel_form() {
    let reference = shaken_lattice(2, pair_kernel());
    assert!(!reference.1.is_empty(), "the shaking should break bonds");
    let mut forms = 0;
    // The forms this CPU cannot run are reported as skipped in the test output.
    for kernel in
        hfdem_kernels::test_support::forms_or_report_skips("same_bits_with_every_kernel_form")
    {
        let run = shaken_lattice(2, kernel);
        assert_eq!(run.0, reference.0, "{kernel:?}");
        assert_eq!(run.1, reference.1, "{kernel:?}");
        assert_eq!(run.2.to_bits(), reference.2.to_bits(), "{kernel:?}");
        forms += 1;
    }
    // the portable lane kernels and the two-lane vectors run everywhere
    assert!(forms >= 2);
}

/// Kinetic energy at the full step from the half-step velocities around it (the discrete energy
/// leapfrog conserves for linear forces) plus the stored bond energy plus the ledger's energy of
/// the broken bonds, after each of `steps` steps of a shaken lattice with bonds only.
fn shaken_energy(frac: f64, strength_pa: f64, steps: usize) -> (Vec<f64>, usize, f64) {
    let mut s = State::new(vec![material()]);
    s.gravity_m_s2 = DVec2::ZERO;
    let block = HexBlock {
        columns: 20,
        rows: 10,
        radius_m: 1e-3,
        origin: DVec2::ZERO,
        material: 0,
    };
    block.push(&mut s, 2650.0);
    for q in 0..s.particles.len() {
        let a = q as f64;
        s.particles.velocity[q] = DVec2::new((a * 1.3).sin(), (a * 0.7).cos()) * 0.3;
        s.particles.spin[q] = (a * 2.1).sin() * 100.0;
    }
    let params = ParallelBondParams {
        tensile_strength_pa: strength_pa,
        tensile_strength_std_pa: if strength_pa.is_finite() {
            0.2 * strength_pa
        } else {
            0.0
        },
        shear_strength_pa: 3.0 * strength_pa,
        shear_strength_std_pa: if strength_pa.is_finite() {
            0.6 * strength_pa
        } else {
            0.0
        },
        ..Default::default()
    };
    let opts = InstallOptions {
        gap_tolerance_m: 1e-12,
        seed: 5,
    };
    install_bonds(&mut s, &params, &opts).unwrap();
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(ParallelBonds::new()),
        Box::new(Leapfrog::default()),
    ];
    // A constant step: a fraction of the critical step at the start.
    let control = TimeStepControl::Auto {
        safety_factor: frac,
        every_steps: u64::MAX,
    };
    let mut p = Pipeline::build(stages, control, &mut s).unwrap();
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let v0 = s.particles.velocity.clone();
        let w0 = s.particles.spin.clone();
        p.step(&mut s).unwrap();
        let pp = &s.particles;
        let mut e = s.stored_bond_energy_j() + s.ledger.value(hfdem_bonds::BOND_BROKEN);
        for q in 0..pp.len() {
            e += 0.5 * pp.mass[q] * v0[q].dot(pp.velocity[q]);
            e += 0.5 * pp.inertia[q] * w0[q] * pp.spin[q];
        }
        out.push(e);
    }
    (
        out,
        s.cracks.len(),
        s.ledger.value(hfdem_bonds::BOND_BROKEN),
    )
}

#[test]
fn the_ledger_closes_the_energy_balance_when_bonds_break() {
    // Shaken hard (0.3 m/s, 100 rad/s) the lattice is geometrically nonlinear, so even without
    // breaks the discrete energy is conserved only to second order in dt (a bounded spread).
    // With a fifth of the energy carried away by broken bonds, the balance must close as well
    // as without breaks, and tighten with dt.
    let mut spreads = vec![];
    for (frac, strength) in [(0.2, f64::INFINITY), (0.2, 3e6), (0.1, 3e6)] {
        let (e, cracks, released) = shaken_energy(frac, strength, 3000);
        let (lo, hi) = e
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let spread = (hi - lo) / e[0];
        println!(
            "dt = {frac} dt_crit, strength {strength:e} Pa: {cracks} cracks, {:.3e} of the \
             energy released, balance spread {spread:.3e}",
            released / e[0],
        );
        if strength.is_finite() {
            assert!(cracks > 5 && released > 0.05 * e[0], "{cracks} cracks");
        }
        spreads.push(spread);
    }
    assert!(spreads[0] < 2e-7, "{spreads:?}");
    assert!(spreads[1] < 2e-7, "{spreads:?}");
    assert!(spreads[2] < 0.5 * spreads[1], "{spreads:?}");
}
