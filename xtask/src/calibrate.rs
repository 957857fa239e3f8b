//! `cargo xtask calibrate`: finds the parallel-bond micro-parameters that reproduce target macro
//! properties by running the lab tests, the way PFC users calibrate by hand, but automatically.
//!
//! Each iteration runs the lab library's tests (`hfdem-lab`, not the scenario runner) on the
//! specimens of the `ucs` scenario: an unconfined compression and a direct tension test of
//! every seed (the settings of the `ucs` case: strain rate, grip depth), the two series side by
//! side on two threads, then updates the micro-parameters from the misfits:
//!
//! - `E`: the contact and bond moduli together, `E_c, E_b <- E_c, E_b * E_target / E` (the
//!   elastic response is linear in the moduli at fixed geometry);
//! - `sigma_t`: the bond tensile strength, `sigma_c <- sigma_c * sigma_t,target / sigma_t`
//!   (tensile failure scales with it);
//! - `ucs`: with `sigma_t` also targeted, the bond shear strength moves the ratio,
//!   `tau_c <- tau_c * (r_target / r)^2` with `r = UCS / sigma_t`; alone, both strengths scale
//!   with `UCS_target / UCS`.
//!
//! It stops when every target is within the tolerance (default 5 %), or says why it cannot:
//! a 2D parallel-bond model's `UCS / sigma_t` saturates (about 4-8, `docs/physics.md#bonded-rock-lab-tests`) once
//! shear failure no longer limits the strength, so raising `tau_c` further changes nothing. The
//! calibrated rock is written as a RON file that a lab scenario uses with `rock_file`.

use hfdem_lab::{compression, direct_tension, mean_std, specimen, LabRun, Rock, TestResult};
use hfdem_scenario::format::Ucs;
use hfdem_scenario::{LoadedScenario, Setup};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// Targets, comma separated, in Pa: E=..., sigma_t=..., ucs=... (any of them), e.g.
    /// --target E=20e9,sigma_t=5e6,ucs=30e6.
    #[arg(long, value_name = "KEY=VALUE,...")]
    target: String,
    /// The ucs scenario whose rock and specimens are the starting point.
    #[arg(long, default_value = "ucs")]
    case: String,
    /// Override fields of that scenario, e.g. --set 'setup.specimen.seeds=[1,2]'.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Relative tolerance of every target.
    #[arg(long, default_value_t = 0.05)]
    tolerance: f64,
    /// Most iterations.
    #[arg(long, default_value_t = 12)]
    max_iterations: usize,
    /// The calibrated rock (RON); default target/calibrate/rock.ron.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Scenario folder.
    #[arg(long)]
    scenarios: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Targets {
    young_pa: Option<f64>,
    tension_pa: Option<f64>,
    ucs_pa: Option<f64>,
}

fn parse_targets(s: &str) -> Result<Targets, String> {
    let mut t = Targets::default();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| format!("--target {part}: expected KEY=VALUE (keys E, sigma_t, ucs)"))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|e| format!("--target {part}: {e}; values in Pa, e.g. E=20e9"))?;
        if !(v > 0.0 && v.is_finite()) {
            return Err(format!("--target {part}: valid range > 0 Pa"));
        }
        match k.trim() {
            "E" => t.young_pa = Some(v),
            "sigma_t" => t.tension_pa = Some(v),
            "ucs" | "UCS" => t.ucs_pa = Some(v),
            other => {
                return Err(format!(
                    "--target {part}: unknown key `{other}`; valid keys: E, sigma_t, ucs"
                ))
            }
        }
    }
    if t.young_pa.is_none() && t.tension_pa.is_none() && t.ucs_pa.is_none() {
        return Err("--target: give at least one of E, sigma_t, ucs".into());
    }
    Ok(t)
}

/// The mean of `f` over `tests` in the unit of the `ucs` case's metric (`unit` Pa), back in
/// Pa: the figures the case reported (the same round trip, so the iterations are unchanged).
fn mean_of(
    tests: &[TestResult],
    f: impl Fn(&TestResult) -> f64,
    unit: f64,
    what: &str,
) -> Result<f64, String> {
    let v: Vec<f64> = tests.iter().map(f).collect();
    let m = mean_std(&v).0 / unit * unit;
    if m.is_finite() {
        Ok(m)
    } else {
        Err(format!("no finite {what}"))
    }
}

#[derive(Debug, Clone, Copy)]
struct Measured {
    young_pa: f64,
    tension_pa: f64,
    ucs_pa: f64,
}

/// One series of tests of `rock` on the specimens of `ucs`, one test per seed: compression
/// (`tension` false) or direct tension.
fn series(
    base: &LoadedScenario,
    ucs: &Ucs,
    rock: &Rock,
    tension: bool,
) -> Result<Vec<TestResult>, String> {
    let dir = base.path.parent().unwrap_or(std::path::Path::new("."));
    let control = hfdem_scenario::cases::time_control(&base.scenario);
    let mut out = Vec::new();
    for &seed in &ucs.specimen.seeds {
        let g = hfdem_scenario::cases::lab::genesis_for(&ucs.specimen, seed);
        let path = ucs.specimen.file_for(dir, seed, None);
        let mut progress = |_: f64| {};
        let mut monitors = Vec::new;
        let mut run = LabRun {
            control,
            progress: &mut progress,
            monitors: &mut monitors,
        };
        let sp = specimen(rock, &g, &path, None).map_err(|e| e.to_string())?;
        let t = if tension {
            direct_tension(
                rock,
                sp,
                ucs.grip_depth_radii,
                ucs.strain_rate_1_s,
                &mut run,
            )
        } else {
            compression(rock, sp, None, ucs.strain_rate_1_s, &mut run)
        };
        out.push(t.map_err(|e| e.to_string())?);
    }
    Ok(out)
}

/// Runs the compression and the tension tests of `rock`: one after the other when `parallel`
/// is false (the first iteration, which may make the specimen files both share), else on two
/// threads.
fn measure(
    base: &LoadedScenario,
    ucs: &Ucs,
    rock: Rock,
    parallel: bool,
) -> Result<Measured, String> {
    let (c, t) = if parallel {
        std::thread::scope(|scope| {
            let c = scope.spawn(|| series(base, ucs, &rock, false));
            let t = series(base, ucs, &rock, true);
            (c.join().expect("the compression thread"), t)
        })
    } else {
        let t = series(base, ucs, &rock, true);
        (series(base, ucs, &rock, false), t)
    };
    let c = c.map_err(|e| format!("compression: {e}"))?;
    let t = t.map_err(|e| format!("direct tension: {e}"))?;
    Ok(Measured {
        young_pa: mean_of(&c, |r| r.young_pa, 1e9, "E (mean)")?,
        ucs_pa: mean_of(&c, |r| r.peak_pa, 1e6, "UCS (mean)")?,
        tension_pa: mean_of(&t, |r| r.peak_pa, 1e6, "sigma_t (mean)")?,
    })
}

impl CalibrateArgs {
    /// The scenario folder given, if any.
    pub fn scenarios_dir(&self) -> Option<PathBuf> {
        self.scenarios.clone()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn rock_ron(rock: &Rock, header: &str) -> String {
    let pretty = ron::ser::PrettyConfig::new().depth_limit(3);
    let body = ron::ser::to_string_pretty(rock, pretty).expect("a rock serialises");
    format!("{header}{body}\n")
}

pub fn run(args: CalibrateArgs, scenario_dir: PathBuf) -> ExitCode {
    let targets = match parse_targets(&args.target) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if !(args.tolerance > 0.0 && args.tolerance < 1.0) {
        eprintln!("error: --tolerance {}: valid range (0, 1)", args.tolerance);
        return ExitCode::from(2);
    }
    let path = if args.case.ends_with(".ron") {
        PathBuf::from(&args.case)
    } else {
        match hfdem_scenario::case_path(&scenario_dir, &args.case) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(e.exit_code() as u8);
            }
        }
    };
    let base = match hfdem_scenario::load(&path, &args.set) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(e.exit_code() as u8);
        }
    };
    let Setup::Ucs(ucs) = base.scenario.setup.clone() else {
        eprintln!(
            "error: {}: calibrate starts from a Ucs scenario (setup: Ucs(...)), found {}",
            path.display(),
            base.scenario.setup.kind()
        );
        return ExitCode::from(2);
    };
    let mut rock = match &ucs.rock_file {
        Some(f) => {
            let p = path.parent().unwrap_or(std::path::Path::new(".")).join(f);
            match std::fs::read_to_string(&p)
                .map_err(|e| e.to_string())
                .and_then(|t| ron::from_str::<Rock>(&t).map_err(|e| e.to_string()))
            {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {}: {e}", p.display());
                    return ExitCode::from(2);
                }
            }
        }
        None => ucs.rock,
    };
    let out = args.out.clone().unwrap_or_else(|| {
        super::workspace_root()
            .join("target")
            .join("calibrate")
            .join("rock.ron")
    });
    let start = Instant::now();
    println!(
        "calibrating {} ({} seed(s)) to {}{}{} within {:.0} %",
        path.display(),
        ucs.specimen.seeds.len(),
        targets
            .young_pa
            .map_or(String::new(), |v| format!("E = {:.3} GPa ", v / 1e9)),
        targets
            .tension_pa
            .map_or(String::new(), |v| format!("sigma_t = {:.3} MPa ", v / 1e6)),
        targets
            .ucs_pa
            .map_or(String::new(), |v| format!("UCS = {:.3} MPa ", v / 1e6)),
        100.0 * args.tolerance
    );
    println!(
        "{:>4} {:>10} {:>10} {:>10} {:>10} | {:>9} {:>9} {:>9} {:>7} {:>8}",
        "iter",
        "E_b GPa",
        "E_c GPa",
        "sig_c MPa",
        "tau_c MPa",
        "E GPa",
        "sig_t MPa",
        "UCS MPa",
        "UCS/st",
        "time s"
    );
    let mut history: Vec<(Rock, Measured)> = Vec::new();
    let mut verdict: Option<String> = None;
    let mut reached = false;
    for iter in 0..args.max_iterations {
        let t0 = Instant::now();
        let m = measure(&base, &ucs, rock, iter > 0);
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                eprintln!("error: iteration {iter}: {e}");
                return ExitCode::from(1);
            }
        };
        let ratio = m.ucs_pa / m.tension_pa;
        println!(
            "{:>4} {:>10.4} {:>10.4} {:>10.4} {:>10.4} | {:>9.4} {:>9.4} {:>9.4} {:>7.3} {:>8.1}",
            iter,
            rock.bonds.bond_modulus_pa / 1e9,
            rock.contact_modulus_pa / 1e9,
            rock.bonds.tensile_strength_pa / 1e6,
            rock.bonds.shear_strength_pa / 1e6,
            m.young_pa / 1e9,
            m.tension_pa / 1e6,
            m.ucs_pa / 1e6,
            ratio,
            t0.elapsed().as_secs_f64()
        );
        history.push((rock, m));
        let ok = |t: Option<f64>, v: f64| t.is_none_or(|t| rel(v, t) <= args.tolerance);
        if ok(targets.young_pa, m.young_pa)
            && ok(targets.tension_pa, m.tension_pa)
            && ok(targets.ucs_pa, m.ucs_pa)
        {
            reached = true;
            break;
        }
        // the next micro-parameters
        let mut next = rock;
        if let Some(e) = targets.young_pa {
            let f = e / m.young_pa;
            next.contact_modulus_pa *= f;
            next.bonds.bond_modulus_pa *= f;
        }
        match (targets.tension_pa, targets.ucs_pa) {
            (Some(st), Some(u)) => {
                next.bonds.tensile_strength_pa *= st / m.tension_pa;
                let want = u / st;
                // saturation: tau_c went up by half or more since the last iteration and the
                // ratio moved by less than 2 %
                if history.len() >= 2 {
                    let (prev_rock, prev) = history[history.len() - 2];
                    let prev_ratio = prev.ucs_pa / prev.tension_pa;
                    let tau_up = rock.bonds.shear_strength_pa / prev_rock.bonds.shear_strength_pa;
                    if want > ratio * (1.0 + args.tolerance)
                        && tau_up >= 1.5
                        && (ratio / prev_ratio - 1.0).abs() < 0.02
                    {
                        verdict = Some(format!(
                            "UCS / sigma_t = {want:.1} cannot be reached by this 2D parallel-bond model: the ratio saturates at {ratio:.2} (tau_c raised {tau_up:.1}x moved it by {:.1} %); 2D bonded-disk models give about 4-8 (Potyondy & Cundall 2004; docs/physics.md#bonded-rock-lab-tests). Calibrate to sigma_t and E, or accept a lower UCS",
                            100.0 * (ratio / prev_ratio - 1.0)
                        ));
                        break;
                    }
                }
                next.bonds.shear_strength_pa *= (want / ratio).powi(2).clamp(0.25, 4.0);
            }
            (Some(st), None) => next.bonds.tensile_strength_pa *= st / m.tension_pa,
            (None, Some(u)) => {
                let f = u / m.ucs_pa;
                next.bonds.tensile_strength_pa *= f;
                next.bonds.shear_strength_pa *= f;
            }
            (None, None) => {}
        }
        rock = next;
    }
    let (best_rock, best) = *history.last().expect("at least one iteration");
    let header = format!(
        "// hfdem rock calibrated by `cargo xtask calibrate --target {}` from {} ({} iterations, {:.0} s).\n// Measured: E = {:.4} GPa, sigma_t = {:.4} MPa, UCS = {:.4} MPa (UCS / sigma_t = {:.3}); {}.\n// Use it in a lab scenario: setup: Ucs((rock_file: \"{}\", ...)).\n",
        args.target,
        path.display(),
        history.len(),
        start.elapsed().as_secs_f64(),
        best.young_pa / 1e9,
        best.tension_pa / 1e6,
        best.ucs_pa / 1e6,
        best.ucs_pa / best.tension_pa,
        if reached { "all targets within the tolerance" } else { "NOT all targets reached" },
        out.display()
    );
    if let Some(dir) = out.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    if let Err(e) = std::fs::write(&out, rock_ron(&best_rock, &header)) {
        eprintln!("error: cannot write {}: {e}", out.display());
        return ExitCode::from(2);
    }
    println!(
        "total {:.1} s; calibrated rock: {}",
        start.elapsed().as_secs_f64(),
        out.display()
    );
    if reached {
        println!("all targets within {:.0} %", 100.0 * args.tolerance);
        ExitCode::SUCCESS
    } else {
        match verdict {
            Some(v) => println!("not reached: {v}"),
            None => println!(
                "not reached within {} iterations (the file holds the last iterate)",
                args.max_iterations
            ),
        }
        ExitCode::from(1)
    }
}
