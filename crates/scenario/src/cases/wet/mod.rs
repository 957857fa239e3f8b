//! The immersed cases: particles colliding through a viscous fluid with the lubrication film
//! of `hfdem-lubrication` (`restitution-wet`: a sphere on a wall; `two-sphere-collision`: two
//! spheres head on), and what they share: the fluid checks, the e(St) figure.

pub mod restitution_wet;
pub mod two_sphere_collision;

use crate::format::{Check, TopLevel};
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

/// The fluid fields of the immersed cases: a finite density >= 0, and a sphere when the drag
/// (a sphere's law) is on.
pub(crate) fn fluid_checks(c: &mut Check, fluid_drag: bool, rho_f: f64, shape: ParticleShape) {
    c.range(
        "setup.fluid_density_kg_m3",
        rho_f,
        rho_f >= 0.0,
        ">= 0 kg/m^3",
    );
    if fluid_drag && shape != ParticleShape::Sphere {
        c.error(
            "setup.shape".into(),
            format!("{shape:?}"),
            "Sphere when setup.fluid_drag is true (the drag law is a sphere's)".into(),
        );
    }
}
