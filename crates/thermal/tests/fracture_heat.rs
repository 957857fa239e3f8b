//! The convective-conductive exchange (`FractureHeat`) with the pore network carrying the
//! fluid's heat: rock plus fluid keep their heat to rounding less what the edges carry, the
//! exchange cools hot rock with cold fluid and never overshoots, and the one-way coupling
//! heats the rock towards the held fluid temperature.

mod common;
use common::*;
use hfdem_core::{DVec2, Pipeline, StageList, State, TimeStepControl};
use hfdem_hydro::{
    Boundaries, Boundary, FluidHeat, FluidHeatInput, FluidParams, FluidUpdate, HydroParams,
    PoreFluid, PoreNetwork,
};
use hfdem_thermal::{
    Conduction, ConductionParams, Coupling, FractureHeat, FractureHeatParams, HeatSources,
    PipeResistance, ThermalState, FROM_FLUID,
};

const R: f64 = 1e-3;
const WATER_RHO_C: f64 = 4.18e6;

/// A bonded 10 x 6 hexagonal block of 1 mm disks at 400 K, permeable (w0 = 1e-5 m), water at
/// 300 K flowing in from the left (drained at 0.1 MPa) and out at the right (drained at 0): the
/// pipeline of the pore network (implicit, no pressure forces), the exchange and conduction,
/// at 0.5 ms steps (the exchange's bound `m c / sum h L` is about 3 ms here: the 10 um water
/// films have `h L` = 450 W/K per channel, against 1.7 W/K per rock pipe).
fn block(coupling: Coupling) -> (State, Pipeline, [hfdem_core::StageKey<FractureHeat>; 1]) {
    let mut state = hex_lattice(10, 6, R, 1e7, |_, _| false);
    state.gravity_m_s2 = DVec2::ZERO;
    let n = state.particles.len();
    state
        .resources
        .insert_particle_data(ThermalState::uniform(n, 400.0, 1050.0));
    let mut hp = HydroParams::new(FluidParams {
        viscosity_pa_s: 1e-3,
        initial_aperture_m: 1e-5,
        ..FluidParams::default()
    });
    hp.update = FluidUpdate::Implicit;
    hp.pressure_forces = false;
    hp.boundaries = Boundaries {
        left: Boundary::Drained { pressure_pa: 1e5 },
        right: Boundary::Drained { pressure_pa: 0.0 },
        ..Boundaries::sealed()
    };
    hp.heat = Some(FluidHeat {
        heat_capacity_j_m3_k: WATER_RHO_C,
        initial_kelvin: 300.0,
        injection_kelvin: 300.0,
        drained_inflow_kelvin: 300.0,
        advect: !matches!(coupling, Coupling::QuasiSteady { .. }),
    });
    let mut stages = StageList::new();
    stages.add(PoreNetwork::new(hp));
    let fh = stages.add(FractureHeat::new(FractureHeatParams {
        fluid_conductivity_w_m_k: 0.6,
        fluid_density_kg_m3: 1000.0,
        fluid_viscosity_pa_s: 1e-3,
        coupling,
    }));
    stages.add(Conduction::new(ConductionParams {
        resistance: PipeResistance::Uniform {
            eta_k_per_w_m: 3f64.sqrt() / (3.0 * 2.0 * R),
        },
        ..ConductionParams::default()
    }));
    let pipe = Pipeline::build(stages, TimeStepControl::Fixed(5e-4), &mut state).unwrap();
    (state, pipe, [fh])
}

fn rock_heat(state: &State) -> f64 {
    state
        .resources
        .get::<ThermalState>()
        .unwrap()
        .heat_content_j(&state.particles)
}

#[test]
fn rock_and_fluid_keep_their_heat_less_what_the_edges_carry() {
    let (mut state, mut pipe, [fh]) = block(Coupling::TwoWay);
    let rock0 = rock_heat(&state);
    pipe.step(&mut state).unwrap();
    let fluid0 = state
        .resources
        .get::<PoreFluid>()
        .unwrap()
        .heat
        .as_ref()
        .unwrap()
        .ledger
        .initial_j;
    let mut last_min = f64::INFINITY;
    for _ in 0..300 {
        pipe.step(&mut state).unwrap();
        let t = &state.resources.get::<ThermalState>().unwrap().kelvin;
        last_min = t.iter().copied().fold(f64::INFINITY, f64::min);
        // cold water cools hot rock, never below the water's temperature
        assert!(t.iter().all(|&k| k > 300.0 - 1e-9 && k <= 400.0 + 1e-9));
    }
    assert!(last_min < 399.0, "the rock did not cool: {last_min}");
    let fluid = state.resources.get::<PoreFluid>().unwrap();
    let view = fluid.heat.as_ref().unwrap();
    let l = view.ledger;
    let fluid_now: f64 = view.domain_heat_j.iter().sum();
    // the fluid's own ledger closes
    assert!(
        (fluid_now - l.expected_j()).abs() <= 1e-12 * l.initial_j.abs().max(l.inflow_j),
        "fluid ledger: {fluid_now} vs {}",
        l.expected_j()
    );
    let pending: f64 = state
        .resources
        .get::<FluidHeatInput>()
        .unwrap()
        .joules
        .iter()
        .sum();
    let sources: f64 = state
        .resources
        .get::<HeatSources>()
        .unwrap()
        .joules
        .iter()
        .sum();
    let r = pipe.get(fh).readout();
    let rock = rock_heat(&state);
    // the rock lost what the fluid took, booked in FROM_FLUID
    let from_fluid = state.ledger.value(FROM_FLUID);
    assert!(
        (rock - rock0 - from_fluid).abs() <= 1e-12 * rock0,
        "rock: {} vs {from_fluid}",
        rock - rock0
    );
    assert!((from_fluid + r.to_fluid_j + sources).abs() <= 1e-12 * rock0 * 1e-3 + 1e-9);
    // rock + fluid + pending = start + what came in - what went out
    let total = rock + fluid_now + pending + sources;
    let expected =
        rock0 + fluid0 + l.inflow_j - l.outflow_j - l.released_j + l.injected_j - r.to_outflow_j;
    assert!(
        (total - expected).abs() <= 1e-12 * (rock0 + l.inflow_j),
        "total {total} vs {expected} (difference {:e} J)",
        total - expected
    );
    eprintln!(
        "rock min {last_min} K, fluid took {:e} J, balance {:e} J of {:e}, Courant {:e}, Re {:e}, entrance/L {:e}",
        r.to_fluid_j,
        total - expected,
        rock0,
        view.max_courant,
        r.max_reynolds,
        r.max_entrance_ratio
    );
    assert!(r.to_fluid_j > 0.0);
    assert!(view.max_courant <= 1.0, "{}", view.max_courant);
    assert!(r.max_reynolds > 0.0 && r.max_reynolds < 2300.0, "{r:?}");
}

#[test]
fn one_way_coupling_heats_the_rock_towards_the_held_fluid_and_leaves_the_fluid_alone() {
    let (mut state, mut pipe, [fh]) = block(Coupling::OneWay {
        fluid_kelvin: 500.0,
    });
    let rock0 = rock_heat(&state);
    for _ in 0..200 {
        pipe.step(&mut state).unwrap();
    }
    let t = &state.resources.get::<ThermalState>().unwrap().kelvin;
    let max = t.iter().copied().fold(0.0, f64::max);
    eprintln!("one-way: hottest particle {max} K");
    assert!(max > 400.5 && max <= 500.0 + 1e-9, "{max}");
    let fluid = state.resources.get::<PoreFluid>().unwrap();
    let l = fluid.heat.as_ref().unwrap().ledger;
    assert_eq!(
        l.added_j, 0.0,
        "one-way: the fluid's heat is not changed by the exchange"
    );
    let r = pipe.get(fh).readout();
    let rock = rock_heat(&state);
    assert!(((rock - rock0) + r.to_fluid_j).abs() <= 1e-12 * rock0);
}

#[test]
fn quasi_steady_fluid_stays_between_the_inflow_and_the_rock_and_the_rock_loses_what_it_takes() {
    let (mut state, mut pipe, [fh]) = block(Coupling::QuasiSteady {
        inflow_kelvin: 300.0,
    });
    let rock0 = rock_heat(&state);
    for _ in 0..300 {
        pipe.step(&mut state).unwrap();
        let steady = pipe.get(fh).steady_kelvin();
        // no new extremum: every reached pore between the inflow's and the hottest rock's
        assert!(steady
            .iter()
            .filter(|t| t.is_finite())
            .all(|&t| (300.0 - 1e-9..=400.0 + 1e-9).contains(&t)));
    }
    assert!(pipe.get(fh).steady_kelvin().iter().any(|t| t.is_finite()));
    let r = pipe.get(fh).readout();
    let rock = rock_heat(&state);
    assert!(r.to_fluid_j > 0.0);
    assert!(((rock - rock0) + r.to_fluid_j).abs() <= 1e-12 * rock0);
    // the fluid stores nothing: all it took left through the outflow or is on its way in the
    // pores' steady temperatures (the exchange of the channels into the right edge)
    assert!(r.to_outflow_j > 0.0 && r.to_outflow_j <= r.to_fluid_j);
}
