//! # hfdem-scenario: the scenario runner
//!
//! Turns a RON scenario file into a validated, timed result: it parses and validates the file
//! (errors name the file, line, column, field and valid range), applies `--set` overrides by dotted
//! path, builds the state and the stage pipeline the case needs, runs it, and reports metrics
//! against their references ([`report::Metric`]) in a [`report::RunSummary`].
//!
//! The cases of the study live in [`cases`], one module per case, grouped by family
//! (`cases::dry`, `cases::wet`, `cases::lab`, `cases::hydro`). Each module holds the case's
//! parameter struct (the `setup` block of a [`format::Scenario`]), which implements
//! [`cases::Case`]: its name, the top-level settings it uses ([`format::TopLevel`]), its
//! validation and its run. One line per case in the `cases!` table of [`cases`] registers it and
//! generates [`Setup`] and its dispatch, so adding a case is one module plus one line.
//! Validation rejects any top-level setting the case does not use but the scenario sets
//! ([`ScenarioError::Unused`]): no setting is silently ignored. The file format is documented
//! field by field in `docs/scenario-format.md`.
//!
//! Cases may also report time series ([`report::Series`]); [`converge`] runs a case on the
//! resolution ladder its file declares ([`format::Ladder`]) and returns a
//! [`report::ConvergenceReport`] (errors against wall time, observed orders).
//!
//! Reads: scenario files. Writes: nothing by itself (a recording when asked); `cargo xtask run`
//! writes `summary.json` and the series, `cargo xtask converge` the convergence table and plot.
#![warn(missing_docs)]

pub mod cases;
pub mod error;
pub mod format;
pub mod overrides;
pub mod report;

pub use error::{Origin, ScenarioError};
pub use format::{FieldError, Ladder, Scenario, Setup, TopLevel};
pub use report::{
    CaseOutcome, ConvergenceReport, CurveStyle, Figure, FigureCurve, LevelRun, Metric, Order,
    RunSummary, Series, Verdict,
};

use std::path::{Path, PathBuf};

/// A scenario loaded from a file, with the overrides applied.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// Case name (the file stem).
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// The scenario, overrides applied.
    pub scenario: Scenario,
}

/// Parses RON text; `path` only names the source in errors.
pub fn parse(source: &str, path: &str) -> Result<Scenario, ScenarioError> {
    let opts =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let sc: Scenario = opts.from_str(source).map_err(|e| ScenarioError::Syntax {
        origin: Origin::File {
            path: path.into(),
            line: e.span.start.line,
            col: e.span.start.col,
        },
        message: e.code.to_string(),
    })?;
    Ok(sc)
}

/// Checks the ranges of every field; the first error names where the field is written.
pub fn validate(
    sc: &Scenario,
    source: &str,
    path: &str,
    overrides: &[String],
) -> Result<(), ScenarioError> {
    if let Some(e) = sc.validate().into_iter().next() {
        let target = normalize_path(e.path());
        // the last `--set` of that field, of a field inside it (`contact.skin_m` for the block
        // `contact`), or of a block holding it
        let from_set = overrides.iter().rev().find(|a| {
            let k = normalize_path(a.split('=').next().unwrap_or(""));
            target == k
                || target.starts_with(&format!("{k}."))
                || k.starts_with(&format!("{target}."))
        });
        let origin = if let Some(a) = from_set {
            Origin::Override(a.clone())
        } else if let Some((line, col)) = error::locate(source, e.path()) {
            Origin::File {
                path: path.into(),
                line,
                col,
            }
        } else {
            Origin::FileDefault(path.into())
        };
        return Err(match e {
            FieldError::Range { path, value, valid } => ScenarioError::Range {
                origin,
                path,
                value,
                valid,
            },
            FieldError::Unused { path, message } => ScenarioError::Unused {
                origin,
                path,
                message,
            },
        });
    }
    Ok(())
}

/// A dotted path in one spelling: `[k]` as `.k`, enum variant names (capitalised) dropped.
fn normalize_path(p: &str) -> String {
    p.trim()
        .replace('[', ".")
        .replace(']', "")
        .split('.')
        .filter(|seg| !seg.is_empty() && !seg.starts_with(|c: char| c.is_ascii_uppercase()))
        .collect::<Vec<_>>()
        .join(".")
}

/// Reads, parses, overrides and validates a scenario file.
pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedScenario, ScenarioError> {
    let shown = path.display().to_string();
    let source = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
        path: shown.clone(),
        reason: e.to_string(),
    })?;
    let sc = parse(&source, &shown)?;
    let sc = overrides::apply(&sc, overrides)?;
    validate(&sc, &source, &shown, overrides)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(LoadedScenario {
        name,
        path: path.to_path_buf(),
        scenario: sc,
    })
}

/// Loads the scenario a recorded run was made from (its `/scenario` message), so a run can be
/// reproduced from the MCAP file alone; `overrides` apply on top.
pub fn load_recorded(path: &Path, overrides: &[String]) -> Result<LoadedScenario, ScenarioError> {
    let shown = path.display().to_string();
    let rec = hfdem_record::read(path).map_err(|e| ScenarioError::Io {
        path: shown.clone(),
        reason: e.to_string(),
    })?;
    let doc = rec.scenario.ok_or_else(|| ScenarioError::Io {
        path: shown.clone(),
        reason: "no /scenario message".into(),
    })?;
    let sc: Scenario =
        serde_json::from_value(doc["scenario"].clone()).map_err(|e| ScenarioError::Syntax {
            origin: Origin::FileDefault(shown.clone()),
            message: format!("the recorded scenario does not match this version's format: {e}"),
        })?;
    let sc = overrides::apply(&sc, overrides)?;
    validate(&sc, "", &shown, overrides)?;
    let name = doc["case"].as_str().unwrap_or("recorded").to_string();
    Ok(LoadedScenario {
        name,
        path: path.to_path_buf(),
        scenario: sc,
    })
}

/// The cases in a scenario folder: `(name, description)`, sorted by name.
pub fn list(dir: &Path) -> Result<Vec<(String, String)>, ScenarioError> {
    let rd = std::fs::read_dir(dir).map_err(|e| ScenarioError::Io {
        path: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut out = vec![];
    for entry in rd.flatten() {
        let p = entry.path();
        if p.extension().is_some_and(|e| e == "ron") {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let desc = match std::fs::read_to_string(&p)
                .map_err(|e| e.to_string())
                .and_then(|s| parse(&s, &p.display().to_string()).map_err(|e| e.to_string()))
            {
                Ok(sc) => sc.description,
                Err(e) => format!("(invalid: {e})"),
            };
            out.push((name, desc));
        }
    }
    out.sort();
    Ok(out)
}

/// Finds the file of case `name` in `dir`.
pub fn case_path(dir: &Path, name: &str) -> Result<PathBuf, ScenarioError> {
    let p = dir.join(format!("{name}.ron"));
    if p.exists() {
        return Ok(p);
    }
    let available = list(dir)?
        .into_iter()
        .map(|(n, _)| n)
        .collect::<Vec<_>>()
        .join(", ");
    Err(ScenarioError::UnknownCase {
        name: name.into(),
        dir: dir.display().to_string(),
        available,
    })
}

/// Recording and interruption settings of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Record the run to this MCAP file.
    pub record: Option<PathBuf>,
    /// Recording interval in steps (overrides the scenario's `record_every_steps`).
    pub record_every_steps: Option<u64>,
    /// When set (e.g. by a Ctrl-C handler) the run stops cleanly at the end of the step.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// The per-particle scalars every recorded run writes into its frames when the state holds
/// them: the temperatures of `hfdem-thermal` ([`hfdem_thermal::ThermalState`], K, under
/// [`hfdem_record::TEMPERATURE_FIELD`]). They are given to the recorder here, in the runner that
/// depends on both crates, so that `hfdem-record` depends on `hfdem-core` only.
pub fn recorded_particle_scalars() -> Vec<hfdem_record::ParticleScalar> {
    use hfdem_thermal::ThermalState;
    vec![hfdem_record::ParticleScalar {
        name: hfdem_record::TEMPERATURE_FIELD,
        data: hfdem_core::DataId::of::<ThermalState>(),
        values: |state| {
            state
                .resources
                .get::<ThermalState>()
                .map(|t| t.kelvin.as_slice())
        },
    }]
}

/// Runs a loaded scenario. `progress` receives the fraction done (0..1) now and then.
pub fn run(
    loaded: &LoadedScenario,
    progress: &mut dyn FnMut(f64),
) -> Result<RunSummary, ScenarioError> {
    run_with(loaded, &RunOptions::default(), progress)
}

/// Runs a loaded scenario with recording and interruption options. A recording is closed
/// (summary section and footer written) whether the run passes, fails, goes unstable or is
/// interrupted; the run summary is its last message when the run completes.
pub fn run_with(
    loaded: &LoadedScenario,
    opts: &RunOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<RunSummary, ScenarioError> {
    let start = std::time::Instant::now();
    let mut sc = loaded.scenario.clone();
    if let Some(n) = opts.record_every_steps {
        if n == 0 {
            return Err(ScenarioError::Range {
                origin: Origin::Override("--record-every 0".into()),
                path: "record_every_steps".into(),
                value: "0".into(),
                valid: ">= 1".into(),
            });
        }
        sc.record_every_steps = n;
    }
    let mut ctx = cases::CaseContext::new(progress);
    if let Some(dir) = loaded.path.parent() {
        ctx.base_dir = dir.to_path_buf();
    }
    if let Some(i) = &opts.interrupt {
        ctx.interrupt = i.clone();
    }
    if let Some(path) = &opts.record {
        let doc = serde_json::json!({ "case": loaded.name, "file": loaded.path.display().to_string(), "scenario": sc });
        let mut rec = hfdem_record::Recorder::create(path, &doc)
            .map_err(|e| ScenarioError::Record(e.to_string()))?;
        for s in recorded_particle_scalars() {
            rec = rec.with_particle_scalar(s);
        }
        ctx.recorder = Some(std::sync::Arc::new(std::sync::Mutex::new(rec)));
    }
    let result = cases::run(&sc, &mut ctx);
    let recorder = ctx.recorder.take();
    let close = |summary: Option<&RunSummary>| -> Result<(), ScenarioError> {
        if let Some(rec) = &recorder {
            let mut r = rec.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(s) = summary {
                let v = serde_json::to_value(s).expect("summary serialises");
                r.summary(&v)
                    .map_err(|e| ScenarioError::Record(e.to_string()))?;
            }
            r.finish()
                .map_err(|e| ScenarioError::Record(e.to_string()))?;
        }
        Ok(())
    };
    let outcome = match result {
        Ok(o) => o,
        Err(e) => {
            close(None)?;
            return Err(e);
        }
    };
    let summary = RunSummary {
        case: loaded.name.clone(),
        wall_s: start.elapsed().as_secs_f64(),
        steps: outcome.steps,
        sim_time_s: outcome.sim_time_s,
        particles: outcome.particles,
        threads: rayon_threads(),
        dt_s: outcome.dt_s,
        dt_bound: outcome.dt_bound,
        fingerprint: outcome.fingerprint,
        verdict: report::Verdict::of(&outcome.metrics),
        metrics: outcome.metrics,
        series: outcome.series,
        figures: outcome.figures,
        files: outcome.files,
        maps: outcome.maps,
    };
    close(Some(&summary))?;
    Ok(summary)
}

/// Runs `loaded` once per level of its convergence ladder (its `convergence` field, overrides
/// already applied), coarse to fine, each level's assignments applied on top of the scenario.
/// `progress` receives the level index and the fraction of that level done. Only the interrupt
/// flag of `opts` is used (levels are not recorded). An error names the level it happened at.
pub fn converge(
    loaded: &LoadedScenario,
    opts: &RunOptions,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<ConvergenceReport, ScenarioError> {
    let ladder = loaded.scenario.convergence.clone().ok_or_else(|| {
        ScenarioError::Setup(format!(
            "{}: the case declares no convergence ladder; add one to its file, e.g. \
             convergence: (parameter: \"time.safety_factor\", levels: [[\"time.safety_factor=0.004\"], \
             [\"time.safety_factor=0.002\"]])",
            loaded.path.display()
        ))
    })?;
    let shown = loaded.path.display().to_string();
    let run_opts = RunOptions {
        record: None,
        record_every_steps: None,
        interrupt: opts.interrupt.clone(),
    };
    let mut levels = vec![];
    for (k, assignments) in ladder.levels.iter().enumerate() {
        let at_level = |e: ScenarioError| {
            let tag = |m: String| format!("convergence level {k} [{}]: {m}", assignments.join(" "));
            match e {
                ScenarioError::Setup(m) => ScenarioError::Setup(tag(m)),
                ScenarioError::Unstable(m) => ScenarioError::Unstable(tag(m)),
                ScenarioError::Interrupted(m) => ScenarioError::Interrupted(tag(m)),
                other => other,
            }
        };
        let sc = overrides::apply(&loaded.scenario, assignments)?;
        validate(&sc, "", &shown, assignments)?;
        let tree = serde_json::to_value(&sc).expect("scenario serialises to JSON");
        let h = value_at(&tree, &ladder.parameter)
            .and_then(|v| v.as_f64())
            .ok_or_else(|| {
                at_level(ScenarioError::Setup(format!(
                    "convergence.parameter `{}` is not a number in the resolved scenario",
                    ladder.parameter
                )))
            })?;
        let level = LoadedScenario {
            scenario: sc,
            ..loaded.clone()
        };
        let summary = run_with(&level, &run_opts, &mut |f| progress(k, f)).map_err(at_level)?;
        levels.push(LevelRun {
            assignments: assignments.clone(),
            h,
            summary,
        });
    }
    Ok(ConvergenceReport {
        case: loaded.name.clone(),
        parameter: ladder.parameter,
        levels,
    })
}

/// The value at a dotted path of a scenario's JSON tree (enum variant wrappers are transparent,
/// as in `--set`).
fn value_at<'a>(mut v: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    for seg in path.split('.') {
        loop {
            match v {
                serde_json::Value::Object(m) => {
                    if let Some(x) = m.get(seg) {
                        v = x;
                        break;
                    }
                    let (k, inner) = m.iter().next().filter(|_| m.len() == 1)?;
                    if !k.starts_with(|c: char| c.is_ascii_uppercase()) {
                        return None;
                    }
                    v = inner;
                }
                serde_json::Value::Array(a) => {
                    v = a.get(seg.parse::<usize>().ok()?)?;
                    break;
                }
                _ => return None,
            }
        }
    }
    Some(v)
}

fn rayon_threads() -> usize {
    hfdem_particles::current_threads()
}
