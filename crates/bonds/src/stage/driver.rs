//! The drivers of the bond kernel: the block loops that take one chunk's intact bonds through
//! one form of the kernel ([`PairKernel`]) into the bond slots, collecting the failures. The
//! lane forms gather the two bodies of [`LANES`] bonds into lanes (in an AVX-512F build by
//! gathers), read the bond constants and loads in place, call [`parallel_bond_lanes`] and copy
//! the lanes into the slots; the two-lane form loads two bonds' bodies straight into registers
//! for [`parallel_bond_x2`]. Every form writes the bits of [`crate::law::parallel_bond`] (the
//! integration test `same_bits_with_every_kernel_form` runs each one).

use super::released_energy_j;
use crate::law::lanes::{
    parallel_bond_lanes, BodyLanes, BondLanesOut, LoadLanes, PropLanes, LANES,
};
use crate::law::x2::{parallel_bond_x2, BondBodyX2, BondLoadX2, BondPropsX2};
use crate::law::{BondBody, BondLoad, BondProps};
use hfdem_core::DVec2;
#[cfg(target_arch = "x86_64")]
use hfdem_kernels::avx512::interleave;
use hfdem_kernels::lanes;
use hfdem_kernels::lanes::{block_mut, try_block};
use hfdem_kernels::prefetch::prefetch;
#[cfg(target_arch = "x86_64")]
use hfdem_kernels::slots::pair_slots_as_f64;
use hfdem_kernels::x2::{pair, unxy};
use hfdem_kernels::PairKernel;

/// How many bonds ahead the bond kernel prefetches its bond arrays (0: no prefetch).
const PREFETCH_BONDS: usize = 8 * LANES;

/// Whether the bond kernel prefetches the second particles of its bonds.
const PREFETCH_BODIES: bool = true;

/// The mutable per-bond slots of one chunk.
pub(super) struct Slots<'a> {
    pub(super) base: usize,
    pub(super) normal: &'a mut [f64],
    pub(super) shear: &'a mut [f64],
    pub(super) moment: &'a mut [f64],
    pub(super) force: &'a mut [DVec2],
    pub(super) torque: &'a mut [[f64; 2]],
}

/// A failed bond of one chunk.
#[derive(Debug, Clone, Copy)]
pub(super) struct Failure {
    /// The bond's index.
    pub(super) bond: u32,
    /// How it failed.
    pub(super) kind: hfdem_core::CrackKind,
    /// The elastic energy it released, J.
    pub(super) released_j: f64,
    /// Its `sigma_max` and `tau_max` in the failing step, Pa.
    pub(super) stresses_pa: (f64, f64),
}

/// The particle and bond arrays the bond kernel reads.
pub(super) struct BondView<'a> {
    pub(super) pos: &'a [DVec2],
    pub(super) vel: &'a [DVec2],
    pub(super) spin: &'a [f64],
    pub(super) rad: &'a [f64],
    pub(super) bi: &'a [u32],
    pub(super) bj: &'a [u32],
    pub(super) brad: &'a [f64],
    pub(super) bkn: &'a [f64],
    pub(super) bks: &'a [f64],
    pub(super) bsc: &'a [f64],
    pub(super) btc: &'a [f64],
    pub(super) bbeta: &'a [f64],
    pub(super) intact: &'a [bool],
    pub(super) dt: f64,
    /// The form to run in (checked against the CPU when it was set).
    pub(super) kernel: PairKernel,
}

/// The arrays of one chunk's bonds and of the particles, each group as slices of one length
/// (so that indexing is checked once per body and once per bond).
#[derive(Clone, Copy)]
struct ChunkView<'a> {
    pos: &'a [DVec2],
    vel: &'a [DVec2],
    spin: &'a [f64],
    rad: &'a [f64],
    bi: &'a [u32],
    bj: &'a [u32],
    intact: &'a [bool],
    brad: &'a [f64],
    bkn: &'a [f64],
    bks: &'a [f64],
    bsc: &'a [f64],
    btc: &'a [f64],
    bbeta: &'a [f64],
}

impl ChunkView<'_> {
    /// The kinematics of particle `q`.
    #[inline(always)]
    fn body(&self, q: usize) -> BondBody {
        BondBody {
            x: self.pos[q],
            v: self.vel[q],
            w: self.spin[q],
            r: self.rad[q],
        }
    }

    /// Software prefetch of the bodies `js` (a hint: no effect on results; nothing without
    /// [`PREFETCH_BODIES`]).
    #[inline(always)]
    fn prefetch_bodies(&self, js: &[u32]) {
        if PREFETCH_BODIES {
            for &j in js {
                let j = j as usize;
                prefetch(self.pos, j);
                prefetch(self.vel, j);
                prefetch(self.spin, j);
                prefetch(self.rad, j);
            }
        }
    }

    /// The constants of the chunk's bond `q`.
    #[inline(always)]
    fn props(&self, q: usize) -> BondProps {
        BondProps {
            radius_m: self.brad[q],
            normal_stiffness_pa_m: self.bkn[q],
            shear_stiffness_pa_m: self.bks[q],
            tensile_strength_pa: self.bsc[q],
            shear_strength_pa: self.btc[q],
            moment_contribution: self.bbeta[q],
        }
    }
}

impl BondView<'_> {
    /// The view of the `len` bonds from `base`.
    #[inline(always)]
    fn chunk(&self, base: usize, len: usize) -> ChunkView<'_> {
        let np = self.pos.len();
        let r = base..base + len;
        ChunkView {
            pos: &self.pos[..np],
            vel: &self.vel[..np],
            spin: &self.spin[..np],
            rad: &self.rad[..np],
            bi: &self.bi[r.clone()],
            bj: &self.bj[r.clone()],
            intact: &self.intact[r.clone()],
            brad: &self.brad[r.clone()],
            bkn: &self.bkn[r.clone()],
            bks: &self.bks[r.clone()],
            bsc: &self.bsc[r.clone()],
            btc: &self.btc[r.clone()],
            bbeta: &self.bbeta[r],
        }
    }

    /// Evaluates the intact bonds of one chunk into its slots; returns the failures in bond
    /// order.
    ///
    /// `#[inline]`: the stage's task closure, in another module (and so, in a release build, in
    /// another codegen unit), inlines it, as it did when the drivers sat in the stage file.
    #[inline]
    pub(super) fn run(&self, s: &mut Slots<'_>) -> Vec<Failure> {
        match self.kernel {
            // SAFETY: the stage's kernel is LanesAvx512 only when the CPU supports AVX-512F.
            #[cfg(target_arch = "x86_64")]
            PairKernel::LanesAvx512 => unsafe { self.run_avx512(s) },
            // SAFETY: the stage's kernel is LanesAvx2 only when the CPU supports AVX2.
            #[cfg(target_arch = "x86_64")]
            PairKernel::LanesAvx2 => unsafe { self.run_avx2(s) },
            PairKernel::TwoLane => self.run_x2(s),
            _ => self.run_generic::<false>(s),
        }
    }

    /// Evaluates the intact bonds of one chunk into its slots two at a time with
    /// [`parallel_bond_x2`] (a lone last bond repeats itself in the second lane, whose results
    /// are unused); returns the failures in bond order.
    #[inline]
    fn run_x2(&self, s: &mut Slots<'_>) -> Vec<Failure> {
        let mut failed = Vec::new();
        let len = s.normal.len();
        let c = self.chunk(s.base, len);
        let body = |q: usize| c.body(q);
        let (bi, bj, intact) = (c.bi, c.bj, c.intact);
        let (brad, bkn, bks, bsc, btc, bbeta) = (c.brad, c.bkn, c.bks, c.bsc, c.btc, c.bbeta);
        let (normal, shear, moment) = (
            &mut s.normal[..len],
            &mut s.shear[..len],
            &mut s.moment[..len],
        );
        let (force, torque) = (&mut s.force[..len], &mut s.torque[..len]);
        let props = |q: usize| c.props(q);
        let mut q = 0;
        while q < len {
            let q1 = (q + 1).min(len - 1);
            let lanes = q1 - q + 1;
            let live = [intact[q], lanes == 2 && intact[q1]];
            if !live[0] && !live[1] {
                q += 2;
                continue;
            }
            let ahead = q + 4 * LANES;
            if ahead + 2 <= len {
                c.prefetch_bodies(&bj[ahead..ahead + 2]);
            }
            let (i0, j0, i1, j1) = (
                bi[q] as usize,
                bj[q] as usize,
                bi[q1] as usize,
                bj[q1] as usize,
            );
            let a = BondBodyX2::new(&body(i0), &body(i1));
            let b = BondBodyX2::new(&body(j0), &body(j1));
            let px = BondPropsX2 {
                rb: pair(brad[q], brad[q1]),
                kn: pair(bkn[q], bkn[q1]),
                ks: pair(bks[q], bks[q1]),
                sc: pair(bsc[q], bsc[q1]),
                tc: pair(btc[q], btc[q1]),
                beta: pair(bbeta[q], bbeta[q1]),
            };
            let mut lx = BondLoadX2 {
                fn_n: pair(normal[q], normal[q1]),
                fs_n: pair(shear[q], shear[q1]),
                m_nm: pair(moment[q], moment[q1]),
            };
            let out = parallel_bond_x2(&px, &mut lx, &a, &b, self.dt);
            let fail = out.failing();
            let fo = unxy(out.on_b[0], out.on_b[1]);
            let to = unxy(out.torque_a, out.torque_b);
            if live == [true, true] && fail == 0 {
                // the common case: two intact bonds, neither failing
                let (n2, s2, m2) = (lx.fn_n.to_array(), lx.fs_n.to_array(), lx.m_nm.to_array());
                for l in 0..2 {
                    normal[q + l] = n2[l];
                    shear[q + l] = s2[l];
                    moment[q + l] = m2[l];
                    force[q + l] = DVec2::from_array(fo[l]);
                    torque[q + l] = to[l];
                }
                q += 2;
                continue;
            }
            for l in 0..lanes {
                let k = q + l;
                if !live[l] {
                    continue;
                }
                let after = lx.lane(l);
                if fail & (1 << l) != 0 {
                    // a failed bond applies no force this step; the loads before the step are
                    // still in the slots
                    let before = BondLoad {
                        normal_force_n: normal[k],
                        shear_force_n: shear[k],
                        moment_n_m: moment[k],
                    };
                    failed.push(Failure {
                        bond: (s.base + k) as u32,
                        kind: out.failure(l).expect("a failure"),
                        released_j: released_energy_j(&props(k), &before, &after),
                        stresses_pa: (out.sigma_max_pa.to_array()[l], out.tau_max_pa.to_array()[l]),
                    });
                    force[k] = DVec2::ZERO;
                    torque[k] = [0.0; 2];
                } else {
                    force[k] = DVec2::from_array(fo[l]);
                    torque[k] = to[l];
                }
                normal[k] = after.normal_force_n;
                shear[k] = after.shear_force_n;
                moment[k] = after.moment_n_m;
            }
            q += 2;
        }
        failed
    }

    /// The same code compiled for AVX2. No FMA: the bits of the portable build.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(&self, s: &mut Slots<'_>) -> Vec<Failure> {
        self.run_generic::<false>(s)
    }

    /// The same code compiled for AVX-512F, again without FMA; the bodies of a full block are
    /// gathered with AVX-512 gathers (the same values, so the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512(&self, s: &mut Slots<'_>) -> Vec<Failure> {
        self.run_generic::<true>(s)
    }

    /// `GATHER`: fill the bodies of a full block with AVX-512 gathers (only in
    /// [`BondView::run_avx512`]).
    #[inline(always)]
    fn run_generic<const GATHER: bool>(&self, s: &mut Slots<'_>) -> Vec<Failure> {
        let mut failed = Vec::new();
        let len = s.normal.len();
        let c = self.chunk(s.base, len);
        let (pos, vel, spin, rad, np) = (c.pos, c.vel, c.spin, c.rad, c.pos.len());
        let body = |q: usize| c.body(q);
        let (bi, bj, intact) = (c.bi, c.bj, c.intact);
        let (brad, bkn, bks, bsc, btc, bbeta) = (c.brad, c.bkn, c.bks, c.bsc, c.btc, c.bbeta);
        let props = |q: usize| c.props(q);
        let mut lanes = BodyLanes::default();
        let mut out = BondLanesOut::default();
        // padded copies for a short last block
        let mut pad = [[0.0f64; LANES]; 9];
        let mut q0 = 0;
        while q0 < len {
            let cnt = LANES.min(len - q0);
            let block = q0..q0 + cnt;
            // Prefetch the bond arrays a few blocks ahead: the kernel streams through some
            // fifteen of them, more than the hardware prefetcher follows.
            if PREFETCH_BONDS > 0 {
                let ahead = q0 + PREFETCH_BONDS;
                for c in [ahead, ahead + LANES / 2] {
                    prefetch(bi, c);
                    prefetch(bj, c);
                    prefetch(brad, c);
                    prefetch(bkn, c);
                    prefetch(bks, c);
                    prefetch(bsc, c);
                    prefetch(btc, c);
                    prefetch(bbeta, c);
                    prefetch(s.normal, c);
                    prefetch(s.shear, c);
                    prefetch(s.moment, c);
                    prefetch(s.force, c);
                    prefetch(s.force, c + LANES / 4);
                    prefetch(s.torque, c);
                    prefetch(s.torque, c + LANES / 4);
                }
                prefetch(intact, ahead);
            }
            // Prefetch the second particles of the bonds four blocks ahead (the leading edge of
            // the sweep: the first particles and most second ones are already in the cache).
            let ahead = q0 + 4 * LANES;
            if ahead < len {
                c.prefetch_bodies(&bj[ahead..(ahead + LANES).min(len)]);
            }
            if !intact[block.clone()].iter().any(|&b| b) {
                q0 += cnt;
                continue;
            }
            // Every bond of the block is evaluated (a broken one is discarded below); a short
            // block repeats its last bond in the spare lanes (results unused).
            #[cfg(target_arch = "x86_64")]
            let gathered = GATHER && cnt == LANES && np < hfdem_kernels::avx512::MAX_BODIES && {
                let (i, j) = (lanes::block(bi, q0), lanes::block(bj, q0));
                // SAFETY: only instantiated with GATHER in the AVX-512F build (CPU checked);
                // the function checks every index against the particle count.
                unsafe { gather_bodies_avx512(&mut lanes, i, j, pos, vel, spin, rad) };
                true
            };
            #[cfg(not(target_arch = "x86_64"))]
            let gathered = false;
            if !gathered {
                for l in 0..LANES {
                    let q = q0 + l.min(cnt - 1);
                    let (i, j) = (bi[q] as usize, bj[q] as usize);
                    assert!(i < np && j < np, "bond ({i}, {j}) out of range");
                    lanes.set(l, &body(i), &body(j));
                }
            }
            {
                if cnt == LANES {
                    let p = PropLanes {
                        rb: try_block(brad, q0).expect("full block"),
                        kn: try_block(bkn, q0).expect("full block"),
                        ks: try_block(bks, q0).expect("full block"),
                        sc: try_block(bsc, q0).expect("full block"),
                        tc: try_block(btc, q0).expect("full block"),
                        beta: try_block(bbeta, q0).expect("full block"),
                    };
                    let ld = LoadLanes {
                        fn_n: try_block(s.normal, q0).expect("full block"),
                        fs_n: try_block(s.shear, q0).expect("full block"),
                        m_nm: try_block(s.moment, q0).expect("full block"),
                    };
                    parallel_bond_lanes(&lanes, &p, &ld, self.dt, &mut out);
                } else {
                    let src: [&[f64]; 9] =
                        [brad, bkn, bks, bsc, btc, bbeta, s.normal, s.shear, s.moment];
                    for (dst, v) in pad.iter_mut().zip(src) {
                        for (l, d) in dst.iter_mut().enumerate() {
                            *d = v[q0 + l.min(cnt - 1)];
                        }
                    }
                    let [rb, kn, ks, sc, tc, beta, f0, s0, m0] = &pad;
                    let p = PropLanes {
                        rb,
                        kn,
                        ks,
                        sc,
                        tc,
                        beta,
                    };
                    let ld = LoadLanes {
                        fn_n: f0,
                        fs_n: s0,
                        m_nm: m0,
                    };
                    parallel_bond_lanes(&lanes, &p, &ld, self.dt, &mut out);
                }
            }
            // The common case, a full block of intact bonds none of which fails: plain copies.
            if cnt == LANES
                && intact[block.clone()].iter().all(|&b| b)
                && out.fail.iter().all(|&f| f == 0)
            {
                *block_mut::<_, LANES>(s.normal, q0) = out.fn_n;
                *block_mut::<_, LANES>(s.shear, q0) = out.fs_n;
                *block_mut::<_, LANES>(s.moment, q0) = out.m_nm;
                let (force, torque) = (
                    block_mut::<_, LANES>(s.force, q0),
                    block_mut::<_, LANES>(s.torque, q0),
                );
                #[cfg(target_arch = "x86_64")]
                let stored = GATHER && {
                    // SAFETY: only instantiated with GATHER in the AVX-512F build (CPU
                    // checked); each destination holds 2 LANES f64.
                    unsafe {
                        interleave(&out.fx, &out.fy, pair_slots_as_f64(force));
                        interleave(&out.ta, &out.tb, pair_slots_as_f64(torque));
                    }
                    true
                };
                #[cfg(not(target_arch = "x86_64"))]
                let stored = false;
                if !stored {
                    for l in 0..LANES {
                        force[l] = DVec2::new(out.fx[l], out.fy[l]);
                        torque[l] = [out.ta[l], out.tb[l]];
                    }
                }
                q0 += cnt;
                continue;
            }
            // failures first (they need the loads before the step, still in the slots)
            for l in 0..cnt {
                let q = q0 + l;
                if intact[q] && out.fail[l] != 0 {
                    let kind = out.failure(l).expect("a failure");
                    let before = BondLoad {
                        normal_force_n: s.normal[q],
                        shear_force_n: s.shear[q],
                        moment_n_m: s.moment[q],
                    };
                    let e = released_energy_j(&props(q), &before, &out.load(l));
                    failed.push(Failure {
                        bond: (s.base + q) as u32,
                        kind,
                        released_j: e,
                        stresses_pa: (out.sigma[l], out.tau[l]),
                    });
                }
            }
            // then the slots of the intact bonds (a failed one applies no force this step)
            for l in 0..cnt {
                let q = q0 + l;
                if !intact[q] {
                    continue;
                }
                s.normal[q] = out.fn_n[l];
                s.shear[q] = out.fs_n[l];
                s.moment[q] = out.m_nm[l];
                if out.fail[l] != 0 {
                    s.force[q] = DVec2::ZERO;
                    s.torque[q] = [0.0; 2];
                } else {
                    s.force[q] = DVec2::new(out.fx[l], out.fy[l]);
                    s.torque[q] = [out.ta[l], out.tb[l]];
                }
            }
            q0 += cnt;
        }
        failed
    }
}

/// Fills `lanes` with the bodies `i[l]` (side `a`) and `j[l]` (side `b`) by AVX-512 gathers:
/// the values [`BodyLanes::set`] copies, so the same bits. Panics when an index is not below
/// the particle count; the caller ensures `pos.len() <` [`hfdem_kernels::avx512::MAX_BODIES`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn gather_bodies_avx512(
    lanes: &mut BodyLanes,
    i: &[u32; LANES],
    j: &[u32; LANES],
    pos: &[DVec2],
    vel: &[DVec2],
    spin: &[f64],
    rad: &[f64],
) {
    use hfdem_kernels::avx512::gather_bodies;
    let l = lanes;
    // SAFETY: AVX-512F is enabled (this function's contract); the helper checks the lengths and
    // the indices.
    unsafe {
        gather_bodies(
            i,
            [pos, vel],
            [spin, rad],
            [[&mut l.ax, &mut l.ay], [&mut l.avx, &mut l.avy]],
            [&mut l.aw, &mut l.ar],
        );
        gather_bodies(
            j,
            [pos, vel],
            [spin, rad],
            [[&mut l.bx, &mut l.by], [&mut l.bvx, &mut l.bvy]],
            [&mut l.bw, &mut l.br],
        );
    }
}
