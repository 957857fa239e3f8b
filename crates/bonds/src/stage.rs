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
//! chunk the bonds go through a vector form of the scalar [`crate::law::parallel_bond`] (the
//! drivers of `stage/driver.rs`), the one of [`pair_kernel`] unless
//! [`ParallelBonds::with_kernel`] names another: two at a time in two-lane vectors (the default
//! without AVX-512), or in blocks of lanes (the bond constants and loads read in place, the two
//! bodies gathered) in an AVX-512, AVX2 or portable build; no fused multiply-add, so every lane
//! gives the bits of the scalar law.

mod driver;

use crate::law::{geometry, stresses, BondBody, BondLoad, BondProps};
use driver::{BondView, Failure, Slots};
use hfdem_core::{
    Access, BondList, Crack, DtBound, EnergyAccount, Field, Phase, Stage, StageError, State,
};
use hfdem_kernels::{pair_kernel, PairKernel, UnsupportedKernel};
use hfdem_particles::neighbors::{sum_pair_slots, PairAdjacency};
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
    kernel: PairKernel,
}

impl Default for ParallelBonds {
    fn default() -> Self {
        Self {
            adj: PairAdjacency::default(),
            built_for: (0, 0),
            kernel: pair_kernel(),
        }
    }
}

impl ParallelBonds {
    /// A new stage.
    pub fn new() -> Self {
        Self::default()
    }

    /// The same stage with its bond kernel in the form `kernel` instead of the one of the
    /// process ([`pair_kernel`]), for benchmarks; every form gives the same bits.
    pub fn with_kernel(mut self, kernel: PairKernel) -> Result<Self, UnsupportedKernel> {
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
