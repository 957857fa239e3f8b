//! The effective conductivity of a small random bonded specimen against the target `k` that
//! set its pipes' resistance (thesis Eq. 2.39): genesis of a 40 x 40 mm box (R_min 0.8 mm,
//! servo walls), bonds on every touching pair, the left band held hot and the right band cold,
//! the steady power through the specimen, and `k_eff = P / (H g)` with `g` the mean gradient
//! fitted over the free particles.

use hfdem_bonds::{install_bonds_removing_loose, InstallOptions, ParallelBondParams};
use hfdem_core::{DVec2, Material, Pipeline, StageList, State, TimeStepControl};
use hfdem_specimen::{generate, GenesisParams, RadiusDistribution};
use hfdem_thermal::{
    Conduction, ConductionParams, ParticleSet, PipeResistance, SpecimenArea, ThermalBoundary,
    ThermalState,
};

const TARGET_K: f64 = 3.0;

struct Measured {
    k_eff: f64,
    particles: usize,
    pipes: usize,
}

fn measure(seed: u64, side_m: f64) -> Measured {
    let genesis = GenesisParams {
        width_m: side_m,
        height_m: side_m,
        radii: RadiusDistribution {
            min_radius_m: 0.8e-3,
            ..Default::default()
        },
        seed,
        ..Default::default()
    };
    let packing = generate(&genesis, |_, _| {}).expect("genesis");
    let mut state = State::new(vec![Material::default()]);
    packing.push_into(&mut state, 0, genesis.density_kg_m3);
    let rmin = state.particles.min_radius();
    install_bonds_removing_loose(
        &mut state,
        &ParallelBondParams::default(),
        &InstallOptions {
            gap_tolerance_m: 1e-3 * rmin,
            seed,
        },
    )
    .expect("bonds");
    let (lo, size) = (packing.box_low_m, packing.box_size_m);
    let band = 1.5 * genesis.radii.min_radius_m * genesis.radii.radius_ratio;
    let far = DVec2::new(1.0, 1.0);
    let left = ParticleSet::Region {
        min_m: lo - far,
        max_m: DVec2::new(lo.x + band, lo.y + size.y + 1.0),
    };
    let right = ParticleSet::Region {
        min_m: DVec2::new(lo.x + size.x - band, lo.y - 1.0),
        max_m: lo + size + far,
    };
    let (hot, cold) = (400.0, 300.0);
    let mut stages = StageList::new();
    let key = stages.add(Conduction::new(ConductionParams {
        resistance: PipeResistance::FromConductivity {
            conductivity_w_m_k: TARGET_K,
            area: SpecimenArea::GivenM2(size.x * size.y),
        },
        initial_kelvin: 0.5 * (hot + cold),
        boundaries: vec![
            ThermalBoundary::held(left, hot),
            ThermalBoundary::held(right, cold),
        ],
        ..Default::default()
    }));
    let control = TimeStepControl::Auto {
        safety_factor: 0.9,
        every_steps: 1000,
    };
    let mut pipe = Pipeline::build(stages, control, &mut state).expect("pipeline");
    // to the steady state: the power into the hot band equals the power out of the cold one
    let mut power = 0.0;
    let mut converged = false;
    for _ in 0..200 {
        pipe.run_steps(&mut state, 2000).unwrap();
        let before = pipe.get(key).boundary_heat_j().to_vec();
        let t0 = state.clock.time_s;
        pipe.run_steps(&mut state, 10).unwrap();
        let span = state.clock.time_s - t0;
        let after = pipe.get(key).boundary_heat_j();
        let (p_hot, p_cold) = ((after[0] - before[0]) / span, (after[1] - before[1]) / span);
        power = p_hot;
        if (p_hot + p_cold).abs() < 1e-9 * p_hot.abs() {
            converged = true;
            break;
        }
    }
    assert!(converged && power > 0.0, "no steady state: {power} W/m");
    // the mean gradient: least squares of T against x over the free particles
    let st = pipe.get(key);
    let mut held = vec![false; state.particles.len()];
    for b in 0..2 {
        for &i in st.boundary_particles(b) {
            held[i as usize] = true;
        }
    }
    let t = &state.resources.get::<ThermalState>().unwrap().kelvin;
    let (mut n, mut sx, mut st_, mut sxx, mut sxt) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..t.len() {
        if held[i] {
            continue;
        }
        let x = state.particles.position[i].x;
        n += 1.0;
        sx += x;
        st_ += t[i];
        sxx += x * x;
        sxt += x * t[i];
    }
    let slope = (n * sxt - sx * st_) / (n * sxx - sx * sx);
    Measured {
        k_eff: power / (size.y * -slope),
        particles: state.particles.len(),
        pipes: st.pipes().len(),
    }
}

/// Three packings of a 40 x 40 mm box (about 360 disks each): k_eff = 2.955, 3.015 and
/// 2.936 W/(m K) for seeds 1-3 (-1.5, +0.5, -2.1 %), each within the 5 %. (At 20 x 20 mm,
/// about 90 disks, seeds 1-5 scattered by -2.5 to +6.4 %: too small a specimen to check 5 %.)
#[test]
fn the_effective_conductivity_of_a_random_bonded_specimen_is_the_target() {
    for seed in 1..=3 {
        let m = measure(seed, 0.04);
        let rel = m.k_eff / TARGET_K - 1.0;
        eprintln!(
            "seed {seed}: k_eff = {:.4} W/(m K) against {TARGET_K} ({:+.2} %), {} particles, {} pipes",
            m.k_eff,
            100.0 * rel,
            m.particles,
            m.pipes
        );
        assert!(
            rel.abs() <= 0.05,
            "seed {seed}: k_eff = {} W/(m K)",
            m.k_eff
        );
    }
}
