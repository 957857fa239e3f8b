//! Conservation of the pore network: fluid mass through random merges and splits with random
//! apertures and the pressure forces on, zero net pressure force of a closed domain and on the
//! particles, and the extreme corners of viscosity, bulk modulus and aperture on a bonded block
//! driven by a borehole.

use hfdem_bonds::{
    install_bonds, specimen::HexBlock, InstallOptions, ParallelBondParams, ParallelBonds,
};
mod common;

use common::{brute_force_contacts, granite, hex_block};
use hfdem_core::{DVec2, Pipeline, Stage, StageKey, StageList, State, TimeStepControl};
use hfdem_hydro::{
    Borehole, BoreholeLoading, Boundaries, Boundary, FluidParams, FluidUpdate, HydroParams,
    PoreFluid, PoreNetwork,
};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, TestCaseError, TestRunner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A jittered hexagonal cloud whose pairs sit near touching, so that small moves open and
/// close contacts (domains merge and split).
fn cloud(rng: &mut ChaCha8Rng, columns: usize, rows: usize, r: f64) -> State {
    let mut s = hex_block(columns, rows, r);
    for i in 0..s.particles.len() {
        let f = 1.0 + rng.random_range(-0.015..0.02);
        s.particles.set_radius(i, r * f, 2630.0);
        s.particles.position[i] +=
            DVec2::new(rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01)) * r;
    }
    s
}

/// The aperture `w0` of the random networks, m: none (impermeable rock: only the channels with
/// a gap conduct) in a fifth of the cases, else log-uniform from 1e-8 to 1e-4.
fn initial_aperture() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        4 => (-8.0f64..-4.0).prop_map(|l| 10f64.powf(l)),
    ]
}

/// One random network case.
#[derive(Debug, Clone)]
struct NetworkCase {
    /// Seed of the cloud and of its moves.
    seed: u64,
    /// Backward Euler everywhere, else the automatic choice.
    implicit: bool,
    /// log10 of the viscosity in Pa s.
    log_mu: f64,
    /// log10 of the fluid bulk modulus in Pa.
    log_kf: f64,
    /// Aperture w0 of the touching channels, m.
    w0: f64,
    /// Left and right boundaries drained (at 0.2 and 0 MPa), else all sealed.
    drained: bool,
}

fn network_case() -> impl Strategy<Value = NetworkCase> {
    (
        0u64..1_000_000,
        any::<bool>(),
        -9.0f64..0.0,
        7.0f64..10.0,
        initial_aperture(),
        any::<bool>(),
    )
        .prop_map(
            |(seed, implicit, log_mu, log_kf, w0, drained)| NetworkCase {
                seed,
                implicit,
                log_mu,
                log_kf,
                w0,
                drained,
            },
        )
}

/// Steps of one network run in which something happened.
#[derive(Debug, Clone, Copy)]
struct NetworkActivity {
    /// The case's aperture w0, m.
    w0: f64,
    /// Steps in which the pressure forces on the particles were not all zero.
    pushed: usize,
    /// Steps in which more fluid than the balance tolerance flowed across the vertical line
    /// through the borehole.
    flowed: usize,
}

/// Runs the network of `c` for 60 steps of random moves and checks, at every step: the mass
/// balance to 1e-9, finite non-negative pressures, every closed domain's pressure forces and
/// all the forces the stage applied to the particles summing to zero.
fn network_run(c: &NetworkCase) -> Result<NetworkActivity, TestCaseError> {
    let NetworkCase {
        seed,
        implicit,
        log_mu,
        log_kf,
        w0,
        drained,
    } = *c;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r = 1e-3;
    let mut state = cloud(&mut rng, 9, 8, r);
    brute_force_contacts(&mut state, -0.1);
    let centre = state.particles.position.iter().sum::<DVec2>() / state.particles.len() as f64;
    let mut params = HydroParams::new(FluidParams {
        viscosity_pa_s: 10f64.powf(log_mu),
        bulk_modulus_pa: 10f64.powf(log_kf),
        initial_aperture_m: w0,
        ..FluidParams::default()
    });
    params.update = if implicit {
        FluidUpdate::Implicit
    } else {
        FluidUpdate::Auto
    };
    prop_assert!(params.pressure_forces, "pressure forces are on by default");
    if drained {
        params.boundaries = Boundaries {
            left: Boundary::Drained { pressure_pa: 2e5 },
            right: Boundary::Drained { pressure_pa: 0.0 },
            ..Boundaries::sealed()
        };
    }
    params.borehole = Some(Borehole {
        centre_m: centre,
        loading: BoreholeLoading::Rate {
            flow_rate_m3_s: 1e-5,
            initial_pressure_pa: 1e6,
        },
    });
    let mut net = PoreNetwork::new(params);
    net.setup(&mut state).unwrap();
    let mut rebuilds_seen = 0;
    let (mut pushed, mut flowed) = (0, 0);
    for step in 0..60 {
        state.clock.dt_s = 10f64.powf(rng.random_range(-8.0..-4.0));
        state.particles.clear_forces();
        if let Err(e) = net.run(&mut state) {
            if std::env::var("HYDRO_DEBUG").is_ok() {
                let t = net.topology();
                for d in 0..t.domain_count() {
                    eprintln!(
                        "d {d}: V {:e} S {:e} P {:e} n {}",
                        net.volumes()[d],
                        net.stored()[d],
                        net.pressures()[d],
                        t.domain_half_edges(d as u32).len()
                    );
                }
            }
            panic!("{e}");
        }
        let out = net.readout().clone();
        if std::env::var("HYDRO_DEBUG").is_ok() {
            eprintln!(
                "step {step}: rebuilds {} max P {:e} released {:e} dt {:e} upd {:?} imp {}",
                out.rebuilds,
                out.max_pressure_pa,
                out.released_m3,
                state.clock.dt_s,
                out.update,
                out.implicit_domains
            );
        }
        prop_assert!(
            out.mass_balance_error().abs() < 1e-9,
            "step {step}: balance error {:e}",
            out.mass_balance_error()
        );
        // the released borehole fluid (the tracer, clamped to each domain's store) is part of
        // the released fluid. (It is not bounded by the borehole's fill plus the injected
        // volume: the upwind tracer is a diagnostic, not conserved to round-off where drained
        // inflow mixes in; this case found 1.03e-5 m^3 released against 1.02e-5 ever held.)
        prop_assert!(
            out.released_injected_m3 >= 0.0
                && out.released_injected_m3 <= out.released_m3 * (1.0 + 1e-12) + 1e-300,
            "step {step}: released borehole fluid {:e} of released {:e}",
            out.released_injected_m3,
            out.released_m3
        );
        for &p in net.pressures() {
            prop_assert!(p.is_finite() && p >= 0.0);
        }
        for d in 0..net.topology().domain_count() as u32 {
            let pr = net.pressures()[d as usize];
            let sum = net.domain_force_sum(d);
            prop_assert!(sum.length() <= 1e-12 * pr * 1e2 * r, "domain {d}: {sum:?}");
        }
        // The pressure forces on the particles: the closed domains' sums, each zero to
        // the tolerance above.
        let p = &state.particles;
        let total: DVec2 = p.force.iter().sum();
        let magnitude: f64 = p.force.iter().map(|f| f.length()).sum();
        let tol: f64 = net.pressures().iter().map(|&pr| 1e-12 * pr * 1e2 * r).sum();
        prop_assert!(
            total.length() <= tol,
            "step {step}: pressure forces sum to {total:?}, tolerance {tol:e}"
        );
        pushed += (magnitude > 0.0) as usize;
        // Fluid moved between domains: the channels across a vertical line through the
        // borehole carried more fluid this step than the balance tolerance, so that an error
        // in moving it would show in the balance.
        let scale = out.initial_stored_m3 + out.injected_m3.abs() + out.inflow_m3;
        let moved = net.flow_across_x(&state, centre.x).abs() * state.clock.dt_s;
        flowed += (moved > 1e-9 * scale) as usize;
        rebuilds_seen = out.rebuilds;
        state.clock.time_s += state.clock.dt_s;
        state.clock.step += 1;
        // move every disk a little: contacts open and close
        for i in 0..state.particles.len() {
            state.particles.position[i] +=
                DVec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * 0.01 * r;
        }
        brute_force_contacts(&mut state, -0.1);
    }
    prop_assert!(
        rebuilds_seen > 5,
        "only {rebuilds_seen} topology changes: the test would not test merges"
    );
    Ok(NetworkActivity { w0, pushed, flowed })
}

/// Random small networks whose contacts open and close every few steps, with random aperture
/// `w0` and the pressure forces on (the default): injected + inflow = stored change + outflow +
/// released, to 1e-9 of the exchanged volume, at every step ([`network_run`]). Every case must
/// push the particles (the borehole starts at 1 MPa), and in at least half the cases with
/// `w0 > 0` more fluid than that tolerance must flow between domains, so that the balance is
/// not just the injection.
#[test]
fn fluid_mass_is_conserved_through_merges_and_splits() {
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
    let mut runner = TestRunner::new(config);
    let result = runner.run(&network_case(), |c| {
        let a = network_run(&c)?;
        prop_assert!(a.pushed > 0, "the pressure forces never acted");
        seen.borrow_mut().push(a);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let seen = seen.into_inner();
    let open: Vec<&NetworkActivity> = seen.iter().filter(|a| a.w0 > 0.0).collect();
    let flowing = open.iter().filter(|a| a.flowed > 0).count();
    eprintln!(
        "networks: {} cases, {} with w0 > 0, {flowing} of them with flow across the borehole \
         line; pressure forces in {:.0} % of the steps",
        seen.len(),
        open.len(),
        100.0 * seen.iter().map(|a| a.pushed).sum::<usize>() as f64 / (60 * seen.len()) as f64
    );
    // Flow across the line needs a pressure difference left at the end of a step (low
    // viscosities equalise the pressures within the step) and a wide enough aperture. Observed:
    // 45 to 50 of 52 to 56 cases with w0 > 0 per run, over 3 runs.
    assert!(
        2 * flowing >= open.len() && !open.is_empty(),
        "fluid flowed in only {flowing} of {} cases with w0 > 0",
        open.len()
    );
}

/// Contact, bonds, the pore network with `params` and leapfrog with local damping 0.7.
fn bonded_pipeline(
    state: &mut State,
    params: HydroParams,
    control: TimeStepControl,
) -> (Pipeline, StageKey<PoreNetwork>) {
    let mut stages = StageList::new();
    stages.add(LinearContact::new(LinearContactParams {
        skin_m: 1e-4,
        ..Default::default()
    }));
    stages.add(ParallelBonds::new());
    let net = stages.add(PoreNetwork::new(params));
    stages.add(Leapfrog {
        local_damping: 0.7,
        ..Leapfrog::default()
    });
    (Pipeline::build(stages, control, state).unwrap(), net)
}

/// A bonded hexagonal block with a hole in the middle (the borehole).
fn holed_block() -> (State, DVec2) {
    let r = 5e-4;
    let mut s = State::new(vec![granite()]);
    let block = HexBlock {
        columns: 24,
        rows: 22,
        radius_m: r,
        origin: DVec2::ZERO,
        material: 0,
    };
    block.push(&mut s, 2630.0);
    let centre = DVec2::new(block.width_m(), block.height_m()) * 0.5;
    let keep: Vec<bool> = s
        .particles
        .position
        .iter()
        .map(|p| (*p - centre).length() > 3.2 * r)
        .collect();
    s.particles.retain(&keep);
    install_bonds(
        &mut s,
        &ParallelBondParams::default(),
        &InstallOptions {
            gap_tolerance_m: 1e-9 * r,
            seed: 3,
        },
    )
    .unwrap();
    (s, centre)
}

/// The corners of the issue: mu = 1e-9 and 100 Pa s, K_f = 1e7 and 1e10 Pa, w0 = 0 and 1e-5 m,
/// each on a bonded block loaded by a fast borehole pressure ramp with full mechanics: no NaN,
/// pressures bounded, mass conserved.
#[test]
fn extreme_fluids_stay_finite_bounded_and_conservative() {
    for &mu in &[1e-9, 100.0] {
        for &kf in &[1e7, 1e10] {
            for &w0 in &[0.0, 1e-5] {
                let (mut state, centre) = holed_block();
                let mut params = HydroParams::new(FluidParams {
                    viscosity_pa_s: mu,
                    bulk_modulus_pa: kf,
                    initial_aperture_m: w0,
                    ..FluidParams::default()
                });
                params.boundaries = Boundaries::drained(0.0);
                let p_max = 20e6;
                params.borehole = Some(Borehole {
                    centre_m: centre,
                    loading: BoreholeLoading::Ramp {
                        start_pa: 0.0,
                        rate_pa_s: 1e11,
                    },
                });
                let (mut pipe, net) = bonded_pipeline(
                    &mut state,
                    params,
                    TimeStepControl::Auto {
                        safety_factor: 0.5,
                        every_steps: 10,
                    },
                );
                let label = format!("mu {mu:e}, Kf {kf:e}, w0 {w0:e}");
                pipe.run_steps(&mut state, 1).unwrap();
                assert!(
                    pipe.get(net).readout().borehole_pressure_pa.is_some(),
                    "{label}: no borehole domain found"
                );
                // ramp to p_max, then hold the state for a while
                let mut steps = 0;
                let mut bore = 0.0;
                let mut broke_through = false;
                while bore < p_max && steps < 20_000 {
                    pipe.run_steps(&mut state, 50)
                        .unwrap_or_else(|e| panic!("{label}: {e}"));
                    steps += 50;
                    let out = pipe.get(net).readout().clone();
                    assert!(
                        out.mass_balance_error().abs() < 1e-9,
                        "{label}: balance {:e}",
                        out.mass_balance_error()
                    );
                    assert!(
                        out.max_pressure_pa.is_finite(),
                        "{label}: non-finite pressure"
                    );
                    let Some(b) = out.borehole_pressure_pa else {
                        // the fracture reached the drained edge: the borehole is open to the
                        // exterior
                        broke_through = true;
                        break;
                    };
                    bore = b;
                    assert!(
                        out.max_pressure_pa.is_finite(),
                        "{label}: non-finite pressure"
                    );
                    assert!(
                        out.max_pressure_pa <= 3.0 * bore.max(1e6),
                        "{label}: {:e} Pa with the borehole at {bore:e}",
                        out.max_pressure_pa
                    );
                }
                let out = pipe.get(net).readout().clone();
                eprintln!(
                    "{label}: {steps} steps, broke through {broke_through}, borehole {:.2} MPa, max {:.2} MPa, cracks {}, updates e/i/m {:?}, balance {:.1e}",
                    out.borehole_pressure_pa.unwrap_or(f64::NAN) / 1e6,
                    out.max_pressure_pa / 1e6,
                    state.cracks.len(),
                    out.steps_by_update,
                    out.mass_balance_error()
                );
                assert!(
                    broke_through || steps < 20_000,
                    "{label}: the ramp did not reach {p_max:e} Pa"
                );
            }
        }
    }
}

/// A staged pressure schedule holds the borehole at each stage's pressure, and the ledger books
/// the fluid that took.
#[test]
fn staged_borehole_pressure_follows_its_schedule() {
    let (mut state, centre) = holed_block();
    let mut params = HydroParams::new(FluidParams {
        initial_aperture_m: 1e-6,
        ..FluidParams::default()
    });
    params.borehole = Some(Borehole {
        centre_m: centre,
        loading: BoreholeLoading::Staged {
            stages: vec![
                hfdem_hydro::PressureStage {
                    until_s: 2e-5,
                    pressure_pa: 2e6,
                },
                hfdem_hydro::PressureStage {
                    until_s: 4e-5,
                    pressure_pa: 5e6,
                },
            ],
        },
    });
    let (mut pipe, net) = bonded_pipeline(&mut state, params, TimeStepControl::Fixed(1e-8));
    let mut seen = Vec::new();
    while state.clock.time_s < 6e-5 {
        pipe.run_steps(&mut state, 100).unwrap();
        let r = pipe.get(net).readout();
        // what the stage publishes in the state is its readout
        let published = state.resources.get::<PoreFluid>().unwrap();
        assert_eq!(published.readout.injected_m3, r.injected_m3);
        assert_eq!(published.domain_pressure_pa, pipe.get(net).pressures());
        seen.push((
            r.time_s,
            r.borehole_pressure_pa.unwrap(),
            r.injected_m3,
            r.mass_balance_error(),
        ));
    }
    for &(t, p, _, err) in &seen {
        let want = if t < 2e-5 { 2e6 } else { 5e6 };
        assert_eq!(p, want, "at {t:e} s");
        assert!(err.abs() < 1e-9);
    }
    // fluid went in at each stage change (the borehole and the rock around it take it)
    let injected: Vec<f64> = seen.iter().map(|s| s.2).collect();
    assert!(injected.last().unwrap() > &injected[0]);
}
