//! The parallel-bond stage: bond forces in parallel with the linear contact, bond failure and
//! crack records.
//!
//! Reads particle kinematics and radii (and, for the time-step bound, the contact list and the
//! materials); writes the bond list (`state.bonds`: loads, per-step forces, broken flags; the
//! stresses follow from the loads, [`max_stresses_pa`]) and appends to the crack log
//! (`state.cracks`, with the stresses at failure); accumulates particle forces and torques and
//! the ledger's `bond_broken_j`.
//!
//! Parallel and deterministic, as the contact stage: the bonds are evaluated into per-bond slots
//! in tasks of [`CHUNK`] particles (the bonds whose first particle is in the task), then each
//! particle sums its bonds in increasing bond order (in its own task while the slots are in the
//! cache, when all its bonds are there; in a second pass otherwise); breaks are collected per
//! task and applied in bond order. The bits never depend on the number of threads. Within a
//! chunk the bonds go through the kernel form of [`hfdem_particles::simd::pair_kernel_isa`]
//! (or [`ParallelBonds::with_kernel`]): two at a time through
//! [`crate::law_x2::parallel_bond_x2`] (the default without AVX-512), or [`LANES`] at a time
//! through [`crate::law::parallel_bond_lanes`] (the bond constants and loads read in place, the
//! two bodies gathered) in an AVX-512, AVX2 or portable build; no fused multiply-add, so every
//! lane gives the bits of the scalar [`crate::law::parallel_bond`].

use crate::law::{
    geometry, parallel_bond_lanes, stresses, BodyLanes, BondBody, BondLanesOut, BondLoad,
    BondProps, LoadLanes, PropLanes, LANES,
};
use crate::law_x2::{parallel_bond_x2, BondBodyX2, BondLoadX2, BondPropsX2};
use hfdem_core::{
    Access, BondList, Crack, DVec2, DtBound, EnergyAccount, Field, Phase, Stage, StageError, State,
};
use hfdem_particles::law_x2::{pair, unxy};
use hfdem_particles::neighbors::{sum_pair_slots, PairAdjacency};
#[cfg(target_arch = "x86_64")]
use hfdem_particles::simd::{interleave_avx512, pair_slots_as_f64};
use hfdem_particles::simd::{pair_kernel_isa, PairKernelIsa, UnsupportedKernel};
use rayon::prelude::*;

/// Particles per parallel task (the task evaluates the bonds whose first particle is among them,
/// then gathers them); fixed so that results never depend on the thread count.
pub const CHUNK: usize = 2048;

/// The elastic energy of the bonds at the moment they broke ([`released_energy_j`]), J, >= 0:
/// it leaves the mechanical system with the bond, so the balance counts it as dissipated.
pub const BOND_BROKEN: EnergyAccount = EnergyAccount::dissipated("bond_broken_j");

/// The parallel-bond stage (Potyondy & Cundall 2004 in 2D; see [`crate::law`] for the
/// equations). Phase `Force`; list it next to `LinearContact`, which keeps acting on bonded pairs
/// that touch ("bonds act in parallel with the linear contact").
///
/// The bonds themselves are data in `state.bonds`, installed before the pipeline is built
/// ([`crate::install_bonds`]); the stage holds only the adjacency it gathers with.
///
/// A bond that fails is removed in the step its stress reaches its strength: it applies no force
/// in that step, its elastic energy ([`released_energy_j`]) goes to
/// the ledger account [`BOND_BROKEN`], and a [`Crack`] is appended to `state.cracks`.
///
/// Time step: for every particle with an intact bond the stage reports the PFC estimate with the
/// bond and contact springs in parallel (`docs/physics.md#time-step-bounds`):
/// `sqrt(m / k_t)`, `k_t = sum_bonds kn_b A + sum_active_contacts kn`, and `sqrt(J / k_r)`,
/// `k_r = sum_bonds (kn_b I + ks_b A R^2) + sum_active_contacts ks R^2` (`R` the particle
/// radius: the lever arm of the shear springs). The contact stiffnesses are the series mix of the
/// two materials, as `LinearContact` uses them; a contact counts when the pair is in the contact
/// list and overlaps at the current positions.
#[derive(Debug, Clone)]
pub struct ParallelBonds {
    /// Per-particle adjacency of the pair list, for the ordered gather.
    adj: PairAdjacency,
    /// (bonds, particles) the adjacency was built for.
    built_for: (usize, usize),
    /// The form the bond kernel runs in.
    kernel: PairKernelIsa,
}

impl Default for ParallelBonds {
    fn default() -> Self {
        Self {
            adj: PairAdjacency::default(),
            built_for: (0, 0),
            kernel: pair_kernel_isa(),
        }
    }
}

impl ParallelBonds {
    /// A new stage.
    pub fn new() -> Self {
        Self::default()
    }

    /// The same stage with its bond kernel in the form `kernel` instead of the detected one
    /// ([`pair_kernel_isa`]); every form gives the same bits.
    pub fn with_kernel(mut self, kernel: PairKernelIsa) -> Result<Self, UnsupportedKernel> {
        self.kernel = kernel.check()?;
        Ok(self)
    }

    fn check(&self, state: &State) -> Result<(), String> {
        let b = &state.bonds;
        let m = b.len();
        let lens = [
            b.j.len(),
            b.radius_m.len(),
            b.normal_stiffness_pa_m.len(),
            b.shear_stiffness_pa_m.len(),
            b.tensile_strength_pa.len(),
            b.shear_strength_pa.len(),
            b.moment_contribution.len(),
            b.normal_force_n.len(),
            b.shear_force_n.len(),
            b.moment_n_m.len(),
            b.intact.len(),
            b.force_on_j_n.len(),
            b.torque_n_m.len(),
        ];
        if lens.iter().any(|&l| l != m) {
            return Err(format!(
                "the bond list's arrays have different lengths ({m} pairs; {lens:?})"
            ));
        }
        let n = state.particles.len();
        for k in 0..m {
            let (i, j) = (b.i[k], b.j[k]);
            if !(i < j && (j as usize) < n) {
                return Err(format!(
                    "bond {k} joins particles ({i}, {j}); need i < j < {n}"
                ));
            }
            if k > 0 && (b.i[k - 1], b.j[k - 1]) >= (i, j) {
                return Err(format!(
                    "bond {k} ({i}, {j}) is out of order: the list must be sorted by (i, j) without duplicates"
                ));
            }
            let pos = |x: f64| x > 0.0 && x.is_finite();
            if !pos(b.radius_m[k]) {
                return Err(format!(
                    "bond {k}: radius_m = {}, valid range > 0 m",
                    b.radius_m[k]
                ));
            }
            if !pos(b.normal_stiffness_pa_m[k]) || !pos(b.shear_stiffness_pa_m[k]) {
                return Err(format!(
                    "bond {k}: stiffnesses {} / {} Pa/m, valid range > 0, finite",
                    b.normal_stiffness_pa_m[k], b.shear_stiffness_pa_m[k]
                ));
            }
            if !(b.tensile_strength_pa[k] > 0.0 && b.shear_strength_pa[k] > 0.0) {
                return Err(format!(
                    "bond {k}: strengths {} / {} Pa, valid range > 0 Pa (may be infinite)",
                    b.tensile_strength_pa[k], b.shear_strength_pa[k]
                ));
            }
            if !(0.0..=1.0).contains(&b.moment_contribution[k]) {
                return Err(format!(
                    "bond {k}: moment_contribution = {}, valid range [0, 1]",
                    b.moment_contribution[k]
                ));
            }
        }
        Ok(())
    }

    /// Per-particle adjacency of the (sorted) bond list.
    fn build_adjacency(&mut self, bonds: &BondList, n: usize) {
        let m = bonds.len();
        self.adj
            .build(n, bonds.i.iter().copied().zip(bonds.j.iter().copied()));
        self.built_for = (m, n);
    }

    fn setup_error(&self, message: String) -> StageError {
        StageError::Setup {
            stage: self.name().into(),
            message,
        }
    }
}

/// The elastic energy a bond takes with it when it breaks, in the mid-point form
/// `Fn0 Fn1 / (2 kn A) + Fs0 Fs1 / (2 ks A) + M0 M1 / (2 kn I)` of its loads before (`0`) and
/// after (`1`) the step's increment.
///
/// That is the energy leapfrog's discrete energy `sum m v_(n-1/2) . v_(n+1/2) / 2 + E_bonds(x_n)`
/// loses when the bond's force is dropped in step `n` (for a spring `k`:
/// `H_(n-1) - m v_(n-1/2)^2 / 2 = k x_(n-1) x_n / 2`), so with it the ledger closes that balance
/// exactly for linear springs; it differs from the strain energy at failure, `F1^2 / (2 k)`, by
/// the fraction `1 - F0 / F1` (one step's load increment, tiny in quasi-static loading).
pub fn released_energy_j(p: &BondProps, before: &BondLoad, after: &BondLoad) -> f64 {
    let (a, inertia) = (p.area_m2(), p.inertia_m4());
    let (kn, ks) = (p.normal_stiffness_pa_m, p.shear_stiffness_pa_m);
    before.normal_force_n * after.normal_force_n / (2.0 * kn * a)
        + before.shear_force_n * after.shear_force_n / (2.0 * ks * a)
        + before.moment_n_m * after.moment_n_m / (2.0 * kn * inertia)
}

/// `(sigma_max, tau_max)` of bond `k` of `bonds` under its stored loads, Pa
/// (`sigma_max = -Fn/A + beta |M| Rb / I`, tension positive; `tau_max = |Fs| / A`): after a step
/// of [`ParallelBonds`], the bits it compared with the strengths (0 for a broken bond, whose loads
/// are cleared). Computed on demand rather than stored per bond: writing two more values per bond
/// every step cost the bond stage some 4 % of its time.
pub fn max_stresses_pa(bonds: &BondList, k: usize) -> (f64, f64) {
    let props = BondProps {
        radius_m: bonds.radius_m[k],
        normal_stiffness_pa_m: bonds.normal_stiffness_pa_m[k],
        shear_stiffness_pa_m: bonds.shear_stiffness_pa_m[k],
        tensile_strength_pa: bonds.tensile_strength_pa[k],
        shear_strength_pa: bonds.shear_strength_pa[k],
        moment_contribution: bonds.moment_contribution[k],
    };
    let load = BondLoad {
        normal_force_n: bonds.normal_force_n[k],
        shear_force_n: bonds.shear_force_n[k],
        moment_n_m: bonds.moment_n_m[k],
    };
    stresses(&props, &load)
}

/// How many bonds ahead the bond kernel prefetches its bond arrays (0: no prefetch).
const PREFETCH_BONDS: usize = 8 * LANES;

/// Whether the bond kernel prefetches the second particles of its bonds.
const PREFETCH_BODIES: bool = true;

/// The mutable per-bond slots of one chunk.
struct Slots<'a> {
    base: usize,
    normal: &'a mut [f64],
    shear: &'a mut [f64],
    moment: &'a mut [f64],
    force: &'a mut [DVec2],
    torque: &'a mut [[f64; 2]],
}

/// A failed bond of one chunk.
#[derive(Debug, Clone, Copy)]
struct Failure {
    /// The bond's index.
    bond: u32,
    /// How it failed.
    kind: hfdem_core::CrackKind,
    /// The elastic energy it released, J.
    released_j: f64,
    /// Its `sigma_max` and `tau_max` in the failing step, Pa.
    stresses_pa: (f64, f64),
}

/// The particle and bond arrays the bond kernel reads.
struct BondView<'a> {
    pos: &'a [DVec2],
    vel: &'a [DVec2],
    spin: &'a [f64],
    rad: &'a [f64],
    bi: &'a [u32],
    bj: &'a [u32],
    brad: &'a [f64],
    bkn: &'a [f64],
    bks: &'a [f64],
    bsc: &'a [f64],
    btc: &'a [f64],
    bbeta: &'a [f64],
    intact: &'a [bool],
    dt: f64,
    /// The form to run in (checked against the CPU when it was set).
    kernel: PairKernelIsa,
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

    /// Evaluates the intact bonds of one chunk into its slots ([`LANES`] at a time); returns
    /// the failures in bond order.
    fn run(&self, s: &mut Slots<'_>) -> Vec<Failure> {
        match self.kernel {
            // SAFETY: the stage's kernel is Avx512f only when the CPU supports AVX-512F.
            #[cfg(target_arch = "x86_64")]
            PairKernelIsa::Avx512f => unsafe { self.run_avx512(s) },
            // SAFETY: the stage's kernel is Avx2 only when the CPU supports AVX2.
            #[cfg(target_arch = "x86_64")]
            PairKernelIsa::Avx2 => unsafe { self.run_avx2(s) },
            PairKernelIsa::X2 => self.run_x2(s),
            _ => self.run_generic::<false>(s),
        }
    }

    /// Evaluates the intact bonds of one chunk into its slots two at a time with
    /// [`parallel_bond_x2`] (a lone last bond repeats itself in the second lane, whose results
    /// are unused); returns the failures in bond order.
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
            let gathered = GATHER && cnt == LANES && np < (1 << 30) && {
                let (i, j) = (full_u32(bi, q0), full_u32(bj, q0));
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
                        rb: full(brad, q0).expect("full block"),
                        kn: full(bkn, q0).expect("full block"),
                        ks: full(bks, q0).expect("full block"),
                        sc: full(bsc, q0).expect("full block"),
                        tc: full(btc, q0).expect("full block"),
                        beta: full(bbeta, q0).expect("full block"),
                    };
                    let ld = LoadLanes {
                        fn_n: full(s.normal, q0).expect("full block"),
                        fs_n: full(s.shear, q0).expect("full block"),
                        m_nm: full(s.moment, q0).expect("full block"),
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
                *full_mut(s.normal, q0) = out.fn_n;
                *full_mut(s.shear, q0) = out.fs_n;
                *full_mut(s.moment, q0) = out.m_nm;
                let (force, torque) = (full_mut(s.force, q0), full_mut(s.torque, q0));
                #[cfg(target_arch = "x86_64")]
                let stored = GATHER && {
                    // SAFETY: only instantiated with GATHER in the AVX-512F build (CPU
                    // checked); each destination holds 2 LANES f64.
                    unsafe {
                        interleave_avx512(&out.fx, &out.fy, pair_slots_as_f64(force));
                        interleave_avx512(&out.ta, &out.tb, pair_slots_as_f64(torque));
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

/// The block of [`LANES`] values of `v` from `q0`, mutable; `v` must hold them all.
#[inline(always)]
fn full_mut<T>(v: &mut [T], q0: usize) -> &mut [T; LANES] {
    (&mut v[q0..q0 + LANES]).try_into().expect("full block")
}

/// The block of [`LANES`] indices of `v` from `q0`; `v` must hold them all.
#[inline(always)]
fn full_u32(v: &[u32], q0: usize) -> &[u32; LANES] {
    v[q0..q0 + LANES].try_into().expect("full block")
}

/// Fills `lanes` with the bodies `i[l]` (side `a`) and `j[l]` (side `b`) by AVX-512 gathers:
/// the values [`BodyLanes::set`] copies, so the same bits. Panics when an index is not below
/// the particle count; the caller ensures `pos.len() < 2^30` (doubled indices fit an `i32`).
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
    use std::arch::x86_64::*;
    let np = pos.len();
    assert!(vel.len() == np && spin.len() == np && rad.len() == np && np < (1 << 30));
    const _: () = assert!(LANES == 16);
    // SAFETY (whole body): AVX-512F is enabled; every gathered index is checked below to be
    // below `np`, the length of all four arrays (`2 q + 1 < 2 np` for the DVec2 arrays).
    unsafe {
        let lim = _mm512_set1_epi32(np as i32);
        let vi = _mm512_loadu_si512(i.as_ptr() as *const _);
        let vj = _mm512_loadu_si512(j.as_ptr() as *const _);
        let bad = _mm512_cmpge_epu32_mask(vi, lim) | _mm512_cmpge_epu32_mask(vj, lim);
        assert!(bad == 0, "a bond's particle index is out of range");
        let (px, vx) = (pos.as_ptr() as *const f64, vel.as_ptr() as *const f64);
        let (w, r) = (spin.as_ptr(), rad.as_ptr());
        for h in 0..2 {
            let (ii, jj) = if h == 0 {
                (_mm512_castsi512_si256(vi), _mm512_castsi512_si256(vj))
            } else {
                (
                    _mm512_extracti64x4_epi64::<1>(vi),
                    _mm512_extracti64x4_epi64::<1>(vj),
                )
            };
            let (i2, j2) = (_mm256_slli_epi32::<1>(ii), _mm256_slli_epi32::<1>(jj));
            let o = 8 * h;
            let st =
                |dst: &mut [f64; LANES], v: __m512d| _mm512_storeu_pd(dst.as_mut_ptr().add(o), v);
            st(&mut lanes.ax, _mm512_i32gather_pd::<8>(i2, px));
            st(&mut lanes.ay, _mm512_i32gather_pd::<8>(i2, px.add(1)));
            st(&mut lanes.avx, _mm512_i32gather_pd::<8>(i2, vx));
            st(&mut lanes.avy, _mm512_i32gather_pd::<8>(i2, vx.add(1)));
            st(&mut lanes.aw, _mm512_i32gather_pd::<8>(ii, w));
            st(&mut lanes.ar, _mm512_i32gather_pd::<8>(ii, r));
            st(&mut lanes.bx, _mm512_i32gather_pd::<8>(j2, px));
            st(&mut lanes.by, _mm512_i32gather_pd::<8>(j2, px.add(1)));
            st(&mut lanes.bvx, _mm512_i32gather_pd::<8>(j2, vx));
            st(&mut lanes.bvy, _mm512_i32gather_pd::<8>(j2, vx.add(1)));
            st(&mut lanes.bw, _mm512_i32gather_pd::<8>(jj, w));
            st(&mut lanes.br, _mm512_i32gather_pd::<8>(jj, r));
        }
    }
}

/// Software prefetch of the cache line holding `v[i]` (a hint: no effect on results).
#[inline(always)]
fn prefetch<T>(v: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    if i < v.len() {
        // SAFETY: the pointer is in bounds; prefetching has no architectural effect.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                v.as_ptr().add(i) as *const i8
            )
        }
    }
}

/// The block of [`LANES`] values of `v` from `q0`, when `v` holds them all.
#[inline(always)]
fn full(v: &[f64], q0: usize) -> Option<&[f64; LANES]> {
    v.get(q0..q0 + LANES).and_then(|x| x.try_into().ok())
}

impl Stage for ParallelBonds {
    fn name(&self) -> &str {
        "parallel-bonds"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Contacts),
            Access::Write(Field::Bonds),
            Access::Write(Field::Cracks),
            Access::Accumulate(Field::Forces),
            Access::Accumulate(Field::Ledger),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        state.ledger.register(BOND_BROKEN);
        self.check(state).map_err(|m| self.setup_error(m))?;
        self.build_adjacency(&state.bonds, state.particles.len());
        Ok(())
    }

    fn stable_dt(&self, state: &State) -> Option<DtBound> {
        let p = &state.particles;
        let b = &state.bonds;
        let n = p.len();
        let mut kt = vec![0.0f64; n];
        let mut kr = vec![0.0f64; n];
        let mut bonded = vec![false; n];
        for k in 0..b.len() {
            if !b.intact[k] {
                continue;
            }
            let (i, j) = (b.i[k] as usize, b.j[k] as usize);
            let (a, inertia) = (b.area_m2(k), b.inertia_m4(k));
            let kn_a = b.normal_stiffness_pa_m[k] * a;
            let ks_a = b.shear_stiffness_pa_m[k] * a;
            let kn_i = b.normal_stiffness_pa_m[k] * inertia;
            for q in [i, j] {
                kt[q] += kn_a;
                kr[q] += kn_i + ks_a * p.radius[q] * p.radius[q];
                bonded[q] = true;
            }
        }
        let c = &state.contacts;
        let mats = &state.materials;
        for k in 0..c.len().min(c.j.len()) {
            let (i, j) = (c.i[k] as usize, c.j[k] as usize);
            // Touching now (from the positions: the contact stage may not have run yet).
            if i >= n
                || j >= n
                || p.position[i].distance(p.position[j]) >= p.radius[i] + p.radius[j]
            {
                continue;
            }
            if !(bonded.get(i).copied().unwrap_or(false) || bonded.get(j).copied().unwrap_or(false))
            {
                continue;
            }
            let (Some(ma), Some(mb)) = (
                mats.get(p.material[i] as usize),
                mats.get(p.material[j] as usize),
            ) else {
                continue;
            };
            let (kn, ks, _) = ma.mix(mb);
            for q in [i, j] {
                kt[q] += kn;
                kr[q] += ks * p.radius[q] * p.radius[q];
            }
        }
        let mut best = f64::INFINITY;
        let mut why = String::new();
        for q in 0..n {
            if !bonded[q] {
                continue;
            }
            if p.inv_mass[q] > 0.0 && kt[q] > 0.0 {
                let t = (p.mass[q] / kt[q]).sqrt();
                if t < best {
                    best = t;
                    why = format!(
                        "parallel-bonds: translational sqrt(m/k) (bonds + contacts) at particle {q}"
                    );
                }
            }
            if p.inv_inertia[q] > 0.0 && kr[q] > 0.0 {
                let t = (p.inertia[q] / kr[q]).sqrt();
                if t < best {
                    best = t;
                    why = format!(
                        "parallel-bonds: rotational sqrt(I/k_rot) (bonds + contacts) at particle {q}"
                    );
                }
            }
        }
        best.is_finite().then_some(DtBound {
            dt_s: best,
            reason: why,
        })
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        if self.built_for != (state.bonds.len(), state.particles.len()) {
            self.check(state).map_err(|m| self.setup_error(m))?;
            self.build_adjacency(&state.bonds, state.particles.len());
        }
        if state.bonds.is_empty() {
            return Ok(());
        }
        let dt = state.clock.dt_s;
        let p = &mut state.particles;
        let b = &mut state.bonds;
        let (pos, vel, spin, rad) = (&p.position, &p.velocity, &p.spin, &p.radius);
        let body = |q: usize| BondBody {
            x: pos[q],
            v: vel[q],
            w: spin[q],
            r: rad[q],
        };
        let (bi, bj, brad, bkn, bks, bsc, btc, bbeta, intact) = (
            &b.i,
            &b.j,
            &b.radius_m,
            &b.normal_stiffness_pa_m,
            &b.shear_stiffness_pa_m,
            &b.tensile_strength_pa,
            &b.shear_strength_pa,
            &b.moment_contribution,
            &b.intact,
        );
        // 1. Per block of CHUNK particles, in parallel: the intact bonds whose first particle is
        // in the block, into their own slots (with the failures of the block), then the gather
        // of the block's particles whose bonds all belong to it (the slots are still in the
        // core's cache). Each particle sums its bonds in increasing bond order: first those where
        // it is `j` (their `i` is smaller, so they come earlier in the sorted list), then those
        // where it is `i`. Newton's third law holds exactly: `i` subtracts the value `j` adds.
        let n = p.len();
        let adj = &self.adj;
        let pair_start = &adj.pair_start;
        let mut tasks = Vec::with_capacity(n.div_ceil(CHUNK));
        {
            let (mut no, mut sh, mut mo, mut fo, mut to) = (
                &mut b.normal_force_n[..],
                &mut b.shear_force_n[..],
                &mut b.moment_n_m[..],
                &mut b.force_on_j_n[..],
                &mut b.torque_n_m[..],
            );
            let (mut fc, mut tc) = (&mut p.force[..], &mut p.torque[..]);
            let mut a0 = 0;
            while a0 < n {
                let a1 = (a0 + CHUNK).min(n);
                let base = pair_start[a0] as usize;
                let len = pair_start[a1] as usize - base;
                let (no0, no1) = std::mem::take(&mut no).split_at_mut(len);
                let (sh0, sh1) = std::mem::take(&mut sh).split_at_mut(len);
                let (mo0, mo1) = std::mem::take(&mut mo).split_at_mut(len);
                let (fo0, fo1) = std::mem::take(&mut fo).split_at_mut(len);
                let (to0, to1) = std::mem::take(&mut to).split_at_mut(len);
                (no, sh, mo, fo, to) = (no1, sh1, mo1, fo1, to1);
                let (fc0, fc1) = std::mem::take(&mut fc).split_at_mut(a1 - a0);
                let (tc0, tc1) = std::mem::take(&mut tc).split_at_mut(a1 - a0);
                (fc, tc) = (fc1, tc1);
                tasks.push((
                    a0,
                    Slots {
                        base,
                        normal: no0,
                        shear: sh0,
                        moment: mo0,
                        force: fo0,
                        torque: to0,
                    },
                    fc0,
                    tc0,
                ));
                a0 = a1;
            }
        }
        let view = BondView {
            pos,
            vel,
            spin,
            rad,
            bi,
            bj,
            brad,
            bkn,
            bks,
            bsc,
            btc,
            bbeta,
            intact,
            dt,
            kernel: self.kernel,
        };
        let failures: Vec<Vec<Failure>> = tasks
            .into_par_iter()
            .map(|(a0, mut s, fc, tc)| {
                let failed = view.run(&mut s);
                let k0 = s.base;
                let (fo, to) = (&*s.force, &*s.torque);
                for q in 0..fc.len() {
                    let a = a0 + q;
                    let bonds = adj.of(a);
                    if bonds.is_empty() || adj.reaches_before(a, k0) {
                        continue;
                    }
                    let (sf, st) = sum_pair_slots(bonds, k0, fo, to);
                    fc[q] += sf;
                    tc[q] += st;
                }
                failed
            })
            .collect();
        // 2. The particles with a bond to an earlier block, once every slot is written.
        let (fo, to) = (&b.force_on_j_n, &b.torque_n_m);
        p.force
            .par_chunks_mut(CHUNK)
            .zip(p.torque.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(chunk, (f, t))| {
                let a0 = chunk * CHUNK;
                let k0 = pair_start[a0] as usize;
                for q in 0..f.len() {
                    let a = a0 + q;
                    if !adj.reaches_before(a, k0) {
                        continue;
                    }
                    let (sf, st) = sum_pair_slots(adj.of(a), 0, fo, to);
                    f[q] += sf;
                    t[q] += st;
                }
            });
        // 3. Failures, in bond order: energy to the ledger, a crack record, the bond removed.
        let (time_s, step) = (state.clock.time_s, state.clock.step);
        for f in failures.into_iter().flatten() {
            let (k, kind) = (f.bond as usize, f.kind);
            state.ledger.add(BOND_BROKEN, f.released_j);
            let (i, j) = (b.i[k] as usize, b.j[k] as usize);
            let (n, la, _) = geometry(&body(i), &body(j));
            let mut orientation = n.y.atan2(n.x) + std::f64::consts::FRAC_PI_2;
            // A line's orientation is defined modulo pi: bring it into [0, pi).
            orientation = orientation.rem_euclid(std::f64::consts::PI);
            if orientation >= std::f64::consts::PI {
                orientation = 0.0;
            }
            state.cracks.push(Crack {
                time_s,
                step,
                location_m: pos[i] + n * la,
                orientation_rad: orientation,
                length_m: 2.0 * b.radius_m[k],
                kind,
                particles: [b.i[k], b.j[k]],
                bond: k as u32,
                sigma_max_pa: f.stresses_pa.0,
                tau_max_pa: f.stresses_pa.1,
            });
            b.intact[k] = false;
            b.normal_force_n[k] = 0.0;
            b.shear_force_n[k] = 0.0;
            b.moment_n_m[k] = 0.0;
        }
        Ok(())
    }
}
