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

/// Number of bonds evaluated together by [`parallel_bond_lanes`]: small enough for the L1 cache,
/// large enough for the vector loops.
pub const LANES: usize = 16;

/// The two bodies of [`LANES`] bonds, one lane per bond (structure of lanes).
#[derive(Debug, Clone, Copy, Default)]
pub struct BodyLanes {
    /// Centre of `a`, x, m.
    pub ax: [f64; LANES],
    /// Centre of `a`, y, m.
    pub ay: [f64; LANES],
    /// Velocity of `a`, x, m/s.
    pub avx: [f64; LANES],
    /// Velocity of `a`, y, m/s.
    pub avy: [f64; LANES],
    /// Spin of `a`, rad/s.
    pub aw: [f64; LANES],
    /// Radius of `a`, m.
    pub ar: [f64; LANES],
    /// Centre of `b`, x, m.
    pub bx: [f64; LANES],
    /// Centre of `b`, y, m.
    pub by: [f64; LANES],
    /// Velocity of `b`, x, m/s.
    pub bvx: [f64; LANES],
    /// Velocity of `b`, y, m/s.
    pub bvy: [f64; LANES],
    /// Spin of `b`, rad/s.
    pub bw: [f64; LANES],
    /// Radius of `b`, m.
    pub br: [f64; LANES],
}

impl BodyLanes {
    /// Fills lane `l` from two bodies.
    #[inline(always)]
    pub fn set(&mut self, l: usize, a: &BondBody, b: &BondBody) {
        self.ax[l] = a.x.x;
        self.ay[l] = a.x.y;
        self.avx[l] = a.v.x;
        self.avy[l] = a.v.y;
        self.aw[l] = a.w;
        self.ar[l] = a.r;
        self.bx[l] = b.x.x;
        self.by[l] = b.x.y;
        self.bvx[l] = b.v.x;
        self.bvy[l] = b.v.y;
        self.bw[l] = b.w;
        self.br[l] = b.r;
    }
}

/// The constants of [`LANES`] bonds ([`BondProps`] by field), read in place from the bond list.
#[derive(Debug, Clone, Copy)]
pub struct PropLanes<'a> {
    /// [`BondProps::radius_m`].
    pub rb: &'a [f64; LANES],
    /// [`BondProps::normal_stiffness_pa_m`].
    pub kn: &'a [f64; LANES],
    /// [`BondProps::shear_stiffness_pa_m`].
    pub ks: &'a [f64; LANES],
    /// [`BondProps::tensile_strength_pa`].
    pub sc: &'a [f64; LANES],
    /// [`BondProps::shear_strength_pa`].
    pub tc: &'a [f64; LANES],
    /// [`BondProps::moment_contribution`].
    pub beta: &'a [f64; LANES],
}

/// The loads of [`LANES`] bonds before the step ([`BondLoad`] by field).
#[derive(Debug, Clone, Copy)]
pub struct LoadLanes<'a> {
    /// [`BondLoad::normal_force_n`].
    pub fn_n: &'a [f64; LANES],
    /// [`BondLoad::shear_force_n`].
    pub fs_n: &'a [f64; LANES],
    /// [`BondLoad::moment_n_m`].
    pub m_nm: &'a [f64; LANES],
}

/// Outputs of [`parallel_bond_lanes`], one lane per bond: the loads after the step and the
/// fields of [`BondOutput`].
#[derive(Debug, Clone, Copy, Default)]
pub struct BondLanesOut {
    /// Normal force after the step, N.
    pub fn_n: [f64; LANES],
    /// Shear force after the step, N.
    pub fs_n: [f64; LANES],
    /// Moment after the step, N m.
    pub m_nm: [f64; LANES],
    /// Force on `b`, x, N.
    pub fx: [f64; LANES],
    /// Force on `b`, y, N.
    pub fy: [f64; LANES],
    /// Torque on `a`, N m.
    pub ta: [f64; LANES],
    /// Torque on `b`, N m.
    pub tb: [f64; LANES],
    /// Maximum tensile stress, Pa.
    pub sigma: [f64; LANES],
    /// Maximum shear stress, Pa.
    pub tau: [f64; LANES],
    /// Failure: 0 none, 1 tensile, 2 shear ([`BondLanesOut::failure`]).
    pub fail: [u8; LANES],
}

impl BondLanesOut {
    /// The failure of lane `l`, as [`BondOutput::failure`].
    #[inline(always)]
    pub fn failure(&self, l: usize) -> Option<CrackKind> {
        match self.fail[l] {
            1 => Some(CrackKind::Tensile),
            2 => Some(CrackKind::Shear),
            _ => None,
        }
    }

    /// The loads of lane `l` after the step.
    #[inline(always)]
    pub fn load(&self, l: usize) -> BondLoad {
        BondLoad {
            normal_force_n: self.fn_n[l],
            shear_force_n: self.fs_n[l],
            moment_n_m: self.m_nm[l],
        }
    }
}

/// [`parallel_bond`] for [`LANES`] bonds at once: the same operations in the same order
/// (no fused multiply-add), written as loops over the lanes so that they vectorise; every lane
/// gives the bits [`parallel_bond`] gives for that bond (tested).
#[inline(always)]
pub fn parallel_bond_lanes(
    b: &BodyLanes,
    p: &PropLanes<'_>,
    load: &LoadLanes<'_>,
    dt: f64,
    out: &mut BondLanesOut,
) {
    let half_dt = 0.5 * dt;
    for l in 0..LANES {
        // geometry (as `geometry`)
        let (dx, dy) = (b.bx[l] - b.ax[l], b.by[l] - b.ay[l]);
        let dist = ((dx * dx) + (dy * dy)).sqrt();
        let pos = dist > 0.0;
        let nx = if pos { dx / dist } else { 1.0 };
        let ny = if pos { dy / dist } else { 0.0 };
        let half_gap = 0.5 * (dist - b.ar[l] - b.br[l]);
        let (la, lb) = (b.ar[l] + half_gap, b.br[l] + half_gap);
        // mid-step plane
        let (dvx, dvy) = (b.bvx[l] - b.avx[l], b.bvy[l] - b.avy[l]);
        let (mx, my) = (dx - dvx * half_dt, dy - dvy * half_dt);
        let mid_len = ((mx * mx) + (my * my)).sqrt();
        let mpos = mid_len > 0.0;
        let nmx = if mpos { mx / mid_len } else { nx };
        let nmy = if mpos { my / mid_len } else { ny };
        let (tmx, tmy) = (-nmy, nmx);
        let half_gap_mid = 0.5 * (mid_len - b.ar[l] - b.br[l]);
        let (lam, lbm) = (b.ar[l] + half_gap_mid, b.br[l] + half_gap_mid);
        // vrel = dv + spin_cross(wb, -nm lbm) - spin_cross(wa, nm lam)
        let (rbx, rby) = (-nmx * lbm, -nmy * lbm);
        let (rax, ray) = (nmx * lam, nmy * lam);
        let (wa, wb) = (b.aw[l], b.bw[l]);
        let vx = (dvx + (-wb * rby)) - (-wa * ray);
        let vy = (dvy + (wb * rbx)) - (wa * rax);
        let rb = p.rb[l];
        let area = 2.0 * rb * BOND_THICKNESS_M;
        let inertia = 2.0 / 3.0 * rb * rb * rb * BOND_THICKNESS_M;
        let (kn, ks) = (p.kn[l], p.ks[l]);
        let f_n = load.fn_n[l] - kn * area * ((vx * nmx) + (vy * nmy)) * dt;
        let f_s = load.fs_n[l] - ks * area * ((vx * tmx) + (vy * tmy)) * dt;
        let m = load.m_nm[l] - kn * inertia * (wb - wa) * dt;
        out.fn_n[l] = f_n;
        out.fs_n[l] = f_s;
        out.m_nm[l] = m;
        // stresses (as `stresses`) and the failure rule (as `failure`)
        let sigma = -f_n / area + p.beta[l] * m.abs() * rb / inertia;
        let tau = f_s.abs() / area;
        out.sigma[l] = sigma;
        out.tau[l] = tau;
        let tensile = sigma >= p.sc[l];
        let shear = tau >= p.tc[l];
        out.fail[l] = if tensile {
            1
        } else if shear {
            2
        } else {
            0
        };
        // on B: Fn n + Fs t, t = (-ny, nx)
        out.fx[l] = nx * f_n + (-ny) * f_s;
        out.fy[l] = ny * f_n + nx * f_s;
        out.ta[l] = -m - la * f_s;
        out.tb[l] = m - lb * f_s;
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

    #[test]
    fn lanes_give_the_bits_of_the_scalar_law() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut u = |a: f64, b: f64| a + (b - a) * rng.random::<f64>();
        for round in 0..200 {
            let mut lanes = BodyLanes::default();
            let mut cases = Vec::new();
            let [mut rb, mut kn, mut ks, mut sc, mut tc, mut beta, mut f0, mut s0, mut m0] =
                [[0.0; LANES]; 9];
            for l in 0..LANES {
                let ra = u(0.5e-3, 1.5e-3);
                let rb_ = u(0.5e-3, 1.5e-3);
                let dir = u(0.0, std::f64::consts::TAU);
                let d = if round == 0 && l == 0 {
                    0.0 // coincident centres: the +x normal
                } else {
                    (ra + rb_) * u(0.98, 1.02)
                };
                let same = round == 0 && l == 0;
                let a = body(
                    u(-1.0, 1.0),
                    u(-1.0, 1.0),
                    u(-1.0, 1.0),
                    u(-1.0, 1.0),
                    u(-50.0, 50.0),
                    ra,
                );
                let b = body(
                    a.x.x + d * dir.cos(),
                    a.x.y + d * dir.sin(),
                    if same { a.v.x } else { u(-1.0, 1.0) },
                    if same { a.v.y } else { u(-1.0, 1.0) },
                    u(-50.0, 50.0),
                    rb_,
                );
                let p = BondProps {
                    radius_m: u(0.5, 1.0) * ra.min(rb_),
                    normal_stiffness_pa_m: u(1e12, 1e13),
                    shear_stiffness_pa_m: u(1e11, 1e13),
                    tensile_strength_pa: u(1e6, 2e7),
                    shear_strength_pa: u(1e6, 4e7),
                    moment_contribution: u(0.0, 1.0),
                };
                let load = BondLoad {
                    normal_force_n: u(-2e4, 2e4),
                    shear_force_n: u(-2e4, 2e4),
                    moment_n_m: u(-5.0, 5.0),
                };
                lanes.set(l, &a, &b);
                (rb[l], kn[l], ks[l], sc[l], tc[l], beta[l]) = (
                    p.radius_m,
                    p.normal_stiffness_pa_m,
                    p.shear_stiffness_pa_m,
                    p.tensile_strength_pa,
                    p.shear_strength_pa,
                    p.moment_contribution,
                );
                (f0[l], s0[l], m0[l]) = (load.normal_force_n, load.shear_force_n, load.moment_n_m);
                cases.push((a, b, p, load));
            }
            let props = PropLanes {
                rb: &rb,
                kn: &kn,
                ks: &ks,
                sc: &sc,
                tc: &tc,
                beta: &beta,
            };
            let loads = LoadLanes {
                fn_n: &f0,
                fs_n: &s0,
                m_nm: &m0,
            };
            let dt = u(1e-8, 1e-6);
            let mut out = BondLanesOut::default();
            parallel_bond_lanes(&lanes, &props, &loads, dt, &mut out);
            for (l, (a, b, p, mut load)) in cases.into_iter().enumerate() {
                let o = parallel_bond(&p, &mut load, &a, &b, dt);
                let bits = |x: f64| x.to_bits();
                assert_eq!(bits(out.fn_n[l]), bits(load.normal_force_n), "lane {l}");
                assert_eq!(bits(out.fs_n[l]), bits(load.shear_force_n), "lane {l}");
                assert_eq!(bits(out.m_nm[l]), bits(load.moment_n_m), "lane {l}");
                assert_eq!(bits(out.fx[l]), bits(o.on_b.x), "lane {l}");
                assert_eq!(bits(out.fy[l]), bits(o.on_b.y), "lane {l}");
                assert_eq!(bits(out.ta[l]), bits(o.torque_a), "lane {l}");
                assert_eq!(bits(out.tb[l]), bits(o.torque_b), "lane {l}");
                assert_eq!(bits(out.sigma[l]), bits(o.sigma_max_pa), "lane {l}");
                assert_eq!(bits(out.tau[l]), bits(o.tau_max_pa), "lane {l}");
                assert_eq!(out.failure(l), o.failure, "lane {l}");
            }
        }
    }
}
