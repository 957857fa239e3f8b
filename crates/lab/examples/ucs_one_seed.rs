//! A short unconfined compression test of one small bonded specimen from a user's program,
//! without the scenario runner: genesis of a 12.5 x 25 mm packing (about 80 disks; the file is
//! kept in the system's temporary directory and reused by the next run), the thesis's granite
//! as the rock, the test, and its UCS and Young's modulus.
//!
//! `cargo run --release -p hfdem-lab --example ucs_one_seed`

use hfdem_core::TimeStepControl;
use hfdem_lab::{compression, specimen, LabRun, Rock};
use hfdem_specimen::{GenesisParams, RadiusDistribution, RadiusLaw};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rock = Rock::default();
    let genesis = GenesisParams {
        width_m: 0.0125,
        height_m: 0.025,
        radii: RadiusDistribution {
            min_radius_m: 0.8e-3,
            radius_ratio: 1.66,
            law: RadiusLaw::Normal,
        },
        seed: 1,
        ..GenesisParams::default()
    };
    let path = std::env::temp_dir().join("hfdem-example-ucs-12x25-1.json");
    let sp = specimen(&rock, &genesis, &path, None)?;
    println!(
        "specimen: {} particles, {} bonds ({})",
        sp.state.particles.len(),
        sp.bonds,
        path.display()
    );
    let mut progress = |_: f64| {};
    let mut monitors = Vec::new;
    let mut run = LabRun {
        control: TimeStepControl::Auto {
            safety_factor: 0.5,
            every_steps: 100,
        },
        progress: &mut progress,
        monitors: &mut monitors,
    };
    let t = compression(&rock, sp, None, 0.5, &mut run)?;
    println!(
        "UCS = {:.3} MPa, E = {:.3} GPa, nu = {:.3} ({} steps, {} cracks)",
        t.peak_pa / 1e6,
        t.young_pa / 1e9,
        t.poisson,
        t.steps,
        t.tensile_cracks + t.shear_cracks
    );
    Ok(())
}
