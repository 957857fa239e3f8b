//! `cargo xtask bench`: the dense dry packing and bonded specimen benchmarks of `docs/benchmarks.md#1-workloads`.
//!
//! The parent settles the 10^4 bed once ([`DenseBed::settled`]) and keeps it as a snapshot in
//! `target/bench/`; every row (size x thread count) then runs in a fresh child process (this same
//! executable, `bench --child N T`) so that each row gets its own peak resident memory. A child
//! tiles the snapshot to N particles, settles the seams briefly ([`SettleOptions::after_tiling`],
//! on all cores), then times a fixed number of pipeline steps (gravity, linear contact with
//! neighbour upkeep, leapfrog) inside a rayon pool of T threads. Only the timed steps count in
//! the particle-steps per second; memory is `(VmHWM - VmRSS before building) / N`, both read from
//! `/proc/self/status`, so it covers building, settling and the timed run.
//!
//! The bonded rows (`--workloads bonded`, default size 10^5) time the bonded specimen of
//! [`hfdem_bench::specimen`] instead. The parent makes (or reuses) the genesis tile of about
//! 4,000 disks, `target/bench/bonded_tile.json` (a few minutes, once); a child mirrors it into
//! the specimen of about N disks, bonds it, puts it under servo confinement, runs a few warm-up
//! steps, then times the same fixed number of steps of its pipeline (linear contact, parallel
//! bonds, leapfrog, load frame) in a pool of T threads, and reports the bonds per particle and
//! the bonds broken (none should: the specimen only vibrates elastically). The rate counts the
//! disks actually in the specimen (the tiles give about N, not exactly N).
//!
//! Results go to `target/bench/summary.json` (rows plus the checks against the targets) and to a
//! table on stdout.

use anyhow::{bail, ensure, Context, Result};
use hfdem_bench::dry::{BedSnapshot, DenseBed, DenseBedConfig, SettleOptions};
use hfdem_bench::specimen::{BondedSpecimen, BondedSpecimenConfig};
use hfdem_core::fingerprint;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// Options of `cargo xtask bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Workloads to time: `dry` (the dense dry packing) and `bonded` (the bonded specimen).
    #[arg(long, value_delimiter = ',', default_value = "dry,bonded")]
    pub workloads: Vec<Workload>,
    /// Particle counts of the dry rows, multiples of 10^4 (one settled bed, tiled), e.g.
    /// 1e4,1e5,1e6. Default 1e4,1e5,1e6 (1e4,1e5 with --quick).
    #[arg(long, value_delimiter = ',', value_parser = parse_count)]
    pub sizes: Option<Vec<usize>>,
    /// Particle counts of the bonded rows (about N disks: whole genesis tiles of about 4,000).
    #[arg(long, value_delimiter = ',', value_parser = parse_count, default_value = "1e5")]
    pub bonded_sizes: Vec<usize>,
    /// Timed steps per row (default: dry 2e8 / N, bonded 1e8 / N, within [200, 5000]; a
    /// quarter of that with --quick).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Thread counts to time each size with.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// A short run: smaller default sizes and steps, one run per row.
    #[arg(long)]
    pub quick: bool,
    /// Runs of each row (each in a fresh process); the row reported is the median by
    /// particle-steps/s (default 3, as the peers' figures in docs/benchmarks.md#8-published-figures; 1 with --quick).
    #[arg(long)]
    pub repeats: Option<usize>,
    /// Reuse the settled 10^4 bed of an earlier run (target/bench/dense_bed_1e4.bin) when its
    /// parameters match, instead of settling it again (about 6 x 10^4 steps).
    #[arg(long)]
    pub reuse_bed: bool,
    /// Summary file.
    #[arg(long, default_value = "target/bench/summary.json")]
    pub out: PathBuf,
    /// Measure the cost of recording instead: run gravity-packing with and without `--record`
    /// at its default interval and report the overhead (writes target/bench/recording.json).
    #[arg(long)]
    pub recording: bool,
    /// Time the `hydrofrac` case instead: particle-steps/s of its injection, the fluid stage's
    /// time against the mechanics and domain updates/s, on each of --threads (writes
    /// target/bench/hydrofrac.json).
    #[arg(long)]
    pub hydrofrac: bool,
    /// With --hydrofrac: the case to time, `hydrofrac` or `hydrofrac-study` (the study's
    /// 30 x 60 cm block; writes target/bench/<case>.json).
    #[arg(long, default_value = "hydrofrac", value_parser = ["hydrofrac", "hydrofrac-study"])]
    pub hydrofrac_case: String,
    /// With --hydrofrac: `--set KEY=VALUE` overrides passed to each timed run, as for
    /// `cargo xtask run` (e.g. the fine assembly of the study's block, listed in
    /// scenarios/hydrofrac-study.ron). Refused without --hydrofrac.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Time the heat conduction stage instead: on the bonded specimen (about the first of
    /// --bonded-sizes disks) with and without conduction, every step and every 10 steps, on
    /// each of --threads, and thermal only on the study's 1 x 1 m block (writes
    /// target/bench/thermal.json).
    #[arg(long)]
    pub thermal: bool,
    /// With --recording: override the case's settling time in s (default: the full case).
    #[arg(long)]
    pub recording_settle_s: Option<f64>,
    /// Internal: run one row (N particles, T threads) in this process and print it as JSON.
    #[arg(long, hide = true, num_args = 2, value_names = ["N", "T"])]
    pub child: Option<Vec<usize>>,
    /// Internal: the settled-bed snapshot a child tiles.
    #[arg(long, hide = true)]
    pub bed: Option<PathBuf>,
    /// Internal: the workload of a child's row.
    #[arg(long, hide = true, default_value = "dry")]
    pub child_workload: Workload,
}

/// A benchmark workload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Workload {
    /// The dense dry packing (`hfdem_bench::dry`).
    #[default]
    Dry,
    /// The bonded specimen (`hfdem_bench::specimen`).
    Bonded,
}

impl Workload {
    fn name(self) -> &'static str {
        match self {
            Workload::Dry => "dry",
            Workload::Bonded => "bonded",
        }
    }
}

/// One measured row.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The workload (`dry` for summaries written before the bonded rows existed).
    #[serde(default)]
    pub workload: Workload,
    /// Particles.
    pub n: usize,
    /// The count asked for when it differs from `n` (bonded rows: whole tiles give about N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub requested_n: Option<usize>,
    /// Threads of the timed part.
    pub threads: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps, s.
    pub wall_s: f64,
    /// `n * steps / wall_s`.
    pub particle_steps_per_s: f64,
    /// Nanoseconds per particle-step (`1e9 / particle_steps_per_s`).
    pub ns_per_particle_step: f64,
    /// Peak resident memory of the child process (VmHWM), bytes.
    pub peak_rss_bytes: u64,
    /// Resident memory of the child before building the bed (VmRSS), bytes.
    pub baseline_rss_bytes: u64,
    /// `(peak_rss_bytes - baseline_rss_bytes) / n`.
    pub bytes_per_particle: f64,
    /// Coordination number after the timed steps (particle-particle contacts only).
    pub coordination: f64,
    /// Neighbour-list rebuilds during the timed steps.
    pub rebuilds: u64,
    /// Candidate pairs in the neighbour list per particle.
    pub pairs_per_particle: f64,
    /// Steps of the settling run after tiling (dry), of the warm-up (bonded).
    pub settle_steps: u64,
    /// Intact bonds per particle when the timing started (0 for the dry rows).
    #[serde(default)]
    pub bonds_per_particle: f64,
    /// Bonds broken during the timed steps (0 for the dry rows).
    #[serde(default)]
    pub bonds_broken: u64,
    /// Dry rows: kinetic energy over `N m g d` when the timing started. Bonded rows: kinetic
    /// energy when the timing started over that of the initial velocities.
    pub ke_ratio_at_start: f64,
    /// Fingerprint of the final state (equal across thread counts when results are bit-identical).
    pub fingerprint: String,
    /// Particle-steps/s of every run of this row, in run order (the row is their median).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub repeat_rates: Vec<f64>,
    /// Bonded rows: each stage's share of the timed steps' wall time (the rest of the step,
    /// outside the stages, is not counted).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stage_shares: Vec<(String, f64)>,
}

/// A target and whether it is met.
#[derive(Debug, Clone, Serialize)]
struct Check {
    name: String,
    value: f64,
    target: String,
    pass: bool,
}

#[derive(Debug, Serialize)]
struct Summary<'a> {
    workload: &'static str,
    bonded_workload: &'static str,
    memory: &'static str,
    cpus: usize,
    /// The CPU's model name (from /proc/cpuinfo where there is one).
    cpu_model: String,
    /// The form of the pair kernels in this process (`hfdem_particles::pair_kernel`; the key
    /// keeps its old name so that summaries stay comparable).
    pair_kernel_isa: &'static str,
    rows: &'a [Row],
    checks: Vec<Check>,
}

const BED_FILE: &str = "dense_bed_1e4.bin";
pub(crate) const TILE_FILE: &str = "bonded_tile.json";

/// Makes the genesis tile of the bonded rows, unless a matching file exists.
pub(crate) fn prepare_tile(path: &Path) -> Result<()> {
    let c = BondedSpecimenConfig::default();
    if path.exists() {
        // the tile is a cache: one made by another genesis (older version, other parameters)
        // is made again
        let checked = hfdem_specimen::SpecimenFile::read(path)
            .and_then(|file| file.check_genesis(path, &c.tile));
        match checked {
            Ok(()) => {
                eprintln!("bench: reusing the bonded tile {}", path.display());
                return Ok(());
            }
            Err(e) => eprintln!("bench: not reusing the tile ({e})"),
        }
        std::fs::remove_file(path).with_context(|| format!("removing {}", path.display()))?;
    }
    eprintln!(
        "bench: genesis of the bonded tile (about {:.0} disks, a few minutes, once) ...",
        c.expected_tile_count()
    );
    let t = Instant::now();
    let mut last = -1.0;
    let (packing, _) = hfdem_specimen::load_or_generate(path, &c.tile, |phase, f| {
        if f - last >= 0.25 || f < last {
            eprintln!("bench:   {phase:?} {:.0} %", 100.0 * f);
            last = f;
        }
    })?;
    eprintln!(
        "bench:   {} disks, {} steps, porosity {:.3}, {:.0} s -> {}",
        packing.disks.len(),
        packing.steps,
        packing.porosity,
        t.elapsed().as_secs_f64(),
        path.display()
    );
    Ok(())
}

/// The CPU's model name, family and model (x86 /proc/cpuinfo fields), or "unknown".
pub(crate) fn cpu_model() -> String {
    let Ok(text) = std::fs::read_to_string("/proc/cpuinfo") else {
        return "unknown".into();
    };
    let field = |name: &str| {
        text.lines()
            .find(|l| l.split(':').next().is_some_and(|k| k.trim() == name))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    };
    match (field("model name"), field("cpu family"), field("model")) {
        (Some(name), Some(f), Some(m)) => format!("{name} (family {f}, model {m})"),
        (Some(name), _, _) => name,
        _ => "unknown".into(),
    }
}

fn parse_count(s: &str) -> Result<usize, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number (use e.g. 1e5 or 100000)"))?;
    if !(v >= 1.0 && v.fract() == 0.0 && v <= 1e9) {
        return Err(format!("`{s}` is not a particle count in [1, 1e9]"));
    }
    Ok(v as usize)
}

fn default_steps(workload: Workload, n: usize, quick: bool) -> u64 {
    let budget = match workload {
        Workload::Dry => 2e8,
        Workload::Bonded => 1e8,
    };
    let s = (budget / n as f64).clamp(200.0, 5000.0) as u64;
    if quick {
        (s / 4).max(50)
    } else {
        s
    }
}

/// Workspace root (the xtask crate sits one level below it).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// A `kB` field of `/proc/self/status`, in bytes.
fn proc_status_bytes(field: &str) -> Result<u64> {
    let text = std::fs::read_to_string("/proc/self/status").context("reading /proc/self/status")?;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix(field).and_then(|r| r.strip_prefix(':')) {
            let kb: u64 = rest
                .trim()
                .trim_end_matches("kB")
                .trim()
                .parse()
                .with_context(|| format!("parsing `{line}`"))?;
            return Ok(kb * 1024);
        }
    }
    bail!("no {field} in /proc/self/status (peak memory needs Linux)")
}

/// Runs the benchmark (parent) or one row (child).
pub fn run(args: BenchArgs) -> Result<()> {
    if args.recording {
        return recording_overhead(&args);
    }
    if args.thermal {
        return crate::bench_thermal::run(
            args.bonded_sizes[0],
            &args.threads,
            args.steps,
            args.quick,
            &workspace_root(),
        );
    }
    if args.hydrofrac {
        return crate::bench_hydro::run(
            &args.threads,
            &args.hydrofrac_case,
            &args.sets,
            &workspace_root(),
        );
    }
    if let Some(c) = &args.child {
        let steps = args.steps.context("--child needs --steps")?;
        let row = match args.child_workload {
            Workload::Dry => {
                let bed = args.bed.as_deref().context("--child needs --bed")?;
                run_child(c[0], c[1], steps, bed)?
            }
            Workload::Bonded => {
                let tile = args.bed.as_deref().context("--child needs --bed")?;
                run_bonded_child(c[0], c[1], steps, tile)?
            }
        };
        println!("{}", serde_json::to_string(&row)?);
        return Ok(());
    }
    ensure!(
        !args.workloads.is_empty(),
        "--workloads needs at least one of dry, bonded"
    );
    let dry = args.workloads.contains(&Workload::Dry);
    let bonded = args.workloads.contains(&Workload::Bonded);
    let sizes = args.sizes.clone().unwrap_or_else(|| {
        if args.quick {
            vec![10_000, 100_000]
        } else {
            vec![10_000, 100_000, 1_000_000]
        }
    });
    ensure!(
        !args.threads.is_empty(),
        "--threads needs at least one count"
    );
    ensure!(
        args.threads.iter().all(|&t| t >= 1),
        "--threads counts must be >= 1"
    );
    let config = DenseBedConfig::default();
    let per_bed = config.particles_per_bed();
    if dry {
        for &n in &sizes {
            ensure!(
                n % per_bed == 0,
                "size {n} is not a multiple of {per_bed} (the bed is tiled from {per_bed}-particle copies)"
            );
        }
    }
    if bonded {
        for &n in &args.bonded_sizes {
            BondedSpecimenConfig::for_count(n)
                .map_err(|e| anyhow::anyhow!("--bonded-sizes: {e}"))?;
        }
    }
    let root = workspace_root();
    let dir = root.join("target").join("bench");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let bed_path = dir.join(BED_FILE);
    if dry {
        prepare_bed(&bed_path, config, args.reuse_bed)?;
    }
    let tile_path = dir.join(TILE_FILE);
    if bonded {
        prepare_tile(&tile_path)?;
    }

    let exe = std::env::current_exe().context("locating the xtask executable")?;
    let mut plan: Vec<(Workload, usize)> = Vec::new();
    if dry {
        plan.extend(sizes.iter().map(|&n| (Workload::Dry, n)));
    }
    if bonded {
        plan.extend(args.bonded_sizes.iter().map(|&n| (Workload::Bonded, n)));
    }
    let repeats = args.repeats.unwrap_or(if args.quick { 1 } else { 3 });
    ensure!(repeats >= 1, "--repeats must be >= 1");
    let mut rows = Vec::new();
    for &(w, n) in &plan {
        for &t in &args.threads {
            let steps = args
                .steps
                .unwrap_or_else(|| default_steps(w, n, args.quick));
            eprintln!(
                "bench: {} N = {n}, {t} thread(s), {steps} steps ...",
                w.name()
            );
            let mut runs: Vec<Row> = Vec::with_capacity(repeats);
            for _ in 0..repeats {
                let out = Command::new(&exe)
                    .args(["bench", "--child", &n.to_string(), &t.to_string()])
                    .args(["--steps", &steps.to_string()])
                    .args(["--child-workload", w.name()])
                    .arg("--bed")
                    .arg(if w == Workload::Bonded {
                        &tile_path
                    } else {
                        &bed_path
                    })
                    .stdin(Stdio::null())
                    .stderr(Stdio::inherit())
                    .output()
                    .with_context(|| format!("starting the child process {}", exe.display()))?;
                ensure!(
                    out.status.success(),
                    "the {} row N = {n}, {t} thread(s) failed ({})",
                    w.name(),
                    out.status
                );
                let text = String::from_utf8_lossy(&out.stdout);
                let line = text
                    .lines()
                    .rev()
                    .find(|l| l.starts_with('{'))
                    .context("the child printed no result")?;
                let row: Row = serde_json::from_str(line).context("parsing the child's result")?;
                eprintln!(
                    "bench:   {:.3e} particle-steps/s, {:.0} B/particle",
                    row.particle_steps_per_s, row.bytes_per_particle
                );
                runs.push(row);
            }
            let rates: Vec<f64> = runs.iter().map(|r| r.particle_steps_per_s).collect();
            ensure!(
                runs.iter().all(|r| r.fingerprint == runs[0].fingerprint),
                "the {} row N = {n}, {t} thread(s) gave different final states in repeated runs",
                w.name()
            );
            runs.sort_by(|a, b| a.particle_steps_per_s.total_cmp(&b.particle_steps_per_s));
            let mut row = runs.swap_remove(runs.len() / 2);
            row.repeat_rates = rates;
            rows.push(row);
        }
    }
    let checks = checks(&rows);
    let cpu = cpu_model();
    let isa = hfdem_particles::pair_kernel().name();
    println!(
        "machine: {cpu}, {} cpu(s), pair kernels {isa} (figures depend on the CPU: compare rows from one machine)",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    print_table(&rows, &checks);
    let summary = Summary {
        workload: "dry: dense dry packing (docs/benchmarks.md#2-dense-dry-packing): settled beds of 10^4-particle copies, fixed dt 6e-6 s, linear contact, gravity, four walls",
        bonded_workload: "bonded: bonded specimen (hfdem_bench::specimen, docs/benchmarks.md#3-bonded-specimen): mirrored copies of one genesis tile (R 0.8-1.33 mm uniform, porosity 0.16, 0.1 MPa), sorted into strips, every pair within 1e-3 R_min bonded (thesis granite bonds), linear contact, parallel bonds, leapfrog with local damping 0.7, servo walls at 0.1 MPa, automatic dt at 0.5 of the bound, elastic vibration (no breakage)",
        memory: "bytes_per_particle = (VmHWM - VmRSS before building) / n, each row in a fresh child process (baseline taken after the thread pools started); it covers reading the 1e4 snapshot, tiling, settling and the timed steps",
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        cpu_model: cpu,
        pair_kernel_isa: isa,
        rows: &rows,
        checks,
    };
    let out = if args.out.is_absolute() {
        args.out.clone()
    } else {
        root.join(&args.out)
    };
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)?;
    }
    std::fs::write(&out, serde_json::to_string_pretty(&summary)? + "\n")
        .with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}

/// Settles the 10^4 bed and writes its snapshot, unless a matching one is reused.
fn prepare_bed(path: &Path, config: DenseBedConfig, reuse: bool) -> Result<()> {
    if reuse {
        if let Ok(mut f) = std::fs::File::open(path) {
            match BedSnapshot::read(&mut std::io::BufReader::new(&mut f)) {
                Ok(s) if s.config == config && s.copies == 1 => {
                    eprintln!("bench: reusing the settled bed {}", path.display());
                    return Ok(());
                }
                _ => eprintln!("bench: {} does not match, settling again", path.display()),
            }
        }
    }
    eprintln!("bench: settling the 10^4 bed from the lattice ...");
    let t = Instant::now();
    let mut bed = DenseBed::lattice(config)?;
    let report = bed.settle(SettleOptions::from_lattice())?;
    eprintln!(
        "bench:   {} steps in {:.1} s, kinetic energy ratio {:.2e}{}, coordination {:.3}",
        report.steps,
        t.elapsed().as_secs_f64(),
        report.kinetic_energy_ratio,
        if report.settled {
            ""
        } else {
            " (step limit reached)"
        },
        bed.coordination()
    );
    let mut buf = Vec::new();
    bed.snapshot().write(&mut buf)?;
    std::fs::write(path, buf).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// One row in this (fresh) process.
fn run_child(n: usize, threads: usize, steps: u64, bed_path: &Path) -> Result<Row> {
    // Start both thread pools (their stacks are not the bed's memory) before the baseline.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    pool.broadcast(|_| ());
    rayon::broadcast(|_| ());
    let baseline = proc_status_bytes("VmRSS")?;
    let snap = {
        let mut f = std::io::BufReader::new(
            std::fs::File::open(bed_path)
                .with_context(|| format!("opening {}", bed_path.display()))?,
        );
        BedSnapshot::read(&mut f)?
    };
    let per_bed = snap.radius.len() * snap.copies;
    ensure!(
        n.is_multiple_of(per_bed),
        "{n} is not a multiple of the bed's {per_bed}"
    );
    let mut bed = DenseBed::tiled_from(snap, n / per_bed)?;
    // Settle on all cores (results do not depend on the thread count).
    let settle = bed.settle(SettleOptions::after_tiling())?;
    let ke_start = bed.kinetic_energy_ratio();
    let (wall_s, rebuilds) = pool.install(|| -> Result<(f64, u64)> {
        let r0 = bed.rebuilds();
        let t = Instant::now();
        bed.pipeline.run_steps(&mut bed.state, steps)?;
        let wall = t.elapsed().as_secs_f64();
        Ok((wall, bed.rebuilds() - r0))
    })?;
    let peak = proc_status_bytes("VmHWM")?;
    let rate = n as f64 * steps as f64 / wall_s;
    let row = Row {
        workload: Workload::Dry,
        n,
        requested_n: None,
        threads,
        steps,
        wall_s,
        particle_steps_per_s: rate,
        ns_per_particle_step: 1e9 / rate,
        peak_rss_bytes: peak,
        baseline_rss_bytes: baseline,
        bytes_per_particle: peak.saturating_sub(baseline) as f64 / n as f64,
        coordination: bed.coordination(),
        rebuilds,
        pairs_per_particle: bed.state.contacts.len() as f64 / n as f64,
        settle_steps: settle.steps,
        bonds_per_particle: 0.0,
        bonds_broken: 0,
        ke_ratio_at_start: ke_start,
        fingerprint: fingerprint(&bed.state.particles),
        repeat_rates: Vec::new(),
        stage_shares: Vec::new(),
    };
    std::io::stdout().flush()?;
    Ok(row)
}

/// Warm-up steps of a bonded row before the timing (the first builds the neighbour list).
const BONDED_WARM_UP_STEPS: u64 = 20;

/// One bonded row in this (fresh) process.
fn run_bonded_child(n: usize, threads: usize, steps: u64, tile: &Path) -> Result<Row> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    pool.broadcast(|_| ());
    rayon::broadcast(|_| ());
    let baseline = proc_status_bytes("VmRSS")?;
    let config = BondedSpecimenConfig::for_count(n).map_err(|e| anyhow::anyhow!(e))?;
    let mut b = BondedSpecimen::build(&config, tile, |_, _| {}).map_err(|e| anyhow::anyhow!(e))?;
    b.pipeline.run_steps(&mut b.state, BONDED_WARM_UP_STEPS)?;
    let ke0 = b.kinetic_energy_ratio();
    let bonds_per_particle = b.bonds_per_particle();
    let cracks0 = b.state.cracks.len();
    let (wall_s, rebuilds) = pool.install(|| -> Result<(f64, u64)> {
        let r0 = b.rebuilds();
        b.pipeline.reset_timings();
        let t = Instant::now();
        b.pipeline.run_steps(&mut b.state, steps)?;
        let wall = t.elapsed().as_secs_f64();
        Ok((wall, b.rebuilds() - r0))
    })?;
    let peak = proc_status_bytes("VmHWM")?;
    let actual = b.state.particles.len();
    let stage_shares = b
        .pipeline
        .stage_timings()
        .into_iter()
        .map(|(name, t)| (name, t / wall_s))
        .collect();
    let rate = actual as f64 * steps as f64 / wall_s;
    let row = Row {
        workload: Workload::Bonded,
        n: actual,
        requested_n: Some(n),
        threads,
        steps,
        wall_s,
        particle_steps_per_s: rate,
        ns_per_particle_step: 1e9 / rate,
        peak_rss_bytes: peak,
        baseline_rss_bytes: baseline,
        bytes_per_particle: peak.saturating_sub(baseline) as f64 / actual as f64,
        coordination: 2.0 * bonds_per_particle,
        rebuilds,
        pairs_per_particle: b.pairs_per_particle(),
        settle_steps: BONDED_WARM_UP_STEPS,
        bonds_per_particle,
        bonds_broken: (b.state.cracks.len() - cracks0) as u64,
        ke_ratio_at_start: ke0,
        fingerprint: fingerprint(&b.state.particles),
        repeat_rates: Vec::new(),
        stage_shares,
    };
    std::io::stdout().flush()?;
    Ok(row)
}

fn find(rows: &[Row], w: Workload, n: usize, t: usize) -> Option<&Row> {
    rows.iter()
        .find(|r| r.workload == w && r.requested_n.unwrap_or(r.n) == n && r.threads == t)
}

/// The targets of the performance issue, from the measured rows.
fn checks(rows: &[Row]) -> Vec<Check> {
    let mut out = Vec::new();
    // Dry: 2e7 particle-steps/s on one thread at 1e5; bonded: 1e7. Both: 1.7x on two threads.
    for (w, target) in [(Workload::Dry, 2e7), (Workload::Bonded, 1e7)] {
        let Some(r) = find(rows, w, 100_000, 1) else {
            continue;
        };
        out.push(Check {
            name: format!("{}: particle-steps/s, 1 thread, N = 1e5", w.name()),
            value: r.particle_steps_per_s,
            target: format!(">= {target:e}"),
            pass: r.particle_steps_per_s >= target,
        });
        if let Some(r2) = find(rows, w, 100_000, 2) {
            let s = r2.particle_steps_per_s / r.particle_steps_per_s;
            out.push(Check {
                name: format!("{}: speed-up 2 threads over 1, N = 1e5", w.name()),
                value: s,
                target: ">= 1.7".into(),
                pass: s >= 1.7,
            });
        }
    }
    if let Some(max) = rows
        .iter()
        .filter(|r| r.workload == Workload::Dry)
        .map(|r| r.bytes_per_particle)
        .max_by(f64::total_cmp)
    {
        out.push(Check {
            name: "dry: peak bytes per particle, worst row".into(),
            value: max,
            target: "<= 400".into(),
            pass: max <= 400.0,
        });
    }
    for t in [1, 2] {
        if let (Some(a), Some(b)) = (
            find(rows, Workload::Dry, 10_000, t),
            find(rows, Workload::Dry, 1_000_000, t),
        ) {
            let ratio = b.ns_per_particle_step / a.ns_per_particle_step;
            out.push(Check {
                name: format!("dry: cost per particle-step, N = 1e6 over 1e4, {t} thread(s)"),
                value: ratio,
                target: "<= 1.5".into(),
                pass: ratio <= 1.5,
            });
        }
    }
    let broken: u64 = rows
        .iter()
        .filter(|r| r.workload == Workload::Bonded)
        .map(|r| r.bonds_broken)
        .sum();
    if rows.iter().any(|r| r.workload == Workload::Bonded) {
        out.push(Check {
            name: "bonded: bonds broken while timed, all rows".into(),
            value: broken as f64,
            target: "0 (elastic)".into(),
            pass: broken == 0,
        });
    }
    let mut keys: Vec<(Workload, usize)> = rows.iter().map(|r| (r.workload, r.n)).collect();
    keys.dedup();
    for (w, n) in keys {
        let prints: Vec<&str> = rows
            .iter()
            .filter(|r| r.workload == w && r.n == n)
            .map(|r| r.fingerprint.as_str())
            .collect();
        if prints.len() > 1 {
            let same = prints.iter().all(|p| *p == prints[0]);
            out.push(Check {
                name: format!(
                    "{}: bit-identical final state across thread counts, N = {n}",
                    w.name()
                ),
                value: if same { 1.0 } else { 0.0 },
                target: "1 (identical)".into(),
                pass: same,
            });
        }
    }
    out
}

fn print_table(rows: &[Row], checks: &[Check]) {
    println!(
        "{:>7} {:>9} {:>7} {:>6} {:>8} {:>15} {:>9} {:>10} {:>8} {:>6} {:>8} {:>9}",
        "load",
        "N",
        "threads",
        "steps",
        "wall_s",
        "p-steps/s",
        "ns/p-step",
        "peak_MiB",
        "B/part",
        "coord",
        "rebuilds",
        "ke@start"
    );
    for r in rows {
        println!(
            "{:>7} {:>9} {:>7} {:>6} {:>8.3} {:>15.4e} {:>9.2} {:>10.1} {:>8.1} {:>6.3} {:>8} {:>9.1e}",
            r.workload.name(),
            r.n,
            r.threads,
            r.steps,
            r.wall_s,
            r.particle_steps_per_s,
            r.ns_per_particle_step,
            r.peak_rss_bytes as f64 / (1024.0 * 1024.0),
            r.bytes_per_particle,
            r.coordination,
            r.rebuilds,
            r.ke_ratio_at_start
        );
        if r.repeat_rates.len() > 1 {
            let runs: Vec<String> = r.repeat_rates.iter().map(|x| format!("{x:.3e}")).collect();
            println!("{:>17} runs: {}", "", runs.join(", "));
        }
        if !r.stage_shares.is_empty() {
            let shares: Vec<String> = r
                .stage_shares
                .iter()
                .map(|(n, f)| format!("{n} {:.0} %", 100.0 * f))
                .collect();
            println!("{:>17} stages: {}", "", shares.join(", "));
        }
    }
    println!("B/part = (peak RSS - RSS before building) / N, each row in a fresh process");
    println!("each row is the median of its runs (--repeats) by p-steps/s");
    println!("bonded rows: coord = 2 x intact bonds per disk; ke@start = KE after the warm-up / initial KE");
    for c in checks {
        println!(
            "[{}] {}: {:.4} (target {})",
            if c.pass { "ok" } else { "MISS" },
            c.name,
            c.value,
            c.target
        );
    }
}

/// Recording overhead on `gravity-packing`: the same run (same seed, same steps) without and
/// with an MCAP recording at the scenario's default interval, three interleaved repeats, the
/// fastest of each. Target: at most 10 %.
fn recording_overhead(args: &BenchArgs) -> Result<()> {
    let path = workspace_root()
        .join("scenarios")
        .join("gravity-packing.ron");
    let mut sets = vec![];
    if let Some(t) = args.recording_settle_s {
        sets.push(format!("setup.settle_time_s={t}"));
    }
    let loaded = hfdem_scenario::load(&path, &sets).map_err(|e| anyhow::anyhow!("{e}"))?;
    let dir = workspace_root().join("target").join("bench");
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("gravity-packing.mcap");
    // Interleaved repeats, best of each: the machine's load drifts more than the effect measured.
    let opts = hfdem_scenario::RunOptions {
        record: Some(file.clone()),
        ..Default::default()
    };
    let (mut plain, mut rec) = (
        None::<hfdem_scenario::RunSummary>,
        None::<hfdem_scenario::RunSummary>,
    );
    for _ in 0..3 {
        let p = hfdem_scenario::run(&loaded, &mut |_| {}).map_err(|e| anyhow::anyhow!("{e}"))?;
        let r = hfdem_scenario::run_with(&loaded, &opts, &mut |_| {})
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        ensure!(
            p.fingerprint == r.fingerprint,
            "recording changed the result bits"
        );
        if plain.as_ref().is_none_or(|b| p.wall_s < b.wall_s) {
            plain = Some(p);
        }
        if rec.as_ref().is_none_or(|b| r.wall_s < b.wall_s) {
            rec = Some(r);
        }
    }
    let (plain, rec) = (plain.unwrap(), rec.unwrap());
    let bytes = std::fs::metadata(&file)?.len();
    let frames = hfdem_record::read(&file)
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .frames
        .len();
    let overhead = rec.wall_s / plain.wall_s - 1.0;
    println!(
        "gravity-packing: {} steps, {} particles; without recording {:.2} s, with recording {:.2} s ({} frames every {} steps, {:.1} MB): overhead {:+.1} % (target <= 10 %: {})",
        plain.steps,
        plain.particles,
        plain.wall_s,
        rec.wall_s,
        frames,
        loaded.scenario.record_every_steps,
        bytes as f64 / 1e6,
        100.0 * overhead,
        if overhead <= 0.10 { "met" } else { "MISSED" }
    );
    let json = serde_json::json!({
        "case": "gravity-packing", "steps": plain.steps, "particles": plain.particles,
        "threads": plain.threads, "wall_s_plain": plain.wall_s, "wall_s_recorded": rec.wall_s,
        "frames": frames, "record_every_steps": loaded.scenario.record_every_steps,
        "file_bytes": bytes, "overhead": overhead, "target": 0.10, "met": overhead <= 0.10,
    });
    std::fs::write(
        dir.join("recording.json"),
        serde_json::to_string_pretty(&json)? + "\n",
    )?;
    std::fs::remove_file(&file).ok();
    Ok(())
}
