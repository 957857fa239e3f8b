//! Property test: the pipes only move heat. In an insulated random network (random sizes,
//! temperatures, specific heats and bonds, some bonds breaking mid-run) the heat held by the
//! reservoirs, `sum m c T`, stays what it was to round-off; with held and given-flux boundaries
//! it changes by exactly what the ledger booked. Both for the explicit update (at its automatic
//! step) and the backward-Euler update (at fixed steps drawn from 0.1 to 100 s, bonds breaking),
//! whose conservation rests on the solve: the pipe terms cancel in the sum of the rows, so the
//! heat error is `dt` times the sum of the Cholesky residuals.

mod common;

use hfdem_core::{Pipeline, StageList, State, TimeStepControl};
use hfdem_thermal::{
    Conduction, ConductionParams, ParticleSet, PipeResistance, Scheme, ThermalBoundary,
    ThermalState, HELD, SUPPLIED,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Explicit at the automatic step (`implicit_dt: None`) or backward Euler at this fixed step.
fn run(
    mut state: State,
    boundaries: Vec<ThermalBoundary>,
    breaks: &[usize],
    seed: u64,
    implicit_dt: Option<f64>,
) -> (f64, f64, f64) {
    let before = state
        .resources
        .get::<ThermalState>()
        .unwrap()
        .heat_content_j(&state.particles);
    let mut stages = StageList::new();
    stages.add(Conduction::new(ConductionParams {
        resistance: PipeResistance::FromConductivity {
            conductivity_w_m_k: 3.0,
            area: hfdem_thermal::SpecimenArea::BoundingBox,
        },
        boundaries,
        scheme: match implicit_dt {
            None => Scheme::ForwardEuler,
            Some(_) => Scheme::BackwardEuler,
        },
        ..Default::default()
    }));
    let control = match implicit_dt {
        None => TimeStepControl::Auto {
            safety_factor: 0.9,
            every_steps: 50,
        },
        Some(dt) => TimeStepControl::Fixed(dt),
    };
    let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xdead);
    for &k in breaks {
        pipe.run_steps(&mut state, 100).unwrap();
        // a bond breaks: its pipe goes (the particles do not touch: no contact list)
        let nb = state.bonds.len();
        state.bonds.intact[(k + rng.random_range(0..nb)) % nb] = false;
    }
    pipe.run_steps(&mut state, 100).unwrap();
    let after = state
        .resources
        .get::<ThermalState>()
        .unwrap()
        .heat_content_j(&state.particles);
    (
        before,
        after,
        state.ledger.value(HELD) + state.ledger.value(SUPPLIED),
    )
}

/// [`common::random_network`] with its temperatures and heats in a `ThermalState`.
fn network(n: usize, seed: u64, lo_k: f64, hi_k: f64) -> State {
    let (mut state, kelvin, specific_heat_j_kg_k) = common::random_network(n, seed, lo_k, hi_k);
    state.resources.insert_particle_data(ThermalState {
        kelvin,
        specific_heat_j_kg_k,
    });
    state
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn an_insulated_network_conserves_heat(
        n in 4usize..80,
        seed in 0u64..1_000_000,
        breaks in proptest::collection::vec(0usize..1000, 0..4),
    ) {
        let (before, after, booked) = run(network(n, seed, 200.0, 800.0), Vec::new(), &breaks, seed, None);
        prop_assert_eq!(booked, 0.0);
        let rel = (after - before).abs() / before;
        prop_assert!(rel <= 1e-12, "relative heat error {:e}", rel);
    }

    #[test]
    fn boundaries_change_the_heat_by_what_the_ledger_booked(
        n in 6usize..80,
        seed in 0u64..1_000_000,
        // a given power drawing heat out of its three disks (the smallest hold about 200 J at
        // 200 K) may not exceed what they hold over the run (up to 100 steps of 100 s): beyond,
        // their temperature falls below 0 K whatever the scheme (a drawn case, -1.25 W over
        // 6,900 s, did), which the stage rightly stops as unstable
        power in -0.05f64..2.0,
    ) {
        let boundaries = vec![
            ThermalBoundary::held(ParticleSet::List(vec![0, 1]), 900.0),
            ThermalBoundary::flux(ParticleSet::List(vec![2, 3, 4]), power),
        ];
        let (before, after, booked) = run(network(n, seed, 200.0, 800.0), boundaries, &[], seed, None);
        let rel = ((after - before) - booked).abs() / before;
        prop_assert!(rel <= 1e-12, "relative heat error {:e}", rel);
    }

    #[test]
    fn backward_euler_conserves_heat_in_an_insulated_network(
        n in 4usize..80,
        seed in 0u64..1_000_000,
        breaks in proptest::collection::vec(0usize..1000, 0..4),
        dt in 0.1f64..100.0,
    ) {
        let (before, after, booked) =
            run(network(n, seed, 200.0, 800.0), Vec::new(), &breaks, seed, Some(dt));
        prop_assert_eq!(booked, 0.0);
        let rel = (after - before).abs() / before;
        prop_assert!(rel <= 1e-12, "relative heat error {:e}", rel);
    }

    #[test]
    fn backward_euler_changes_the_heat_by_what_the_ledger_booked(
        n in 6usize..80,
        seed in 0u64..1_000_000,
        // a given power drawing heat out of its three disks (the smallest hold about 200 J at
        // 200 K) may not exceed what they hold over the run (up to 100 steps of 100 s): beyond,
        // their temperature falls below 0 K whatever the scheme (a drawn case, -1.25 W over
        // 6,900 s, did), which the stage rightly stops as unstable
        power in -0.05f64..2.0,
        dt in 0.1f64..100.0,
    ) {
        let boundaries = vec![
            ThermalBoundary::held(ParticleSet::List(vec![0, 1]), 900.0),
            ThermalBoundary::flux(ParticleSet::List(vec![1, 2, 3, 4]), power),
        ];
        let (before, after, booked) =
            run(network(n, seed, 200.0, 800.0), boundaries, &[], seed, Some(dt));
        let rel = ((after - before) - booked).abs() / before;
        prop_assert!(rel <= 1e-12, "relative heat error {:e}", rel);
    }
}
