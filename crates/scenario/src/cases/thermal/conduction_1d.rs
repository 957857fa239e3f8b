//! `conduction-1d`: transient heat conduction across a bonded hexagonal strip whose end rows
//! are held at two temperatures, against the Fourier series of a slab; and the semi-infinite
//! variant (one end held, the front far from the other) against `erfc`.
//!
//! ## The model and its continuum
//!
//! The strip is a hexagonal lattice of equal touching disks (radius `R`, rows along x, odd rows
//! shifted by `R`), every touching pair bonded, with heat flowing across the rows (along y). The
//! bottom row is held at `T_b`, the top row at `T_t`, all others start at `T_0`; the sides are
//! insulated. Pipes have the one resistance `eta = sqrt(3) / (2 R k)` that gives the lattice the
//! conductivity `k` (thesis Eq. 2.39 on the infinite lattice, `hex_eta_k_per_w_m` in `cases::thermal`).
//!
//! Its continuum is a slab `0 <= y <= L` (`L` between the held rows' centres) of conductivity
//! `k` and heat capacity per unit area `C = n_x m c_v / (W h)`: a row of `n_x` disks of mass
//! `m = rho pi R^2` (1 m deep) per row spacing `h = sqrt(3) R`, over the width between the
//! strip's outer centres `W = (n_x - 1/2) 2 R`, the width over which the strip conducts exactly
//! `k` (the unit test `a_hexagonal_block_conducts_the_closed_form_flux` of `hfdem-thermal`).
//! With `kappa = k / C` and the Fourier number `Fo = kappa t / L^2` (Carslaw & Jaeger 1959,
//! section 3.4, a slab with its faces held at two temperatures and a uniform initial
//! temperature; derived by separation of variables):
//!
//! ```text
//! T(y, t) = T_b + (T_t - T_b) y / L + sum_(n>=1) b_n sin(n pi y / L) exp(-n^2 pi^2 Fo),
//! b_n = (2 / (n pi)) [ (T_0 - T_b) (1 - (-1)^n) + (T_t - T_b) (-1)^n ]
//! ```
//!
//! and, for the semi-infinite variant (`T_t = T_0`, the front far from the top: Fo <= 0.03,
//! where `erfc(L / (2 sqrt(kappa t)))` < 5e-5), `T = T_0 + (T_b - T_0) erfc(y / (2 sqrt(kappa t)))`
//! (Carslaw & Jaeger 1959, section 2.4).
//!
//! ## What is measured
//!
//! At each Fourier number, the temperatures (linearly interpolated between the two steps around
//! the time) against the closed form, over the largest temperature difference of the data, two
//! ways:
//!
//! - **row means**: the largest difference of a free row's mean temperature (its heat content,
//!   the slab's temperature at the row's height). Its error is second order in `R` at a fixed
//!   `Fo` (the `convergence` ladder halves `R` and shows it): the lattice's difference quotient
//!   across the rows (`O(h^2)`) and forward Euler's `O(dt)` at a step `dt ~ R^2` (the explicit
//!   bound `m c / sum G` times the safety factor). Backward Euler (`setup.scheme:
//!   BackwardEuler` with `time.dt_s`) is first order in its own step.
//! - **particles**: the largest difference of any one free particle. Its error is first order
//!   in `R`: the disk at each row's end that has one pipe, not two, to each neighbouring row makes
//!   the free sides a layer one grain thick that conducts less along y; the heat it lacks,
//!   `O(R)` per unit length of side, comes across the width from the bulk, so the sides lag by
//!   `O(R W d^2T/dy^2)` (measured: the side disks carry the largest errors, falling about 2.2
//!   times per halving of `R`, the row means 4 times).
//!
//! Mechanics are frozen: the pipeline holds the conduction stage alone (thermal-only stepping,
//! see the `hfdem-thermal` crate doc).

use super::{hex_eta_k_per_w_m, hex_strip, kelvin_check, material_checks, ThermalMaterial};
use crate::cases::{build, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel, MAX_PARTICLES};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric};
use hfdem_core::{state_fingerprint_all, StageList, State};
use hfdem_thermal::{
    Conduction, ConductionParams, ParticleSet, PipeResistance, Scheme, ThermalBoundary,
    ThermalState,
};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How the reservoirs are advanced (`hfdem_thermal::Scheme`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ThermalScheme {
    /// Forward Euler at the explicit bound times `time.safety_factor` (or at `time.dt_s`,
    /// refused above the bound).
    #[default]
    ForwardEuler,
    /// Backward Euler at `time.dt_s` (required: the scheme has no step bound).
    BackwardEuler,
}

impl ThermalScheme {
    fn scheme(self) -> Scheme {
        match self {
            ThermalScheme::ForwardEuler => Scheme::ForwardEuler,
            ThermalScheme::BackwardEuler => Scheme::BackwardEuler,
        }
    }
}

/// The semi-infinite variant of `conduction-1d`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SemiInfinite {
    /// Fourier numbers `kappa t / L^2` of the comparisons (at least one, each in (0, 0.03]:
    /// beyond, the front reaches the far end and the strip is no longer semi-infinite).
    pub fourier_numbers: Vec<f64>,
    /// Largest difference from `erfc` over `|T_b - T_0|`, in (0, 1].
    pub tolerance: f64,
}

/// `conduction-1d` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conduction1d {
    /// Disk radius `R`, m (> 0).
    pub radius_m: f64,
    /// Length of the strip along the heat flow, m: rows `round(L / (sqrt(3) R)) + 1` (at least
    /// 5); the slab's `L` is then the distance between the held rows' centres, reported.
    pub length_m: f64,
    /// Width of the strip, m: `round(W / (2 R))` disks per row (at least 2).
    pub width_m: f64,
    /// The rock's thermal properties.
    #[serde(default)]
    pub material: ThermalMaterial,
    /// Initial temperature `T_0` of the free particles, K.
    pub initial_kelvin: f64,
    /// Temperature of the bottom row `T_b`, K.
    pub bottom_kelvin: f64,
    /// Temperature of the top row `T_t`, K.
    pub top_kelvin: f64,
    /// Reservoir update.
    #[serde(default)]
    pub scheme: ThermalScheme,
    /// Fourier numbers `kappa t / L^2` of the comparisons (at least one, each in (0, 10]).
    pub fourier_numbers: Vec<f64>,
    /// Largest difference from the series over the largest temperature difference, in (0, 1].
    pub tolerance: f64,
    /// The semi-infinite variant (none: not run).
    #[serde(default)]
    pub semi_infinite: Option<SemiInfinite>,
    /// Largest relative error of the heat balance (heat content change against the heat the
    /// held rows put in, over that heat), in (0, 1].
    pub heat_balance_tolerance: f64,
}

impl Case for Conduction1d {
    const KIND: &'static str = "conduction-1d";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    /// `seed`, `gravity_m_s2`, `material`, `contact` and `integrator` (the strip has no
    /// mechanics; its material is `setup.material`). `record_every_steps` is used: a recorded
    /// run's frames carry the particles' temperatures.
    fn instead(block: TopLevel) -> String {
        super::unused_note(block)
    }
    fn validate(&self, sc: &Scenario, c: &mut Check) {
        c.positive("setup.radius_m", self.radius_m, " m");
        let r = self.radius_m;
        if r > 0.0 && r.is_finite() {
            let rows = rows_of(self.length_m, r);
            let columns = columns_of(self.width_m, r);
            c.range(
                "setup.length_m",
                self.length_m,
                self.length_m > 0.0 && rows >= 5,
                &format!(
                    ">= 4 sqrt(3) R = {:.4e} m (at least 5 rows)",
                    4.0 * 3f64.sqrt() * r
                ),
            );
            c.range(
                "setup.width_m",
                self.width_m,
                self.width_m > 0.0 && columns >= 2,
                &format!(">= 3 R = {:.4e} m (at least 2 disks per row)", 3.0 * r),
            );
            if rows.saturating_mul(columns) > MAX_PARTICLES as u64 {
                c.error(
                    "setup.radius_m".into(),
                    format!("{r}"),
                    format!(
                        "large enough that the strip holds at most {MAX_PARTICLES} disks (this one: {rows} rows of {columns})"
                    ),
                );
            }
        }
        material_checks(c, "setup.material", &self.material);
        kelvin_check(c, "setup.initial_kelvin", self.initial_kelvin);
        kelvin_check(c, "setup.bottom_kelvin", self.bottom_kelvin);
        kelvin_check(c, "setup.top_kelvin", self.top_kelvin);
        if self.temperature_scale() == 0.0 {
            c.error(
                "setup.bottom_kelvin".into(),
                format!("{}", self.bottom_kelvin),
                "different from setup.initial_kelvin or setup.top_kelvin (nothing conducts)".into(),
            );
        }
        c.list(
            "setup.fourier_numbers",
            &self.fourier_numbers,
            1,
            |f| f > 0.0 && f <= 10.0,
            "in (0, 10]",
        );
        c.relative_tolerance("setup.tolerance", self.tolerance);
        c.relative_tolerance("setup.heat_balance_tolerance", self.heat_balance_tolerance);
        if let Some(s) = &self.semi_infinite {
            c.list(
                "setup.semi_infinite.fourier_numbers",
                &s.fourier_numbers,
                1,
                |f| f > 0.0 && f <= 0.03,
                "in (0, 0.03] (beyond, the front reaches the far end)",
            );
            c.relative_tolerance("setup.semi_infinite.tolerance", s.tolerance);
            if self.bottom_kelvin == self.initial_kelvin {
                c.error(
                    "setup.bottom_kelvin".into(),
                    format!("{}", self.bottom_kelvin),
                    "different from setup.initial_kelvin (the semi-infinite variant heats from the bottom)".into(),
                );
            }
        }
        if self.scheme == ThermalScheme::BackwardEuler && sc.time.dt_s.is_none() {
            c.error(
                "setup.scheme".into(),
                "BackwardEuler".into(),
                "ForwardEuler, or BackwardEuler with time.dt_s set (backward Euler has no step bound to take the automatic step from)".into(),
            );
        }
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

fn rows_of(length_m: f64, r: f64) -> u64 {
    let n = (length_m / (3f64.sqrt() * r)).round();
    if n.is_finite() && n >= 0.0 {
        (n as u64).saturating_add(1)
    } else {
        0
    }
}

fn columns_of(width_m: f64, r: f64) -> u64 {
    let n = (width_m / (2.0 * r)).round();
    if n.is_finite() && n >= 0.0 {
        n as u64
    } else {
        0
    }
}

impl Conduction1d {
    /// The largest temperature difference of the data, K.
    fn temperature_scale(&self) -> f64 {
        let (a, b, c) = (self.initial_kelvin, self.bottom_kelvin, self.top_kelvin);
        (a - b).abs().max((a - c).abs()).max((b - c).abs())
    }
}

/// The slab's temperature at `y` (0 at the bottom face, `l` at the top) and Fourier number `fo`.
fn slab_kelvin(t0: f64, tb: f64, tt: f64, y: f64, l: f64, fo: f64) -> f64 {
    let mut t = tb + (tt - tb) * y / l;
    let mut n = 1u32;
    // terms until exp(-n^2 pi^2 Fo) < 1e-18 of the first (and at least 10 000 at tiny Fo)
    loop {
        let nf = n as f64;
        let decay = (-nf * nf * PI * PI * fo).exp();
        if decay < 1e-18 || n > 100_000 {
            break;
        }
        let sign = if n.is_multiple_of(2) { 1.0 } else { -1.0 };
        let b = 2.0 / (nf * PI) * ((t0 - tb) * (1.0 - sign) + (tt - tb) * sign);
        t += b * (nf * PI * y / l).sin() * decay;
        n += 1;
    }
    t
}

/// The semi-infinite solid's temperature at depth `y` and time `t`.
fn semi_infinite_kelvin(t0: f64, tb: f64, y: f64, kappa: f64, t: f64) -> f64 {
    t0 + (tb - t0) * libm::erfc(y / (2.0 * (kappa * t).sqrt()))
}

/// The largest differences from a closed form over the free rows, K.
struct Errors {
    /// Of a row's mean temperature (the slab's temperature at the row's height).
    row_mean: f64,
    /// Of any one particle.
    particle: f64,
}

/// The differences of `kelvin` (particle order: row after row) from `exact(y)`.
fn errors(strip: &Strip, ys: &[f64], kelvin: &[f64], exact: impl Fn(f64) -> f64) -> Errors {
    let mut e = Errors {
        row_mean: 0.0,
        particle: 0.0,
    };
    let n = strip.columns;
    for row in 1..strip.rows - 1 {
        let mut sum = 0.0;
        for i in row * n..(row + 1) * n {
            let d = kelvin[i] - exact(ys[i]);
            e.particle = e.particle.max(d.abs());
            sum += d;
        }
        e.row_mean = e.row_mean.max((sum / n as f64).abs());
    }
    e
}

/// One run of the strip: the temperatures of every particle at each time (interpolated), the
/// heat balance error, and the final state.
struct StripRun {
    profiles: Vec<Vec<f64>>,
    heat_balance_error: f64,
    state: State,
}

/// Geometry and continuum of the strip.
struct Strip {
    columns: usize,
    rows: usize,
    /// Distance between the held rows' centres, m.
    length_m: f64,
    /// Diffusivity of the continuum, m^2/s.
    kappa_m2_s: f64,
}

impl Strip {
    fn of(s: &Conduction1d) -> Self {
        let r = s.radius_m;
        let rows = rows_of(s.length_m, r) as usize;
        let columns = columns_of(s.width_m, r) as usize;
        let h = 3f64.sqrt() * r;
        let m = s.material.density_kg_m3 * PI * r * r;
        let w = 2.0 * r * (columns as f64 - 0.5);
        let capacity = columns as f64 * m * s.material.specific_heat_j_kg_k / (w * h);
        Self {
            columns,
            rows,
            length_m: (rows - 1) as f64 * h,
            kappa_m2_s: s.material.conductivity_w_m_k / capacity,
        }
    }
}

fn run_strip(
    sc: &Scenario,
    s: &Conduction1d,
    strip: &Strip,
    top_kelvin: f64,
    times_s: &[f64],
    ctx: &mut CaseContext,
    progress: (f64, f64),
) -> Result<StripRun, ScenarioError> {
    let r = s.radius_m;
    let mut state = hex_strip(strip.columns, strip.rows, r, s.material.density_kg_m3);
    let h = 3f64.sqrt() * r;
    let box_of = |row: usize| ParticleSet::Region {
        min_m: hfdem_core::DVec2::new(-2.0 * r, (row as f64 - 0.25) * h),
        max_m: hfdem_core::DVec2::new(
            2.0 * r * strip.columns as f64 + 2.0 * r,
            (row as f64 + 0.25) * h,
        ),
    };
    let params = ConductionParams {
        resistance: PipeResistance::Uniform {
            eta_k_per_w_m: hex_eta_k_per_w_m(r, s.material.conductivity_w_m_k),
        },
        initial_kelvin: s.initial_kelvin,
        specific_heat_j_kg_k: s.material.specific_heat_j_kg_k,
        boundaries: vec![
            ThermalBoundary::held(box_of(0), s.bottom_kelvin),
            ThermalBoundary::held(box_of(strip.rows - 1), top_kelvin),
        ],
        scheme: s.scheme.scheme(),
        ..ConductionParams::default()
    };
    let mut stages = StageList::new();
    let key = stages.add(Conduction::new(params));
    let mut pipe = build(sc, &mut state, stages, ctx)?;
    let heat = |st: &State| {
        st.resources
            .get::<ThermalState>()
            .map(|t| t.heat_content_j(&st.particles))
            .unwrap_or(0.0)
    };
    let kelvin = |st: &State| -> Vec<f64> {
        st.resources
            .get::<ThermalState>()
            .map(|t| t.kelvin.clone())
            .unwrap_or_default()
    };
    // the held rows take their temperatures in the first update: the heat content is counted
    // from the set-up state (all at T_0), the held heat from zero, so both include that jump
    let heat0 = state.particles.mass.iter().sum::<f64>()
        * s.material.specific_heat_j_kg_k
        * s.initial_kelvin;
    let mut before = kelvin(&state);
    let mut t_before = state.clock.time_s;
    let mut profiles = Vec::with_capacity(times_s.len());
    let end = times_s.last().copied().unwrap_or(0.0);
    let mut since_progress = 0u32;
    for &t in times_s {
        while state.clock.time_s < t {
            if state.clock.time_s + state.clock.dt_s >= t {
                if let Some(th) = state.resources.get::<ThermalState>() {
                    before.clone_from(&th.kelvin);
                }
                t_before = state.clock.time_s;
            }
            pipe.step(&mut state)
                .map_err(crate::cases::pipeline_error)?;
            since_progress += 1;
            if since_progress >= 1000 {
                since_progress = 0;
                ctx.progress(progress.0 + (progress.1 - progress.0) * state.clock.time_s / end);
            }
        }
        let after = kelvin(&state);
        let f = (t - t_before) / (state.clock.time_s - t_before);
        profiles.push(
            before
                .iter()
                .zip(&after)
                .map(|(a, b)| a + f * (b - a))
                .collect(),
        );
    }
    let held: f64 = pipe.get(key).boundary_heat_j().iter().sum();
    let change = heat(&state) - heat0;
    let heat_balance_error = (change - held).abs() / held.abs().max(f64::MIN_POSITIVE);
    drop(pipe);
    Ok(StripRun {
        profiles,
        heat_balance_error,
        state,
    })
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &Conduction1d,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let strip = Strip::of(s);
    let l = strip.length_m;
    let kappa = strip.kappa_m2_s;
    let scale = s.temperature_scale();
    let mut out = CaseOutcome {
        particles: strip.rows * strip.columns,
        ..Default::default()
    };
    out.metrics.push(Metric::info(
        "rows x disks per row",
        "-",
        (strip.rows * strip.columns) as f64,
    ));
    out.metrics.push(Metric::info(
        "slab length L (between the held rows' centres)",
        "m",
        l,
    ));
    out.metrics
        .push(Metric::info("diffusivity kappa = k / C", "m^2/s", kappa));
    out.metrics
        .push(Metric::info("time scale L^2 / kappa", "s", l * l / kappa));
    let mut fos = s.fourier_numbers.clone();
    fos.sort_by(f64::total_cmp);
    let times: Vec<f64> = fos.iter().map(|fo| fo * l * l / kappa).collect();
    let semi_share = if s.semi_infinite.is_some() { 0.3 } else { 0.0 };
    let slab = run_strip(
        sc,
        s,
        &strip,
        s.top_kelvin,
        &times,
        ctx,
        (0.0, 1.0 - semi_share),
    )?;
    let ys: Vec<f64> = slab.state.particles.position.iter().map(|p| p.y).collect();
    let mut fig = Figure::new(
        "profiles",
        "conduction-1d: temperature across the strip, particles against the Fourier series",
        ("y", "m"),
        ("T", "K"),
    );
    for (&fo, prof) in fos.iter().zip(&slab.profiles) {
        let exact = |y: f64| slab_kelvin(s.initial_kelvin, s.bottom_kelvin, s.top_kelvin, y, l, fo);
        let e = errors(&strip, &ys, prof, exact);
        out.metrics.push(Metric::checked(
            format!("row means: largest |T_row - T_series| / dT_max at Fo = {fo}"),
            "-",
            e.row_mean / scale,
            0.0,
            s.tolerance,
        ));
        out.metrics.push(Metric::checked(
            format!("particles: largest |T - T_series| / dT_max at Fo = {fo}"),
            "-",
            e.particle / scale,
            0.0,
            s.tolerance,
        ));
        fig = fig.curve(
            format!("particles, Fo = {fo}"),
            CurveStyle::Points,
            (0..ys.len()).map(|i| (ys[i], prof[i])).collect(),
        );
        fig = fig.curve(
            format!("Fourier series, Fo = {fo}"),
            CurveStyle::Line,
            (0..=200)
                .map(|j| {
                    let y = l * j as f64 / 200.0;
                    (
                        y,
                        slab_kelvin(s.initial_kelvin, s.bottom_kelvin, s.top_kelvin, y, l, fo),
                    )
                })
                .collect(),
        );
    }
    out.figures.push(fig);
    out.metrics.push(Metric::checked(
        "heat balance error (content change vs held heat)",
        "-",
        slab.heat_balance_error,
        0.0,
        s.heat_balance_tolerance,
    ));
    out.steps += slab.state.clock.step;
    out.sim_time_s += slab.state.clock.time_s;
    out.dt_s = slab.state.clock.dt_s;
    out.dt_bound = slab.state.clock.dt_bound.clone();
    let mut finals = vec![slab.state];
    if let Some(semi) = &s.semi_infinite {
        let mut fos = semi.fourier_numbers.clone();
        fos.sort_by(f64::total_cmp);
        let times: Vec<f64> = fos.iter().map(|fo| fo * l * l / kappa).collect();
        let run = run_strip(
            sc,
            s,
            &strip,
            s.initial_kelvin,
            &times,
            ctx,
            (1.0 - semi_share, 1.0),
        )?;
        let dt0 = (s.bottom_kelvin - s.initial_kelvin).abs();
        let mut fig = Figure::new(
            "semi-infinite",
            "conduction-1d: one end held, against erfc",
            ("y", "m"),
            ("T", "K"),
        );
        for ((&fo, &t), prof) in fos.iter().zip(&times).zip(&run.profiles) {
            let exact =
                |y: f64| semi_infinite_kelvin(s.initial_kelvin, s.bottom_kelvin, y, kappa, t);
            let e = errors(&strip, &ys, prof, exact);
            out.metrics.push(Metric::checked(
                format!(
                    "semi-infinite, row means: largest |T_row - T_erfc| / |T_b - T_0| at Fo = {fo}"
                ),
                "-",
                e.row_mean / dt0,
                0.0,
                semi.tolerance,
            ));
            out.metrics.push(Metric::checked(
                format!(
                    "semi-infinite, particles: largest |T - T_erfc| / |T_b - T_0| at Fo = {fo}"
                ),
                "-",
                e.particle / dt0,
                0.0,
                semi.tolerance,
            ));
            fig = fig.curve(
                format!("particles, Fo = {fo}"),
                CurveStyle::Points,
                (0..ys.len()).map(|i| (ys[i], prof[i])).collect(),
            );
            fig = fig.curve(
                format!("erfc, Fo = {fo}"),
                CurveStyle::Line,
                (0..=200)
                    .map(|j| {
                        let y = l * j as f64 / 200.0;
                        (
                            y,
                            semi_infinite_kelvin(s.initial_kelvin, s.bottom_kelvin, y, kappa, t),
                        )
                    })
                    .collect(),
            );
        }
        out.figures.push(fig);
        out.metrics.push(Metric::checked(
            "semi-infinite: heat balance error",
            "-",
            run.heat_balance_error,
            0.0,
            s.heat_balance_tolerance,
        ));
        out.steps += run.state.clock.step;
        out.sim_time_s += run.state.clock.time_s;
        finals.push(run.state);
    }
    out.fingerprint = state_fingerprint_all(finals.iter());
    ctx.progress(1.0);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_series_meets_its_boundary_and_initial_values() {
        let (t0, tb, tt, l) = (293.15, 373.15, 273.15, 0.04);
        // faces
        assert!((slab_kelvin(t0, tb, tt, 0.0, l, 0.01) - tb).abs() < 1e-12);
        assert!((slab_kelvin(t0, tb, tt, l, l, 0.01) - tt).abs() < 1e-9);
        // near t = 0 the interior is at T_0 (the series converges slowly there)
        assert!((slab_kelvin(t0, tb, tt, 0.5 * l, l, 1e-5) - t0).abs() < 1e-3);
        // steady state
        assert!(
            (slab_kelvin(t0, tb, tt, 0.25 * l, l, 10.0) - (tb + 0.25 * (tt - tb))).abs() < 1e-9
        );
    }

    #[test]
    fn the_series_and_erfc_agree_while_the_front_is_far_from_the_far_face() {
        // a slab whose far face stays at T_0 is semi-infinite at small Fo
        let (t0, tb, l, kappa) = (293.15, 373.15, 1.0, 1.0);
        let fo = 0.01;
        for y in [0.05, 0.1, 0.2, 0.3] {
            let a = slab_kelvin(t0, tb, t0, y, l, fo);
            let b = semi_infinite_kelvin(t0, tb, y, kappa, fo);
            assert!((a - b).abs() < 1e-6 * (tb - t0), "y = {y}: {a} vs {b}");
        }
    }
}
