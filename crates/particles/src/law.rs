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
    #[inline(always)]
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
