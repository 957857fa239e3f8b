//! The Brazilian test: a bonded disk cut from a square packing of side D, split between two
//! rigid loading jaws (rim arcs of half angle 10 degrees) closing at a constant rate.
//!
//! - Brazilian strength `sigma_B = 2 P / (pi D t)` (thesis TA.1), `P` the peak jaw force,
//!   `t = 1 m` (the point-load formula; for the 10-degree arcs Hondros's centre stress is
//!   [`hondros_factor`] = 0.960 of it);
//! - fracture toughness from the energy released up to the peak (thesis Appendix A):
//!   `G_c = d(U_t - U_s) / dA_c`, the slope of the boundary work `U_t` (jaw force times
//!   displacement, integrated) minus the stored strain energy `U_s` (bonds and particle
//!   contacts) against the crack area `A_c` (the sum of the crack lengths, each the bond
//!   diameter, times `t`: the thesis's `A_c = N_c D t` with `D` read as the crack length),
//!   fitted from the first crack to the peak.

use crate::measure::fit_line;
use crate::procedures::{
    bonded_stages, contact_energy_j, specimen, LoadPoint, TestResult, MAX_STRAIN, SAMPLE_EVERY,
};
use crate::rock::Rock;
use crate::{LabError, LabRun};
use hfdem_core::{DVec2, State, BOND_THICKNESS_M};
use hfdem_specimen::GenesisParams;

/// One Brazilian test's figures.
#[derive(Debug, Clone, Default)]
pub struct BrazilianResult {
    /// The test (curve: jaw approach / D against the jaw force per D t, Pa).
    pub test: TestResult,
    /// Peak jaw force per unit thickness, N.
    pub peak_force_n: f64,
    /// `2 P / (pi D t)`, Pa.
    pub sigma_b_pa: f64,
    /// `G_c`, J/m^2 (NaN when fewer than 3 cracks before the peak).
    pub g_c_j_m2: f64,
    /// Mean radius of the disk's particles, m.
    pub mean_radius_m: f64,
}

/// Half angle of the loading arcs, rad (10 degrees: the contact arc of the ISRM curved jaws,
/// 2 alpha about 10-20 degrees).
pub const LOADING_ARC_HALF_ANGLE_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// Depth of the jaws below the rim, in largest radii: the particles whose centres lie within it
/// and within the loading arc are the jaw.
pub const JAW_DEPTH_RADII: f64 = 1.5;

/// The load has fallen when it stays below this fraction of the peak ...
pub const FAILED_FRACTION: f64 = 0.5;

/// ... over a further approach of this fraction of the approach at the peak.
pub const FAILED_OVER: f64 = 0.1;

/// Hondros (1959): the tensile stress at the centre of a disk loaded by a uniform pressure over
/// two opposite arcs of half angle `alpha`, as a fraction of `2 P / (pi D t)`:
/// `(sin 2 alpha - alpha) / alpha` (0.960 for 10 degrees; 1 for point loads).
pub fn hondros_factor(alpha_rad: f64) -> f64 {
    ((2.0 * alpha_rad).sin() - alpha_rad) / alpha_rad
}

/// Runs one Brazilian test on a disk of diameter `d` cut from the packing of `g`.
///
/// The disk is loaded through two rigid jaws, as the ISRM curved jaws load it: the particles
/// within [`JAW_DEPTH_RADII`] of the rim over the arcs of half angle
/// [`LOADING_ARC_HALF_ANGLE_RAD`] about the top and the bottom are held (no rotation, no lateral
/// motion; at least the two rim particles nearest the axis, for a coarse disk), then moved
/// towards each other at `strain_rate D / 2` each. Held jaws neither rattle
/// nor let the disk slide or roll as frictionless platens do, and they spread the load over an
/// arc instead of the one or two rim grains a flat platen touches. `P` is the mean vertical force
/// of the disk on the two jaws. The loading stops once `P` has stayed below [`FAILED_FRACTION`]
/// of its peak over a further approach of [`FAILED_OVER`] of the approach at the peak (a split
/// disk, not a local dip), or at the strain limit [`MAX_STRAIN`].
pub fn brazilian_test(
    rock: &Rock,
    g: &GenesisParams,
    path: &std::path::Path,
    d: f64,
    strain_rate: f64,
    run: &mut LabRun,
) -> Result<BrazilianResult, LabError> {
    let centre = DVec2::splat(0.5 * d);
    let keep = move |x: DVec2, r: f64| x.distance(centre) + r <= 0.5 * d;
    let mut sp = specimen(rock, g, path, Some(&keep))?;
    let state = &mut sp.state;
    let p = &state.particles;
    let n = p.len();
    let mean_r = p.radius.iter().sum::<f64>() / n as f64;
    let depth = JAW_DEPTH_RADII * p.max_radius();
    let cos_arc = LOADING_ARC_HALF_ANGLE_RAD.cos();
    // the rim particles of an arc; at least the two nearest the axis (a coarse disk may have
    // no centre inside the arc itself)
    let jaw = |up: bool| -> Vec<usize> {
        let mut rim: Vec<(f64, usize)> = (0..n)
            .filter_map(|i| {
                let r = p.position[i] - centre;
                let dist = r.length();
                let axial = if up { r.y } else { -r.y };
                (dist > 0.5 * d - depth && axial > 0.0).then_some((axial / dist, i))
            })
            .collect();
        // nearest the axis first (largest cosine), ties by index
        rim.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let inside = rim.iter().filter(|c| c.0 >= cos_arc).count();
        let mut out: Vec<usize> = rim.iter().take(inside.max(2)).map(|c| c.1).collect();
        out.sort_unstable();
        out
    };
    let (top, bottom) = (jaw(true), jaw(false));
    if top.is_empty() || bottom.is_empty() {
        return Err(LabError::Setup(format!(
            "brazilian: the disk of D = {} mm has no particle in a loading arc \
             (the particles are too coarse for it); use a larger diameter",
            d * 1e3
        )));
    }
    for &i in top.iter().chain(&bottom) {
        state.particles.fix(i, DVec2::ZERO);
    }
    let stages = bonded_stages(rock, state);
    let mut pipe = run.pipeline(state, stages)?;
    let v = 0.5 * strain_rate * d;
    for &i in &top {
        state.particles.velocity[i] = DVec2::new(0.0, -v);
    }
    for &i in &bottom {
        state.particles.velocity[i] = DVec2::new(0.0, v);
    }
    // compression positive: the disk pushes the top jaw up and the bottom jaw down
    let jaw_force = |st: &State| -> f64 {
        let f_top: f64 = top.iter().map(|&i| st.particles.force[i].y).sum();
        let f_bottom: f64 = bottom.iter().map(|&i| st.particles.force[i].y).sum();
        0.5 * (f_top - f_bottom)
    };
    let t0 = state.clock.time_s;
    let mut res = BrazilianResult {
        mean_radius_m: mean_r,
        ..Default::default()
    };
    let mut peak = f64::NEG_INFINITY;
    let mut peak_at = 0.0;
    let mut work = 0.0;
    let mut last = (0.0, 0.0); // (approach, force)
    let mut below_since: Option<f64> = None;
    // (A_c, U_t - U_s) up to the peak
    let mut energy: Vec<(f64, f64)> = Vec::new();
    let u0 = state.stored_bond_energy_j() + contact_energy_j(state, rock);
    loop {
        pipe.run_steps(state, SAMPLE_EVERY)?;
        let approach = 2.0 * v * (state.clock.time_s - t0);
        let f = jaw_force(state);
        // both jaws do work: mean force times the total approach
        work += 0.5 * (f + last.1) * (approach - last.0);
        last = (approach, f);
        let a_c: f64 =
            state.cracks.all().iter().map(|c| c.length_m).sum::<f64>() * BOND_THICKNESS_M;
        let u_s = state.stored_bond_energy_j() + contact_energy_j(state, rock) - u0;
        res.test.curve.push(LoadPoint {
            axial_strain: approach / d,
            axial_stress_pa: f / (d * BOND_THICKNESS_M),
            lateral_strain: 0.0,
            cracks: state.cracks.len() as u64,
        });
        if f > peak {
            peak = f;
            peak_at = approach;
            if a_c > 0.0 {
                energy.push((a_c, work - u_s));
            }
        }
        (run.progress)((approach / (2.0 * peak_at.max(1e-4 * d))).min(1.0));
        below_since = if f < FAILED_FRACTION * peak && !state.cracks.is_empty() {
            below_since.or(Some(approach))
        } else {
            None
        };
        let failed = below_since.is_some_and(|a0| approach - a0 >= FAILED_OVER * peak_at);
        if failed || approach > MAX_STRAIN * d {
            break;
        }
    }
    res.peak_force_n = peak;
    res.sigma_b_pa = 2.0 * peak / (std::f64::consts::PI * d * BOND_THICKNESS_M);
    res.g_c_j_m2 = if energy.len() >= 3 {
        let x: Vec<f64> = energy.iter().map(|e| e.0).collect();
        let y: Vec<f64> = energy.iter().map(|e| e.1).collect();
        fit_line(&x, &y).1
    } else {
        f64::NAN
    };
    res.test.peak_pa = peak / (d * BOND_THICKNESS_M);
    res.test.finish(state);
    Ok(res)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hondros_factor_tends_to_the_point_load_and_is_0_96_at_10_degrees() {
        assert!((hondros_factor(1e-4) - 1.0).abs() < 1e-7);
        let f = hondros_factor(LOADING_ARC_HALF_ANGLE_RAD);
        assert!((f - 0.9600).abs() < 5e-4, "{f}");
    }
}
