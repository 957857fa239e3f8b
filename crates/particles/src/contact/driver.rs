//! The drivers of the contact kernel: the block loops that take a chunk of the pair list
//! through one form of the kernel ([`PairKernel`]) into the pair slots. The lane forms gather
//! the bodies of [`LANES`] pairs into lanes, call [`linear_pair_lanes`] and scatter the lanes
//! into the slots (in an AVX-512F build by gathers and permutes); the two-lane form loads two
//! pairs' bodies straight into registers for [`linear_pair_x2`]. Every form writes the bits of
//! [`linear_pair`] (the stage's slot test checks each one).

use crate::law::lanes::{linear_pair_lanes, PairLanes, PairLanesOut, LANES};
use crate::law::x2::{linear_pair_x2, BodyX2, LawX2};
use crate::law::{linear_pair, Body, MixedLaw};
use hfdem_core::DVec2;
use hfdem_kernels::lanes::as_block_mut;
use hfdem_kernels::prefetch::prefetch;
use hfdem_kernels::x2::{unxy, xy};
use hfdem_kernels::PairKernel;

/// Whether the pair kernel prefetches the second particles of the block four blocks ahead.
const PREFETCH: bool = true;

/// The particle arrays the pair kernel reads, as slices of one length.
pub(super) struct BodyView<'a> {
    pub(super) pos: &'a [DVec2],
    pub(super) vel: &'a [DVec2],
    pub(super) spin: &'a [f64],
    pub(super) rad: &'a [f64],
    pub(super) inv_m: &'a [f64],
    pub(super) mat: &'a [u16],
}

impl<'a> BodyView<'a> {
    /// The same arrays as slices of one length, so that indexing them is checked once per body.
    #[inline(always)]
    fn even(&self) -> BodyView<'a> {
        let np = self.pos.len();
        BodyView {
            pos: &self.pos[..np],
            vel: &self.vel[..np],
            spin: &self.spin[..np],
            rad: &self.rad[..np],
            inv_m: &self.inv_m[..np],
            mat: &self.mat[..np],
        }
    }

    /// Software prefetch of the bodies `js` (a hint: no effect on results; nothing without
    /// [`PREFETCH`] or off x86_64).
    #[inline(always)]
    fn prefetch_bodies(&self, js: &[u32]) {
        if PREFETCH {
            for &j in js {
                let j = j as usize;
                prefetch(self.pos, j);
                prefetch(self.vel, j);
                prefetch(self.spin, j);
                prefetch(self.rad, j);
                prefetch(self.inv_m, j);
            }
        }
    }

    /// The kinematics of particle `i`.
    #[inline(always)]
    fn body(&self, i: usize) -> Body {
        Body {
            x: self.pos[i],
            v: self.vel[i],
            w: self.spin[i],
            r: self.rad[i],
            inv_m: self.inv_m[i],
        }
    }
}

/// One chunk of the particle-particle pair list and what its kernel reads.
pub(super) struct PairChunk<'a> {
    /// The form to run in (checked against the CPU when it was set).
    pub(super) kernel: PairKernel,
    pub(super) view: &'a BodyView<'a>,
    pub(super) laws: &'a [MixedLaw],
    pub(super) n_mat: usize,
    /// The index in `laws` of every pair's law, when they all share one.
    pub(super) uniform_law: Option<usize>,
    pub(super) ci: &'a [u32],
    pub(super) cj: &'a [u32],
    pub(super) dt: f64,
}

impl PairChunk<'_> {
    /// Evaluates the chunk into its slots; returns the (damping, friction) work summed in pair
    /// order.
    ///
    /// `#[inline]`: the stage's task closure, in another module (and so, in a release build, in
    /// another codegen unit), inlines it, as it did when the drivers sat in the stage file.
    #[inline]
    pub(super) fn run(
        &self,
        sh: &mut [DVec2],
        fo: &mut [DVec2],
        to: &mut [[f64; 2]],
        ov: &mut [f64],
    ) -> (f64, f64) {
        match self.kernel {
            // SAFETY: the stage's kernel is LanesAvx512 only when the CPU supports AVX-512F.
            #[cfg(target_arch = "x86_64")]
            PairKernel::LanesAvx512 => unsafe { self.run_avx512(sh, fo, to, ov) },
            // SAFETY: the stage's kernel is LanesAvx2 only when the CPU supports AVX2.
            #[cfg(target_arch = "x86_64")]
            PairKernel::LanesAvx2 => unsafe { self.run_avx2(sh, fo, to, ov) },
            PairKernel::TwoLane => self.run_x2(sh, fo, to, ov),
            _ => self.run_generic::<false>(sh, fo, to, ov),
        }
    }

    /// Evaluates the chunk two pairs at a time with [`linear_pair_x2`] (an odd last pair with
    /// the scalar law, which gives the same bits); returns the (damping, friction) work summed
    /// in pair order. The undamped form is used when no pair's law has a dashpot.
    #[inline]
    fn run_x2(
        &self,
        sh: &mut [DVec2],
        fo: &mut [DVec2],
        to: &mut [[f64; 2]],
        ov: &mut [f64],
    ) -> (f64, f64) {
        // With one particle law, the wall laws (other materials) do not matter here.
        let undamped = match self.uniform_law {
            Some(k) => self.laws[k].undamped(),
            None => self.laws.iter().all(MixedLaw::undamped),
        };
        if undamped {
            self.run_x2_with::<false>(sh, fo, to, ov)
        } else {
            self.run_x2_with::<true>(sh, fo, to, ov)
        }
    }

    #[inline(always)]
    fn run_x2_with<const DAMPED: bool>(
        &self,
        sh: &mut [DVec2],
        fo: &mut [DVec2],
        to: &mut [[f64; 2]],
        ov: &mut [f64],
    ) -> (f64, f64) {
        let v = self.view;
        let n = sh.len();
        let (fo, to, ov) = (&mut fo[..n], &mut to[..n], &mut ov[..n]);
        let (ci, cj) = (&self.ci[..n], &self.cj[..n]);
        let v = v.even();
        let mat = v.mat;
        let body = |i: usize| v.body(i);
        let law_of = |i: usize, j: usize| match self.uniform_law {
            Some(k) => &self.laws[k],
            None => &self.laws[mat[i] as usize * self.n_mat + mat[j] as usize],
        };
        let uniform = self.uniform_law.map(|k| LawX2::splat(&self.laws[k]));
        let (mut damp, mut fric) = (0.0, 0.0);
        let mut q = 0;
        while q + 2 <= n {
            let ahead = q + 4 * LANES;
            if ahead + 2 <= n {
                v.prefetch_bodies(&cj[ahead..ahead + 2]);
            }
            let (i0, j0, i1, j1) = (
                ci[q] as usize,
                cj[q] as usize,
                ci[q + 1] as usize,
                cj[q + 1] as usize,
            );
            let a = BodyX2::new(&body(i0), &body(i1));
            let b = BodyX2::new(&body(j0), &body(j1));
            let law = match uniform {
                Some(l) => l,
                None => LawX2::new(law_of(i0, j0), law_of(i1, j1)),
            };
            let mut shear = xy(sh[q], sh[q + 1]);
            let f = linear_pair_x2::<DAMPED>(&law, &a, &b, &mut shear, self.dt);
            let [s0, s1] = unxy(shear[0], shear[1]);
            sh[q] = DVec2::from_array(s0);
            sh[q + 1] = DVec2::from_array(s1);
            let [f0, f1] = unxy(f.on_b[0], f.on_b[1]);
            fo[q] = DVec2::from_array(f0);
            fo[q + 1] = DVec2::from_array(f1);
            let [t0, t1] = unxy(f.torque_a, f.torque_b);
            to[q] = t0;
            to[q + 1] = t1;
            let o = f.overlap.to_array();
            ov[q] = o[0];
            ov[q + 1] = o[1];
            let (d, r) = (f.damping_j.to_array(), f.friction_j.to_array());
            damp += d[0];
            damp += d[1];
            fric += r[0];
            fric += r[1];
            q += 2;
        }
        if q < n {
            let (i, j) = (ci[q] as usize, cj[q] as usize);
            let f = linear_pair(law_of(i, j), &body(i), &body(j), &mut sh[q], self.dt);
            fo[q] = f.on_b;
            to[q] = [f.torque_a, f.torque_b];
            ov[q] = f.overlap;
            damp += f.damping_j;
            fric += f.friction_j;
        }
        (damp, fric)
    }

    /// The same code compiled for AVX2 (four f64 lanes per register). No FMA: the results are
    /// the bits of the portable build.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(
        &self,
        sh: &mut [DVec2],
        fo: &mut [DVec2],
        to: &mut [[f64; 2]],
        ov: &mut [f64],
    ) -> (f64, f64) {
        self.run_generic::<false>(sh, fo, to, ov)
    }

    /// The same code compiled for AVX-512 (eight f64 lanes per register), again without FMA;
    /// full blocks are filled by AVX-512 gathers and written back by interleaving permutes
    /// (the same values moved, so the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512(
        &self,
        sh: &mut [DVec2],
        fo: &mut [DVec2],
        to: &mut [[f64; 2]],
        ov: &mut [f64],
    ) -> (f64, f64) {
        self.run_generic::<true>(sh, fo, to, ov)
    }

    /// `SIMD`: move full blocks in and out with AVX-512 gathers and permutes (only in the
    /// AVX-512F build).
    #[inline(always)]
    fn run_generic<const SIMD: bool>(
        &self,
        sh: &mut [DVec2],
        fo: &mut [DVec2],
        to: &mut [[f64; 2]],
        ov: &mut [f64],
    ) -> (f64, f64) {
        let v = self.view;
        let n = sh.len();
        let (fo, to, ov) = (&mut fo[..n], &mut to[..n], &mut ov[..n]);
        let (ci, cj) = (&self.ci[..n], &self.cj[..n]);
        let v = v.even();
        let (np, mat) = (v.pos.len(), v.mat);
        let body = |i: usize| v.body(i);
        let one_law = self.uniform_law.is_some();
        let (mut damp, mut fric) = (0.0, 0.0);
        let mut lanes = PairLanes::default();
        if let Some(k) = self.uniform_law {
            lanes.set_law_all(&self.laws[k]);
        }
        let mut out = PairLanesOut::default();
        let mut start = 0;
        while start < n {
            let len = LANES.min(n - start);
            // Prefetch the second particles four blocks ahead (the leading edge of the
            // sweep: the first particles and most second ones are already in the cache).
            let ahead = start + 4 * LANES;
            if ahead < n {
                v.prefetch_bodies(&cj[ahead..(ahead + LANES).min(n)]);
            }
            #[cfg(target_arch = "x86_64")]
            let gathered = SIMD && len == LANES && np < hfdem_kernels::avx512::MAX_BODIES && {
                let r = start..start + LANES;
                let (i, j): (&[u32; LANES], &[u32; LANES]) = (
                    ci[r.clone()].try_into().expect("a full block"),
                    cj[r.clone()].try_into().expect("a full block"),
                );
                let shear: &[DVec2; LANES] = (&sh[r]).try_into().expect("a full block");
                // SAFETY: only instantiated with SIMD in the AVX-512F build (CPU checked); the
                // function checks every index against the particle count.
                unsafe { gather_pairs_avx512(&mut lanes, i, j, shear, &v) };
                true
            };
            #[cfg(not(target_arch = "x86_64"))]
            let gathered = false;
            if !gathered {
                for l in 0..LANES {
                    // A short last block repeats its last pair in the spare lanes (results
                    // unused).
                    let q = start + l.min(len - 1);
                    let (i, j) = (ci[q] as usize, cj[q] as usize);
                    assert!(i < np && j < np, "contact pair ({i}, {j}) out of range");
                    lanes.set_bodies(l, &body(i), &body(j), sh[q]);
                }
            }
            if !one_law {
                for l in 0..LANES {
                    let q = start + l.min(len - 1);
                    let (i, j) = (ci[q] as usize, cj[q] as usize);
                    let law = &self.laws[mat[i] as usize * self.n_mat + mat[j] as usize];
                    lanes.set_law(l, law);
                }
            }
            linear_pair_lanes(&mut lanes, self.dt, &mut out);
            if len == LANES {
                // A full block: fixed-length slices, so that the stores are unrolled and checked
                // once per block.
                let r = start..start + LANES;
                let (sh, fo, to, ov) = (
                    as_block_mut(&mut sh[r.clone()]),
                    as_block_mut(&mut fo[r.clone()]),
                    as_block_mut(&mut to[r.clone()]),
                    as_block_mut(&mut ov[r]),
                );
                #[cfg(target_arch = "x86_64")]
                let stored = SIMD && {
                    // SAFETY: only instantiated with SIMD in the AVX-512F build (CPU checked).
                    unsafe { store_pairs_avx512(&lanes, &out, sh, fo, to) };
                    true
                };
                #[cfg(not(target_arch = "x86_64"))]
                let stored = false;
                if !stored {
                    for l in 0..LANES {
                        sh[l] = DVec2::new(lanes.shx[l], lanes.shy[l]);
                        fo[l] = DVec2::new(out.fx[l], out.fy[l]);
                        to[l] = [out.ta[l], out.tb[l]];
                    }
                }
                *ov = out.overlap;
                for l in 0..LANES {
                    damp += out.damping_j[l];
                    fric += out.friction_j[l];
                }
                start += len;
                continue;
            }
            for l in 0..len {
                let q = start + l;
                sh[q] = DVec2::new(lanes.shx[l], lanes.shy[l]);
                fo[q] = DVec2::new(out.fx[l], out.fy[l]);
                to[q] = [out.ta[l], out.tb[l]];
                ov[q] = out.overlap[l];
                damp += out.damping_j[l];
                fric += out.friction_j[l];
            }
            start += len;
        }
        (damp, fric)
    }
}

/// Fills the bodies and shear histories of a full block of `lanes` for the pairs `(i[l], j[l])`
/// by AVX-512 gathers and permutes: the values [`PairLanes::set_bodies`] copies, so the same
/// bits. Panics when an index is not below the particle count; the caller ensures
/// `v.pos.len() <` [`hfdem_kernels::avx512::MAX_BODIES`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn gather_pairs_avx512(
    lanes: &mut PairLanes,
    i: &[u32; LANES],
    j: &[u32; LANES],
    shear: &[DVec2; LANES],
    v: &BodyView<'_>,
) {
    use hfdem_kernels::avx512::{deinterleave, gather_bodies};
    use hfdem_kernels::slots::pair_slots_as_f64_ref;
    let (vecs, scalars) = ([v.pos, v.vel], [v.spin, v.rad, v.inv_m]);
    let l = lanes;
    // SAFETY: AVX-512F is enabled (this function's contract); the helpers check the lengths
    // and the indices.
    unsafe {
        gather_bodies(
            i,
            vecs,
            scalars,
            [[&mut l.ax, &mut l.ay], [&mut l.avx, &mut l.avy]],
            [&mut l.aw, &mut l.ar, &mut l.am],
        );
        gather_bodies(
            j,
            vecs,
            scalars,
            [[&mut l.bx, &mut l.by], [&mut l.bvx, &mut l.bvy]],
            [&mut l.bw, &mut l.br, &mut l.bm],
        );
        deinterleave(pair_slots_as_f64_ref(shear), &mut l.shx, &mut l.shy);
    }
}

/// Writes a full block's shear histories, forces and torques into the pair slots, interleaving
/// the lanes with AVX-512 permutes (the values the scalar loop stores, so the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn store_pairs_avx512(
    lanes: &PairLanes,
    out: &PairLanesOut,
    sh: &mut [DVec2; LANES],
    fo: &mut [DVec2; LANES],
    to: &mut [[f64; 2]; LANES],
) {
    use hfdem_kernels::avx512::interleave;
    use hfdem_kernels::slots::pair_slots_as_f64;
    // SAFETY: AVX-512F is enabled (this function's contract); the lengths match.
    unsafe {
        interleave(&lanes.shx, &lanes.shy, pair_slots_as_f64(sh));
        interleave(&out.fx, &out.fy, pair_slots_as_f64(fo));
        interleave(&out.ta, &out.tb, pair_slots_as_f64(to));
    }
}
