//! [`crate::law::parallel_bond`] on two bonds at once, in two-lane vectors (the two-lane form of
//! the bond kernel, [`hfdem_kernels::PairKernel::TwoLane`]), for the reason given in
//! [`hfdem_kernels::x2`]: the bodies go straight from the particle arrays into registers and
//! only the results are stored, where the lane form ([`super::lanes`]) moves every input through
//! arrays in memory.
//!
//! Every lane performs exactly the floating-point operations of `parallel_bond`, in its order,
//! and selects where it branches (no fused multiply-add), so the bits are those of the scalar
//! law (the unit test checks random bonds, loaded and failing).

#[cfg(test)]
use crate::law::BondProps;
use crate::law::{BondBody, BondLoad};
use hfdem_core::BOND_THICKNESS_M;
use hfdem_kernels::x2::{pair, xy, Fx};

/// One body of each of two bonds, lane by lane.
#[derive(Debug, Clone, Copy)]
pub struct BondBodyX2 {
    /// Centre, x and y, m.
    pub x: [Fx; 2],
    /// Velocity, x and y, m/s.
    pub v: [Fx; 2],
    /// Spin, rad/s.
    pub w: Fx,
    /// Radius, m.
    pub r: Fx,
}

impl BondBodyX2 {
    /// Lane 0 from `p`, lane 1 from `q`.
    #[inline(always)]
    pub fn new(p: &BondBody, q: &BondBody) -> Self {
        Self {
            x: xy(p.x, q.x),
            v: xy(p.v, q.v),
            w: pair(p.w, q.w),
            r: pair(p.r, q.r),
        }
    }
}

/// The constants of two bonds, lane by lane (the fields of [`BondProps`]).
#[derive(Debug, Clone, Copy)]
pub struct BondPropsX2 {
    /// Bond radius, m.
    pub rb: Fx,
    /// Normal stiffness per area, Pa/m.
    pub kn: Fx,
    /// Shear stiffness per area, Pa/m.
    pub ks: Fx,
    /// Tensile strength, Pa.
    pub sc: Fx,
    /// Shear strength, Pa.
    pub tc: Fx,
    /// Moment-contribution factor.
    pub beta: Fx,
}

impl BondPropsX2 {
    /// Lane 0 from `p`, lane 1 from `q`.
    #[cfg(test)]
    pub fn new(p: &BondProps, q: &BondProps) -> Self {
        Self {
            rb: pair(p.radius_m, q.radius_m),
            kn: pair(p.normal_stiffness_pa_m, q.normal_stiffness_pa_m),
            ks: pair(p.shear_stiffness_pa_m, q.shear_stiffness_pa_m),
            sc: pair(p.tensile_strength_pa, q.tensile_strength_pa),
            tc: pair(p.shear_strength_pa, q.shear_strength_pa),
            beta: pair(p.moment_contribution, q.moment_contribution),
        }
    }
}

/// The loads of two bonds, lane by lane (the fields of [`BondLoad`]).
#[derive(Debug, Clone, Copy)]
pub struct BondLoadX2 {
    /// Normal force, N, compression positive.
    pub fn_n: Fx,
    /// Shear force, N.
    pub fs_n: Fx,
    /// Moment, N m.
    pub m_nm: Fx,
}

impl BondLoadX2 {
    /// Lane 0 from `p`, lane 1 from `q`.
    #[cfg(test)]
    pub fn new(p: &BondLoad, q: &BondLoad) -> Self {
        Self {
            fn_n: pair(p.normal_force_n, q.normal_force_n),
            fs_n: pair(p.shear_force_n, q.shear_force_n),
            m_nm: pair(p.moment_n_m, q.moment_n_m),
        }
    }

    /// Lane `l` as a [`BondLoad`].
    pub fn lane(&self, l: usize) -> BondLoad {
        BondLoad {
            normal_force_n: self.fn_n.to_array()[l],
            shear_force_n: self.fs_n.to_array()[l],
            moment_n_m: self.m_nm.to_array()[l],
        }
    }
}

/// What [`parallel_bond_x2`] gives per lane (the fields of [`crate::law::BondOutput`]).
#[derive(Debug, Clone, Copy)]
pub struct BondOutputX2 {
    /// Force on B, x and y, N.
    pub on_b: [Fx; 2],
    /// Torque on A, N m.
    pub torque_a: Fx,
    /// Torque on B, N m.
    pub torque_b: Fx,
    /// Maximum tensile stress, Pa.
    pub sigma_max_pa: Fx,
    /// Maximum shear stress, Pa.
    pub tau_max_pa: Fx,
    /// Lanes whose tensile stress reached the strength (a mask).
    pub tensile: Fx,
    /// Lanes whose shear stress reached the strength (a mask; tensile failure takes
    /// precedence).
    pub shear: Fx,
}

impl BondOutputX2 {
    /// Bit `l` set when lane `l` fails, in tension or in shear.
    #[inline(always)]
    pub fn failing(&self) -> u32 {
        (self.tensile | self.shear).to_bitmask()
    }

    /// How lane `l` fails, if it does ([`crate::law::failure`]).
    pub fn failure(&self, l: usize) -> Option<hfdem_core::CrackKind> {
        if self.tensile.to_bitmask() & (1 << l) != 0 {
            Some(hfdem_core::CrackKind::Tensile)
        } else if self.shear.to_bitmask() & (1 << l) != 0 {
            Some(hfdem_core::CrackKind::Shear)
        } else {
            None
        }
    }
}

/// [`crate::law::parallel_bond`] for two bonds; `load` is updated in place.
#[inline(always)]
pub fn parallel_bond_x2(
    p: &BondPropsX2,
    load: &mut BondLoadX2,
    a: &BondBodyX2,
    b: &BondBodyX2,
    dt: f64,
) -> BondOutputX2 {
    let zero = Fx::ZERO;
    let half = Fx::splat(0.5);
    let half_dt = Fx::splat(0.5 * dt);
    let dt = Fx::splat(dt);
    // geometry (as `geometry`)
    let (dx, dy) = (b.x[0] - a.x[0], b.x[1] - a.x[1]);
    let dist = ((dx * dx) + (dy * dy)).sqrt();
    let pos = dist.simd_gt(zero);
    let nx = pos.select(dx / dist, Fx::ONE);
    let ny = pos.select(dy / dist, zero);
    let half_gap = half * (dist - a.r - b.r);
    let (la, lb) = (a.r + half_gap, b.r + half_gap);
    // mid-step plane
    let (dvx, dvy) = (b.v[0] - a.v[0], b.v[1] - a.v[1]);
    let (mx, my) = (dx - dvx * half_dt, dy - dvy * half_dt);
    let mid_len = ((mx * mx) + (my * my)).sqrt();
    let mpos = mid_len.simd_gt(zero);
    let nmx = mpos.select(mx / mid_len, nx);
    let nmy = mpos.select(my / mid_len, ny);
    let (tmx, tmy) = (-nmy, nmx);
    let half_gap_mid = half * (mid_len - a.r - b.r);
    let (lam, lbm) = (a.r + half_gap_mid, b.r + half_gap_mid);
    // vrel = dv + spin_cross(wb, -nm lbm) - spin_cross(wa, nm lam)
    let (rbx, rby) = (-nmx * lbm, -nmy * lbm);
    let (rax, ray) = (nmx * lam, nmy * lam);
    let (wa, wb) = (a.w, b.w);
    let vx = (dvx + (-wb * rby)) - (-wa * ray);
    let vy = (dvy + (wb * rbx)) - (wa * rax);
    let rb = p.rb;
    let area = Fx::splat(2.0) * rb * Fx::splat(BOND_THICKNESS_M);
    let inertia = Fx::splat(2.0 / 3.0) * rb * rb * rb * Fx::splat(BOND_THICKNESS_M);
    let f_n = load.fn_n - p.kn * area * ((vx * nmx) + (vy * nmy)) * dt;
    let f_s = load.fs_n - p.ks * area * ((vx * tmx) + (vy * tmy)) * dt;
    let m = load.m_nm - p.kn * inertia * (wb - wa) * dt;
    *load = BondLoadX2 {
        fn_n: f_n,
        fs_n: f_s,
        m_nm: m,
    };
    // stresses (as `stresses`) and the failure rule (as `failure`)
    let sigma = -f_n / area + p.beta * m.abs() * rb / inertia;
    let tau = f_s.abs() / area;
    let tensile = sigma.simd_ge(p.sc);
    let shear = tau.simd_ge(p.tc);
    BondOutputX2 {
        // on B: Fn n + Fs t, t = (-ny, nx)
        on_b: [nx * f_n + (-ny) * f_s, ny * f_n + nx * f_s],
        torque_a: -m - la * f_s,
        torque_b: m - lb * f_s,
        sigma_max_pa: sigma,
        tau_max_pa: tau,
        tensile,
        shear,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::parallel_bond;
    use hfdem_core::DVec2;
    use hfdem_kernels::x2::unxy;

    /// Every lane must give the bits of `parallel_bond`: loads, forces, torques, stresses and
    /// the failure, over random loaded bonds of which some fail in tension or in shear.
    #[test]
    fn two_lanes_are_bit_identical_to_the_scalar_law() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut kinds = [0usize; 3];
        for round in 0..10000 {
            let mut case = || {
                let ra = 5e-4 + rnd() * 5e-4;
                let rb = 5e-4 + rnd() * 5e-4;
                let a = BondBody {
                    x: DVec2::new(rnd() * 1e-2, rnd() * 1e-2),
                    v: DVec2::new(rnd() - 0.5, rnd() - 0.5) * 10f64.powf(rnd() * 3.0 - 3.0),
                    w: (rnd() - 0.5) * 50.0,
                    r: ra,
                };
                let dir = DVec2::from_angle(rnd() * 7.0);
                let b = BondBody {
                    x: if round % 101 == 0 {
                        a.x
                    } else {
                        a.x + dir * (ra + rb + (rnd() - 0.5) * 2e-5)
                    },
                    v: DVec2::new(rnd() - 0.5, rnd() - 0.5) * 10f64.powf(rnd() * 3.0 - 3.0),
                    w: (rnd() - 0.5) * 50.0,
                    r: rb,
                };
                let p = BondProps {
                    radius_m: ra.min(rb) * (0.5 + rnd() * 0.5),
                    normal_stiffness_pa_m: 1e12 * (1.0 + rnd()),
                    shear_stiffness_pa_m: 4e11 * (1.0 + rnd()),
                    tensile_strength_pa: 1e7 * (0.5 + rnd()),
                    shear_strength_pa: 2e7 * (0.5 + rnd()),
                    moment_contribution: rnd(),
                };
                let load = BondLoad {
                    normal_force_n: (rnd() - 0.5) * 2e4,
                    shear_force_n: (rnd() - 0.5) * 2e4,
                    moment_n_m: (rnd() - 0.5) * 5.0,
                };
                (a, b, p, load)
            };
            let c = [case(), case()];
            let dt = 1e-7 * (1.0 + rnd());
            let px = BondPropsX2::new(&c[0].2, &c[1].2);
            let mut lx = BondLoadX2::new(&c[0].3, &c[1].3);
            let a = BondBodyX2::new(&c[0].0, &c[1].0);
            let b = BondBodyX2::new(&c[0].1, &c[1].1);
            let out = parallel_bond_x2(&px, &mut lx, &a, &b, dt);
            let fo = unxy(out.on_b[0], out.on_b[1]);
            for l in 0..2 {
                let (a, b, p, mut load) = c[l];
                let f = parallel_bond(&p, &mut load, &a, &b, dt);
                let bits = |x: f64| x.to_bits();
                let lane = |v: Fx| v.to_array()[l].to_bits();
                assert_eq!(
                    lane(lx.fn_n),
                    bits(load.normal_force_n),
                    "round {round} lane {l}"
                );
                assert_eq!(lane(lx.fs_n), bits(load.shear_force_n));
                assert_eq!(lane(lx.m_nm), bits(load.moment_n_m));
                assert_eq!(bits(fo[l][0]), bits(f.on_b.x), "round {round} lane {l}");
                assert_eq!(bits(fo[l][1]), bits(f.on_b.y));
                assert_eq!(lane(out.torque_a), bits(f.torque_a));
                assert_eq!(lane(out.torque_b), bits(f.torque_b));
                assert_eq!(lane(out.sigma_max_pa), bits(f.sigma_max_pa));
                assert_eq!(lane(out.tau_max_pa), bits(f.tau_max_pa));
                assert_eq!(out.failure(l), f.failure);
                assert_eq!(out.failing() & (1 << l) != 0, f.failure.is_some());
                kinds[match f.failure {
                    None => 0,
                    Some(hfdem_core::CrackKind::Tensile) => 1,
                    Some(hfdem_core::CrackKind::Shear) => 2,
                }] += 1;
            }
        }
        assert!(kinds.iter().all(|&k| k > 100), "cases {kinds:?}");
    }
}
