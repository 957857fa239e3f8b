//! The conduction stage gives the same bits on one and two threads: a 120 x 100 hexagonal
//! block (12,000 disks, about 36,000 pipes), with some bonds broken and cracks insulating. (The
//! stage runs on one thread; a chunked parallel gather and update were tried and were slower,
//! docs/benchmarks.md section 10. This test guards whatever comes next.)

mod common;
use common::*;
use hfdem_core::{hash_f64s, Crack, CrackKind, Pipeline, StageList, TimeStepControl};
use hfdem_thermal::{Conduction, ConductionParams, PipeResistance, ThermalState};
use std::hash::Hasher;

fn run(threads: usize) -> (u64, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut state = hex_lattice(120, 100, 1e-3, 1e7, |_, _| false);
        let n = state.particles.len();
        let kelvin = (0..n).map(|i| 300.0 + (i % 97) as f64).collect();
        state.resources.insert_particle_data(ThermalState {
            kelvin,
            specific_heat_j_kg_k: vec![1050.0; n],
        });
        // every 13th bond broken and logged
        for k in (0..state.bonds.len()).step_by(13) {
            state.bonds.intact[k] = false;
            let (i, j) = (state.bonds.i[k], state.bonds.j[k]);
            state.cracks.push(Crack {
                time_s: 0.0,
                step: 0,
                location_m: state.particles.position[i as usize],
                orientation_rad: 0.0,
                length_m: 2e-3,
                kind: CrackKind::Tensile,
                particles: [i, j],
                bond: k as u32,
                sigma_max_pa: 0.0,
                tau_max_pa: 0.0,
            });
        }
        let mut stages = StageList::new();
        let key = stages.add(Conduction::new(ConductionParams {
            resistance: PipeResistance::Uniform {
                eta_k_per_w_m: 300.0,
            },
            cracks_insulate: true,
            ..ConductionParams::default()
        }));
        let control = TimeStepControl::Auto {
            safety_factor: 0.5,
            every_steps: 10,
        };
        let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
        pipe.run_steps(&mut state, 20).unwrap();
        let pipes = pipe.get(key).pipes().len();
        let mut h = fnv::FnvHasher::default();
        hash_f64s(
            &mut h,
            &state.resources.get::<ThermalState>().unwrap().kelvin,
        );
        (h.finish(), pipes)
    })
}

#[test]
fn one_and_two_threads_give_the_same_temperatures() {
    let (a, pa) = run(1);
    let (b, pb) = run(2);
    assert_eq!(pa, pb);
    assert_eq!(a, b, "temperatures differ between 1 and 2 threads");
}
