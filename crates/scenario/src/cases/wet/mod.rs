//! The immersed cases: particles colliding through a viscous fluid with the lubrication film
//! of `hfdem-lubrication` (`restitution-wet`: a sphere on a wall; `two-sphere-collision`: two
//! spheres head on), and what they share: the fluid checks, the e(St) figure.

pub mod restitution_wet;
pub mod two_sphere_collision;

use crate::format::{Check, TopLevel};
use crate::report::{log_grid, CurveStyle, Figure};
use hfdem_core::ParticleShape;

/// What an immersed case does instead of the top-level block it does not use.
pub(crate) fn unused_note(block: TopLevel) -> String {
    match block {
        TopLevel::Seed => "(the case draws no random numbers); remove it".into(),
        TopLevel::Gravity => "(the spheres collide without gravity); remove it".into(),
        _ => "(the case does not read it); remove it".into(),
    }
}

pub(crate) fn default_true() -> bool {
    true
}

pub(crate) fn default_fluid_density() -> f64 {
    1000.0
}

/// The fluid fields of the immersed cases: a finite density >= 0, given only with the drag (the
/// one model that reads it), and a sphere when the drag (a sphere's law) is on.
pub(crate) fn fluid_checks(c: &mut Check, fluid_drag: bool, rho_f: f64, shape: ParticleShape) {
    c.range(
        "setup.fluid_density_kg_m3",
        rho_f,
        rho_f >= 0.0,
        ">= 0 kg/m^3",
    );
    if !fluid_drag && rho_f != default_fluid_density() {
        c.unused(
            "setup.fluid_density_kg_m3",
            "setup.fluid_density_kg_m3: only the fluid drag reads it (the lubrication film has no inertia); remove it or set setup.fluid_drag=true".into(),
        );
    }
    if fluid_drag && shape != ParticleShape::Sphere {
        c.error(
            "setup.shape".into(),
            format!("{shape:?}"),
            "Sphere when setup.fluid_drag is true (the drag law is a sphere's)".into(),
        );
    }
}

/// The sweep and film fields the immersed cases share: at least one viscosity and one Stokes
/// number, each > 0; at least one Stokes number to compare at, each one of the swept ones (any
/// other has no e/e_dry to report); the shell, the minimum gap inside it, the bisection steps.
pub(crate) fn sweep_checks(
    c: &mut Check,
    viscosities: &[f64],
    stokes: &[f64],
    compare_at: &[f64],
    shell_m: f64,
    min_gap_m: f64,
    iterations: u32,
) {
    c.positive_list("setup.viscosities_pa_s", viscosities, " Pa s");
    c.positive_list("setup.stokes_numbers", stokes, "");
    c.positive_list("setup.compare_at_stokes", compare_at, "");
    for (k, &st) in compare_at.iter().enumerate() {
        if st > 0.0 && !stokes.contains(&st) {
            c.error(
                format!("setup.compare_at_stokes[{k}]"),
                format!("{st}"),
                format!("one of setup.stokes_numbers {stokes:?} (a Stokes number that is not run has no e/e_dry)"),
            );
        }
    }
    c.positive("setup.shell_thickness_m", shell_m, " m");
    c.range(
        "setup.min_gap_m",
        min_gap_m,
        min_gap_m > 0.0 && min_gap_m < shell_m,
        "(0, setup.shell_thickness_m) m",
    );
    c.count(
        "setup.critical_stokes_iterations",
        iterations as u64,
        0,
        40,
        "0 to 40",
    );
}

/// The valid range of a tolerance on a difference or spread of restitution coefficients (or of
/// `e/e_dry`), which lie in [0, 1].
pub(crate) const RESTITUTION_TOLERANCE: &str =
    "(0, 1]: a difference of restitution coefficients, which lie in [0, 1]; 0 passes only an exact floating-point result";

/// The critical Stokes number of the simple fit `e/e_dry = 1 - St_c/St` drawn on the e(St)
/// figures: the experiments' value (Joseph et al. 2001; Gondret et al. 2002).
pub const SIMPLE_FIT_CRITICAL_STOKES: f64 = 10.0;

/// The e(St) figure of the immersed cases: `e/e_dry` against St on a logarithmic axis, each
/// viscosity's measured points (`(mu, [(St, e/e_dry)])`), and as lines over the swept range the
/// references: Legendre et al. (2006) `exp(-35/St)`, the simple fit `1 - St_c/St` with
/// `St_c = 10` (0 below it: no rebound), and the film model's rigid-sphere theory `theory`.
pub(crate) fn e_st_figure(
    name: &str,
    title: String,
    x_name: &str,
    measured: &[(f64, Vec<(f64, f64)>)],
    theory_label: String,
    theory: impl Fn(f64) -> f64,
) -> Figure {
    let mut fig = Figure::new(name, title, (x_name, "-"), ("e/e_dry", "-")).log_x();
    let (lo, hi) = measured
        .iter()
        .flat_map(|m| m.1.iter().map(|p| p.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, st| {
            (a.0.min(st), a.1.max(st))
        });
    // the references first, so that the measured points are drawn on top of them
    if lo > 0.0 && hi.is_finite() {
        let grid = log_grid(lo, hi, 241);
        let on = |f: &dyn Fn(f64) -> f64| grid.iter().map(|&st| (st, f(st))).collect::<Vec<_>>();
        let st_c = SIMPLE_FIT_CRITICAL_STOKES;
        fig = fig
            .curve(theory_label, CurveStyle::Line, on(&theory))
            .curve(
                "Legendre et al. 2006: exp(-35/St)",
                CurveStyle::Line,
                on(&|st| (-35.0 / st).exp()),
            )
            .curve(
                format!("simple fit: 1 - St_c/St, St_c = {st_c}"),
                CurveStyle::Dashed,
                on(&|st| (1.0 - st_c / st).max(0.0)),
            );
    }
    for (mu, pts) in measured {
        if !pts.is_empty() {
            fig = fig.curve(format!("mu = {mu} Pa s"), CurveStyle::Points, pts.clone());
        }
    }
    fig
}
