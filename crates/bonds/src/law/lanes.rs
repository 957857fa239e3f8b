//! [`parallel_bond`] on [`LANES`] bonds at once, through arrays (the lane form of the bond
//! kernel, run by the bond stage's drivers in an AVX-512F, AVX2 or portable build).

#[cfg(doc)]
use super::BondOutput;
#[cfg(doc)]
use super::{parallel_bond, BondProps};
use super::{BondBody, BondLoad};
use hfdem_core::{CrackKind, BOND_THICKNESS_M};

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
    use crate::law::{parallel_bond, BondProps};
    use hfdem_core::DVec2;

    fn body(x: f64, y: f64, vx: f64, vy: f64, w: f64, r: f64) -> BondBody {
        BondBody {
            x: DVec2::new(x, y),
            v: DVec2::new(vx, vy),
            w,
            r,
        }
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
