//! `cargo xtask bench --hydrofrac`: the `hydrofrac` case (or, with `--hydrofrac-case
//! hydrofrac-study`, the study's block) timed on each thread count, one child process per row
//! (`cargo xtask run <case> --threads T`). From the case's own LAMMPS-style
//! stage timings of the injection (the confinement and the tension test for T are not timed):
//! particle-steps/s of the injection, its speed-up over the 1-thread row, domain updates/s of
//! the fluid stage, each stage's share of the injection's stage time, and the fluid stage's time
//! over the mechanics' (contact + bonds + integration), and the wall time from the start of the
//! confinement to breakdown. The table starts with the CPU model. Issue 18's targets: fluid /
//! mechanics <= 0.6, >= 1.6x from 1 to 2 threads, and (study block) confinement to breakdown
//! in under 5 minutes on 2 threads.

use anyhow::{ensure, Context, Result};
use std::path::Path;
use std::process::{Command, Stdio};

fn metric(summary: &serde_json::Value, name: &str) -> Result<f64> {
    summary["metrics"]
        .as_array()
        .context("summary.json has no metrics")?
        .iter()
        .find(|m| m["name"].as_str().is_some_and(|n| n.starts_with(name)))
        .and_then(|m| m["value"].as_f64())
        .with_context(|| format!("summary.json has no metric `{name}`"))
}

/// Runs the rows and prints the table; writes target/bench/hydrofrac.json.
/// `sets`: `--set` overrides for every run.
pub fn run(threads: &[usize], case: &str, sets: &[String], root: &Path) -> Result<()> {
    let exe = std::env::current_exe().context("locating the xtask executable")?;
    let dir = root.join("target").join("bench");
    std::fs::create_dir_all(&dir)?;
    let mut rows = Vec::new();
    for &t in threads {
        let out = dir.join(format!("{case}-{t}"));
        eprintln!("bench: {case}, {t} thread(s) ...");
        let mut cmd = Command::new(&exe);
        cmd.args(["run", case, "--threads", &t.to_string(), "--out"])
            .arg(&out);
        for kv in sets {
            cmd.arg("--set").arg(kv);
        }
        let status = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .status()
            .context("starting the child run")?;
        // exit 1 is a failed metric, still a timed run
        ensure!(
            status.code().is_some_and(|c| c <= 1),
            "the {case} run on {t} thread(s) failed ({status})"
        );
        let text = std::fs::read_to_string(out.join("summary.json"))?;
        let s: serde_json::Value = serde_json::from_str(&text)?;
        let particles = s["particles"].as_f64().context("particles")?;
        let steps = metric(&s, "injection steps")?;
        let wall = metric(&s, "injection wall time in the stages")?;
        let ratio = metric(&s, "fluid stage time / mechanics")?;
        let domains = metric(&s, "domain updates per second")?;
        let fluid_share = metric(&s, "injection wall time share: pore-network")?;
        // NaN (null in the JSON) when the run had no breakdown
        let to_breakdown = metric(
            &s,
            "wall time from the start of the confinement to breakdown",
        )
        .unwrap_or(f64::NAN);
        const SHARE: &str = "injection wall time share: ";
        let shares: serde_json::Map<String, serde_json::Value> = s["metrics"]
            .as_array()
            .context("summary.json has no metrics")?
            .iter()
            .filter_map(|m| {
                let stage = m["name"].as_str()?.strip_prefix(SHARE)?;
                Some((stage.to_string(), m["value"].clone()))
            })
            .collect();
        rows.push(serde_json::json!({
            "threads": t,
            "particles": particles,
            "injection_steps": steps,
            "injection_wall_s": wall,
            "particle_steps_per_s": particles * steps / wall,
            "domain_updates_per_s_of_fluid_time": domains,
            "fluid_share_of_step": fluid_share,
            "fluid_over_mechanics": ratio,
            "confinement_to_breakdown_wall_s": to_breakdown,
            "stage_shares": shares,
            "fingerprint": s["fingerprint"],
        }));
    }
    let one = rows
        .iter()
        .find(|r| r["threads"] == 1)
        .and_then(|r| r["particle_steps_per_s"].as_f64());
    for r in &mut rows {
        let speedup = one
            .zip(r["particle_steps_per_s"].as_f64())
            .map(|(a, b)| b / a);
        r["speedup_over_1_thread"] = serde_json::json!(speedup);
    }
    let cpu = crate::bench::cpu_model();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "machine: {cpu}, {cpus} cpu(s) (figures depend on the CPU and its load: compare rows from one machine)"
    );
    if !sets.is_empty() {
        println!("case: {case} --set {}", sets.join(" --set "));
    }
    println!(
        "{:>7} {:>9} {:>8} {:>10} {:>14} {:>8} {:>16} {:>11} {:>10} {:>13}",
        "threads",
        "particles",
        "steps",
        "wall_s",
        "p-steps/s",
        "speedup",
        "domain upd/s",
        "fluid share",
        "fluid/mech",
        "breakdown_s"
    );
    for r in &rows {
        println!(
            "{:>7} {:>9.0} {:>8.0} {:>10.3} {:>14.4e} {:>8.3} {:>16.4e} {:>11.3} {:>10.3} {:>13.1}",
            r["threads"],
            r["particles"].as_f64().unwrap_or(f64::NAN),
            r["injection_steps"].as_f64().unwrap_or(f64::NAN),
            r["injection_wall_s"].as_f64().unwrap_or(f64::NAN),
            r["particle_steps_per_s"].as_f64().unwrap_or(f64::NAN),
            r["speedup_over_1_thread"].as_f64().unwrap_or(f64::NAN),
            r["domain_updates_per_s_of_fluid_time"]
                .as_f64()
                .unwrap_or(f64::NAN),
            r["fluid_share_of_step"].as_f64().unwrap_or(f64::NAN),
            r["fluid_over_mechanics"].as_f64().unwrap_or(f64::NAN),
            r["confinement_to_breakdown_wall_s"]
                .as_f64()
                .unwrap_or(f64::NAN),
        );
    }
    for r in &rows {
        let shares: Vec<String> = r["stage_shares"]
            .as_object()
            .map(|m| {
                m.iter()
                    .map(|(k, v)| format!("{k} {:.3}", v.as_f64().unwrap_or(f64::NAN)))
                    .collect()
            })
            .unwrap_or_default();
        println!(
            "  {} thread(s), stage shares: {}",
            r["threads"],
            shares.join(", ")
        );
    }
    let worst = rows
        .iter()
        .filter_map(|r| r["fluid_over_mechanics"].as_f64())
        .fold(0.0, f64::max);
    // issue 18's targets (stated for the study's block)
    println!(
        "[{}] fluid stage time / mechanics time, worst row: {worst:.3} (target <= 0.6)",
        if worst <= 0.6 { "ok" } else { "MISS" }
    );
    let speed = |t: u64| {
        rows.iter()
            .find(|r| r["threads"].as_u64() == Some(t))
            .and_then(|r| r["particle_steps_per_s"].as_f64())
    };
    if let (Some(one), Some(two)) = (speed(1), speed(2)) {
        let up = two / one;
        println!(
            "[{}] speed-up from 1 to 2 threads: {up:.2} (target >= 1.6)",
            if up >= 1.6 { "ok" } else { "MISS" }
        );
    }
    // the 5-minute target is stated for the study's coarse block as the scenario has it
    if case == "hydrofrac-study" && sets.is_empty() {
        let two = rows
            .iter()
            .find(|r| r["threads"].as_u64() == Some(2))
            .and_then(|r| r["confinement_to_breakdown_wall_s"].as_f64());
        if let Some(w) = two {
            println!(
                "[{}] confinement to breakdown on 2 threads: {w:.1} s (target < 300 s)",
                if w < 300.0 { "ok" } else { "MISS" }
            );
        }
    }
    let prints: Vec<&serde_json::Value> = rows.iter().map(|r| &r["fingerprint"]).collect();
    let same = prints.windows(2).all(|w| w[0] == w[1]);
    println!(
        "[{}] bit-identical {case} result across thread counts",
        if same { "ok" } else { "MISS" }
    );
    let path = dir.join(format!("{case}.json"));
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&serde_json::json!({
            "case": case,
            "sets": sets,
            "cpu": cpu,
            "cpus": cpus,
            "rows": rows
        }))? + "\n",
    )?;
    println!("wrote {}", path.display());
    Ok(())
}
