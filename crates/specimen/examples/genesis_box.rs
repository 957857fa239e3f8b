//! Generates one rectangular packing and prints what genesis made of it: the disk count, the
//! porosity, the installed stress, the floaters left and the steps and time it took.
//!
//! ```text
//! cargo run --release -p hfdem-specimen --example genesis_box -- \
//!     <width_m> <height_m> <min_radius_m> [seed] [specimen.json] [--shrink | --shrink-direct]
//! ```
//!
//! Radii are normal between `R_min` and `1.66 R_min` (the study's law), porosity 0.16, 0.1 MPa,
//! `E_c` 7 GPa. With a file name the packing is saved as a specimen file (or loaded, if the file
//! exists and was made with the same parameters). `--shrink` installs the isotropic stress with
//! `StressInstall::Shrink`, which boxes of a few thousand disks need, `--shrink-direct` with
//! `StressInstall::ShrinkDirect`: the study's fine block, `0.3 0.6 1.2e-3 1 --shrink` (18,631
//! disks, as many as a 50 x 100 mm box at `R_min` 0.2 mm), takes 113,550 steps, about 195 s
//! of one core in a release build, and 44,550 steps, about 80 s, with `--shrink-direct`
//! (`docs/benchmarks.md`, "Genesis speed").

use hfdem_specimen::{
    generate, load_or_generate, GenesisParams, Packing, RadiusDistribution, RadiusLaw,
    StressInstall,
};
use std::path::Path;
use std::process::ExitCode;

fn number(args: &[String], k: usize, name: &str) -> Result<Option<f64>, String> {
    match args.get(k) {
        None => Ok(None),
        Some(s) => s
            .parse::<f64>()
            .map(Some)
            .map_err(|_| format!("argument {} ({name}) = {s:?} is not a number", k + 1)),
    }
}

fn main() -> ExitCode {
    let all: Vec<String> = std::env::args().skip(1).collect();
    let shrink = all.iter().any(|a| a == "--shrink");
    let direct = all.iter().any(|a| a == "--shrink-direct");
    let args: Vec<String> = all
        .into_iter()
        .filter(|a| a != "--shrink" && a != "--shrink-direct")
        .collect();
    let usage =
        "usage: genesis_box <width_m> <height_m> <min_radius_m> [seed] [specimen.json] [--shrink | --shrink-direct]";
    let parsed = (|| -> Result<GenesisParams, String> {
        let need = |k, name| number(&args, k, name)?.ok_or_else(|| format!("{name} missing"));
        let seed = number(&args, 3, "seed")?.unwrap_or(1.0);
        if seed < 0.0 || seed.fract() != 0.0 {
            return Err(format!("seed = {seed}: a whole number >= 0"));
        }
        Ok(GenesisParams {
            width_m: need(0, "width_m")?,
            height_m: need(1, "height_m")?,
            radii: RadiusDistribution {
                min_radius_m: need(2, "min_radius_m")?,
                radius_ratio: 1.66,
                law: RadiusLaw::Normal,
            },
            seed: seed as u64,
            stress_install: if direct {
                StressInstall::ShrinkDirect
            } else if shrink {
                StressInstall::Shrink
            } else {
                StressInstall::Servo
            },
            ..Default::default()
        })
    })();
    let params = match parsed {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}\n{usage}");
            return ExitCode::from(2);
        }
    };
    let start = std::time::Instant::now();
    let progress = |phase, fraction: f64| {
        eprint!(
            "\r{:8.1} s  {phase:?} {:3.0} %   ",
            start.elapsed().as_secs_f64(),
            100.0 * fraction
        )
    };
    let result: Result<Packing, String> = match args.get(4) {
        Some(file) => load_or_generate(Path::new(file), &params, progress)
            .map(|(p, _)| p)
            .map_err(|e| e.to_string()),
        None => generate(&params, progress).map_err(|e| e.to_string()),
    };
    eprintln!();
    match result {
        Ok(p) => {
            println!(
                "{} disks, porosity {:.4}, stress {:.4e} / {:.4e} Pa (x / y), {} floaters \
                 ({} before elimination), smallest radius {:.4} R_min, {} steps, {:.1} s",
                p.disks.len(),
                p.porosity,
                p.stress_pa.x,
                p.stress_pa.y,
                p.floaters,
                p.floaters_before_elimination,
                p.min_radius_m() / params.radii.min_radius_m,
                p.steps,
                start.elapsed().as_secs_f64()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
