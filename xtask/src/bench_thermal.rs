//! `cargo xtask bench --thermal`: the cost of the heat conduction stage (`hfdem-thermal`).
//!
//! - On the bonded benchmark specimen (`hfdem_bench::specimen`, about `--bonded-sizes` disks,
//!   the mechanics of the bonded rows), for each of `--threads`: the mechanics alone, then with
//!   the conduction stage every step and every 10 steps (sub-cycled): particle-steps/s, and the
//!   conduction stage's time over the contact stage's (issue 19's target: at most 0.3 when run
//!   every step), from the pipeline's own stage timings.
//! - Thermal only on the study's 1 x 1 m block (ch. 4.2) as a hexagonal lattice of 5 mm disks
//!   (11,600 disks): forward Euler at half its explicit bound, steps/s and simulated seconds per
//!   wall second.
//!
//! In one process, rows one after the other (the specimen is rebuilt for each); prints the CPU
//! model; writes target/bench/thermal.json.

use anyhow::{Context, Result};
use hfdem_bench::specimen::{BondedSpecimen, BondedSpecimenConfig};
use hfdem_core::{DVec2, Pipeline, Stage, StageList, State, TimeStepControl};
use hfdem_thermal::{Conduction, ConductionParams, PipeResistance, ThermalState};
use std::path::Path;
use std::time::Instant;

/// Warm-up steps before timing (as the bonded rows).
const WARM_UP_STEPS: u64 = 20;

/// One timed configuration of the bonded specimen.
#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    threads: usize,
    /// `mechanics`, `conduction every step`, `conduction every 10 steps`.
    variant: String,
    particles: usize,
    steps: u64,
    wall_s: f64,
    particle_steps_per_s: f64,
    /// The conduction stage's time over the contact stage's (NaN without conduction).
    conduction_over_contact: f64,
    /// Each stage's share of the timed wall time.
    stage_shares: Vec<(String, f64)>,
}

fn conduction(every_steps: u32) -> Box<dyn Stage> {
    Box::new(Conduction::new(ConductionParams {
        every_steps,
        ..ConductionParams::default()
    }))
}

/// Times `steps` steps of the bonded specimen of about `n` disks with `extra` stages.
fn bonded_row(
    n: usize,
    threads: usize,
    steps: u64,
    tile: &Path,
    variant: &str,
    extra: Vec<Box<dyn Stage>>,
) -> Result<Row> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    let config = BondedSpecimenConfig::for_count(n).map_err(|e| anyhow::anyhow!(e))?;
    let mut b = BondedSpecimen::build_with(&config, tile, |_, _| {}, extra)
        .map_err(|e| anyhow::anyhow!(e))?;
    let wall_s = pool.install(|| -> Result<f64> {
        b.pipeline.run_steps(&mut b.state, WARM_UP_STEPS)?;
        b.pipeline.reset_timings();
        let t = Instant::now();
        b.pipeline.run_steps(&mut b.state, steps)?;
        Ok(t.elapsed().as_secs_f64())
    })?;
    let timings = b.pipeline.stage_timings();
    let time_of = |name: &str| {
        timings
            .iter()
            .find(|(s, _)| s == name)
            .map(|(_, t)| *t)
            .unwrap_or(f64::NAN)
    };
    let np = b.state.particles.len();
    Ok(Row {
        threads,
        variant: variant.into(),
        particles: np,
        steps,
        wall_s,
        particle_steps_per_s: np as f64 * steps as f64 / wall_s,
        conduction_over_contact: time_of("thermal-conduction") / time_of("linear-contact"),
        stage_shares: timings
            .into_iter()
            .map(|(name, t)| (name, t / wall_s))
            .collect(),
    })
}

/// The 1 x 1 m block as a bonded hexagonal lattice of 5 mm disks, thermal only (left column
/// held at 100 C, the rest from 0 C: heat flows), forward Euler at half its bound.
fn block_row(steps: u64) -> Result<serde_json::Value> {
    let r: f64 = 5e-3;
    let columns = (1.0 / (2.0 * r)).round() as usize;
    let rows = (1.0 / (3f64.sqrt() * r)).round() as usize + 1;
    let mut state = State::new(vec![hfdem_core::Material {
        density_kg_m3: 2630.0,
        ..hfdem_core::Material::default()
    }]);
    state.gravity_m_s2 = DVec2::ZERO;
    hfdem_bonds::specimen::HexBlock {
        columns,
        rows,
        radius_m: r,
        origin: DVec2::ZERO,
        material: 0,
    }
    .push(&mut state, 2630.0);
    hfdem_bonds::install_bonds(
        &mut state,
        &hfdem_lab::Rock::default().bonds,
        &hfdem_bonds::InstallOptions {
            gap_tolerance_m: 1e-9 * r,
            seed: 1,
        },
    )?;
    let n = state.particles.len();
    state
        .resources
        .insert_particle_data(ThermalState::uniform(n, 273.15, 1050.0));
    let mut stages = StageList::new();
    stages.add(Conduction::new(ConductionParams {
        resistance: PipeResistance::Uniform {
            // T2.39 on the hexagonal lattice for k = 3 W/(m K)
            eta_k_per_w_m: 3f64.sqrt() / (2.0 * r * 3.0),
        },
        boundaries: vec![hfdem_thermal::ThermalBoundary::held(
            hfdem_thermal::ParticleSet::Region {
                min_m: DVec2::new(-r, -r),
                max_m: DVec2::new(1.5 * r, 2.0),
            },
            373.15,
        )],
        ..ConductionParams::default()
    }));
    let control = TimeStepControl::Auto {
        safety_factor: 0.5,
        every_steps: 100,
    };
    let mut pipe = Pipeline::build(stages, control, &mut state)?;
    pipe.run_steps(&mut state, WARM_UP_STEPS)?;
    let t0 = state.clock.time_s;
    let t = Instant::now();
    pipe.run_steps(&mut state, steps)?;
    let wall = t.elapsed().as_secs_f64();
    Ok(serde_json::json!({
        "particles": n,
        "steps": steps,
        "wall_s": wall,
        "dt_s": state.clock.dt_s,
        "steps_per_s": steps as f64 / wall,
        "particle_steps_per_s": n as f64 * steps as f64 / wall,
        "simulated_s_per_wall_s": (state.clock.time_s - t0) / wall,
    }))
}

/// Runs the rows, prints the table, writes target/bench/thermal.json.
pub fn run(
    n: usize,
    threads: &[usize],
    steps: Option<u64>,
    quick: bool,
    root: &Path,
) -> Result<()> {
    let dir = root.join("target").join("bench");
    std::fs::create_dir_all(&dir)?;
    let tile = dir.join(crate::bench::TILE_FILE);
    crate::bench::prepare_tile(&tile)?;
    let steps = steps.unwrap_or_else(|| {
        let s = (1e8 / n as f64).clamp(200.0, 5000.0) as u64;
        if quick {
            (s / 4).max(50)
        } else {
            s
        }
    });
    let mut rows = Vec::new();
    for &t in threads {
        for (variant, extra) in [
            ("mechanics", Vec::new()),
            ("conduction every step", vec![conduction(1)]),
            ("conduction every 10 steps", vec![conduction(10)]),
        ] {
            eprintln!("bench: thermal, {variant}, {t} thread(s) ...");
            rows.push(bonded_row(n, t, steps, &tile, variant, extra)?);
        }
    }
    let block_steps = if quick { 500 } else { 2000 };
    eprintln!("bench: thermal only, the 1 x 1 m block ...");
    let block = block_row(block_steps)?;
    println!("CPU: {}", crate::bench::cpu_model());
    println!(
        "{:>7} {:<28} {:>9} {:>6} {:>14} {:>22}",
        "threads", "variant", "particles", "steps", "p-steps/s", "conduction / contact"
    );
    for r in &rows {
        println!(
            "{:>7} {:<28} {:>9} {:>6} {:>14.3e} {:>22}",
            r.threads,
            r.variant,
            r.particles,
            r.steps,
            r.particle_steps_per_s,
            if r.conduction_over_contact.is_finite() {
                format!("{:.3}", r.conduction_over_contact)
            } else {
                "-".into()
            }
        );
    }
    println!(
        "thermal only, 1 x 1 m block ({} disks of 5 mm): {:.0} steps/s, {:.3e} particle-steps/s, {:.3e} simulated s per wall s (dt {:.3} s)",
        block["particles"],
        block["steps_per_s"].as_f64().unwrap_or(f64::NAN),
        block["particle_steps_per_s"].as_f64().unwrap_or(f64::NAN),
        block["simulated_s_per_wall_s"].as_f64().unwrap_or(f64::NAN),
        block["dt_s"].as_f64().unwrap_or(f64::NAN),
    );
    let every = rows
        .iter()
        .filter(|r| r.variant == "conduction every step")
        .map(|r| r.conduction_over_contact)
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "target: conduction every step <= 0.3 of the contact stage: {:.3} ({})",
        every,
        if every <= 0.3 { "met" } else { "MISSED" }
    );
    let out = dir.join("thermal.json");
    std::fs::write(
        &out,
        serde_json::to_string_pretty(&serde_json::json!({
            "cpu_model": crate::bench::cpu_model(),
            "rows": rows,
            "block": block,
            "conduction_over_contact_every_step_max": every,
        }))?,
    )?;
    println!("summary: {}", out.display());
    Ok(())
}
