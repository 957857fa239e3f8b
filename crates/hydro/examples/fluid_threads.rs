//! Times the pore-network stage against the mechanics on a bonded hexagonal block with a
//! borehole, on 1 and 2 threads, with the fluid loops sequential and chunked in parallel:
//! `cargo run --release -p hfdem-hydro --example fluid_threads -- [columns] [steps]`
//! (default 100 columns, about 10^4 disks, 300 steps). Prints the seconds per step of each
//! stage, the fluid / mechanics ratio and the fingerprint of each run (all must agree).

use hfdem_bonds::{
    install_bonds, specimen::HexBlock, InstallOptions, ParallelBondParams, ParallelBonds,
};
use hfdem_core::{state_fingerprint, DVec2, Material, Pipeline, StageList, State, TimeStepControl};
use hfdem_hydro::{Borehole, BoreholeLoading, FluidParams, HydroParams, PoreNetwork};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};

fn run(columns: usize, steps: u64, threads: usize, parallel_min_edges: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let r = 5e-4;
        let mut state = State::new(vec![Material {
            density_kg_m3: 2630.0,
            normal_stiffness_n_m: 1.4e10,
            shear_stiffness_n_m: 5.6e9,
            friction: 0.5,
        }]);
        let block = HexBlock {
            columns,
            rows: columns,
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
        let mut params = HydroParams::new(FluidParams {
            initial_aperture_m: 1e-7,
            ..FluidParams::default()
        });
        params.borehole = Some(Borehole {
            centre_m: centre,
            loading: BoreholeLoading::Rate {
                flow_rate_m3_s: 1e-6,
                initial_pressure_pa: 2e6,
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
            every_steps: 50,
        };
        let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
        pipe.run_steps(&mut state, 20).unwrap();
        pipe.reset_timings();
        pipe.run_steps(&mut state, steps).unwrap();
        let t = pipe.stage_timings();
        let time = |n: &str| t.iter().find(|(s, _)| s == n).map_or(0.0, |(_, s)| *s);
        let fluid = time("pore-network");
        let mech = time("linear-contact") + time("parallel-bonds") + time("leapfrog");
        let edges = pipe.get(net).topology().edge_count();
        println!(
            "{:>7} {:>8} {:>7} {:>9} {:>12.3e} {:>12.3e} {:>8.3} {:>8} {}",
            state.particles.len(),
            edges,
            threads,
            if edges >= parallel_min_edges && threads > 1 {
                "parallel"
            } else {
                "sequent."
            },
            fluid / steps as f64,
            mech / steps as f64,
            fluid / mech,
            state.cracks.len(),
            state_fingerprint(&state)
        );
    });
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let columns = args.get(1).map_or(100, |a| a.parse().unwrap());
    let steps = args.get(2).map_or(300, |a| a.parse().unwrap());
    println!(
        "{:>7} {:>8} {:>7} {:>9} {:>12} {:>12} {:>8} {:>8} fingerprint",
        "disks", "edges", "threads", "fluid", "fluid s/step", "mech s/step", "ratio", "cracks"
    );
    for (threads, min) in [
        (1, usize::MAX),
        (2, usize::MAX),
        (2, 0),
        (1, usize::MAX),
        (2, 0),
    ] {
        run(columns, steps, threads, min);
    }
}
