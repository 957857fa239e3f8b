//! The pore network's result bits do not depend on the thread count: a bonded block fractured
//! by a borehole pressure ramp (bonds break, the network is rebuilt, domains merge) run on 1, 2
//! and 3 threads ends in the same whole-state fingerprint. On 1 thread the fluid stage runs its
//! loops on the calling thread; on 2 and 3 threads it is told to run them in parallel whatever
//! the size (`with_parallel_min_edges(0)`), over several chunks of edges and of domains. A
//! sealed block at mu = 1e-9 Pa s checks the same for the sparse-Cholesky solves.

use hfdem_bonds::{
    install_bonds, specimen::HexBlock, InstallOptions, ParallelBondParams, ParallelBonds,
};
mod common;

use common::granite;
use hfdem_core::{state_fingerprint, DVec2, Pipeline, StageList, State, TimeStepControl};
use hfdem_hydro::stage::{DOMAIN_CHUNK, EDGE_CHUNK};
use hfdem_hydro::{Borehole, BoreholeLoading, Boundaries, FluidParams, HydroParams, PoreNetwork};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};

/// What a run ends with: the fingerprint, the cracks, the rebuilds, the edges and domains at
/// the end, and the steps of each update.
struct Outcome {
    fingerprint: String,
    cracks: usize,
    rebuilds: u64,
    edges: usize,
    domains: usize,
    steps_by_update: [u64; 3],
    direct_solves: u64,
    direct_analyses: u64,
    direct_orderings: u64,
}

/// A 30 x 28 bonded hexagonal block with a hole in the middle, loaded by a fast borehole
/// pressure ramp with the given outer edge, `steps` steps on `threads` threads; the fluid
/// stage's loops go to the pool from `parallel_min_edges` edges on.
fn fractured_block(
    threads: usize,
    parallel_min_edges: usize,
    steps: u64,
    fluid: FluidParams,
    boundaries: Boundaries,
) -> Outcome {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let r = 5e-4;
        let mut state = State::new(vec![granite()]);
        let block = HexBlock {
            columns: 30,
            rows: 28,
            radius_m: r,
            origin: DVec2::ZERO,
            material: 0,
        };
        block.push(&mut state, 2630.0);
        let centre = DVec2::new(block.width_m(), block.height_m()) * 0.5;
        let keep: Vec<bool> = state
            .particles
            .position
            .iter()
            .map(|p| (*p - centre).length() > 3.2 * r)
            .collect();
        state.particles.retain(&keep);
        install_bonds(
            &mut state,
            &ParallelBondParams::default(),
            &InstallOptions {
                gap_tolerance_m: 1e-9 * r,
                seed: 3,
            },
        )
        .unwrap();
        let mut params = HydroParams::new(fluid);
        params.boundaries = boundaries;
        params.borehole = Some(Borehole {
            centre_m: centre,
            loading: BoreholeLoading::Ramp {
                start_pa: 5e6,
                rate_pa_s: 6e11,
            },
        });
        let mut stages = StageList::new();
        stages.add(LinearContact::new(LinearContactParams {
            skin_m: 1e-4,
            ..Default::default()
        }));
        stages.add(ParallelBonds::new());
        let net = stages.add(PoreNetwork::new(params).with_parallel_min_edges(parallel_min_edges));
        stages.add(Leapfrog {
            local_damping: 0.7,
            ..Leapfrog::default()
        });
        let control = TimeStepControl::Auto {
            safety_factor: 0.5,
            every_steps: 10,
        };
        let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
        pipe.run_steps(&mut state, steps).unwrap();
        let stage = pipe.get(net);
        let out = stage.readout();
        assert!(
            out.mass_balance_error().abs() < 1e-9,
            "balance {:e}",
            out.mass_balance_error()
        );
        Outcome {
            fingerprint: state_fingerprint(&state),
            cracks: state.cracks.len(),
            rebuilds: out.rebuilds,
            edges: stage.topology().edge_count(),
            domains: stage.topology().domain_count(),
            steps_by_update: out.steps_by_update,
            direct_solves: out.direct_solves,
            direct_analyses: out.direct_analyses,
            direct_orderings: out.direct_orderings,
        }
    })
}

/// Water in a rock with `w0 = 1e-6 m`.
fn permeable() -> FluidParams {
    FluidParams {
        initial_aperture_m: 1e-6,
        ..FluidParams::default()
    }
}

#[test]
fn fractured_block_gives_the_same_bits_on_1_2_and_3_threads() {
    let steps = 1600;
    let one = fractured_block(1, usize::MAX, steps, permeable(), Boundaries::drained(0.0));
    eprintln!(
        "1 thread: {} cracks, {} rebuilds, {} edges, {} domains, updates e/i/m {:?}, {}",
        one.cracks, one.rebuilds, one.edges, one.domains, one.steps_by_update, one.fingerprint
    );
    assert!(one.cracks >= 5, "only {} bonds broke", one.cracks);
    assert!(one.rebuilds >= 2, "only {} rebuilds", one.rebuilds);
    assert!(
        one.edges >= 4 * EDGE_CHUNK && one.domains >= 4 * DOMAIN_CHUNK,
        "{} edges and {} domains: too few for the parallel loops",
        one.edges,
        one.domains
    );
    for threads in [2, 3] {
        let other = fractured_block(threads, 0, steps, permeable(), Boundaries::drained(0.0));
        assert_eq!(
            other.fingerprint, one.fingerprint,
            "{threads} threads: {} cracks, {} rebuilds",
            other.cracks, other.rebuilds
        );
    }
}

/// At mu = 1e-9 Pa s and `w0 = 1e-5 m` in a sealed block the implicit system is nearly a pure network Laplacian:
/// conjugate gradients exceed their budget and the sparse Cholesky takes over. Mass is still
/// conserved to round-off and the bits do not depend on the thread count.
#[test]
fn stiff_network_solved_by_the_sparse_cholesky_gives_the_same_bits_on_1_and_2_threads() {
    let steps = 400;
    let fluid = FluidParams {
        viscosity_pa_s: 1e-9,
        initial_aperture_m: 1e-5,
        ..FluidParams::default()
    };
    let one = fractured_block(1, usize::MAX, steps, fluid.clone(), Boundaries::sealed());
    eprintln!(
        "1 thread: {} cracks, {} direct solves, {} analyses ({} fresh orderings), updates e/i/m {:?}, {}",
        one.cracks,
        one.direct_solves,
        one.direct_analyses,
        one.direct_orderings,
        one.steps_by_update,
        one.fingerprint
    );
    assert!(
        one.direct_solves >= steps / 4,
        "only {} of {steps} steps solved directly",
        one.direct_solves
    );
    let two = fractured_block(2, 0, steps, fluid, Boundaries::sealed());
    assert_eq!(two.fingerprint, one.fingerprint);
    assert_eq!(two.direct_solves, one.direct_solves);
}
