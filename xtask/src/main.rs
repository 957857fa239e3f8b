//! `cargo xtask`: the hfdem command line (list and run study cases, convergence ladders,
//! pictures of recorded runs, benchmarks).

mod bench;
mod bench_hydro;
mod bench_thermal;
mod calibrate;

use clap::{Parser, Subcommand};
use hfdem_scenario::{ConvergenceReport, CurveStyle, Figure, RunSummary, ScenarioError, Series};
use hfdem_viz as viz;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The case `cargo xtask run` runs when none is named.
const DEFAULT_CASE: &str = "hydrofrac";

#[derive(Parser)]
#[command(name = "cargo xtask", about = "hfdem: run study cases and benchmarks")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// List the cases in scenarios/, one line each.
    List {
        /// Scenario folder.
        #[arg(long)]
        scenarios: Option<PathBuf>,
    },
    /// Run a case and report its metrics against their references.
    Run(RunArgs),
    /// Run the performance benchmarks (writes target/bench/summary.json).
    Bench(bench::BenchArgs),
    /// Show what a recorded run holds: topics, message counts, time span, the scenario.
    Inspect {
        /// The MCAP file.
        file: PathBuf,
    },
    /// Run a case on the resolution ladder its scenario file declares (`convergence`): relative
    /// error of each metric against wall time (convergence.csv, convergence.png) and the observed
    /// order of convergence between levels.
    Converge(ConvergeArgs),
    /// Find the bond micro-parameters that reproduce target macro properties (E, sigma_t, UCS)
    /// by running the ucs and direct-tension cases; writes the calibrated rock as RON.
    Calibrate(calibrate::CalibrateArgs),
    /// Render one frame of a recorded run as a PNG: particles at true scale coloured by a field,
    /// walls, a colour bar.
    Replay(ReplayArgs),
}

#[derive(clap::Args)]
struct ConvergeArgs {
    /// Case name (a file in scenarios/ without .ron) or a path to a .ron file.
    case: String,
    /// Override a scenario field for every level, e.g. --set setup.damping_ratios=[0.3]; the
    /// ladder itself can be replaced too: --set 'convergence.levels=[["time.safety_factor=0.004"],["time.safety_factor=0.002"]]'.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output folder (default target/runs/<case>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Scenario folder.
    #[arg(long)]
    scenarios: Option<PathBuf>,
}

#[derive(clap::Args)]
struct ReplayArgs {
    /// The recorded run (`cargo xtask run CASE --record FILE.mcap`).
    file: PathBuf,
    /// Frame index, 0-based over the whole recording (default: the last frame).
    #[arg(long, conflicts_with = "time")]
    frame: Option<usize>,
    /// Time in s on the recording's time axis (sub-runs follow one another): the nearest frame.
    #[arg(long)]
    time: Option<f64>,
    /// Output PNG (default: FILE with the extension replaced by frame-K.png).
    #[arg(long, value_name = "OUT.png")]
    png: Option<PathBuf>,
    /// Field the particles are coloured by: speed, vx, vy, spin, angle, radius, temperature (K,
    /// in recordings of thermal runs), or another recorded stage field.
    #[arg(long, default_value = "speed")]
    field: String,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1000x800", value_parser = parse_size)]
    size: (u32, u32),
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}`: expected WIDTHxHEIGHT, e.g. 1000x800"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|e| format!("`{s}`: {e}; expected WIDTHxHEIGHT, e.g. 1000x800"))
    };
    Ok((p(w)?, p(h)?))
}

#[derive(clap::Args)]
struct RunArgs {
    /// Case name (a file in scenarios/ without .ron), a path to a .ron file, or a recorded
    /// .mcap file (re-runs the scenario it was recorded from).
    #[arg(default_value = DEFAULT_CASE)]
    case: String,
    /// Override a scenario field by its dotted path, e.g. --set contact.damping_ratio=0.3.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output folder (default target/runs/<case>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seed of the case's random choices (same as --set seed=N).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Scenario folder.
    #[arg(long)]
    scenarios: Option<PathBuf>,
    /// Record the run to an MCAP file (open it in Foxglove, or `cargo xtask inspect`).
    #[arg(long, value_name = "FILE.mcap")]
    record: Option<PathBuf>,
    /// Recording interval in steps, with --record (same as --set record_every_steps=N; default:
    /// the scenario's record_every_steps).
    #[arg(long, value_name = "N")]
    record_every: Option<u64>,
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn scenario_dir(given: Option<PathBuf>) -> PathBuf {
    given.unwrap_or_else(|| workspace_root().join("scenarios"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::List { scenarios } => match hfdem_scenario::list(&scenario_dir(scenarios)) {
            Ok(cases) => {
                let w = cases.iter().map(|c| c.0.len()).max().unwrap_or(0);
                for (name, desc) in cases {
                    println!("{name:<w$}  {desc}");
                }
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e),
        },
        Cmd::Run(args) => run(args),
        Cmd::Inspect { file } => inspect(&file),
        Cmd::Converge(args) => converge(args),
        Cmd::Replay(args) => replay(args),
        Cmd::Calibrate(args) => {
            let dir = scenario_dir(args_scenarios(&args));
            calibrate::run(args, dir)
        }
        // bad input exits 2, as for `run`
        Cmd::Bench(args) if !args.hydrofrac && !args.sets.is_empty() => {
            eprintln!(
                "error: --set {}: only the --hydrofrac benchmark runs a scenario; the other workloads take --sizes, --bonded-sizes, --steps and --threads",
                args.sets[0]
            );
            ExitCode::from(2)
        }
        Cmd::Bench(args) => match bench::run(args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e:#}");
                ExitCode::from(1)
            }
        },
    }
}

fn args_scenarios(a: &calibrate::CalibrateArgs) -> Option<PathBuf> {
    a.scenarios_dir()
}

fn fail(e: &ScenarioError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(e.exit_code() as u8)
}

/// Sets the global rayon pool size; an exit code on failure.
fn set_threads(threads: Option<usize>) -> Result<(), ExitCode> {
    if let Some(t) = threads {
        if t == 0 {
            eprintln!("error: --threads 0: valid range >= 1");
            return Err(ExitCode::from(2));
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
        {
            eprintln!("error: cannot start {t} threads: {e}");
            return Err(ExitCode::from(2));
        }
    }
    Ok(())
}

/// Stops runs cleanly on Ctrl-C (the current step ends, a recording is closed).
fn interrupt_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    let interrupt = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupt.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    interrupt
}

fn run(args: RunArgs) -> ExitCode {
    if let Err(code) = set_threads(args.threads) {
        return code;
    }
    let path = if args.case.ends_with(".ron") || args.case.ends_with(".mcap") {
        PathBuf::from(&args.case)
    } else {
        match hfdem_scenario::case_path(&scenario_dir(args.scenarios.clone()), &args.case) {
            Ok(p) => p,
            Err(e) => return fail(&e),
        }
    };
    let mut sets = args.set.clone();
    if let Some(seed) = args.seed {
        sets.push(format!("seed={seed}"));
    }
    // `--record-every N` is `--set record_every_steps=N`, so a case that records nothing refuses
    // it the same way; without `--record` there is nothing to record
    if let Some(n) = args.record_every {
        if args.record.is_none() {
            eprintln!("error: --record-every {n}: nothing is recorded without --record FILE.mcap");
            return ExitCode::from(2);
        }
        sets.push(format!("record_every_steps={n}"));
    }
    let loaded = if args.case.ends_with(".mcap") {
        hfdem_scenario::load_recorded(Path::new(&args.case), &sets)
    } else {
        hfdem_scenario::load(&path, &sets)
    };
    let loaded = match loaded {
        Ok(l) => l,
        Err(e) => return fail(&e),
    };
    let out = args.out.unwrap_or_else(|| {
        workspace_root()
            .join("target")
            .join("runs")
            .join(&loaded.name)
    });
    let opts = hfdem_scenario::RunOptions {
        record: args.record.clone(),
        record_every_steps: None,
        interrupt: Some(interrupt_flag()),
    };
    let mut progress = Progress::new(&loaded.name);
    let result = hfdem_scenario::run_with(&loaded, &opts, &mut |f| progress.update(f));
    progress.finish();
    let summary = match result {
        Ok(s) => s,
        Err(e) => return fail(&e),
    };
    print_summary(&summary);
    if let Err(e) = write_summary(&out, &summary) {
        eprintln!(
            "error: cannot write {}: {e}",
            out.join("summary.json").display()
        );
        return ExitCode::from(2);
    }
    println!("summary: {}", out.join("summary.json").display());
    // a plot with no finite point (a sweep whose points all failed to fracture, say) gets its
    // CSV and a note instead of a PNG; the run's other outputs are still written
    let empty = |e: &anyhow::Error| {
        matches!(
            e.downcast_ref::<viz::VizError>(),
            Some(viz::VizError::Empty(_))
        )
    };
    for series in &summary.series {
        match write_series(&out, series) {
            Ok((csv, png)) => println!("series: {} {}", csv.display(), png.display()),
            Err(e) if empty(&e) => println!(
                "series: {} (no PNG: {e})",
                out.join(format!("{}.csv", series.name)).display()
            ),
            Err(e) => {
                eprintln!("error: series {}: {e}", series.name);
                return ExitCode::from(2);
            }
        }
    }
    for figure in &summary.figures {
        match write_figure(&out, figure) {
            Ok((csv, png)) => println!("figure: {} {}", csv.display(), png.display()),
            Err(e) if empty(&e) => println!(
                "figure: {} (no PNG: {e})",
                out.join(format!("{}.csv", figure.name)).display()
            ),
            Err(e) => {
                eprintln!("error: figure {}: {e}", figure.name);
                return ExitCode::from(2);
            }
        }
    }
    for map in &summary.maps {
        match write_map(&out, map) {
            Ok(png) => println!("map: {}", png.display()),
            Err(e) => {
                eprintln!("error: map {}: {e}", map.name);
                return ExitCode::from(2);
            }
        }
    }
    for file in &summary.files {
        let path = out.join(&file.name);
        if let Err(e) = std::fs::write(&path, &file.text) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::from(2);
        }
        println!("file: {}", path.display());
    }
    if let Some(r) = &args.record {
        println!("recording: {}", r.display());
    }
    // a run that judges nothing completed without a failure: exit 0, reported as NOT JUDGED
    match summary.verdict() {
        hfdem_scenario::Verdict::Fail => ExitCode::from(1),
        _ => ExitCode::SUCCESS,
    }
}

/// Writes `<name>.csv` and `<name>.png` of a series into `dir`.
fn write_series(dir: &Path, s: &Series) -> anyhow::Result<(PathBuf, PathBuf)> {
    std::fs::create_dir_all(dir)?;
    let csv = dir.join(format!("{}.csv", s.name));
    std::fs::write(&csv, s.to_csv()).map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
    let png = dir.join(format!("{}.png", s.name));
    let mut y = viz::Axis::new(&s.y.name, &s.y.unit);
    y.log = s.log_y;
    let plot = viz::Plot::new(
        &s.title,
        viz::Axis::new(&s.x.name, &s.x.unit),
        y,
        vec![viz::Curve::new(&s.name, s.points.clone())],
    );
    viz::plot_series(&plot, &png)?;
    Ok((csv, png))
}

/// Draws `<name>.png` of a specimen map into `dir`.
fn write_map(dir: &Path, m: &hfdem_scenario::report::MapFigure) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let png = dir.join(format!("{}.png", m.name));
    let c = |k: [u8; 3]| viz::Rgb(k[0], k[1], k[2]);
    let scene = viz::MapScene {
        title: m.title.clone(),
        disks: m.disks.iter().map(|&(d, k)| (d, c(k))).collect(),
        polygons: m.polygons.iter().map(|(p, k)| (p.clone(), c(*k))).collect(),
        segments: m
            .segments
            .iter()
            .map(|s| viz::ColoredSegment {
                a: s.a,
                b: s.b,
                colour: c(s.colour),
                width_px: s.width_px,
            })
            .collect(),
        legend: m.legend.iter().map(|(l, k)| (l.clone(), c(*k))).collect(),
    };
    viz::render_map(&scene, &png, (1000, 1060))?;
    Ok(png)
}

/// Writes `<name>.csv` (long form: curve, x, y) and `<name>.png` (every curve, with a legend) of
/// a figure into `dir`.
fn write_figure(dir: &Path, f: &Figure) -> anyhow::Result<(PathBuf, PathBuf)> {
    std::fs::create_dir_all(dir)?;
    let csv = dir.join(format!("{}.csv", f.name));
    std::fs::write(&csv, f.to_csv()).map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
    let png = dir.join(format!("{}.png", f.name));
    let mut x = viz::Axis::new(&f.x.name, &f.x.unit);
    x.log = f.log_x;
    let mut y = viz::Axis::new(&f.y.name, &f.y.unit);
    y.log = f.log_y;
    let curves = f
        .curves
        .iter()
        .map(|c| {
            let style = match c.style {
                CurveStyle::Line => viz::LineStyle::Solid,
                CurveStyle::Points => viz::LineStyle::Points,
                CurveStyle::Dashed => viz::LineStyle::Dashed,
            };
            viz::Curve::new(&c.label, c.points.clone()).styled(style)
        })
        .collect();
    viz::plot_series(&viz::Plot::new(&f.title, x, y, curves), &png)?;
    Ok((csv, png))
}

fn converge(args: ConvergeArgs) -> ExitCode {
    if let Err(code) = set_threads(args.threads) {
        return code;
    }
    let path = if args.case.ends_with(".ron") {
        PathBuf::from(&args.case)
    } else {
        match hfdem_scenario::case_path(&scenario_dir(args.scenarios.clone()), &args.case) {
            Ok(p) => p,
            Err(e) => return fail(&e),
        }
    };
    let loaded = match hfdem_scenario::load(&path, &args.set) {
        Ok(l) => l,
        Err(e) => return fail(&e),
    };
    let out = args.out.unwrap_or_else(|| {
        workspace_root()
            .join("target")
            .join("runs")
            .join(&loaded.name)
    });
    let opts = hfdem_scenario::RunOptions {
        interrupt: Some(interrupt_flag()),
        ..Default::default()
    };
    let levels = loaded
        .scenario
        .convergence
        .as_ref()
        .map_or(0, |l| l.levels.len());
    let mut progress = Progress::new(&loaded.name);
    let mut last_level = usize::MAX;
    let result = hfdem_scenario::converge(&loaded, &opts, &mut |k, f| {
        if k != last_level {
            last_level = k;
            if !progress.enabled {
                eprintln!("level {k} of {levels}...");
            }
        }
        progress.update((k as f64 + f) / levels.max(1) as f64)
    });
    progress.finish();
    let report = match result {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    print!("{}", report.table());
    if let Err(e) = write_convergence(&out, &report) {
        eprintln!("error: {e:#}");
        return ExitCode::from(2);
    }
    ExitCode::SUCCESS
}

/// Writes `convergence.csv` and `convergence.png` (relative error against wall time, log-log,
/// one line per metric with a reference, dashed slopes -1 and -2).
fn write_convergence(dir: &Path, r: &ConvergenceReport) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    let csv = dir.join("convergence.csv");
    std::fs::write(&csv, r.to_csv()).map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
    println!("table: {}", csv.display());
    let mut curves = vec![];
    let mut at_round_off = vec![];
    let mut first: Option<(f64, f64)> = None;
    let walls: Vec<f64> = r.levels.iter().map(|l| l.summary.wall_s).collect();
    for name in r.checked_metrics() {
        let pts: Vec<(f64, f64)> = r
            .errors(&name)
            .iter()
            .enumerate()
            .filter(|(k, _)| !r.at_round_off(*k, &name))
            .filter_map(|(k, e)| e.map(|e| (walls[k], e)))
            .filter(|&(w, e)| w > 0.0 && e.is_finite() && e > 0.0)
            .collect();
        if pts.is_empty() {
            at_round_off.push(name);
            continue;
        }
        if first.is_none_or(|f| pts[0].1 > f.1) {
            first = Some(pts[0]);
        }
        curves.push(viz::Curve::new(name, pts).styled(viz::LineStyle::Markers));
    }
    if curves.is_empty() {
        println!("plot: none (every error is at round-off or missing)");
        return Ok(());
    }
    // Reference slopes through the largest coarsest-level error, across the wall-time range:
    // with wall time ~ 1/h, slope -p is order p.
    let (w0, e0) = first.expect("a curve");
    let w1 = walls.iter().copied().fold(w0, f64::max);
    if w1 > w0 {
        for p in [1.0, 2.0] {
            curves.push(
                viz::Curve::new(
                    format!("slope -{p} (order {p} if wall time ~ 1/h)"),
                    vec![(w0, e0), (w1, e0 * (w0 / w1).powf(p))],
                )
                .styled(viz::LineStyle::Dashed),
            );
        }
    }
    let png = dir.join("convergence.png");
    let plot = viz::Plot::new(
        format!(
            "{}: relative error against wall time, h = {}",
            r.case, r.parameter
        ),
        viz::Axis::new("wall time", "s"),
        viz::Axis::new("relative error", "-"),
        curves,
    );
    viz::plot_loglog(&plot, &png)?;
    println!("plot: {}", png.display());
    if !at_round_off.is_empty() {
        println!(
            "not plotted (error at round-off at every level): {}",
            at_round_off.join(", ")
        );
    }
    Ok(())
}

fn replay(args: ReplayArgs) -> ExitCode {
    let rec = match hfdem_record::read(&args.file) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if rec.frames.is_empty() {
        if let Some(why) = &rec.truncated_by {
            eprintln!(
                "error: {}: not a readable MCAP recording: {why}",
                args.file.display()
            );
            return ExitCode::from(2);
        }
    }
    let sel = match (args.frame, args.time) {
        (Some(k), _) => viz::FrameSelect::Index(k),
        (None, Some(t)) => viz::FrameSelect::Time(t),
        (None, None) => viz::FrameSelect::Last,
    };
    let k = match viz::select_frame(&rec, sel) {
        Ok(k) => k,
        Err(e) => {
            eprintln!("error: {}: {e}", args.file.display());
            return ExitCode::from(2);
        }
    };
    let png = args
        .png
        .unwrap_or_else(|| args.file.with_extension(format!("frame-{k}.png")));
    let frame = &rec.frames[k];
    let case = rec
        .scenario
        .as_ref()
        .and_then(|s| s["case"].as_str())
        .unwrap_or("recorded run");
    let opts = viz::FrameOptions {
        size: args.size,
        title: Some(format!(
            "{case}, frame {k}: {}",
            viz::default_title(frame, &args.field)
        )),
        view: None,
    };
    match viz::replay(&rec, viz::FrameSelect::Index(k), &args.field, &png, &opts) {
        Ok((_, info)) => {
            println!(
                "frame {k} of {} (run {}, step {}, t = {:.6e} s on the recording's axis): {} in [{}, {}] {}",
                rec.frames.len(),
                frame.run,
                frame.step,
                rec.frame_times_ns[k] as f64 * 1e-9,
                info.field,
                viz::format_number(info.min),
                viz::format_number(info.max),
                info.unit
            );
            println!("png: {}", png.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn inspect(file: &Path) -> ExitCode {
    let rec = match hfdem_record::read(file) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    println!(
        "{}: {}",
        file.display(),
        if rec.complete {
            "complete"
        } else {
            "cut short (no footer); read up to the last complete chunk"
        }
    );
    if let Some(why) = &rec.truncated_by {
        println!("  reading stopped at: {why}");
    }
    let (mut t0, mut t1) = (u64::MAX, 0u64);
    println!(
        "{:<12} {:<22} {:>8} {:>14} {:>14}",
        "topic", "schema", "messages", "first_s", "last_s"
    );
    for (topic, t) in &rec.topics {
        t0 = t0.min(t.first_ns);
        t1 = t1.max(t.last_ns);
        println!(
            "{:<12} {:<22} {:>8} {:>14.6e} {:>14.6e}",
            topic,
            t.schema,
            t.count,
            t.first_ns as f64 * 1e-9,
            t.last_ns as f64 * 1e-9
        );
    }
    if t0 <= t1 {
        println!(
            "time span: {:.6e} s to {:.6e} s (simulated)",
            t0 as f64 * 1e-9,
            t1 as f64 * 1e-9
        );
    }
    if let Some(f) = rec.frames.last() {
        println!(
            "frames: {} ({} particles in the last, run {}, step {})",
            rec.frames.len(),
            f.x_m.len(),
            f.run,
            f.step
        );
        println!("fields: {}", viz::field_names(f).join(", "));
    }
    match &rec.scenario {
        Some(s) => {
            println!(
                "case: {}  (from {})",
                s["case"].as_str().unwrap_or("?"),
                s["file"].as_str().unwrap_or("?")
            );
            println!(
                "scenario:\n{}",
                serde_json::to_string_pretty(&s["scenario"]).unwrap_or_default()
            );
        }
        None => println!("no /scenario message"),
    }
    if let Some(s) = &rec.summary {
        println!("summary: {}", serde_json::to_string(s).unwrap_or_default());
    }
    ExitCode::SUCCESS
}

fn print_summary(s: &RunSummary) {
    println!(
        "case {}: {} steps, {:.4e} s simulated, {} particles, {} threads, dt {:.4e} s ({}), wall {:.3} s",
        s.case, s.steps, s.sim_time_s, s.particles, s.threads, s.dt_s, s.dt_bound, s.wall_s
    );
    print!("{}", s.table());
    println!(
        "fingerprint {}  result {}",
        s.fingerprint,
        s.verdict().label()
    );
}

fn write_summary(dir: &Path, s: &RunSummary) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let json = serde_json::to_string_pretty(s).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), json + "\n")
}

/// A progress bar on stderr, shown only on a terminal and only once a run has taken 2 s.
/// The run's progress on stderr: a bar on a terminal; otherwise (a log file, a batch job) a
/// line at a further 10 % at most every 10 s, and at least every 5 minutes.
struct Progress {
    start: std::time::Instant,
    bar: Option<indicatif::ProgressBar>,
    enabled: bool,
    name: String,
    /// Off a terminal: the tenths reported so far and when the last line was written.
    tenths: i64,
    last_line: std::time::Instant,
}

impl Progress {
    fn new(name: &str) -> Self {
        Self {
            start: std::time::Instant::now(),
            bar: None,
            enabled: std::io::stderr().is_terminal(),
            name: name.to_string(),
            tenths: 0,
            last_line: std::time::Instant::now(),
        }
    }

    fn update(&mut self, fraction: f64) {
        if !self.enabled {
            let tenths = (fraction.clamp(0.0, 1.0) * 10.0).floor() as i64;
            let elapsed = self.start.elapsed().as_secs_f64();
            let quiet = self.last_line.elapsed().as_secs_f64();
            if (tenths > self.tenths && quiet > 10.0) || quiet > 300.0 {
                eprintln!(
                    "{}: {:.0} % after {:.0} s",
                    self.name,
                    100.0 * fraction.clamp(0.0, 1.0),
                    elapsed
                );
                self.tenths = tenths;
                self.last_line = std::time::Instant::now();
            }
            return;
        }
        if self.bar.is_none() && self.start.elapsed().as_secs_f64() > 2.0 {
            let bar = indicatif::ProgressBar::new(1000);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:40}] {percent:>3}% {elapsed} (eta {eta})",
                )
                .unwrap()
                .progress_chars("=> "),
            );
            bar.set_prefix(self.name.clone());
            self.bar = Some(bar);
        }
        if let Some(b) = &self.bar {
            b.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
