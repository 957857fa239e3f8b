//! The parallel bond as a pure pair function (Potyondy & Cundall 2004, IJRMMS 41:1329, in 2D).
//!
//! Bond between disks A and B of radii `RA`, `RB` (thickness `t = 1 m`), `n` the unit vector from
//! A to B, `t = (-n_y, n_x)` the tangent, `g = |xB - xA| - RA - RB` the gap (negative: overlap):
//!
//! ```text
//! contact point   xc = xA + (RA + g/2) n            (lever arms la = RA + g/2, lb = RB + g/2)
//! relative velocity at the contact point:
//!                 v = (vB + wB x (-lb n)) - (vA + wA x (la n))
//! section         A = 2 Rb t,  I = (2/3) Rb^3 t
//! increments      dFn = -kn_b A (v . n) dt     (= kn_b A dUn, dUn the overlap increment)
//!                 dFs = -ks_b A (v . t) dt     (dUs = v_t dt)
//!                 dM  = -kn_b I (wB - wA) dt
//! stresses        sigma_max = -Fn/A + beta |M| Rb / I      (tension positive)
//!                 tau_max   = |Fs| / A
//! failure         tensile if sigma_max >= sigma_c, else shear if tau_max >= tau_c
//! on B            F = Fn n + Fs t,   torque M - lb Fs;   on A: -F, torque -M - la Fs
//! ```
//!
//! `Fn` is compression positive, as in Potyondy & Cundall (2004), where `dFn = kn A dUn` with `dUn`
//! the increment of the overlap ("dUn is the overlap increment between particles", as a paper
//! restating their scheme puts it), so `-Fn/A` is the tensile stress and `sigma_max` is positive in
//! tension, as `docs/physics.md#bond-stresses-and-failure` states it. The failure rule (either maximum stress reaching its
//! strength breaks the bond, which is then removed with its force, moment and stiffness) follows
//! the description of PFC's linear parallel bond model (Itasca, `linearpbond`, which "corresponds
//! with the parallel-bond model of \[Potyondy2004\]"); the project's notes ask for `>=` (`docs/physics.md#bond-stresses-and-failure`), which is what is
//! used. The moment-contribution factor `beta` is PFC's (`beta = 1` gives Potyondy & Cundall).
//!
//! **Where the increments are evaluated (our choice, not in the paper).** Leapfrog gives the
//! positions `x_n` and the half-step velocities `v_(n-1/2)`, which are exactly the mean velocities
//! over the last step. The increments `v dt` are therefore projected on the contact plane of the
//! mid-step configuration, `d_mid = (xB - xA) - (vB - vA) dt/2` (its normal `n_mid`, tangent and
//! lever arms), the mid-point rule of incrementally objective updates (Hughes & Winget 1980).
//! The forces are then applied along the current `n` and `t`. With the end-of-step plane, as PFC
//! evaluates it, a pair turning rigidly at `W` would be pulled apart by `d (W dt)^2 / 2` every
//! step (an error that grows with time), and the coupling of stretching and shear would not
//! conserve energy to second order; with the mid-step plane a rigid motion changes no load to
//! round-off and the discrete energy of an undamped pair shows no drift (see the tests). The two
//! agree as `dt -> 0`.
//!
//! The shear force is stored as a scalar along `t`: in 2D that is exactly the shear-force vector
//! rotated with the contact plane. A rigid motion of the pair (common translation and rotation)
//! gives `v = 0` at the contact point and `wB - wA = 0`, so it loads nothing.
//!
//! The torques are exact moment balance: about any origin, `xA x (-F) + xB x F + torque_A +
//! torque_B = (la + lb - |xB - xA|) Fs = 0`.

use hfdem_core::{spin_cross, CrackKind, DVec2, BOND_THICKNESS_M};

// The vector forms of `parallel_bond`, internal to the crate: the bond stage's drivers run
// them, their tests check them against `parallel_bond` bit for bit.
pub(crate) mod lanes;
pub(crate) mod x2;

/// Kinematics of one bonded disk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondBody {
    /// Centre, m.
    pub x: DVec2,
    /// Velocity, m/s.
    pub v: DVec2,
    /// Spin, rad/s (counter-clockwise positive).
    pub w: f64,
    /// Radius, m.
    pub r: f64,
}

/// Constant properties of one bond.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondProps {
    /// Bond radius `Rb`, m.
    pub radius_m: f64,
    /// Normal stiffness per unit area `kn_b`, Pa/m.
    pub normal_stiffness_pa_m: f64,
    /// Shear stiffness per unit area `ks_b`, Pa/m.
    pub shear_stiffness_pa_m: f64,
    /// Tensile strength `sigma_c`, Pa.
    pub tensile_strength_pa: f64,
    /// Shear strength `tau_c`, Pa.
    pub shear_strength_pa: f64,
    /// Moment-contribution factor `beta`.
    pub moment_contribution: f64,
}

impl BondProps {
    /// Section area `A = 2 Rb t`, m^2.
    #[inline(always)]
    pub fn area_m2(&self) -> f64 {
        2.0 * self.radius_m * BOND_THICKNESS_M
    }

    /// Second moment of area `I = (2/3) Rb^3 t`, m^4.
    #[inline(always)]
    pub fn inertia_m4(&self) -> f64 {
        2.0 / 3.0 * self.radius_m * self.radius_m * self.radius_m * BOND_THICKNESS_M
    }

    /// Axial stiffness `kn_b A`, N/m.
    pub fn axial_stiffness_n_m(&self) -> f64 {
        self.normal_stiffness_pa_m * self.area_m2()
    }

    /// Shear stiffness `ks_b A`, N/m.
    pub fn shear_stiffness_n_m(&self) -> f64 {
        self.shear_stiffness_pa_m * self.area_m2()
    }

    /// Bending (relative rotation) stiffness `kn_b I`, N m/rad.
    pub fn bending_stiffness_n_m_rad(&self) -> f64 {
        self.normal_stiffness_pa_m * self.inertia_m4()
    }
}

/// The loads carried by one bond (its history).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BondLoad {
    /// Normal force, N, compression positive.
    pub normal_force_n: f64,
    /// Shear force on B along the tangent, N.
    pub shear_force_n: f64,
    /// Moment on B, N m.
    pub moment_n_m: f64,
}

/// What one bond evaluation produces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondOutput {
    /// Force on B, N (A gets the opposite).
    pub on_b: DVec2,
    /// Torque on A, N m.
    pub torque_a: f64,
    /// Torque on B, N m.
    pub torque_b: f64,
    /// Maximum tensile stress at the bond periphery, Pa.
    pub sigma_max_pa: f64,
    /// Maximum shear stress, Pa.
    pub tau_max_pa: f64,
    /// How the bond fails this step, if it does (the caller removes it and its force).
    pub failure: Option<CrackKind>,
}

/// Unit normal from A to B, and the lever arms `la`, `lb` from the centres to the contact point.
/// Coincident centres (never bonded in practice) get the normal `+x`.
#[inline(always)]
pub fn geometry(a: &BondBody, b: &BondBody) -> (DVec2, f64, f64) {
    let d = b.x - a.x;
    let dist = d.length();
    let n = if dist > 0.0 { d / dist } else { DVec2::X };
    let half_gap = 0.5 * (dist - a.r - b.r);
    (n, a.r + half_gap, b.r + half_gap)
}

/// The stresses of a bond carrying `load`: `(sigma_max, tau_max)` in Pa.
#[inline(always)]
pub fn stresses(p: &BondProps, load: &BondLoad) -> (f64, f64) {
    let area = p.area_m2();
    let sigma = -load.normal_force_n / area
        + p.moment_contribution * load.moment_n_m.abs() * p.radius_m / p.inertia_m4();
    (sigma, load.shear_force_n.abs() / area)
}

/// The failure rule: tension first (`sigma >= sigma_c`), then shear (`tau >= tau_c`).
#[inline(always)]
pub fn failure(p: &BondProps, sigma_pa: f64, tau_pa: f64) -> Option<CrackKind> {
    if sigma_pa >= p.tensile_strength_pa {
        Some(CrackKind::Tensile)
    } else if tau_pa >= p.shear_strength_pa {
        Some(CrackKind::Shear)
    } else {
        None
    }
}

/// Advances the bond by one step `dt` (updating `load`) and returns its force, torques, stresses
/// and whether it fails (see the module docs for the equations).
#[inline(always)]
pub fn parallel_bond(
    p: &BondProps,
    load: &mut BondLoad,
    a: &BondBody,
    b: &BondBody,
    dt: f64,
) -> BondOutput {
    let (n, la, lb) = geometry(a, b);
    let t = DVec2::new(-n.y, n.x);
    // The increments are projected on the contact plane of the mid-step configuration, to
    // which the half-step velocities belong (see the module docs).
    let dv = b.v - a.v;
    let mid = (b.x - a.x) - dv * (0.5 * dt);
    let mid_len = mid.length();
    let nm = if mid_len > 0.0 { mid / mid_len } else { n };
    let tm = DVec2::new(-nm.y, nm.x);
    let half_gap_mid = 0.5 * (mid_len - a.r - b.r);
    let (lam, lbm) = (a.r + half_gap_mid, b.r + half_gap_mid);
    let vrel = dv + spin_cross(b.w, -nm * lbm) - spin_cross(a.w, nm * lam);
    let area = p.area_m2();
    let inertia = p.inertia_m4();
    load.normal_force_n -= p.normal_stiffness_pa_m * area * vrel.dot(nm) * dt;
    load.shear_force_n -= p.shear_stiffness_pa_m * area * vrel.dot(tm) * dt;
    load.moment_n_m -= p.normal_stiffness_pa_m * inertia * (b.w - a.w) * dt;
    let (sigma, tau) = stresses(p, load);
    let fs = load.shear_force_n;
    BondOutput {
        on_b: n * load.normal_force_n + t * fs,
        torque_a: -load.moment_n_m - la * fs,
        torque_b: load.moment_n_m - lb * fs,
        sigma_max_pa: sigma,
        tau_max_pa: tau,
        failure: failure(p, sigma, tau),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hfdem_core::cross;

    fn props() -> BondProps {
        BondProps {
            radius_m: 1e-3,
            normal_stiffness_pa_m: 7e9 / 2e-3,
            shear_stiffness_pa_m: 7e9 / 2e-3 / 2.5,
            tensile_strength_pa: 10e6,
            shear_strength_pa: 30e6,
            moment_contribution: 1.0,
        }
    }

    fn body(x: f64, y: f64, vx: f64, vy: f64, w: f64, r: f64) -> BondBody {
        BondBody {
            x: DVec2::new(x, y),
            v: DVec2::new(vx, vy),
            w,
            r,
        }
    }

    #[test]
    fn separation_is_tension_and_approach_compression() {
        let p = props();
        let a = body(0.0, 0.0, 0.0, 0.0, 0.0, 1e-3);
        let b = body(2e-3, 0.0, 1e-3, 0.0, 0.0, 1e-3);
        let mut load = BondLoad::default();
        let out = parallel_bond(&p, &mut load, &a, &b, 1e-6);
        // B moves away: the bond pulls B back towards A (force on B along -x), tension > 0.
        assert!(out.on_b.x < 0.0 && load.normal_force_n < 0.0);
        let expect = p.normal_stiffness_pa_m * 1e-3 * 1e-6; // kn v dt, Pa
        assert!((out.sigma_max_pa - expect).abs() <= 1e-12 * expect);
        let b = body(2e-3, 0.0, -1e-3, 0.0, 0.0, 1e-3);
        let mut load = BondLoad::default();
        let out = parallel_bond(&p, &mut load, &a, &b, 1e-6);
        assert!(out.on_b.x > 0.0 && out.sigma_max_pa < 0.0);
    }

    #[test]
    fn rigid_motion_loads_nothing() {
        let p = props();
        // A discrete rigid motion, as leapfrog sees it: the pair turned by W dt about its
        // midpoint and translated by c dt during the last step; the half-step velocities are the
        // chords over dt and both spins are W.
        let (om, c, dt) = (5.0f64, DVec2::new(3.0, -2.0), 1e-6f64);
        let mid = DVec2::new(1e-3, 0.0);
        let now = [DVec2::new(0.0, 0.0), DVec2::new(2e-3, 0.0)];
        let (sn, cs) = (-om * dt).sin_cos();
        let rot = |r: DVec2| DVec2::new(cs * r.x - sn * r.y, sn * r.x + cs * r.y);
        let before = now.map(|x| mid - c * dt + rot(x - mid));
        let v = [0, 1].map(|q| (now[q] - before[q]) / dt);
        let a = body(now[0].x, now[0].y, v[0].x, v[0].y, om, 1e-3);
        let b = body(now[1].x, now[1].y, v[1].x, v[1].y, om, 1e-3);
        let mut load = BondLoad::default();
        let out = parallel_bond(&p, &mut load, &a, &b, dt);
        // Exact up to the rounding of the chord velocities, ulp(1e-3 m) / dt = 2e-13 m/s, which
        // is kn A 2e-13 m/s dt = 1.4e-9 N (the shear adds the chord-versus-arc term
        // ks A |d| W (W dt)^2 / 12 dt = 3e-11 N). A relative sliding of 1e-2 m/s would give 7e-5 N.
        assert!(load.normal_force_n.abs() < 2e-9, "{load:?}");
        assert!(load.shear_force_n.abs() < 2e-9, "{load:?}");
        assert_eq!(load.moment_n_m, 0.0);
        assert!(out.failure.is_none());
    }

    #[test]
    fn forces_and_moments_balance_about_any_origin() {
        let p = props();
        let a = body(0.3, -0.1, 0.2, 0.7, -40.0, 1.1e-3);
        let b = body(0.3 + 1.5e-3, -0.1 + 1.2e-3, -0.4, 0.1, 25.0, 0.9e-3);
        let mut load = BondLoad {
            normal_force_n: 120.0,
            shear_force_n: -35.0,
            moment_n_m: 0.02,
        };
        let out = parallel_bond(&p, &mut load, &a, &b, 1e-6);
        for origin in [DVec2::ZERO, DVec2::new(10.0, -3.0), DVec2::new(-1e3, 2e3)] {
            let m = cross(a.x - origin, -out.on_b)
                + cross(b.x - origin, out.on_b)
                + out.torque_a
                + out.torque_b;
            let scale = out.on_b.length() * ((a.x - origin).length() + (b.x - origin).length())
                + out.torque_a.abs()
                + out.torque_b.abs();
            assert!(
                m.abs() <= 8.0 * f64::EPSILON * scale,
                "moment {m} scale {scale}"
            );
        }
    }

    #[test]
    fn breaks_at_the_strength_and_not_a_hair_below() {
        let p = props();
        let area = p.area_m2();
        let below = BondLoad {
            normal_force_n: -(p.tensile_strength_pa * area) * (1.0 - 1e-12),
            ..Default::default()
        };
        let (s, t) = stresses(&p, &below);
        assert!(s < p.tensile_strength_pa);
        assert_eq!(failure(&p, s, t), None);
        // The stress exactly at the strength (the largest float below it is one ulp lower).
        assert_eq!(
            failure(&p, p.tensile_strength_pa, 0.0),
            Some(CrackKind::Tensile)
        );
        let hair = f64::from_bits(p.tensile_strength_pa.to_bits() - 1);
        assert_eq!(failure(&p, hair, 0.0), None);
        assert_eq!(
            failure(&p, 0.0, p.shear_strength_pa),
            Some(CrackKind::Shear)
        );
        let hair = f64::from_bits(p.shear_strength_pa.to_bits() - 1);
        assert_eq!(failure(&p, 0.0, hair), None);
        // Tension wins when both are reached.
        assert_eq!(
            failure(&p, p.tensile_strength_pa, p.shear_strength_pa),
            Some(CrackKind::Tensile)
        );
    }

    #[test]
    fn the_moment_adds_tension_scaled_by_beta() {
        let mut p = props();
        let load = BondLoad {
            moment_n_m: -2.0,
            ..Default::default()
        };
        let full = stresses(&p, &load).0;
        assert!((full - 2.0 * p.radius_m / p.inertia_m4()).abs() <= 1e-9 * full);
        p.moment_contribution = 0.5;
        assert!((stresses(&p, &load).0 - 0.5 * full).abs() <= 1e-9 * full);
    }
}
