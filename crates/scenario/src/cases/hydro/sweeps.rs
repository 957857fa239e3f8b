//! `hydrofrac-viscosity` and `hydrofrac-loading-rate`: sweeps of `hydrofrac`, their points run
//! in parallel (each point is a whole injection; results do not depend on the thread count).
//!
//! Loading rate: the borehole pressure ramps at `dP/dt = E eps_dot` (Hooke's law for the radial
//! stress at the wall, the study's ch. 3.3). The initiation pressure (first crack) is compared
//! with the quasi-static Kirsch value `3 sigma_min - sigma_max + T` and with the dynamic
//! strength of Kipp, Grady & Chen (1980), `sigma_f = [9 pi E K_Ic^2 eps_dot / (16 N^2 c)]^(1/3)`,
//! `c = sqrt(E / rho)`, `N = 1.12` (N is not yet checked against the paper, `docs/physics.md#hydraulic-cases`; it enters as N^(-2/3) only).

use super::hydrofrac::{analyse, breakdown_references, FractureFigures};
use super::{inject, tensile_strength};
use crate::cases::CaseContext;
use crate::error::ScenarioError;
use crate::format::{Hydrofrac, HydrofracLoadingRate, HydrofracViscosity, Scenario, TensionSource};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric, OutputFile};
use hfdem_hydro::BoreholeLoading;
use rayon::prelude::*;
use std::hash::Hasher;

/// One point of a sweep.
struct Point {
    figures: FractureFigures,
    steps: u64,
    sim_time_s: f64,
    particles: usize,
    fingerprint: String,
    stop: String,
    mass_error: f64,
    implicit_steps: u64,
    dt_s: f64,
    dt_bound: String,
}

/// Runs `cases` (a prepared `Hydrofrac` each) in parallel; the specimen files exist already.
fn run_points(
    sc: &Scenario,
    cases: &[(Hydrofrac, Option<usize>)],
    ctx: &mut CaseContext,
) -> Result<Vec<Point>, ScenarioError> {
    let base_dir = ctx.base_dir.clone();
    let interrupt = ctx.interrupt.clone();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let n = cases.len();
    let results: Vec<Result<Point, ScenarioError>> = cases
        .par_iter()
        .map(|(h, stop)| {
            let mut quiet = |_: f64| {};
            let mut c = CaseContext::new(&mut quiet);
            c.base_dir = base_dir.clone();
            c.interrupt = interrupt.clone();
            let inj = inject(sc, h, *stop, &mut c)?;
            done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let [_, i, m] = inj.readout.steps_by_update;
            Ok(Point {
                figures: analyse(&inj),
                steps: inj.state.clock.step,
                sim_time_s: inj.state.clock.time_s,
                particles: inj.state.particles.len(),
                fingerprint: super::final_fingerprint(&inj),
                stop: inj.stop_reason.clone(),
                mass_error: inj.readout.mass_balance_error(),
                implicit_steps: i + m,
                dt_s: inj.state.clock.dt_s,
                dt_bound: inj.state.clock.dt_bound.clone(),
            })
        })
        .collect();
    ctx.progress(done.load(std::sync::atomic::Ordering::Relaxed) as f64 / n as f64);
    results.into_iter().collect()
}

/// Makes the specimen files (serially, before the parallel points) and measures T once.
fn prepare(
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

fn outcome(points: &[Point]) -> CaseOutcome {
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

/// Runs `hydrofrac-viscosity`.
pub fn run_viscosity(
    sc: &Scenario,
    s: &HydrofracViscosity,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let (base, t) = prepare(sc, &s.base, ctx)?;
    let mut cases = Vec::new();
    for &w0 in &s.apertures_m {
        for &mu in &s.viscosities_pa_s {
            let mut h = base.clone();
            h.fluid.viscosity_pa_s = mu;
            h.fluid.initial_aperture_m = w0;
            cases.push((h, None));
        }
    }
    let points = run_points(sc, &cases, ctx)?;
    let mut out = outcome(&points);
    let (hw, hf) = breakdown_references(&base, t);
    out.metrics.push(Metric::info(
        "T (direct tension, same rock)",
        "MPa",
        t / 1e6,
    ));
    out.metrics
        .push(Metric::info("Hubbert-Willis breakdown", "MPa", hw / 1e6));
    out.metrics
        .push(Metric::info("Haimson-Fairhurst breakdown", "MPa", hf / 1e6));
    let mut table = String::from(
        "viscosity_pa_s,w0_m,breakdown_pa,initiation_pa,tensile_cracks,shear_cracks,arms,pressure_drop,angle_to_sigma_max_deg,length_m,wetted_length_m,speed_m_s,implicit_steps,mass_balance_error,stopped\n",
    );
    let nmu = s.viscosities_pa_s.len();
    let mut figs = [
        Figure::new(
            "breakdown-vs-viscosity",
            "breakdown pressure against viscosity",
            ("viscosity", "Pa s"),
            ("breakdown pressure", "MPa"),
        )
        .log_x(),
        Figure::new(
            "cracks-vs-viscosity",
            "cracks at the end against viscosity",
            ("viscosity", "Pa s"),
            ("cracks", "-"),
        )
        .log_x(),
        Figure::new(
            "arms-vs-viscosity",
            "arms of the crack pattern against viscosity (2: one straight fracture)",
            ("viscosity", "Pa s"),
            ("arms", "-"),
        )
        .log_x(),
        Figure::new(
            "pressure-drop-vs-viscosity",
            "post-peak borehole pressure drop against viscosity",
            ("viscosity", "Pa s"),
            ("drop / peak", "-"),
        )
        .log_x(),
    ];
    for (a, &w0) in s.apertures_m.iter().enumerate() {
        let pts = &points[a * nmu..(a + 1) * nmu];
        let mut curves: [Vec<(f64, f64)>; 4] = Default::default();
        for (k, p) in pts.iter().enumerate() {
            let mu = s.viscosities_pa_s[k];
            let f = &p.figures;
            table += &format!(
                "{mu:e},{w0:e},{:e},{:e},{},{},{},{:e},{:e},{:e},{:e},{:e},{},{:e},{}\n",
                f.breakdown_pa,
                f.initiation_pa,
                f.tensile,
                f.shear,
                f.arms,
                f.pressure_drop,
                f.angle_to_sigma_max_deg,
                f.length_m,
                f.wetted_length_m,
                f.speed_m_s,
                p.implicit_steps,
                p.mass_error,
                crate::report::csv_field(&p.stop)
            );
            curves[0].push((mu, f.breakdown_pa / 1e6));
            curves[1].push((mu, (f.tensile + f.shear) as f64));
            curves[2].push((mu, f.arms as f64));
            curves[3].push((mu, f.pressure_drop));
            let tag = format!("mu = {mu:e} Pa s, w0 = {w0:e} m");
            out.metrics.push(Metric::info(
                format!("breakdown ({tag})"),
                "MPa",
                f.breakdown_pa / 1e6,
            ));
            out.metrics.push(Metric::info(
                format!("cracks ({tag})"),
                "-",
                (f.tensile + f.shear) as f64,
            ));
            out.metrics
                .push(Metric::info(format!("arms ({tag})"), "-", f.arms as f64));
            out.metrics.push(Metric::info(
                format!("post-peak drop ({tag})"),
                "-",
                f.pressure_drop,
            ));
            out.metrics.push(Metric::info(
                format!("angle to sigma_max ({tag})"),
                "deg",
                f.angle_to_sigma_max_deg,
            ));
            out.metrics.push(Metric::checked(
                format!("mass balance ({tag})"),
                "-",
                p.mass_error,
                0.0,
                1e-9,
            ));
        }
        let bd: Vec<f64> = curves[0].iter().map(|p| p.1).collect();
        let (lo, hi) = bd.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
        out.metrics.push(Metric::info(
            format!("breakdown spread over viscosities, max/min - 1 (w0 = {w0:e} m; study: nearly independent)"),
            "-",
            hi / lo - 1.0,
        ));
        for (fig, c) in figs.iter_mut().zip(curves) {
            *fig = fig
                .clone()
                .curve(format!("w0 = {w0:e} m"), CurveStyle::Points, c);
        }
    }
    figs[0] = figs[0].clone().curve(
        "Hubbert-Willis",
        CurveStyle::Dashed,
        vec![
            (s.viscosities_pa_s[0], hw / 1e6),
            (s.viscosities_pa_s[nmu - 1], hw / 1e6),
        ],
    );
    out.figures.extend(figs);
    out.files.push(OutputFile {
        name: "viscosity-sweep.csv".into(),
        text: table,
    });
    Ok(out)
}

/// Kipp, Grady & Chen (1980) dynamic initiation stress, Pa.
pub fn kipp(e: f64, k_ic: f64, rate: f64, density: f64) -> f64 {
    let c = (e / density).sqrt();
    let n = 1.12f64;
    (9.0 * std::f64::consts::PI * e * k_ic * k_ic * rate / (16.0 * n * n * c)).cbrt()
}

/// Runs `hydrofrac-loading-rate`.
pub fn run_loading_rate(
    sc: &Scenario,
    s: &HydrofracLoadingRate,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let (base, t) = prepare(sc, &s.base, ctx)?;
    let (kirsch, _) = breakdown_references(&base, t);
    let mut cases = Vec::new();
    for &rate in &s.strain_rates_1_s {
        let mut h = base.clone();
        let dpdt = s.young_modulus_pa * rate;
        h.injection = BoreholeLoading::Ramp {
            start_pa: s.ramp_start_pa,
            rate_pa_s: dpdt,
        };
        // time to ramp to 5 x the Kirsch value at the most
        h.max_injection_time_s =
            (5.0 * kirsch.max(s.ramp_start_pa) - s.ramp_start_pa).max(0.0) / dpdt;
        cases.push((h, Some(20)));
    }
    let points = run_points(sc, &cases, ctx)?;
    let mut out = outcome(&points);
    out.metrics.push(Metric::info(
        "T (direct tension, same rock)",
        "MPa",
        t / 1e6,
    ));
    out.metrics.push(Metric::info(
        "Kirsch initiation 3 s_min - s_max + T",
        "MPa",
        kirsch / 1e6,
    ));
    let mut measured = Vec::new();
    for (k, p) in points.iter().enumerate() {
        let rate = s.strain_rates_1_s[k];
        let pi = p.figures.initiation_pa;
        measured.push((rate, pi / 1e6));
        out.metrics.push(Metric::compared(
            format!("initiation at {rate} 1/s vs Kirsch"),
            "MPa",
            pi / 1e6,
            kirsch / 1e6,
        ));
        out.metrics.push(Metric::compared(
            format!("initiation at {rate} 1/s vs Kipp et al."),
            "MPa",
            pi / 1e6,
            kipp(
                s.young_modulus_pa,
                s.fracture_toughness_pa_m05,
                rate,
                base.rock.density_kg_m3,
            ) / 1e6,
        ));
        if let Some(r) = s
            .reference_pressures
            .iter()
            .find(|r| (r.0 / rate - 1.0).abs() < 1e-9)
        {
            out.metrics.push(Metric::compared(
                format!("initiation at {rate} 1/s vs the study's PFC2D"),
                "MPa",
                pi / 1e6,
                r.1 / 1e6,
            ));
        }
        out.metrics.push(Metric::info(
            format!("stopped at {rate} 1/s: {}", p.stop),
            "-",
            1.0,
        ));
    }
    // the slope of ln P_i against ln rate over the two fastest rates (Kipp: 1/3)
    if measured.len() >= 2 {
        let mut m = measured.clone();
        m.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (a, b) = (m[m.len() - 2], m[m.len() - 1]);
        out.metrics.push(Metric::compared(
            "d ln P_i / d ln rate over the two fastest rates (Kipp et al.: 1/3)",
            "-",
            (b.1 / a.1).ln() / (b.0 / a.0).ln(),
            1.0 / 3.0,
        ));
    }
    let (lo, hi) = s
        .strain_rates_1_s
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &r| {
            (a.0.min(r), a.1.max(r))
        });
    let grid = crate::report::log_grid(lo, hi, 60);
    let mut fig = Figure::new(
        "initiation-vs-rate",
        "fracture initiation pressure against strain rate",
        ("strain rate", "1/s"),
        ("initiation pressure", "MPa"),
    )
    .log_x()
    .log_y()
    .curve(
        "Kirsch (quasi-static)",
        CurveStyle::Dashed,
        vec![(lo, kirsch / 1e6), (hi, kirsch / 1e6)],
    )
    .curve(
        format!(
            "Kipp et al. 1980, K_Ic = {:.2} MPa m^0.5",
            s.fracture_toughness_pa_m05 / 1e6
        ),
        CurveStyle::Line,
        grid.iter()
            .map(|&r| {
                (
                    r,
                    kipp(
                        s.young_modulus_pa,
                        s.fracture_toughness_pa_m05,
                        r,
                        base.rock.density_kg_m3,
                    ) / 1e6,
                )
            })
            .collect(),
    );
    if !s.reference_pressures.is_empty() {
        fig = fig.curve(
            "study (PFC2D)",
            CurveStyle::Points,
            s.reference_pressures
                .iter()
                .map(|r| (r.0, r.1 / 1e6))
                .collect(),
        );
    }
    fig = fig.curve("hfdem", CurveStyle::Points, measured);
    out.figures.push(fig);
    Ok(out)
}
