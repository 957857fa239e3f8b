//! A bonded bar pulled apart: parallel bonds with the thesis granite parameters (and a 20 %
//! strength spread), grips of fixed disks at both ends, the right grip moving out at a constant
//! speed. Prints the peak grip stress against the bond strength, the crack counts, and writes
//! the crack-event CSV and the crack-count series.
//!
//! The specimen is a hexagonal lattice of equal disks, not a genesis specimen (that comes with
//! the lab cases), so its strength is that of a lattice: higher than the thesis's direct tension
//! of 0.44 sigma_c.
//!
//! `cargo run -p hfdem-bonds --example tension_bar [-- <output dir>]`

use hfdem_bonds::specimen::HexBlock;
use hfdem_bonds::{
    install_bonds, write_count_csv, CrackMonitor, InstallOptions, ParallelBondParams, ParallelBonds,
};
use hfdem_core::*;
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/examples/tension_bar"));
    std::fs::create_dir_all(&out)?;
    let r = 1e-3;
    let mut state = State::new(vec![Material {
        density_kg_m3: 2650.0,
        normal_stiffness_n_m: 7e9,
        shear_stiffness_n_m: 2.8e9,
        friction: 0.5,
    }]);
    state.gravity_m_s2 = DVec2::ZERO;
    let block = HexBlock {
        columns: 40,
        rows: 12,
        radius_m: r,
        origin: DVec2::ZERO,
        material: 0,
    };
    block.push(&mut state, 2650.0);
    // Grips: the two outer columns of each end, fixed; the right grip moves out at v.
    let v = 0.1;
    let (mut left, mut right) = (vec![], vec![]);
    for q in 0..state.particles.len() {
        let x = state.particles.position[q].x;
        if x < 2.5 * r {
            left.push(q);
        } else if x > block.width_m() - 2.5 * r {
            right.push(q);
        }
    }
    for &q in left.iter().chain(&right) {
        state.particles.inv_mass[q] = 0.0;
        state.particles.inv_inertia[q] = 0.0;
    }
    for &q in &right {
        state.particles.velocity[q] = DVec2::new(v, 0.0);
    }
    let params = ParallelBondParams {
        tensile_strength_std_pa: 2e6,
        shear_strength_std_pa: 6e6,
        ..Default::default()
    };
    let opts = InstallOptions {
        gap_tolerance_m: 1e-9 * r,
        seed: 1,
    };
    let report = install_bonds(&mut state, &params, &opts)?;
    println!(
        "{} disks, {} bonds ({:.2} bonds per particle, the bond coordination number)",
        state.particles.len(),
        report.bonds,
        report.bonds_per_particle
    );
    let csv = out.join("cracks.csv");
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(LinearContact::new(LinearContactParams {
            skin_m: 0.2 * r,
            ..Default::default()
        })),
        Box::new(ParallelBonds::new()),
        Box::new(Leapfrog {
            local_damping: 0.7,
            ..Default::default()
        }),
        Box::new(CrackMonitor::new().csv(&csv)),
    ];
    let control = TimeStepControl::Auto {
        safety_factor: 0.5,
        every_steps: 100,
    };
    let mut pipeline = Pipeline::build(stages, control, &mut state)?;
    println!(
        "dt = {:.3e} s, set by {}",
        state.clock.dt_s, state.clock.dt_bound
    );
    let height = block.height_m() + 2.0 * r;
    let mut peak: f64 = 0.0;
    let started = std::time::Instant::now();
    let mut steps = 0u64;
    // Pull until the bar has lost most of its load after the peak.
    loop {
        pipeline.step(&mut state)?;
        steps += 1;
        // The grip force: the bonds' and contacts' pull on the right grip, per unit area.
        let pull: f64 = right.iter().map(|&q| -state.particles.force[q].x).sum();
        let stress = pull / (height * BOND_THICKNESS_M);
        peak = peak.max(stress);
        if (peak > 0.0 && stress < 0.1 * peak && !state.cracks.is_empty()) || steps > 200_000 {
            break;
        }
    }
    let secs = started.elapsed().as_secs_f64();
    let counts = state.cracks.counts();
    println!(
        "{steps} steps in {secs:.2} s ({:.3e} particle-steps/s, this build's profile); t = {:.3e} s",
        steps as f64 * state.particles.len() as f64 / secs,
        state.clock.time_s
    );
    println!(
        "peak grip stress {:.3} MPa = {:.3} sigma_c; cracks: {} tensile, {} shear; {:.3e} J released",
        peak / 1e6,
        peak / params.tensile_strength_pa,
        counts.tensile,
        counts.shear,
        state.ledger.value(hfdem_bonds::BOND_BROKEN)
    );
    let series = out.join("crack_counts.csv");
    write_count_csv(
        &mut std::io::BufWriter::new(std::fs::File::create(&series)?),
        &state.cracks.count_series(),
    )?;
    println!("wrote {} and {}", csv.display(), series.display());
    Ok(())
}
