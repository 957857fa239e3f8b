//! The notched direct tension test for the mode I fracture toughness (the thesis's Table 3.1
//! calibration: "the fracture toughness from the notched direct tensile test").
//!
//! A direct tension specimen ([`direct_tension`]) with an edge notch of depth `a` cut at
//! mid-height from the left face: every intact bond whose centre line crosses the segment
//! `y = y_mid, x_left <= x <= x_left + a` is removed before the test (the particles stay; across
//! the notch they only touch, and a linear contact carries no tension). The toughness follows
//! from the peak gross stress `sigma = F_peak / (W t)` (LEFM):
//!
//! ```text
//! K_Ic = Y(a/W) sigma sqrt(pi a)
//! ```
//!
//! with `Y` the single-edge-notched tension factor of Tada, Paris & Irwin (The Stress Analysis
//! of Cracks Handbook, 3rd ed., ASME 2000, p. 52; [`sent_factor`]). Tada's factor is for a
//! strip under uniform remote tension whose ends are free to rotate; the grips here are held
//! (no rotation), which lowers the true factor at a given `a/W`, so `K_Ic` with Tada's `Y` is an
//! upper estimate and `sigma sqrt(pi a)` (`Y = 1`) is reported next to it.

use crate::procedures::{direct_tension, Specimen, TestResult};
use crate::rock::Rock;
use crate::{LabError, LabRun};
use hfdem_core::State;
use std::f64::consts::PI;

/// Tada's factor `Y(s)`, `s = a/W`, of a single-edge-notched strip in uniform tension (Tada,
/// Paris & Irwin 2000, p. 52; better than 0.5 % for any `s` in [0, 1)):
///
/// ```text
/// Y = sqrt(2 / (pi s) tan(pi s / 2)) [0.752 + 2.02 s + 0.37 (1 - sin(pi s / 2))^3] / cos(pi s / 2)
/// ```
///
/// `Y -> 1.122` as `s -> 0` (the edge crack in a half-plane), 1.37 at `s = 0.2`, 2.83 at 0.5.
pub fn sent_factor(a_over_w: f64) -> f64 {
    let s = a_over_w;
    let h = 0.5 * PI * s;
    let root = if s > 1e-12 { (h.tan() / h).sqrt() } else { 1.0 };
    root * (0.752 + 2.02 * s + 0.37 * (1.0 - h.sin()).powi(3)) / h.cos()
}

/// Removes (marks broken, without a crack record) the intact bonds whose centre line crosses
/// the horizontal segment at `y` from `x_from` to `x_to`; returns how many.
pub fn cut_bonds_along(state: &mut State, y: f64, x_from: f64, x_to: f64) -> usize {
    let p = &state.particles;
    let b = &mut state.bonds;
    let mut cut = 0;
    for k in 0..b.len() {
        if !b.intact[k] {
            continue;
        }
        let (pi, pj) = (p.position[b.i[k] as usize], p.position[b.j[k] as usize]);
        if (pi.y < y) == (pj.y < y) {
            continue;
        }
        let x = pi.x + (y - pi.y) * (pj.x - pi.x) / (pj.y - pi.y);
        if x >= x_from && x <= x_to {
            b.intact[k] = false;
            cut += 1;
        }
    }
    cut
}

/// One notched tension test's figures.
#[derive(Debug, Clone, Default)]
pub struct NotchedResult {
    /// The direct tension test of the notched specimen (peak: the gross stress `F / (W t)`).
    pub test: TestResult,
    /// Notch depth `a`, m.
    pub notch_depth_m: f64,
    /// Specimen width `W`, m.
    pub width_m: f64,
    /// Bonds removed along the notch.
    pub bonds_cut: usize,
    /// Tada's `Y(a/W)`.
    pub geometry_factor: f64,
    /// `Y sigma_peak sqrt(pi a)`, Pa m^0.5.
    pub k_ic_pa_m05: f64,
    /// `sigma_peak sqrt(pi a)` (no width correction), Pa m^0.5.
    pub k_ic_uncorrected_pa_m05: f64,
}

/// Cuts an edge notch of depth `notch_depth_m` at mid-height from the left face of `sp` and
/// pulls it apart as [`direct_tension`] does; `K_Ic` from the peak (module doc). The depth must
/// lie in `(0, W/2]` (the caller checks it; a [`LabError::Setup`] otherwise).
pub fn notched_tension(
    rock: &Rock,
    mut sp: Specimen,
    notch_depth_m: f64,
    grip_depth_radii: f64,
    strain_rate: f64,
    run: &mut LabRun,
) -> Result<NotchedResult, LabError> {
    let lo = sp.packing.box_low_m;
    let size = sp.packing.box_size_m;
    let w = size.x;
    let inside = notch_depth_m > 0.0 && notch_depth_m <= 0.5 * w;
    if !inside {
        return Err(LabError::Setup(format!(
            "notched tension: notch depth {notch_depth_m} m not in (0, W/2] = (0, {}] m",
            0.5 * w
        )));
    }
    let bonds_cut = cut_bonds_along(
        &mut sp.state,
        lo.y + 0.5 * size.y,
        f64::NEG_INFINITY,
        lo.x + notch_depth_m,
    );
    let test = direct_tension(rock, sp, grip_depth_radii, strain_rate, run)?;
    let y = sent_factor(notch_depth_m / w);
    let k0 = test.peak_pa * (PI * notch_depth_m).sqrt();
    Ok(NotchedResult {
        test,
        notch_depth_m,
        width_m: w,
        bonds_cut,
        geometry_factor: y,
        k_ic_pa_m05: y * k0,
        k_ic_uncorrected_pa_m05: k0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tada_factor_has_the_handbook_values() {
        // the edge crack in a half-plane, 1.1215 (Tada's 0.752 + 0.37 = 1.122)
        assert!((sent_factor(0.0) - 1.122).abs() < 1e-12);
        assert!((sent_factor(1e-6) - 1.122).abs() < 1e-4);
        // tabulated SENT values (Tada 2000; Brown & Srawley): 1.37 at 0.2, 2.83 at 0.5
        assert!(
            (sent_factor(0.2) - 1.37).abs() < 0.01,
            "{}",
            sent_factor(0.2)
        );
        assert!(
            (sent_factor(0.5) - 2.83).abs() < 0.02,
            "{}",
            sent_factor(0.5)
        );
    }

    #[test]
    fn a_bond_is_cut_only_where_it_crosses_the_notch() {
        use hfdem_core::{BondSpec, DVec2, Material, ParticleShape, ParticleSpec};
        let mut s = State::new(vec![Material::default()]);
        for (x, y) in [(0.0, 0.0), (0.0, 2.0), (5.0, 0.0), (5.0, 2.0)] {
            let spec = ParticleSpec {
                position: DVec2::new(x, y),
                velocity: DVec2::ZERO,
                spin: 0.0,
                radius_m: 1.0,
                material: 0,
                shape: ParticleShape::Disk,
                fixed: false,
            };
            s.particles.push(spec, 1.0);
        }
        for (i, j) in [(0, 1), (0, 2), (2, 3)] {
            s.bonds.push(BondSpec {
                i,
                j,
                radius_m: 1.0,
                normal_stiffness_pa_m: 1.0,
                shear_stiffness_pa_m: 1.0,
                tensile_strength_pa: 1.0,
                shear_strength_pa: 1.0,
                moment_contribution: 1.0,
            });
        }
        // the notch from the left face to x = 2 at y = 1 crosses the bond 0-1 only
        assert_eq!(cut_bonds_along(&mut s, 1.0, f64::NEG_INFINITY, 2.0), 1);
        assert_eq!(s.bonds.intact, vec![false, true, true]);
    }
}
