//! Load a scenario file with an override, run it, and print the metrics: what `cargo xtask run`
//! does, from another program.
//!
//! ```text
//! cargo run -p hfdem-scenario --example run_case
//! cargo run -p hfdem-scenario --example run_case -- setup.impact_angle_deg=30 contact.damping_ratio=0.1
//! ```
//!
//! Arguments are `--set` assignments (dotted path = value, see `docs/scenario-format.md`); without
//! any, the example lowers the approach speed to 0.5 m/s. The exit code follows the runner:
//! 0 when every checked metric passes, 1 when one fails or the run went unstable, 2 for bad input.

use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/collision-pair.ron");
    let mut overrides: Vec<String> = std::env::args().skip(1).collect();
    if overrides.is_empty() {
        overrides.push("setup.approach_speed_m_s=0.5".to_string());
    }

    // Parse, apply the overrides in order, validate every field's range.
    let loaded = match hfdem_scenario::load(&file, &overrides) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(e.exit_code() as u8);
        }
    };
    println!(
        "case `{}` ({}), overrides: {}",
        loaded.name,
        loaded.scenario.setup.kind(),
        overrides.join(" ")
    );

    // Run it; the callback receives the fraction done now and then.
    let summary = match hfdem_scenario::run(&loaded, &mut |_fraction| {}) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(e.exit_code() as u8);
        }
    };
    println!(
        "{} steps, {:.4e} s simulated, dt {:.4e} s ({}), {} threads, fingerprint {}",
        summary.steps,
        summary.sim_time_s,
        summary.dt_s,
        summary.dt_bound,
        summary.threads,
        summary.fingerprint
    );
    print!("{}", summary.table());
    let verdict = summary.verdict();
    println!("result {}", verdict.label());
    if verdict == hfdem_scenario::Verdict::Fail {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
