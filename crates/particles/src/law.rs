//! The linear contact law as a pure pair function (PFC2D linear model with dashpots).
//!
//! Equations (thesis T2.1-T2.8; Itasca PFC2D linear model; Cundall & Strack 1979):
//! - normal: `Fn = kn d - cn vn`, `d` the overlap, `vn` the normal relative velocity
//!   (negative when approaching), `kn = knA knB / (knA + knB)`;
//! - viscous dashpots: `cn = 2 beta_n sqrt(m* kn)`, `cs = 2 beta_s sqrt(m* ks)`,
//!   `m* = mA mB / (mA + mB)` (the particle mass against a wall);
//! - shear: `Fs <- rot(Fs) - ks vt dt` (incremental, history rotated into the new contact plane),
//!   Coulomb slip `|Fs| <= mu kn d`; the shear dashpot acts only while not slipping;
//! - the dashpot is "full" (PFC mode 0): the total normal force may turn tensile at the end of a
//!   damped impact, which is what makes `e = exp(-pi beta / sqrt(1 - beta^2))` exact.
//!
//! Energy booked per step: dashpot work `-(Fd . v_rel) dt` and slip work
//! `(|Fs_trial| - |Fs|) |Fs| / ks` (the elastic shear energy lost when the force is capped).

use hfdem_core::{cross, spin_cross, DVec2};

// The vector forms of `linear_pair`, internal to the crate: the contact stage's drivers run
// them, their tests check them against `linear_pair` bit for bit.
pub(crate) mod lanes;
pub(crate) mod x2;

/// Contact parameters of a pair of materials, mixed once per material pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MixedLaw {
    /// Normal stiffness in series, N/m.
    pub kn: f64,
    /// Shear stiffness in series, N/m.
    pub ks: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// `2 beta_n sqrt(kn)`: times `sqrt(m*)` gives the normal dashpot, N s/m.
    pub cn_per_sqrt_mass: f64,
    /// `2 beta_s sqrt(ks)`: times `sqrt(m*)` gives the shear dashpot, N s/m.
    pub cs_per_sqrt_mass: f64,
}

impl MixedLaw {
    /// True when the law has no dashpot (`cn = cs = 0`): the bonded rock's contacts, damped
    /// locally instead.
    pub fn undamped(&self) -> bool {
        self.cn_per_sqrt_mass == 0.0 && self.cs_per_sqrt_mass == 0.0
    }

    /// Mixes two materials' stiffnesses in series and takes the smaller friction.
    pub fn new(
        a: &hfdem_core::Material,
        b: &hfdem_core::Material,
        normal_damping_ratio: f64,
        shear_damping_ratio: f64,
    ) -> Self {
        let (kn, ks, mu) = a.mix(b);
        Self {
            kn,
            ks,
            mu,
            cn_per_sqrt_mass: 2.0 * normal_damping_ratio * kn.sqrt(),
            cs_per_sqrt_mass: 2.0 * shear_damping_ratio * ks.sqrt(),
        }
    }
}

/// Kinematics of one side of a contact.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    /// Centre (for a wall: the closest point), m.
    pub x: DVec2,
    /// Velocity, m/s.
    pub v: DVec2,
    /// Spin, rad/s.
    pub w: f64,
    /// Radius (0 for a wall point), m.
    pub r: f64,
    /// Inverse mass, 1/kg (0 for walls and fixed particles).
    pub inv_m: f64,
}

/// What one contact evaluation produces.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairForce {
    /// Force on body `b` (body `a` gets the opposite), N.
    pub on_b: DVec2,
    /// Torque on `a`, N m.
    pub torque_a: f64,
    /// Torque on `b`, N m.
    pub torque_b: f64,
    /// Overlap, m (negative: gap).
    pub overlap: f64,
    /// Energy dissipated by the dashpots this step, J.
    pub damping_j: f64,
    /// Energy dissipated by slip this step, J.
    pub friction_j: f64,
}

/// Evaluates the linear contact between `a` and `b`, updating the shear history `shear`
/// (the shear force on `b`). A pair that does not overlap gets zero force and loses its history.
#[inline(always)]
pub fn linear_pair(law: &MixedLaw, a: &Body, b: &Body, shear: &mut DVec2, dt: f64) -> PairForce {
    let d = b.x - a.x;
    let dist2 = d.length_squared();
    let rsum = a.r + b.r;
    if dist2 >= rsum * rsum || dist2 == 0.0 {
        *shear = DVec2::ZERO;
        return PairForce {
            overlap: rsum - dist2.sqrt(),
            ..Default::default()
        };
    }
    let dist = dist2.sqrt();
    let n = d / dist;
    let overlap = rsum - dist;
    let la = a.r - 0.5 * overlap;
    let lb = b.r - 0.5 * overlap;
    let va = a.v + spin_cross(a.w, n * la);
    let vb = b.v + spin_cross(b.w, -n * lb);
    let vrel = vb - va;
    let vn = vrel.dot(n);
    let vt = vrel - n * vn;
    let inv_sum = a.inv_m + b.inv_m;
    let sqrt_m = if inv_sum > 0.0 {
        (1.0 / inv_sum).sqrt()
    } else {
        0.0
    };
    let fn_elastic = law.kn * overlap;
    let fn_damp = -law.cn_per_sqrt_mass * sqrt_m * vn;
    // Rotate the shear history into the current tangent plane, keeping its magnitude.
    let mut fs = *shear;
    let old = fs.length_squared();
    if old > 0.0 {
        fs -= n * fs.dot(n);
        let new = fs.length_squared();
        if new > 0.0 {
            fs *= (old / new).sqrt();
        }
    }
    fs -= vt * (law.ks * dt);
    let limit = law.mu * fn_elastic.max(0.0);
    let mag2 = fs.length_squared();
    let mut friction_j = 0.0;
    let mut fs_damp = DVec2::ZERO;
    if mag2 > limit * limit {
        let mag = mag2.sqrt();
        if law.ks > 0.0 {
            friction_j = (mag - limit) * limit / law.ks;
        }
        fs *= limit / mag;
    } else {
        fs_damp = -vt * (law.cs_per_sqrt_mass * sqrt_m);
    }
    *shear = fs;
    let tangential = fs + fs_damp;
    let on_b = n * (fn_elastic + fn_damp) + tangential;
    let m = cross(n, tangential);
    let damping_j = -(fn_damp * vn + fs_damp.dot(vt)) * dt;
    PairForce {
        on_b,
        torque_a: -la * m,
        torque_b: -lb * m,
        overlap,
        damping_j,
        friction_j,
    }
}

/// A random pair for the tests of the vector forms: touching, separated or slipping, with a
/// fresh or an old shear history; every 97th round coincident centres, every 53rd a zero radius
/// (a wall point), sometimes infinite masses.
#[cfg(test)]
pub(crate) fn random_pair(rnd: &mut impl FnMut() -> f64, round: usize) -> (Body, Body, DVec2) {
    let a = Body {
        x: DVec2::new(rnd() * 1e-3, rnd() * 1e-3),
        v: DVec2::new(rnd() - 0.5, rnd() - 0.5) * 10f64.powf(rnd() * 4.0 - 3.0),
        w: (rnd() - 0.5) * 100.0,
        r: 5e-4 + rnd() * 5e-4,
        inv_m: if rnd() < 0.1 { 0.0 } else { 1e5 + rnd() * 1e5 },
    };
    let dir = DVec2::from_angle(rnd() * 7.0);
    let r = 5e-4 + rnd() * 5e-4;
    let gap = (rnd() - 0.7) * 1e-4;
    let b = Body {
        x: if round.is_multiple_of(97) {
            a.x
        } else {
            a.x + dir * (a.r + r + gap)
        },
        v: DVec2::new(rnd() - 0.5, rnd() - 0.5) * 10f64.powf(rnd() * 4.0 - 3.0),
        w: (rnd() - 0.5) * 100.0,
        r: if round.is_multiple_of(53) { 0.0 } else { r },
        inv_m: if rnd() < 0.05 { 0.0 } else { 1e5 + rnd() * 1e5 },
    };
    let hist = if rnd() < 0.2 {
        DVec2::ZERO
    } else {
        DVec2::from_angle(rnd() * 7.0) * rnd() * 1e-2
    };
    (a, b, hist)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> MixedLaw {
        let m = hfdem_core::Material::default();
        MixedLaw::new(&m, &m, 0.2, 0.2)
    }

    #[test]
    fn equal_and_opposite_with_zero_total_moment() {
        let a = Body {
            x: DVec2::new(0.0, 0.0),
            v: DVec2::new(0.3, -0.1),
            w: 5.0,
            r: 1e-3,
            inv_m: 1e5,
        };
        let b = Body {
            x: DVec2::new(1.9e-3, 2e-4),
            v: DVec2::new(-0.2, 0.4),
            w: -3.0,
            r: 1e-3,
            inv_m: 2e5,
        };
        let mut hist = DVec2::new(0.0, 1e-3);
        let f = linear_pair(&law(), &a, &b, &mut hist, 1e-6);
        assert!(f.overlap > 0.0);
        // moment about the origin of (-F at a, F at b) plus the torques is zero
        let total = cross(a.x, -f.on_b) + cross(b.x, f.on_b) + f.torque_a + f.torque_b;
        let scale = f.on_b.length() * 2e-3;
        assert!(total.abs() <= 1e-12 * scale, "moment {total} vs {scale}");
    }

    #[test]
    fn separated_pair_has_no_force_and_forgets_history() {
        let a = Body {
            x: DVec2::ZERO,
            v: DVec2::ZERO,
            w: 0.0,
            r: 1e-3,
            inv_m: 1.0,
        };
        let b = Body {
            x: DVec2::new(2.1e-3, 0.0),
            ..a
        };
        let mut hist = DVec2::new(0.0, 1.0);
        let f = linear_pair(&law(), &a, &b, &mut hist, 1e-6);
        assert_eq!(f.on_b, DVec2::ZERO);
        assert_eq!(hist, DVec2::ZERO);
        assert!((f.overlap + 1e-4).abs() < 1e-15);
    }

    #[test]
    fn slip_caps_shear_at_coulomb_limit() {
        let l = law();
        let a = Body {
            x: DVec2::ZERO,
            v: DVec2::ZERO,
            w: 0.0,
            r: 1e-3,
            inv_m: 1e5,
        };
        let b = Body {
            x: DVec2::new(1.99e-3, 0.0),
            v: DVec2::new(0.0, 10.0),
            w: 0.0,
            r: 1e-3,
            inv_m: 1e5,
        };
        let mut hist = DVec2::ZERO;
        let f = linear_pair(&l, &a, &b, &mut hist, 1e-5);
        let fn_el = l.kn * 1e-5;
        assert!((hist.length() - l.mu * fn_el).abs() < 1e-9 * fn_el);
        assert!(f.friction_j > 0.0);
    }
}
