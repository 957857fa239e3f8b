//! Property tests of issue 19, section 4: pure conduction creates no new extremum (maximum
//! principle), forward Euler at its bound and backward Euler at any step; the pipe network moves
//! heat symmetrically; and the channel exchange over extreme corners (conductivities 1e-3 to
//! 1e3 W/(m K), apertures 1e-7 to 1e-2 m, temperature differences 0 to 500 K, flows from 0 to
//! far beyond the laminar range) gives no NaN, no outlet beyond the inlet and wall temperatures,
//! and walls whose heat sums to the fluid's gain.

mod common;

use hfdem_core::{Pipeline, StageList, State, TimeStepControl};
use hfdem_thermal::convection::{exchange, ChannelFlow, FluidThermal};
use hfdem_thermal::{Conduction, ConductionParams, PipeResistance, Scheme, ThermalState};
use proptest::prelude::*;

fn extremes(state: &State) -> (f64, f64) {
    let t = &state.resources.get::<ThermalState>().unwrap().kelvin;
    t.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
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
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn pure_conduction_creates_no_new_extremum(
        n in 4usize..60,
        seed in 0u64..1_000_000,
        k in 1e-3f64..1e3,
        implicit_dt in proptest::option::of(0.01f64..1e4),
    ) {
        let mut state = network(n, seed, 250.0, 750.0);
        let (lo, hi) = extremes(&state);
        let mut stages = StageList::new();
        stages.add(Conduction::new(ConductionParams {
            resistance: PipeResistance::FromConductivity {
                conductivity_w_m_k: k,
                area: hfdem_thermal::SpecimenArea::BoundingBox,
            },
            scheme: if implicit_dt.is_some() { Scheme::BackwardEuler } else { Scheme::ForwardEuler },
            ..Default::default()
        }));
        // forward Euler at its bound itself (safety 1): the reservoir update is then a convex
        // combination of the neighbours' temperatures
        let control = match implicit_dt {
            Some(dt) => TimeStepControl::Fixed(dt),
            None => TimeStepControl::Auto { safety_factor: 1.0, every_steps: 1 },
        };
        let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
        for _ in 0..50 {
            pipe.step(&mut state).unwrap();
            let (a, b) = extremes(&state);
            let tol = 1e-12 * hi;
            prop_assert!(a >= lo - tol && b <= hi + tol, "[{a}, {b}] beyond [{lo}, {hi}]");
        }
    }

    #[test]
    fn the_pipes_move_heat_symmetrically(
        n in 4usize..60,
        seed in 0u64..1_000_000,
    ) {
        // one explicit update: each particle's change times its heat capacity is the sum of its
        // pipes' powers, and the powers cancel over the network to rounding
        let mut state = network(n, seed, 250.0, 750.0);
        let before = state.resources.get::<ThermalState>().unwrap().clone();
        let mut stages = StageList::new();
        let key = stages.add(Conduction::new(ConductionParams {
            resistance: PipeResistance::Uniform { eta_k_per_w_m: 100.0 },
            ..Default::default()
        }));
        let mut pipe = Pipeline::build(stages, TimeStepControl::Auto { safety_factor: 0.5, every_steps: 1 }, &mut state).unwrap();
        let dt = state.clock.dt_s;
        pipe.step(&mut state).unwrap();
        let after = state.resources.get::<ThermalState>().unwrap();
        let pipes = pipe.get(key).pipes();
        let mut gained = vec![0.0f64; n];
        for k in 0..pipes.len() {
            let (i, j) = (pipes.i[k] as usize, pipes.j[k] as usize);
            let q = (before.kelvin[i] - before.kelvin[j]) / (100.0 * pipes.length_m[k]);
            gained[i] -= q * dt;
            gained[j] += q * dt;
        }
        let mut total = 0.0;
        let mut scale = 0.0f64;
        for i in 0..n {
            let c = state.particles.mass[i] * before.specific_heat_j_kg_k[i];
            let change = c * (after.kelvin[i] - before.kelvin[i]);
            prop_assert!((change - gained[i]).abs() <= 1e-9 * gained[i].abs().max(1e-12 * c * before.kelvin[i]),
                "particle {i}: {change} vs {}", gained[i]);
            total += gained[i];
            scale = scale.max(gained[i].abs());
        }
        prop_assert!(total.abs() <= 1e-12 * scale.max(1e-300) * n as f64, "{total}");
    }

    #[test]
    fn the_channel_exchange_stays_bounded_over_extreme_corners(
        k_f in 1e-3f64..1e3,
        aperture in 1e-7f64..1e-2,
        length in 1e-4f64..1e-1,
        log_flow in -16.0f64..2.0,
        inlet in 273.0f64..773.0,
        dti in 0.0f64..500.0,
        dtj in -500.0f64..500.0,
    ) {
        let fluid = FluidThermal { conductivity_w_m_k: k_f, heat_capacity_j_m3_k: 4.18e6 };
        let q = 10f64.powf(log_flow);
        let ch = ChannelFlow { aperture_m: aperture, length_m: length, flow_m3_s: q };
        let (ti, tj) = (inlet + dti, (inlet + dtj).max(1.0));
        let x = exchange(&fluid, &ch, inlet, ti, tj);
        prop_assert!(x.outlet_kelvin.is_finite() && x.from_i_w.is_finite() && x.from_j_w.is_finite());
        let lo = inlet.min(ti).min(tj);
        let hi = inlet.max(ti).max(tj);
        let tol = 1e-12 * hi;
        prop_assert!(x.outlet_kelvin >= lo - tol && x.outlet_kelvin <= hi + tol,
            "outlet {} beyond [{lo}, {hi}]", x.outlet_kelvin);
        // the outlet lies between the inlet and the walls' mean
        let ts = 0.5 * (ti + tj);
        prop_assert!((x.outlet_kelvin - inlet) * (ts - inlet) >= -tol * tol);
        let gain = 4.18e6 * q * (x.outlet_kelvin - inlet);
        let given = x.from_i_w + x.from_j_w;
        // to the rounding of the larger of the two walls' powers (walls far hotter and colder
        // than the fluid give and take far more than the fluid keeps)
        let scale = gain.abs().max(x.from_i_w.abs()).max(x.from_j_w.abs()).max(1e-300);
        prop_assert!((given - gain).abs() <= 1e-12 * scale + 1e-12 * 4.18e6 * q * hi,
            "walls {given} vs fluid {gain}");
    }
}
