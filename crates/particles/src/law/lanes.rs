//! [`linear_pair`] on [`LANES`] pairs at once, through arrays (the lane form of the contact
//! kernel, run by the contact stage's drivers in an AVX-512F, AVX2 or portable build).

#[cfg(doc)]
use super::linear_pair;
use super::{Body, MixedLaw};
use hfdem_core::DVec2;

/// Number of pairs evaluated together by [`linear_pair_lanes`]: a block small enough for the L1
/// cache, large enough that the gathered inputs are in the cache (not in flight in the store
/// buffer) when the vector loop loads them.
pub const LANES: usize = 32;

/// Inputs of [`LANES`] pair evaluations, one lane per pair (structure of lanes): body `a`, body
/// `b`, the mixed law and the shear history of each pair.
#[derive(Debug, Clone, Copy)]
pub struct PairLanes {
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
    /// Inverse mass of `a`, 1/kg.
    pub am: [f64; LANES],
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
    /// Inverse mass of `b`, 1/kg.
    pub bm: [f64; LANES],
    /// [`MixedLaw::kn`].
    pub kn: [f64; LANES],
    /// [`MixedLaw::ks`].
    pub ks: [f64; LANES],
    /// [`MixedLaw::mu`].
    pub mu: [f64; LANES],
    /// [`MixedLaw::cn_per_sqrt_mass`].
    pub cn: [f64; LANES],
    /// [`MixedLaw::cs_per_sqrt_mass`].
    pub cs: [f64; LANES],
    /// Shear history (force on `b`), x, N; updated in place.
    pub shx: [f64; LANES],
    /// Shear history, y, N; updated in place.
    pub shy: [f64; LANES],
}

impl Default for PairLanes {
    fn default() -> Self {
        let z = [0.0; LANES];
        Self {
            ax: z,
            ay: z,
            avx: z,
            avy: z,
            aw: z,
            ar: z,
            am: z,
            bx: z,
            by: z,
            bvx: z,
            bvy: z,
            bw: z,
            br: z,
            bm: z,
            kn: z,
            ks: z,
            mu: z,
            cn: z,
            cs: z,
            shx: z,
            shy: z,
        }
    }
}

impl PairLanes {
    /// Fills lane `l` from two bodies, a law and a shear history.
    #[cfg(test)]
    pub fn set(&mut self, l: usize, a: &Body, b: &Body, law: &MixedLaw, shear: DVec2) {
        self.set_bodies(l, a, b, shear);
        self.set_law(l, law);
    }

    /// Sets the law of every lane.
    pub fn set_law_all(&mut self, law: &MixedLaw) {
        for l in 0..LANES {
            self.set_law(l, law);
        }
    }

    /// Sets the law of lane `l`.
    #[inline(always)]
    pub fn set_law(&mut self, l: usize, law: &MixedLaw) {
        self.kn[l] = law.kn;
        self.ks[l] = law.ks;
        self.mu[l] = law.mu;
        self.cn[l] = law.cn_per_sqrt_mass;
        self.cs[l] = law.cs_per_sqrt_mass;
    }

    /// Fills the bodies and the shear history of lane `l`.
    #[inline(always)]
    pub fn set_bodies(&mut self, l: usize, a: &Body, b: &Body, shear: DVec2) {
        self.ax[l] = a.x.x;
        self.ay[l] = a.x.y;
        self.avx[l] = a.v.x;
        self.avy[l] = a.v.y;
        self.aw[l] = a.w;
        self.ar[l] = a.r;
        self.am[l] = a.inv_m;
        self.bx[l] = b.x.x;
        self.by[l] = b.x.y;
        self.bvx[l] = b.v.x;
        self.bvy[l] = b.v.y;
        self.bw[l] = b.w;
        self.br[l] = b.r;
        self.bm[l] = b.inv_m;
        self.shx[l] = shear.x;
        self.shy[l] = shear.y;
    }
}

/// Outputs of [`linear_pair_lanes`], one lane per pair (the fields of [`PairForce`]), and the
/// intermediate values shared by its loops.
#[derive(Debug, Clone, Copy)]
pub struct PairLanesOut {
    /// Force on `b`, x, N.
    pub fx: [f64; LANES],
    /// Force on `b`, y, N.
    pub fy: [f64; LANES],
    /// Torque on `a`, N m.
    pub ta: [f64; LANES],
    /// Torque on `b`, N m.
    pub tb: [f64; LANES],
    /// Overlap, m.
    pub overlap: [f64; LANES],
    /// Dashpot work, J.
    pub damping_j: [f64; LANES],
    /// Slip work, J.
    pub friction_j: [f64; LANES],
    // Intermediates.
    touch: [bool; LANES],
    slip: [bool; LANES],
    nx: [f64; LANES],
    ny: [f64; LANES],
    la: [f64; LANES],
    lb: [f64; LANES],
    vn: [f64; LANES],
    vtx: [f64; LANES],
    vty: [f64; LANES],
    sqrt_m: [f64; LANES],
    fn_el: [f64; LANES],
    fn_d: [f64; LANES],
    limit: [f64; LANES],
}

impl Default for PairLanesOut {
    fn default() -> Self {
        let z = [0.0; LANES];
        Self {
            fx: z,
            fy: z,
            ta: z,
            tb: z,
            overlap: z,
            damping_j: z,
            friction_j: z,
            touch: [false; LANES],
            slip: [false; LANES],
            nx: z,
            ny: z,
            la: z,
            lb: z,
            vn: z,
            vtx: z,
            vty: z,
            sqrt_m: z,
            fn_el: z,
            fn_d: z,
            limit: z,
        }
    }
}

/// [`linear_pair`] for [`LANES`] pairs at once, without branches per pair so that the compiler
/// can evaluate the lanes in SIMD registers. Every lane performs exactly the floating-point
/// operations of [`linear_pair`], in the same order, and selects where [`linear_pair`] branches,
/// so the results are bit-identical to it (the unit tests check this). The shear history in
/// `p.shx`, `p.shy` is updated in place.
#[inline(always)]
pub fn linear_pair_lanes(p: &mut PairLanes, dt: f64, o: &mut PairLanesOut) {
    for l in 0..LANES {
        let dx = p.bx[l] - p.ax[l];
        let dy = p.by[l] - p.ay[l];
        let dist2 = dx * dx + dy * dy;
        let rsum = p.ar[l] + p.br[l];
        // `linear_pair` returns early when `dist2 >= rsum^2 || dist2 == 0`.
        o.touch[l] = !(dist2 >= rsum * rsum || dist2 == 0.0);
        let dist = dist2.sqrt();
        let overlap = rsum - dist;
        o.overlap[l] = overlap;
        let nx = dx / dist;
        let ny = dy / dist;
        let la = p.ar[l] - 0.5 * overlap;
        let lb = p.br[l] - 0.5 * overlap;
        // va = a.v + spin_cross(a.w, n la), vb = b.v + spin_cross(b.w, -n lb)
        let (rax, ray) = (nx * la, ny * la);
        let vax = p.avx[l] + -p.aw[l] * ray;
        let vay = p.avy[l] + p.aw[l] * rax;
        let (rbx, rby) = (-nx * lb, -ny * lb);
        let vbx = p.bvx[l] + -p.bw[l] * rby;
        let vby = p.bvy[l] + p.bw[l] * rbx;
        let vrx = vbx - vax;
        let vry = vby - vay;
        let vn = vrx * nx + vry * ny;
        let vtx = vrx - nx * vn;
        let vty = vry - ny * vn;
        let inv_sum = p.am[l] + p.bm[l];
        let sqrt_m = if inv_sum > 0.0 {
            (1.0 / inv_sum).sqrt()
        } else {
            0.0
        };
        let fn_el = p.kn[l] * overlap;
        let fn_d = -p.cn[l] * sqrt_m * vn;
        // Rotate the history into the tangent plane, keeping its magnitude.
        let (hx, hy) = (p.shx[l], p.shy[l]);
        let old = hx * hx + hy * hy;
        let d = hx * nx + hy * ny;
        let rx = hx - nx * d;
        let ry = hy - ny * d;
        let new = rx * rx + ry * ry;
        let s = (old / new).sqrt();
        let (qx, qy) = if new > 0.0 {
            (rx * s, ry * s)
        } else {
            (rx, ry)
        };
        let (hx, hy) = if old > 0.0 { (qx, qy) } else { (hx, hy) };
        let kdt = p.ks[l] * dt;
        let fsx = hx - vtx * kdt;
        let fsy = hy - vty * kdt;
        let limit = p.mu[l] * fn_el.max(0.0);
        let mag2 = fsx * fsx + fsy * fsy;
        o.slip[l] = mag2 > limit * limit;
        o.nx[l] = nx;
        o.ny[l] = ny;
        o.la[l] = la;
        o.lb[l] = lb;
        o.vn[l] = vn;
        o.vtx[l] = vtx;
        o.vty[l] = vty;
        o.sqrt_m[l] = sqrt_m;
        o.fn_el[l] = fn_el;
        o.fn_d[l] = fn_d;
        o.limit[l] = limit;
        p.shx[l] = fsx;
        p.shy[l] = fsy;
    }
    let mut any_slip = false;
    for l in 0..LANES {
        any_slip |= o.slip[l] & o.touch[l];
    }
    o.friction_j = [0.0; LANES];
    if any_slip {
        for l in 0..LANES {
            let (fsx, fsy, limit) = (p.shx[l], p.shy[l], o.limit[l]);
            let mag = (fsx * fsx + fsy * fsy).sqrt();
            let f = if p.ks[l] > 0.0 {
                (mag - limit) * limit / p.ks[l]
            } else {
                0.0
            };
            let q = limit / mag;
            let slip = o.slip[l];
            o.friction_j[l] = if slip { f } else { 0.0 };
            p.shx[l] = if slip { fsx * q } else { fsx };
            p.shy[l] = if slip { fsy * q } else { fsy };
        }
    }
    for l in 0..LANES {
        let (nx, ny, vtx, vty, vn) = (o.nx[l], o.ny[l], o.vtx[l], o.vty[l], o.vn[l]);
        let (fsx, fsy) = (p.shx[l], p.shy[l]);
        let c = p.cs[l] * o.sqrt_m[l];
        let slip = o.slip[l];
        let dfx = if slip { 0.0 } else { -vtx * c };
        let dfy = if slip { 0.0 } else { -vty * c };
        let tx = fsx + dfx;
        let ty = fsy + dfy;
        let fnt = o.fn_el[l] + o.fn_d[l];
        let fx = nx * fnt + tx;
        let fy = ny * fnt + ty;
        let m = nx * ty - ny * tx;
        let damping = -(o.fn_d[l] * vn + (dfx * vtx + dfy * vty)) * dt;
        let t = o.touch[l];
        o.fx[l] = if t { fx } else { 0.0 };
        o.fy[l] = if t { fy } else { 0.0 };
        o.ta[l] = if t { -o.la[l] * m } else { 0.0 };
        o.tb[l] = if t { -o.lb[l] * m } else { 0.0 };
        o.damping_j[l] = if t { damping } else { 0.0 };
        o.friction_j[l] = if t { o.friction_j[l] } else { 0.0 };
        p.shx[l] = if t { fsx } else { 0.0 };
        p.shy[l] = if t { fsy } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::{linear_pair, random_pair};

    fn law() -> MixedLaw {
        let m = hfdem_core::Material::default();
        MixedLaw::new(&m, &m, 0.2, 0.2)
    }

    /// The lane kernel must give the bits of `linear_pair`, over touching, separated, slipping,
    /// fresh and wall-like (infinite mass) pairs.
    #[test]
    fn lanes_are_bit_identical_to_the_scalar_law() {
        let mut rnd = crate::test_uniform(0x1234_5678);
        let laws = [
            law(),
            MixedLaw::new(
                &hfdem_core::Material::default(),
                &hfdem_core::Material::default(),
                0.0,
                0.0,
            ),
        ];
        let mut checked = [0usize; 3];
        for round in 0..4000 {
            let mut lanes = PairLanes::default();
            let mut cases = vec![];
            for l in 0..LANES {
                let (a, b, hist) = random_pair(&mut rnd, round);
                let lw = laws[(rnd() * 2.0) as usize];
                lanes.set(l, &a, &b, &lw, hist);
                cases.push((a, b, lw, hist));
            }
            let dt = 1e-6 * (1.0 + rnd());
            let mut out = PairLanesOut::default();
            linear_pair_lanes(&mut lanes, dt, &mut out);
            for (l, (a, b, lw, hist)) in cases.into_iter().enumerate() {
                let mut h = hist;
                let f = linear_pair(&lw, &a, &b, &mut h, dt);
                let bits = |x: f64| x.to_bits();
                assert_eq!(bits(out.fx[l]), bits(f.on_b.x), "round {round} lane {l}");
                assert_eq!(bits(out.fy[l]), bits(f.on_b.y));
                assert_eq!(bits(out.ta[l]), bits(f.torque_a));
                assert_eq!(bits(out.tb[l]), bits(f.torque_b));
                assert_eq!(bits(out.overlap[l]), bits(f.overlap));
                assert_eq!(bits(out.damping_j[l]), bits(f.damping_j));
                assert_eq!(bits(out.friction_j[l]), bits(f.friction_j));
                assert_eq!(bits(lanes.shx[l]), bits(h.x));
                assert_eq!(bits(lanes.shy[l]), bits(h.y));
                let k = if f.overlap <= 0.0 {
                    0
                } else if f.friction_j > 0.0 {
                    2
                } else {
                    1
                };
                checked[k] += 1;
            }
        }
        assert!(checked.iter().all(|&c| c > 100), "cases {checked:?}");
    }
}
