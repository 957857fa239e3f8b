//! `hydrofrac-viscosity` and `hydrofrac-loading-rate`: sweeps of `hydrofrac`, their points run
//! in parallel (each point is a whole injection; results do not depend on the thread count).
//!
//! Loading rate: the borehole pressure ramps at `dP/dt = E eps_dot` (Hooke's law for the radial
//! stress at the wall, the study's ch. 3.3). The initiation pressure (first crack) is compared
//! with the quasi-static Kirsch value `3 sigma_min - sigma_max + T` and with the dynamic
//! strength of Kipp, Grady & Chen (1980), `sigma_f = [9 pi E K_Ic^2 eps_dot / (16 N^2 c)]^(1/3)`,
//! `c = sqrt(E / rho)`, `N = 1.12` (N is not yet checked against the paper, `docs/physics.md#hydraulic-cases`; it enters as N^(-2/3) only).

use super::hydrofrac::Hydrofrac;
use super::hydrofrac::{analyse, FractureFigures};
use super::TensionSource;
use super::{inject, tensile_strength};
use crate::cases::CaseContext;
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, MapFigure};
use rayon::prelude::*;
use std::hash::Hasher;

/// One point of a sweep.
pub(super) struct Point {
    pub(super) figures: FractureFigures,
    pub(super) steps: u64,
    pub(super) sim_time_s: f64,
    pub(super) particles: usize,
    pub(super) fingerprint: String,
    pub(super) stop: String,
    /// Mass-balance error over the injected volume.
    pub(super) mass_error: f64,
    pub(super) implicit_steps: u64,
    pub(super) dt_s: f64,
    pub(super) dt_bound: String,
    /// The cracks and wet domains at the point's end (`super::fracture_map`), named by
    /// [`push_crack_maps`].
    pub(super) crack_map: MapFigure,
    /// Wall time of the point's run (genesis and tension excluded: they are made before), s.
    pub(super) wall_s: f64,
}

/// Runs `cases` (a prepared `Hydrofrac` each) in parallel; the specimen files exist already.
/// Every point runs to its end: a point that goes unstable or is refused is returned as its
/// error (naming the point), the others as their results, so a long sweep keeps what it made.
/// A Ctrl-C is returned as the whole sweep's error.
pub(super) fn run_points(
    sc: &Scenario,
    cases: &[(Hydrofrac, Option<usize>)],
    ctx: &mut CaseContext,
) -> Result<Vec<Result<Point, ScenarioError>>, ScenarioError> {
    let base_dir = ctx.base_dir.clone();
    let interrupt = ctx.interrupt.clone();
    let n = cases.len();
    // the points report their progress through a channel; the calling thread passes the mean
    // over the points to the runner's progress (it cannot be shared with the workers)
    let (tx, rx) = std::sync::mpsc::channel::<(usize, f64)>();
    let mut results: Option<Vec<Result<Point, ScenarioError>>> = None;
    rayon::in_place_scope(|scope| {
        let out = &mut results;
        scope.spawn(move |_| {
            let runs = cases
                .par_iter()
                .enumerate()
                .map_with(tx, |tx, (k, (h, stop))| {
                    let mut report = |f: f64| {
                        let _ = tx.send((k, f));
                    };
                    let run = run_point(sc, h, *stop, k, n, &base_dir, &interrupt, &mut report);
                    let _ = tx.send((k, 1.0));
                    run
                })
                .collect();
            *out = Some(runs);
        });
        let mut done = vec![0.0f64; n];
        loop {
            match rx.try_recv() {
                Ok((k, f)) => {
                    done[k] = done[k].max(f.clamp(0.0, 1.0));
                    ctx.progress(done.iter().sum::<f64>() / n as f64);
                }
                Err(std::sync::mpsc::TryRecvError::Disconnected) => break,
                Err(std::sync::mpsc::TryRecvError::Empty) => {
                    // on a pool's worker thread, help with the points (a 1-thread pool has no
                    // other); off the pool, wait a little
                    if !matches!(rayon::yield_now(), Some(rayon::Yield::Executed)) {
                        std::thread::sleep(std::time::Duration::from_millis(20));
                    }
                }
            }
        }
    });
    let results = results.unwrap_or_default();
    if let Some(e) = results.iter().find_map(|r| {
        r.as_ref()
            .err()
            .filter(|e| matches!(e, ScenarioError::Interrupted(_)))
    }) {
        return Err(ScenarioError::Interrupted(e.to_string()));
    }
    Ok(results)
}

/// Runs point `k` of `n` (`h`, stopped after `stop` cracks of the borehole fracture if given),
/// reporting its progress to `report`.
#[allow(clippy::too_many_arguments)]
fn run_point(
    sc: &Scenario,
    h: &Hydrofrac,
    stop: Option<usize>,
    k: usize,
    n: usize,
    base_dir: &std::path::Path,
    interrupt: &std::sync::Arc<std::sync::atomic::AtomicBool>,
    report: &mut dyn FnMut(f64),
) -> Result<Point, ScenarioError> {
    let mut c = CaseContext::new(report);
    c.base_dir = base_dir.to_path_buf();
    c.interrupt = interrupt.clone();
    let started = std::time::Instant::now();
    // a failed point names itself: which of the sweep's runs, with what fluid and loading
    let which = || {
        format!(
            "point {} of {n} (viscosity {:e} Pa s, w0 {:e} m, injection {:?})",
            k + 1,
            h.fluid.viscosity_pa_s,
            h.fluid.initial_aperture_m,
            h.injection
        )
    };
    let inj = inject(sc, h, stop, &mut c).map_err(|e| match e {
        ScenarioError::Unstable(m) => ScenarioError::Unstable(format!("{}: {m}", which())),
        ScenarioError::Setup(m) => ScenarioError::Setup(format!("{}: {m}", which())),
        other => other,
    })?;
    let wall_s = started.elapsed().as_secs_f64();
    let [_, i, m] = inj.readout.steps_by_update;
    Ok(Point {
        figures: analyse(&inj),
        steps: inj.state.clock.step,
        sim_time_s: inj.state.clock.time_s,
        particles: inj.state.particles.len(),
        fingerprint: super::final_fingerprint(&inj),
        stop: inj.stop_reason.clone(),
        mass_error: inj.readout.mass_balance_error_over_injected(),
        implicit_steps: i + m,
        dt_s: inj.state.clock.dt_s,
        dt_bound: inj.state.clock.dt_bound.clone(),
        crack_map: super::fracture_map("crack-map", &inj),
        wall_s,
    })
}

/// The points of `runs` that completed, or the first point's error when one did not (for a
/// sweep whose figures need every point).
pub(super) fn all_points(
    runs: Vec<Result<Point, ScenarioError>>,
) -> Result<Vec<Point>, ScenarioError> {
    runs.into_iter().collect()
}

/// Makes the specimen files (serially, before the parallel points) and measures T once.
pub(super) fn prepare(
    sc: &Scenario,
    base: &Hydrofrac,
    ctx: &mut CaseContext,
) -> Result<(Hydrofrac, f64), ScenarioError> {
    let mut b = base.clone();
    b.rock = crate::cases::lab::resolve_rock(&base.rock, &base.rock_file, ctx)?;
    b.rock_file = None;
    let t = tensile_strength(sc, &b.rock, &b.tension, ctx)?;
    b.tension = TensionSource::Given {
        tensile_strength_pa: t,
    };
    let seed = b.specimen.seeds[0];
    let g = crate::cases::lab::genesis_for(&b.specimen, seed);
    let path = crate::cases::lab::specimen_path(ctx, &b.specimen, seed, None);
    hfdem_specimen::load_or_generate(&path, &g, |_, _| {})
        .map_err(|e| ScenarioError::Setup(e.to_string()))?;
    Ok((b, t))
}

/// The sweep's totals and fingerprint over the points that completed.
pub(super) fn outcome(points: &[&Point]) -> CaseOutcome {
    let mut h = fnv::FnvHasher::default();
    for p in points {
        h.write(p.fingerprint.as_bytes());
    }
    CaseOutcome {
        steps: points.iter().map(|p| p.steps).sum(),
        sim_time_s: points.iter().map(|p| p.sim_time_s).sum(),
        particles: points.iter().map(|p| p.particles).max().unwrap_or(0),
        fingerprint: format!("{:016x}", h.finish()),
        dt_s: points.last().map_or(0.0, |p| p.dt_s),
        dt_bound: points
            .last()
            .map(|p| p.dt_bound.clone())
            .unwrap_or_default(),
        ..Default::default()
    }
}

/// Moves each completed point's crack map into `out` as `crack-map-<label>.png`, its title led
/// by the label's text (`k`: the point's index in the sweep): the crack-pattern picture per point
/// of the study's figures.
pub(super) fn push_crack_maps<'a>(
    out: &mut CaseOutcome,
    points: impl IntoIterator<Item = (usize, &'a mut Point)>,
    label: impl Fn(usize) -> (String, String),
) {
    for (k, p) in points {
        let (stem, text) = label(k);
        let mut map = std::mem::take(&mut p.crack_map);
        map.name = format!("crack-map-{stem}");
        map.title = format!("{text}: {}", map.title);
        out.maps.push(map);
    }
}

/// The points of a sweep run without the recorder (in parallel), so a recording of a sweep holds
/// only the direct tension test of `base.tension`, if any. Without one, a `record_every_steps`
/// that differs from its default changes nothing and is refused.
pub(super) fn unrecorded_points(sc: &Scenario, base: &Hydrofrac, kind: &str, c: &mut Check) {
    let block = TopLevel::RecordEverySteps;
    if matches!(base.tension, TensionSource::Given { .. }) && block.is_set(sc) {
        c.unused(
            block.path(),
            format!(
                "{}: the {kind} case does not use the top-level {} (its points are not recorded, and setup.base.tension is Given, so no tension test is either); remove it",
                block.path(),
                block.label()
            ),
        );
    }
}
