//! The linear-contact stage: neighbour upkeep, particle-particle and particle-wall contacts.
//!
//! Reads particle kinematics, radii, masses, materials and walls; writes the shared
//! [`hfdem_core::ContactList`]; accumulates particle forces and torques, wall reactions and the
//! ledger's damping, friction and wall work.
//!
//! Parallel and deterministic: pair forces are computed in parallel into per-pair slots, then each
//! particle gathers its pairs in increasing pair order, so the bits never depend on thread count.
//! A task's pairs go through the form of the kernel the stage was given ([`PairKernel`]); the
//! block loops that run each form are in `contact/driver.rs`, the law itself in
//! [`crate::law::linear_pair`].

mod driver;

use crate::energy::{DAMPING, FRICTION, WALL_WORK};
use crate::law::{linear_pair, Body, MixedLaw};
use crate::neighbors::NeighborGrid;
use crate::neighbors::{sum_pair_slots, PairAdjacency};
use driver::{BodyView, PairChunk};
use hfdem_core::{Access, DVec2, DtBound, Field, Phase, Stage, StageError, State};
use hfdem_kernels::{pair_kernel, PairKernel, UnsupportedKernel};
use rayon::prelude::*;

/// Parameters of the linear contact model (mixing of stiffness and friction is per material).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearContactParams {
    /// Normal dashpot as a fraction of critical damping, in [0, 1).
    pub normal_damping_ratio: f64,
    /// Shear dashpot as a fraction of critical damping, in [0, 1).
    pub shear_damping_ratio: f64,
    /// Verlet skin in m (> 0); the neighbour list is rebuilt when a particle moved `skin / 2`.
    pub skin_m: f64,
}

impl Default for LinearContactParams {
    fn default() -> Self {
        Self {
            normal_damping_ratio: 0.0,
            shear_damping_ratio: 0.0,
            skin_m: 1e-4,
        }
    }
}

/// Particles per task of the pair stage (fixed, so results never depend on thread count).
/// Re-exported, hidden, as `hfdem_particles::PAIR_BLOCK_PARTICLES` for the tests that must
/// span several tasks.
pub const BLOCK: usize = 2048;

/// Particle-wall contact candidates (structure of arrays), sorted by (particle, wall, feature).
#[derive(Debug, Clone, Default)]
pub struct WallContacts {
    /// Particle index.
    pub particle: Vec<u32>,
    /// Wall index.
    pub wall: Vec<u32>,
    /// Feature (segment) of the wall.
    pub feature: Vec<u32>,
    /// Shear force history on the particle... stored as the force on the wall side, N.
    pub shear: Vec<DVec2>,
    /// Whether the candidate touched in the last step.
    pub active: Vec<bool>,
    /// Total force on the particle this step, N.
    pub force_on_particle: Vec<DVec2>,
}

impl WallContacts {
    fn clear(&mut self) {
        self.particle.clear();
        self.wall.clear();
        self.feature.clear();
        self.shear.clear();
        self.active.clear();
        self.force_on_particle.clear();
    }
}

/// The linear contact stage (see the module docs).
#[derive(Debug, Clone)]
pub struct LinearContact {
    /// Model parameters.
    pub params: LinearContactParams,
    grid: NeighborGrid,
    laws: Vec<MixedLaw>,
    n_mat: usize,
    /// Per-particle adjacency of the pair list, for the ordered gather.
    adj: PairAdjacency,
    /// Wall contact candidates and their history.
    pub walls: WallContacts,
    wall_ref: Vec<DVec2>,
    touch_scratch: Vec<(usize, DVec2)>,
    /// The form the pair kernel runs in.
    kernel: PairKernel,
}

impl LinearContact {
    /// A new stage with the given parameters.
    pub fn new(params: LinearContactParams) -> Self {
        Self {
            params,
            grid: NeighborGrid::default(),
            laws: vec![],
            n_mat: 0,
            adj: PairAdjacency::default(),
            walls: WallContacts::default(),
            wall_ref: vec![],
            touch_scratch: vec![],
            kernel: pair_kernel(),
        }
    }

    /// The same stage with its pair kernel in the form `kernel` instead of the one of the
    /// process ([`pair_kernel`]), for benchmarks; every form gives the same bits.
    pub fn with_kernel(mut self, kernel: PairKernel) -> Result<Self, UnsupportedKernel> {
        self.kernel = kernel.check()?;
        Ok(self)
    }

    /// The form the pair kernel runs in.
    pub fn kernel(&self) -> PairKernel {
        self.kernel
    }

    /// Number of neighbour-list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.grid.rebuilds
    }

    /// Mixed law of two materials.
    #[inline(always)]
    fn law(&self, a: u16, b: u16) -> &MixedLaw {
        &self.laws[a as usize * self.n_mat + b as usize]
    }

    fn needs_rebuild(&self, state: &State) -> bool {
        let half = 0.5 * self.params.skin_m;
        if self.grid.reference.len() != state.particles.len()
            || self.wall_ref.len() != state.walls.len()
        {
            return true;
        }
        if state
            .walls
            .list
            .iter()
            .zip(&self.wall_ref)
            .any(|(w, r)| w.displacement_m.distance_squared(*r) > half * half)
        {
            return true;
        }
        self.grid.max_displacement_sq(&state.particles.position) > half * half
    }

    fn rebuild(&mut self, state: &mut State) {
        let p = &state.particles;
        let skin = self.params.skin_m;
        // The new pairs arrive in sorted per-chunk lists, so that no full-size scratch list is
        // needed next to the old contact list (this keeps the peak memory of a rebuild low).
        let chunks = self.grid.build_chunks(&p.position, &p.radius, skin);
        let m: usize = chunks.iter().map(Vec::len).sum();
        // No allocation at a rebuild once the buffers are large enough (fresh pages cost a
        // page fault each, which dominated frequent rebuilds): the new shear history is built in
        // the old force buffer (its content is recomputed before anyone reads it), the buffers
        // then swap, and the other per-step outputs are resized in place.
        let c = &mut state.contacts;
        let mut shear = std::mem::take(&mut c.force_on_j_n);
        shear.clear();
        shear.reserve_exact(m);
        // Carry shear history from the old list (both sorted by (i, j)).
        let mut k = 0usize;
        for &(i, j) in chunks.iter().flatten() {
            while k < c.i.len() && (c.i[k], c.j[k]) < (i, j) {
                k += 1;
            }
            if k < c.i.len() && (c.i[k], c.j[k]) == (i, j) {
                shear.push(c.shear_force_n[k]);
            } else {
                shear.push(DVec2::ZERO);
            }
        }
        let mut force = std::mem::replace(&mut c.shear_force_n, shear);
        c.i.clear();
        c.j.clear();
        c.i.reserve_exact(m);
        c.j.reserve_exact(m);
        for chunk in chunks {
            c.i.extend(chunk.iter().map(|p| p.0));
            c.j.extend(chunk.iter().map(|p| p.1));
        }
        // reserve_exact: grow to the new size, not to double the old capacity.
        force.clear();
        force.reserve_exact(m);
        force.resize(m, DVec2::ZERO);
        c.force_on_j_n = force;
        c.torque_n_m.clear();
        c.torque_n_m.reserve_exact(m);
        c.torque_n_m.resize(m, [0.0; 2]);
        c.overlap_m.clear();
        c.overlap_m.reserve_exact(m);
        c.overlap_m.resize(m, 0.0);
        // Per-particle adjacency for the ordered gather.
        let n = p.len();
        self.adj
            .build(n, c.i.iter().copied().zip(c.j.iter().copied()));
        self.rebuild_walls(state);
    }

    fn rebuild_walls(&mut self, state: &State) {
        let old = std::mem::take(&mut self.walls);
        let mut new = WallContacts::default();
        new.clear();
        let p = &state.particles;
        let reach = self.params.skin_m;
        let mut feats = Vec::new();
        for i in 0..p.len() {
            for (w, wall) in state.walls.list.iter().enumerate() {
                feats.clear();
                wall.features_near(p.position[i], p.radius[i] + reach, |f| feats.push(f));
                feats.sort_unstable();
                for &f in &feats {
                    new.particle.push(i as u32);
                    new.wall.push(w as u32);
                    new.feature.push(f);
                }
            }
        }
        // Carry history by key.
        let mut k = 0usize;
        let key = |wc: &WallContacts, a: usize| (wc.particle[a], wc.wall[a], wc.feature[a]);
        for a in 0..new.particle.len() {
            let kk = key(&new, a);
            while k < old.particle.len() && key(&old, k) < kk {
                k += 1;
            }
            if k < old.particle.len() && key(&old, k) == kk {
                new.shear.push(old.shear[k]);
                new.active.push(old.active[k]);
            } else {
                new.shear.push(DVec2::ZERO);
                new.active.push(false);
            }
        }
        new.force_on_particle
            .resize(new.particle.len(), DVec2::ZERO);
        self.walls = new;
        self.wall_ref = state.walls.list.iter().map(|w| w.displacement_m).collect();
    }

    /// Pair forces and their gather, one block of [`BLOCK`] particles per task: a task evaluates
    /// the pairs whose first particle is in its block, then sums the pairs of each of its
    /// particles whose pairs all belong to the block (the slots are still in the core's cache);
    /// the remaining particles, whose partner `i < j` lies in an earlier block, are summed in a
    /// second pass once every slot is written. Each particle sums its pairs in increasing pair
    /// order either way, so the bits never depend on the thread count.
    fn particle_pairs(&mut self, state: &mut State) {
        let dt = state.clock.dt_s;
        let p = &mut state.particles;
        let c = &mut state.contacts;
        let n = p.len();
        let np = n;
        let view = BodyView {
            pos: &p.position[..np],
            vel: &p.velocity[..np],
            spin: &p.spin[..np],
            rad: &p.radius[..np],
            inv_m: &p.inv_mass[..np],
            mat: &p.material[..np],
        };
        let (laws, n_mat, kernel) = (&self.laws[..], self.n_mat, self.kernel);
        // When every particle has one material (walls may have others), every particle pair
        // has the same law, which the kernel then sets once instead of per lane.
        let uniform_law = match view.mat.first() {
            Some(&m) if view.mat.iter().all(|&x| x == m) => Some(m as usize * (n_mat + 1)),
            _ => None,
        };
        let (ci, cj) = (&c.i[..], &c.j[..]);
        let adj = &self.adj;
        let pair_start = &adj.pair_start;
        // Split the pair slots and the particle accumulators into the blocks' disjoint slices.
        let mut tasks = Vec::with_capacity(n.div_ceil(BLOCK));
        {
            let (mut sh, mut fo, mut to, mut ov) = (
                &mut c.shear_force_n[..],
                &mut c.force_on_j_n[..],
                &mut c.torque_n_m[..],
                &mut c.overlap_m[..],
            );
            let (mut fc, mut tc) = (&mut p.force[..], &mut p.torque[..]);
            let mut a0 = 0;
            while a0 < n {
                let a1 = (a0 + BLOCK).min(n);
                let m = (pair_start[a1] - pair_start[a0]) as usize;
                let (sh0, sh1) = std::mem::take(&mut sh).split_at_mut(m);
                let (fo0, fo1) = std::mem::take(&mut fo).split_at_mut(m);
                let (to0, to1) = std::mem::take(&mut to).split_at_mut(m);
                let (ov0, ov1) = std::mem::take(&mut ov).split_at_mut(m);
                let (fc0, fc1) = std::mem::take(&mut fc).split_at_mut(a1 - a0);
                let (tc0, tc1) = std::mem::take(&mut tc).split_at_mut(a1 - a0);
                (sh, fo, to, ov, fc, tc) = (sh1, fo1, to1, ov1, fc1, tc1);
                tasks.push((a0, sh0, fo0, to0, ov0, fc0, tc0));
                a0 = a1;
            }
        }
        let energies: Vec<(f64, f64)> = tasks
            .into_par_iter()
            .map(|(a0, sh, fo, to, ov, fc, tc)| {
                let k0 = pair_start[a0] as usize;
                let m = sh.len();
                let pairs = PairChunk {
                    kernel,
                    view: &view,
                    laws,
                    n_mat,
                    uniform_law,
                    ci: &ci[k0..k0 + m],
                    cj: &cj[k0..k0 + m],
                    dt,
                };
                let energy = pairs.run(sh, fo, to, ov);
                // Gather the particles whose pairs are all in this block.
                let (fo, to) = (&*fo, &*to);
                for q in 0..fc.len() {
                    let a = a0 + q;
                    if adj.reaches_before(a, k0) {
                        continue;
                    }
                    let (f, t) = sum_pair_slots(adj.of(a), k0, fo, to);
                    fc[q] += f;
                    tc[q] += t;
                }
                energy
            })
            .collect();
        for &(d, f) in &energies {
            state.ledger.add(DAMPING, d);
            state.ledger.add(FRICTION, f);
        }
        // Second pass: the particles with a partner in an earlier block.
        let c = &state.contacts;
        let (fo, to) = (&c.force_on_j_n[..], &c.torque_n_m[..]);
        let p = &mut state.particles;
        p.force
            .par_chunks_mut(BLOCK)
            .zip(p.torque.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (fc, tc))| {
                let a0 = b * BLOCK;
                let k0 = pair_start[a0] as usize;
                for q in 0..fc.len() {
                    let a = a0 + q;
                    if !adj.reaches_before(a, k0) {
                        continue;
                    }
                    let (f, t) = sum_pair_slots(adj.of(a), 0, fo, to);
                    fc[q] += f;
                    tc[q] += t;
                }
            });
    }

    fn wall_pairs(&mut self, state: &mut State) {
        let dt = state.clock.dt_s;
        let (laws, n_mat) = (&self.laws, self.n_mat);
        let wc = &mut self.walls;
        let touching = &mut self.touch_scratch;
        let n = wc.particle.len();
        let mut k = 0;
        while k < n {
            // One group: all candidate features of one particle on one wall.
            let mut end = k + 1;
            while end < n && wc.particle[end] == wc.particle[k] && wc.wall[end] == wc.wall[k] {
                end += 1;
            }
            let i = wc.particle[k] as usize;
            let wall = &state.walls.list[wc.wall[k] as usize];
            let p = &state.particles;
            let x = p.position[i];
            let r = p.radius[i];
            // Closest points and whether each is at a vertex (t = 0 or 1).
            touching.clear();
            for a in k..end {
                let f = wc.feature[a];
                let (s0, s1) = wall.feature(f);
                let ab = s1 - s0;
                let l2 = ab.length_squared();
                let t = if l2 > 0.0 {
                    ((x - s0).dot(ab) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let cp = s0 + ab * t;
                if cp.distance_squared(x) >= r * r {
                    continue;
                }
                // A vertex contact is kept by one feature only: skip the start vertex when the
                // previous feature is a candidate (it has the same vertex or a closer interior
                // point), and the end vertex when the particle projects past it onto the next
                // feature (which then has a closer point: in its interior or further along).
                let has = |g: u32| (k..end).any(|b| wc.feature[b] == g);
                if t == 0.0 && f > 0 && has(f - 1) {
                    continue;
                }
                if t == 1.0 && has(f + 1) {
                    let (n0, n1) = wall.feature(f + 1);
                    let nab = n1 - n0;
                    let nl2 = nab.length_squared();
                    let nt_ = if nl2 > 0.0 {
                        (x - n0).dot(nab) / nl2
                    } else {
                        0.0
                    };
                    if nt_ > 0.0 {
                        continue;
                    }
                }
                // Right above a vertex, rounding can put the projection just inside both
                // neighbouring features (t = 1 - eps and t = eps): the same point, one contact.
                let same_point = (r * 1e-9).powi(2);
                if touching.iter().any(|&(b, q)| {
                    wc.feature[b].abs_diff(f) == 1 && q.distance_squared(cp) <= same_point
                }) {
                    continue;
                }
                touching.push((a, cp));
            }
            let is_touching = |a: usize| touching.iter().any(|t| t.0 == a);
            // History follows a contact that rolls from one feature onto its neighbour.
            for &(a, _) in touching.iter() {
                if !wc.active[a] && wc.shear[a] == DVec2::ZERO {
                    for b in k..end {
                        if b != a
                            && wc.active[b]
                            && !is_touching(b)
                            && wc.feature[b].abs_diff(wc.feature[a]) == 1
                        {
                            wc.shear[a] = wc.shear[b];
                            wc.shear[b] = DVec2::ZERO;
                            wc.active[b] = false;
                            break;
                        }
                    }
                }
            }
            let law = laws[p.material[i] as usize * n_mat + wall.material as usize];
            let body = Body {
                x,
                v: p.velocity[i],
                w: p.spin[i],
                r,
                inv_m: p.inv_mass[i],
            };
            let mut force = DVec2::ZERO;
            let mut torque = 0.0;
            for a in k..end {
                let touch = touching.iter().find(|t| t.0 == a);
                match touch {
                    None => {
                        wc.shear[a] = DVec2::ZERO;
                        wc.active[a] = false;
                        wc.force_on_particle[a] = DVec2::ZERO;
                    }
                    Some(&(_, cp)) => {
                        let wp = Body {
                            x: cp,
                            v: wall.velocity_m_s,
                            w: 0.0,
                            r: 0.0,
                            inv_m: 0.0,
                        };
                        let f = linear_pair(&law, &body, &wp, &mut wc.shear[a], dt);
                        wc.active[a] = true;
                        wc.force_on_particle[a] = -f.on_b;
                        force -= f.on_b;
                        torque += f.torque_a;
                        state.ledger.add(DAMPING, f.damping_j);
                        state.ledger.add(FRICTION, f.friction_j);
                        state
                            .ledger
                            .add(WALL_WORK, (-f.on_b).dot(wall.velocity_m_s) * dt);
                    }
                }
            }
            let w = wc.wall[k] as usize;
            state.particles.force[i] += force;
            state.particles.torque[i] += torque;
            state.walls.list[w].reaction_n -= force;
            k = end;
        }
    }
}

impl Stage for LinearContact {
    fn name(&self) -> &str {
        "linear-contact"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Walls),
            Access::Write(Field::Contacts),
            Access::Accumulate(Field::Forces),
            Access::Accumulate(Field::WallReactions),
            Access::Accumulate(Field::Ledger),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        let bad = |message: String| StageError::Setup {
            stage: self.name().into(),
            message,
        };
        let pr = &self.params;
        if !(0.0..1.0).contains(&pr.normal_damping_ratio) {
            return Err(bad(format!(
                "normal_damping_ratio = {}, valid range [0, 1)",
                pr.normal_damping_ratio
            )));
        }
        if !(0.0..1.0).contains(&pr.shear_damping_ratio) {
            return Err(bad(format!(
                "shear_damping_ratio = {}, valid range [0, 1)",
                pr.shear_damping_ratio
            )));
        }
        if !(pr.skin_m > 0.0 && pr.skin_m.is_finite()) {
            return Err(bad(format!("skin_m = {}, valid range > 0 m", pr.skin_m)));
        }
        for account in [DAMPING, FRICTION, WALL_WORK] {
            state.ledger.register(account);
        }
        let mats = &state.materials;
        if mats.is_empty() {
            return Err(bad("the scene has no material".into()));
        }
        if mats.len() > u16::MAX as usize {
            return Err(bad(format!(
                "{} materials, at most {}",
                mats.len(),
                u16::MAX
            )));
        }
        for (k, &m) in state.particles.material.iter().enumerate() {
            if m as usize >= mats.len() {
                return Err(bad(format!(
                    "particle {k} uses material {m}, valid range 0..{}",
                    mats.len()
                )));
            }
        }
        for (k, w) in state.walls.list.iter().enumerate() {
            if w.material as usize >= mats.len() {
                return Err(bad(format!(
                    "wall {k} uses material {}, valid range 0..{}",
                    w.material,
                    mats.len()
                )));
            }
        }
        self.n_mat = mats.len();
        self.laws.clear();
        for a in mats {
            for b in mats {
                self.laws.push(MixedLaw::new(
                    a,
                    b,
                    pr.normal_damping_ratio,
                    pr.shear_damping_ratio,
                ));
            }
        }
        self.rebuild(state);
        Ok(())
    }

    fn stable_dt(&self, state: &State) -> Option<DtBound> {
        // PFC estimate: dt_crit = min_i sqrt(m_i / sum kn) and sqrt(I_i / sum ks r^2) over the
        // contacts of each particle; a particle without contacts is assumed to have one (against
        // the stiffest partner its material can meet), so free flight never gives an unbounded step.
        let p = &state.particles;
        let n = p.len();
        if n == 0 {
            return None;
        }
        let mut kn_sum = vec![0.0f64; n];
        let mut ks_sum = vec![0.0f64; n];
        let c = &state.contacts;
        for k in 0..c.len() {
            if c.overlap_m[k] > 0.0 {
                let (i, j) = (c.i[k] as usize, c.j[k] as usize);
                let l = self.law(p.material[i], p.material[j]);
                kn_sum[i] += l.kn;
                kn_sum[j] += l.kn;
                ks_sum[i] += l.ks;
                ks_sum[j] += l.ks;
            }
        }
        for a in 0..self.walls.particle.len() {
            if self.walls.active[a] {
                let i = self.walls.particle[a] as usize;
                let l = self.law(
                    p.material[i],
                    state.walls.list[self.walls.wall[a] as usize].material,
                );
                kn_sum[i] += l.kn;
                ks_sum[i] += l.ks;
            }
        }
        let mut best = f64::INFINITY;
        let mut why = String::new();
        for i in 0..n {
            if p.inv_mass[i] == 0.0 {
                continue;
            }
            let (mut kn, mut ks) = (kn_sum[i], ks_sum[i]);
            if kn == 0.0 {
                let row = &self.laws[p.material[i] as usize * self.n_mat..][..self.n_mat];
                kn = row.iter().map(|l| l.kn).fold(0.0, f64::max);
                ks = row.iter().map(|l| l.ks).fold(0.0, f64::max);
            }
            if kn > 0.0 {
                let t = (p.mass[i] / kn).sqrt();
                if t < best {
                    best = t;
                    why = format!("linear-contact: translational sqrt(m/k) at particle {i}");
                }
            }
            if ks > 0.0 && p.inv_inertia[i] > 0.0 {
                let t = (p.inertia[i] / (ks * p.radius[i] * p.radius[i])).sqrt();
                if t < best {
                    best = t;
                    why = format!("linear-contact: rotational sqrt(I/(ks r^2)) at particle {i}");
                }
            }
        }
        best.is_finite().then_some(DtBound {
            dt_s: best,
            reason: why,
        })
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        if self.needs_rebuild(state) {
            self.rebuild(state);
        }
        self.particle_pairs(state);
        self.wall_pairs(state);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hfdem_core::{Material, ParticleShape, ParticleSpec};

    /// The stage's pair slots (gathered, evaluated in lanes and stored back by the SIMD path
    /// where the CPU has it) hold exactly what the scalar law gives, for every pair of many
    /// full blocks, on a first step (no shear history) and a second one (with history).
    #[test]
    fn stage_slots_are_bit_identical_to_the_scalar_law() {
        let mat = |kn: f64| Material {
            density_kg_m3: 2650.0,
            normal_stiffness_n_m: kn,
            shear_stiffness_n_m: 0.4 * kn,
            friction: 0.5,
        };
        // The forms this CPU runs; the others are reported as skipped in the test output.
        let kernels = hfdem_kernels::test_support::forms_or_report_skips(
            "contact::tests::stage_slots_are_bit_identical_to_the_scalar_law",
        );
        assert!(
            kernels.contains(&PairKernel::TwoLane) && kernels.contains(&PairKernel::LanesPortable)
        );
        for (kernel, materials) in kernels
            .into_iter()
            .flat_map(|k| [(k, vec![mat(1e7)]), (k, vec![mat(1e7), mat(3e7)])])
        {
            let n_mat = materials.len();
            let mut s = State::new(materials);
            s.gravity_m_s2 = DVec2::ZERO;
            s.clock.dt_s = 1e-6;
            let (cols, rows) = (40, 30);
            for q in 0..cols * rows {
                let (c, r) = ((q % cols) as f64, (q / cols) as f64);
                let a = q as f64;
                // a square lattice a little tighter than the diameters, jittered
                let x = DVec2::new(
                    c * 1.9e-3 + 1e-4 * (a * 1.7).sin(),
                    r * 1.9e-3 + 1e-4 * (a * 0.9).cos(),
                );
                s.particles.push(
                    ParticleSpec {
                        position: x,
                        velocity: DVec2::new((a * 1.3).sin(), (a * 0.7).cos()) * 0.05,
                        spin: 3.0 * (a * 0.3).sin(),
                        radius_m: 1e-3 * (1.0 + 0.05 * (a * 2.3).sin()),
                        material: (q % n_mat) as u16,
                        shape: ParticleShape::Disk,
                        fixed: false,
                    },
                    2650.0,
                );
            }
            let mut stage = LinearContact::new(LinearContactParams::default())
                .with_kernel(kernel)
                .unwrap();
            stage.setup(&mut s).unwrap();
            for step in 0..2 {
                let before = s.contacts.clone();
                let history: Vec<DVec2> = if step == 0 {
                    vec![]
                } else {
                    before.shear_force_n.clone()
                };
                s.particles.force.iter_mut().for_each(|f| *f = DVec2::ZERO);
                s.particles.torque.iter_mut().for_each(|t| *t = 0.0);
                stage.run(&mut s).unwrap();
                let c = &s.contacts;
                assert!(c.len() > 20 * crate::law::lanes::LANES, "{} pairs", c.len());
                if step == 1 {
                    assert_eq!((&c.i, &c.j), (&before.i, &before.j), "the list was rebuilt");
                }
                let p = &s.particles;
                let body = |i: usize| Body {
                    x: p.position[i],
                    v: p.velocity[i],
                    w: p.spin[i],
                    r: p.radius[i],
                    inv_m: p.inv_mass[i],
                };
                let mut touching = 0;
                for k in 0..c.len() {
                    let (i, j) = (c.i[k] as usize, c.j[k] as usize);
                    let mut h = history.get(k).copied().unwrap_or(DVec2::ZERO);
                    let law = stage.law(p.material[i], p.material[j]);
                    let f = linear_pair(law, &body(i), &body(j), &mut h, s.clock.dt_s);
                    touching += (f.overlap > 0.0) as usize;
                    assert_eq!(
                        c.force_on_j_n[k], f.on_b,
                        "{kernel:?}: pair {k}, step {step}"
                    );
                    assert_eq!(c.torque_n_m[k], [f.torque_a, f.torque_b], "pair {k} torque");
                    assert_eq!(
                        c.overlap_m[k].to_bits(),
                        f.overlap.to_bits(),
                        "pair {k} overlap"
                    );
                    assert_eq!(c.shear_force_n[k], h, "pair {k} shear, step {step}");
                }
                assert!(touching > c.len() / 2, "{touching} of {} touch", c.len());
            }
        }
    }
}
