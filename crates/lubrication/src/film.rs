//! The film law as pure functions: the squeeze-film coefficient, its regularisation below the
//! roughness scale, and the implicit (backward-Euler) damper that integrates it.
//!
//! Equations (see the crate documentation for the sources and the proofs):
//! - film coefficient `c = 6 pi mu R*^2 / h_eff`, `h_eff = max(h, h_min)`, for `0 < h < delta`;
//! - reduced radius `R* = R1 R2 / (R1 + R2)`, `R* = a` against a wall;
//! - implicit damper `F = -lambda u n`, `lambda = c / (1 + c dt w)`, with `u` the normal relative
//!   velocity (positive when the gap opens) and `w = n_a / m_a + n_b / m_b` the split inverse
//!   mass (`n` = number of films acting on the body this step; `w = 1 / m*` for an isolated pair).

use std::f64::consts::PI;

/// Parameters of the lubrication film (checked by [`crate::Lubrication`] when the pipeline is
/// built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LubricationParams {
    /// Dynamic viscosity of the fluid `mu`, Pa s (>= 0; 0 turns the film off).
    pub viscosity_pa_s: f64,
    /// Shell thickness `delta`, m (> 0): the film acts while the surface gap is below it.
    pub shell_thickness_m: f64,
    /// Minimum gap `h_min`, m, in `(0, shell_thickness_m)`: below it the film coefficient stays
    /// at its value at `h_min` (the roughness scale).
    pub min_gap_m: f64,
    /// Whether the film also resists separation (default `true`: the squeeze-film force is
    /// symmetric in the normal velocity). With `false` only approaching pairs feel it.
    pub acts_on_separation: bool,
    /// Verlet margin of the film's own neighbour list, m (> 0), or `None` for
    /// `0.5 * shell_thickness_m`. Pairs are listed while their gap is below
    /// `shell_thickness_m + margin`; the list is rebuilt once a particle or a wall has moved half
    /// the margin.
    pub margin_m: Option<f64>,
}

impl Default for LubricationParams {
    /// Water at 20 C around a 0.4 mm sand grain: `mu = 1e-3 Pa s`, `delta = 40 um` (0.1 a),
    /// `h_min = 0.4 um` (1e-3 a).
    fn default() -> Self {
        Self {
            viscosity_pa_s: 1e-3,
            shell_thickness_m: 4e-5,
            min_gap_m: 4e-7,
            acts_on_separation: true,
            margin_m: None,
        }
    }
}

impl LubricationParams {
    /// The margin in use, m.
    pub fn margin(&self) -> f64 {
        self.margin_m.unwrap_or(0.5 * self.shell_thickness_m)
    }

    /// The first parameter outside its valid range, as `name = value, valid range ...`.
    pub fn check(&self) -> Result<(), String> {
        let mu = self.viscosity_pa_s;
        if !(mu >= 0.0 && mu.is_finite()) {
            return Err(format!(
                "viscosity_pa_s = {mu}, valid range >= 0 Pa s (finite)"
            ));
        }
        let d = self.shell_thickness_m;
        if !(d > 0.0 && d.is_finite()) {
            return Err(format!(
                "shell_thickness_m = {d}, valid range > 0 m (finite)"
            ));
        }
        let h = self.min_gap_m;
        if !(h > 0.0 && h < d) {
            return Err(format!(
                "min_gap_m = {h}, valid range (0, shell_thickness_m = {d}) m"
            ));
        }
        if let Some(m) = self.margin_m {
            if !(m > 0.0 && m.is_finite()) {
                return Err(format!("margin_m = {m}, valid range > 0 m (finite)"));
            }
        }
        Ok(())
    }
}

/// Reduced radius `R1 R2 / (R1 + R2)`, m. Pass `f64::INFINITY` as `rb` for a wall (gives `ra`).
#[inline(always)]
pub fn reduced_radius(ra: f64, rb: f64) -> f64 {
    if rb.is_infinite() {
        ra
    } else {
        ra * rb / (ra + rb)
    }
}

/// Squeeze-film coefficient `c = 6 pi mu R*^2 / max(h, h_min)`, N s/m.
#[inline(always)]
pub fn film_coefficient(viscosity_pa_s: f64, r_star_m: f64, gap_m: f64, min_gap_m: f64) -> f64 {
    6.0 * PI * viscosity_pa_s * r_star_m * r_star_m / gap_m.max(min_gap_m)
}

/// The coefficient of the backward-Euler damper, `lambda = c / (1 + c dt w)`, N s/m, with `w` the
/// (split) inverse mass of the pair in 1/kg. The force `-lambda u` is the one that, applied over
/// `dt` to a pair of inverse mass `w` with no other force, gives the relative normal velocity
/// `u / (1 + c dt w)`: the exact implicit step of `du/dt = -c w u`, which shrinks `u` without
/// ever changing its sign.
#[inline(always)]
pub fn implicit_coefficient(c: f64, dt_s: f64, inv_mass_1_kg: f64) -> f64 {
    c / (1.0 + c * dt_s * inv_mass_1_kg)
}

/// Whether a film acts on a pair at surface gap `gap_m` with normal relative velocity `u_m_s`
/// (positive when the gap opens), and if so its coefficient `c` (N s/m).
#[inline(always)]
pub fn film(params: &LubricationParams, r_star_m: f64, gap_m: f64, u_m_s: f64) -> Option<f64> {
    if !(gap_m > 0.0 && gap_m < params.shell_thickness_m) {
        return None;
    }
    if !params.acts_on_separation && u_m_s >= 0.0 {
        return None;
    }
    Some(film_coefficient(
        params.viscosity_pa_s,
        r_star_m,
        gap_m,
        params.min_gap_m,
    ))
}

/// Velocity lost by a rigid sphere crossing the film from `delta` to contact, divided by its
/// impact speed, in the model's own theory (no other force): `L / St` with
/// `L = 1 + ln(delta / h_min)` and `St = m v / (6 pi mu a^2)`.
///
/// From `m dv = -c(h) dh`: `int_0^delta dh / max(h, h_min) = 1 + ln(delta / h_min)`. The same
/// loss applies on the way out when the film acts on separation. With a dry restitution
/// `e_dry` this gives `e = e_dry (1 - L/St) - L/St` and a critical Stokes number
/// `St_c = L (1 + e_dry) / e_dry`. This is the rigid-sphere result `v(h)/v0 = 1 - ln(h0/h)/St`
/// (`docs/physics.md#stokes-number-and-the-film-theory`) integrated down to the cut-off, plus the constant-coefficient layer
/// below it; gravity and the contact's own duration are left out.
pub fn rigid_sphere_log_factor(params: &LubricationParams) -> f64 {
    1.0 + (params.shell_thickness_m / params.min_gap_m).ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficient_is_constant_below_the_minimum_gap() {
        let c1 = film_coefficient(1e-3, 4e-4, 1e-7, 4e-7);
        let c2 = film_coefficient(1e-3, 4e-4, 4e-7, 4e-7);
        assert_eq!(c1, c2);
        let c3 = film_coefficient(1e-3, 4e-4, 8e-7, 4e-7);
        assert!((c3 - 0.5 * c2).abs() < 1e-15 * c2);
        let exact = 6.0 * PI * 1e-3 * 1.6e-7 / 4e-7;
        assert!((c2 - exact).abs() < 1e-14 * exact);
    }

    #[test]
    fn implicit_coefficient_never_overshoots() {
        for &x in &[1e-6, 1.0, 1e6, 1e300] {
            let (c, dt, w) = (x, 1.0, 1.0);
            let l = implicit_coefficient(c, dt, w);
            // the velocity after one step, u (1 - l dt w), stays in [0, u]
            let ratio = 1.0 - l * dt * w;
            assert!((0.0..=1.0).contains(&ratio), "x = {x}: {ratio}");
        }
    }

    #[test]
    fn film_window_and_separation_switch() {
        let mut p = LubricationParams::default();
        assert!(film(&p, 4e-4, 0.0, -1.0).is_none());
        assert!(film(&p, 4e-4, p.shell_thickness_m, -1.0).is_none());
        assert!(film(&p, 4e-4, 1e-6, 1.0).is_some());
        p.acts_on_separation = false;
        assert!(film(&p, 4e-4, 1e-6, 1.0).is_none());
        assert!(film(&p, 4e-4, 1e-6, -1.0).is_some());
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let p = LubricationParams {
            min_gap_m: 1.0,
            ..Default::default()
        };
        assert!(p.check().unwrap_err().starts_with("min_gap_m"));
        let p = LubricationParams {
            viscosity_pa_s: -1.0,
            ..Default::default()
        };
        assert!(p.check().unwrap_err().starts_with("viscosity_pa_s"));
        let p = LubricationParams {
            shell_thickness_m: f64::NAN,
            ..Default::default()
        };
        assert!(p.check().unwrap_err().starts_with("shell_thickness_m"));
        assert!(LubricationParams::default().check().is_ok());
    }
}
