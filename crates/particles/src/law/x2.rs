//! [`crate::law::linear_pair`] on two pairs at once, in two-lane vectors (the two-lane form of
//! the contact kernel, [`hfdem_kernels::PairKernel::TwoLane`]; why it exists next to the lane
//! form: [`hfdem_kernels::x2`]).
//!
//! Every lane performs exactly the floating-point operations of `linear_pair`, in its order, and
//! selects where it branches, so the bits are those of the scalar law (the unit test checks
//! random touching, separated, slipping, fresh and infinite-mass pairs). No fused multiply-add
//! is used.

use crate::law::{Body, MixedLaw};
use hfdem_kernels::x2::{pair, xy, Fx};

/// One body of each of the two pairs, lane by lane.
#[derive(Debug, Clone, Copy)]
pub struct BodyX2 {
    /// Centre, x and y, m.
    pub x: [Fx; 2],
    /// Velocity, x and y, m/s.
    pub v: [Fx; 2],
    /// Spin, rad/s.
    pub w: Fx,
    /// Radius, m.
    pub r: Fx,
    /// Inverse mass, 1/kg.
    pub inv_m: Fx,
}

impl BodyX2 {
    /// Lane 0 from `p`, lane 1 from `q`.
    #[inline(always)]
    pub fn new(p: &Body, q: &Body) -> Self {
        Self {
            x: xy(p.x, q.x),
            v: xy(p.v, q.v),
            w: pair(p.w, q.w),
            r: pair(p.r, q.r),
            inv_m: pair(p.inv_m, q.inv_m),
        }
    }
}

/// The law of each of the two pairs, lane by lane (the fields of [`MixedLaw`]).
#[derive(Debug, Clone, Copy)]
pub struct LawX2 {
    /// Normal stiffness, N/m.
    pub kn: Fx,
    /// Shear stiffness, N/m.
    pub ks: Fx,
    /// Friction coefficient.
    pub mu: Fx,
    /// Normal dashpot per sqrt(kg).
    pub cn: Fx,
    /// Shear dashpot per sqrt(kg).
    pub cs: Fx,
}

impl LawX2 {
    /// Lane 0 from `p`, lane 1 from `q`.
    #[inline(always)]
    pub fn new(p: &MixedLaw, q: &MixedLaw) -> Self {
        Self {
            kn: pair(p.kn, q.kn),
            ks: pair(p.ks, q.ks),
            mu: pair(p.mu, q.mu),
            cn: pair(p.cn_per_sqrt_mass, q.cn_per_sqrt_mass),
            cs: pair(p.cs_per_sqrt_mass, q.cs_per_sqrt_mass),
        }
    }

    /// Both lanes from `m`.
    pub fn splat(m: &MixedLaw) -> Self {
        Self::new(m, m)
    }
}

/// What [`linear_pair_x2`] gives per lane (the fields of [`crate::law::PairForce`]).
#[derive(Debug, Clone, Copy)]
pub struct PairForceX2 {
    /// Force on `b`, x and y, N.
    pub on_b: [Fx; 2],
    /// Torque on `a`, N m.
    pub torque_a: Fx,
    /// Torque on `b`, N m.
    pub torque_b: Fx,
    /// Overlap, m (negative: gap).
    pub overlap: Fx,
    /// Dashpot work this step, J.
    pub damping_j: Fx,
    /// Slip work this step, J.
    pub friction_j: Fx,
}

/// [`crate::law::linear_pair`] for two pairs; `shear` (x and y) is the history, updated in
/// place.
///
/// `DAMPED = false` may be used only when all lanes have `cn = cs = 0` ([`MixedLaw::undamped`]).
/// It then skips the effective mass `sqrt(m*)`, which only multiplies the zero dashpot
/// constants: `(-0 * s) * vn` and `0 * s` have the same bits for every finite `s >= 0`, so the
/// results are those of the damped form whenever `m*` is finite.
#[inline(always)]
pub fn linear_pair_x2<const DAMPED: bool>(
    law: &LawX2,
    a: &BodyX2,
    b: &BodyX2,
    shear: &mut [Fx; 2],
    dt: f64,
) -> PairForceX2 {
    let zero = Fx::ZERO;
    let half = Fx::splat(0.5);
    let dt = Fx::splat(dt);
    let dx = b.x[0] - a.x[0];
    let dy = b.x[1] - a.x[1];
    let dist2 = dx * dx + dy * dy;
    let rsum = a.r + b.r;
    // `linear_pair` returns early when `dist2 >= rsum^2 || dist2 == 0`.
    let apart = dist2.simd_ge(rsum * rsum) | dist2.simd_eq(zero);
    let dist = dist2.sqrt();
    let overlap = rsum - dist;
    let nx = dx / dist;
    let ny = dy / dist;
    let la = a.r - half * overlap;
    let lb = b.r - half * overlap;
    // va = a.v + spin_cross(a.w, n la), vb = b.v + spin_cross(b.w, -n lb)
    let (rax, ray) = (nx * la, ny * la);
    let vax = a.v[0] + -a.w * ray;
    let vay = a.v[1] + a.w * rax;
    let (rbx, rby) = (-nx * lb, -ny * lb);
    let vbx = b.v[0] + -b.w * rby;
    let vby = b.v[1] + b.w * rbx;
    let vrx = vbx - vax;
    let vry = vby - vay;
    let vn = vrx * nx + vry * ny;
    let vtx = vrx - nx * vn;
    let vty = vry - ny * vn;
    let sqrt_m = if DAMPED {
        let inv_sum = a.inv_m + b.inv_m;
        inv_sum
            .simd_gt(zero)
            .select((Fx::ONE / inv_sum).sqrt(), zero)
    } else {
        Fx::ONE
    };
    let fn_el = law.kn * overlap;
    let fn_d = -law.cn * sqrt_m * vn;
    // Rotate the history into the tangent plane, keeping its magnitude.
    let [hx, hy] = *shear;
    let old = hx * hx + hy * hy;
    let d = hx * nx + hy * ny;
    let rx = hx - nx * d;
    let ry = hy - ny * d;
    let new = rx * rx + ry * ry;
    let s = (old / new).sqrt();
    let turned = new.simd_gt(zero);
    let (qx, qy) = (turned.select(rx * s, rx), turned.select(ry * s, ry));
    let had = old.simd_gt(zero);
    let (hx, hy) = (had.select(qx, hx), had.select(qy, hy));
    let kdt = law.ks * dt;
    let mut fsx = hx - vtx * kdt;
    let mut fsy = hy - vty * kdt;
    let limit = law.mu * fn_el.max(zero);
    let mag2 = fsx * fsx + fsy * fsy;
    let slip = mag2.simd_gt(limit * limit);
    let mut friction_j = zero;
    if (slip & !apart).any() {
        let mag = mag2.sqrt();
        let f = law
            .ks
            .simd_gt(zero)
            .select((mag - limit) * limit / law.ks, zero);
        let q = limit / mag;
        friction_j = slip.select(f, zero);
        fsx = slip.select(fsx * q, fsx);
        fsy = slip.select(fsy * q, fsy);
    }
    let c = law.cs * sqrt_m;
    let dfx = slip.select(zero, -vtx * c);
    let dfy = slip.select(zero, -vty * c);
    let tx = fsx + dfx;
    let ty = fsy + dfy;
    let fnt = fn_el + fn_d;
    let fx = nx * fnt + tx;
    let fy = ny * fnt + ty;
    let m = nx * ty - ny * tx;
    let damping = -(fn_d * vn + (dfx * vtx + dfy * vty)) * dt;
    let off = |v: Fx| apart.select(zero, v);
    *shear = [off(fsx), off(fsy)];
    PairForceX2 {
        on_b: [off(fx), off(fy)],
        torque_a: off(-la * m),
        torque_b: off(-lb * m),
        overlap,
        damping_j: off(damping),
        friction_j: off(friction_j),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::linear_pair;
    use hfdem_kernels::x2::{unxy, W};

    /// Every lane must give the bits of `linear_pair`, damped and undamped, over touching,
    /// separated, slipping, fresh, coincident and infinite-mass pairs.
    #[test]
    fn two_lanes_are_bit_identical_to_the_scalar_law() {
        let mut rnd = crate::test_uniform(0x2468_ace0);
        let m = hfdem_core::Material::default();
        let damped = MixedLaw::new(&m, &m, 0.2, 0.3);
        let undamped = MixedLaw::new(&m, &m, 0.0, 0.0);
        let mut checked = [0usize; 4];
        for round in 0..10000 {
            let mut case = || crate::law::random_pair(&mut rnd, round);
            let cases: [_; W] = std::array::from_fn(|_| case());
            let dt = 1e-6 * (1.0 + rnd());
            let laws = match round % 3 {
                0 => std::array::from_fn(|l| if l % 2 == 0 { damped } else { undamped }),
                1 => [damped; W],
                _ => [undamped; W],
            };
            let lx = LawX2::new(&laws[0], &laws[1]);
            let a = BodyX2::new(&cases[0].0, &cases[1].0);
            let b = BodyX2::new(&cases[0].1, &cases[1].1);
            let mut sh = xy(cases[0].2, cases[1].2);
            let out = if laws.iter().all(MixedLaw::undamped) {
                linear_pair_x2::<false>(&lx, &a, &b, &mut sh, dt)
            } else {
                linear_pair_x2::<true>(&lx, &a, &b, &mut sh, dt)
            };
            let sh = unxy(sh[0], sh[1]);
            let fo = unxy(out.on_b[0], out.on_b[1]);
            for l in 0..W {
                let (a, b, mut h) = cases[l];
                let f = linear_pair(&laws[l], &a, &b, &mut h, dt);
                let bits = |x: f64| x.to_bits();
                let lane = |v: Fx| v.to_array()[l].to_bits();
                assert_eq!(bits(fo[l][0]), bits(f.on_b.x), "round {round} lane {l}");
                assert_eq!(bits(fo[l][1]), bits(f.on_b.y), "round {round} lane {l}");
                assert_eq!(lane(out.torque_a), bits(f.torque_a));
                assert_eq!(lane(out.torque_b), bits(f.torque_b));
                assert_eq!(lane(out.overlap), bits(f.overlap));
                assert_eq!(lane(out.damping_j), bits(f.damping_j));
                assert_eq!(lane(out.friction_j), bits(f.friction_j));
                assert_eq!(bits(sh[l][0]), bits(h.x));
                assert_eq!(bits(sh[l][1]), bits(h.y));
                let k = if f.overlap <= 0.0 {
                    0
                } else if f.friction_j > 0.0 {
                    2
                } else if f.damping_j != 0.0 {
                    3
                } else {
                    1
                };
                checked[k] += 1;
            }
        }
        assert!(checked.iter().all(|&c| c > 100), "cases {checked:?}");
    }
}
