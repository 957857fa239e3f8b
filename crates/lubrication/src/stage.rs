//! The `lubrication` stage: neighbour upkeep of its own, film forces between particles and
//! against walls, the ledger's lubrication work and the step bound.
//!
//! Reads particle kinematics, radii and masses, and walls; accumulates particle forces, wall
//! reactions and the ledger ([`LUBRICATION`], `hfdem_particles::WALL_WORK`). It neither reads nor writes the
//! contact list of `LinearContact`, so the two stages compose in one scene without knowing of
//! each other.
//!
//! Parallel and deterministic: the pair films are evaluated in fixed chunks into per-pair slots,
//! each particle then sums its own pairs in increasing pair order, and the wall films are
//! evaluated one after another in `(particle, wall, feature)` order; energies are summed per
//! chunk and added in chunk order. The bits never depend on the thread count.

use crate::film::{film, implicit_coefficient, reduced_radius, LubricationParams};
use hfdem_core::{Access, DVec2, DtBound, EnergyAccount, Field, Phase, Stage, StageError, State};
use hfdem_particles::WALL_WORK;

/// Work of the lubrication films between immersed surfaces, J, >= 0 ([`Lubrication`]).
pub const LUBRICATION: EnergyAccount = EnergyAccount::dissipated("lubrication_j");
use hfdem_particles::neighbors::NeighborGrid;
use hfdem_particles::neighbors::PairAdjacency;
use rayon::prelude::*;

/// Pairs or particles per parallel task (fixed, so results never depend on the thread count).
const CHUNK: usize = 4096;

/// One particle-particle film slot: evaluated in the first pass, turned into a force in the second.
#[derive(Debug, Clone, Copy, Default)]
struct PairFilm {
    /// Unit normal from `i` to `j`.
    n: DVec2,
    /// Normal relative velocity `(v_j - v_i) . n`, m/s (positive: opening).
    u: f64,
    /// Film coefficient `c`, N s/m; 0 when no film acts.
    c: f64,
}

/// One particle-wall film acting this step.
#[derive(Debug, Clone, Copy)]
struct WallFilm {
    particle: u32,
    wall: u32,
    /// Unit normal from the wall point to the particle centre.
    n: DVec2,
    /// `(v_particle - v_wall) . n`, m/s (positive: opening).
    u: f64,
    /// Film coefficient `c`, N s/m.
    c: f64,
}

/// The lubrication stage (see the crate documentation for the model, its sources and proofs).
#[derive(Debug, Clone)]
pub struct Lubrication {
    /// Film parameters.
    pub params: LubricationParams,
    grid: NeighborGrid,
    /// Candidate pairs `(i, j)`, `i < j`, sorted.
    pairs: Vec<(u32, u32)>,
    /// Per-particle adjacency of the pair list, for the ordered gather.
    adj: PairAdjacency,
    films: Vec<PairFilm>,
    /// Force of each pair's film on `j`, N (on `i`: the opposite).
    pair_force: Vec<DVec2>,
    /// Wall candidates `(particle, wall, feature)`, sorted.
    wall_candidates: Vec<(u32, u32, u32)>,
    wall_ref: Vec<DVec2>,
    wall_films: Vec<WallFilm>,
    /// Films acting on each particle this step (the mass split of the implicit damper).
    counts: Vec<u32>,
    /// Film force on each particle this step, N.
    film_force: Vec<DVec2>,
    active: usize,
}

impl Lubrication {
    /// A new stage with the given parameters.
    pub fn new(params: LubricationParams) -> Self {
        Self {
            params,
            grid: NeighborGrid::default(),
            pairs: vec![],
            adj: PairAdjacency::default(),
            films: vec![],
            pair_force: vec![],
            wall_candidates: vec![],
            wall_ref: vec![],
            wall_films: vec![],
            counts: vec![],
            film_force: vec![],
            active: 0,
        }
    }

    /// Films (particle-particle and particle-wall) that acted in the last step.
    pub fn active_films(&self) -> usize {
        self.active
    }

    /// Neighbour-list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.grid.rebuilds
    }

    /// The film force on each particle in the last step, N.
    pub fn film_forces(&self) -> &[DVec2] {
        &self.film_force
    }

    fn needs_rebuild(&self, state: &State) -> bool {
        let half = 0.5 * self.params.margin();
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

    fn rebuild(&mut self, state: &State) {
        let p = &state.particles;
        let reach = self.params.shell_thickness_m + self.params.margin();
        self.grid
            .build(&p.position, &p.radius, reach, &mut self.pairs);
        let n = p.len();
        let m = self.pairs.len();
        self.adj.build(n, self.pairs.iter().copied());
        self.films.clear();
        self.films.resize(m, PairFilm::default());
        self.pair_force.clear();
        self.pair_force.resize(m, DVec2::ZERO);
        // Wall candidates: every feature within `r + reach` of a centre.
        self.wall_candidates.clear();
        let mut feats = Vec::new();
        for i in 0..n {
            if !p.position[i].is_finite() {
                continue;
            }
            for (w, wall) in state.walls.list.iter().enumerate() {
                feats.clear();
                wall.features_near(p.position[i], p.radius[i] + reach, |f| feats.push(f));
                feats.sort_unstable();
                for &f in &feats {
                    self.wall_candidates.push((i as u32, w as u32, f));
                }
            }
        }
        self.wall_ref = state.walls.list.iter().map(|w| w.displacement_m).collect();
    }

    /// First pass over the particle pairs (parallel, fixed chunks): gap, normal, normal velocity
    /// and film coefficient of each candidate pair.
    fn pair_films(&mut self, state: &State) {
        let p = &state.particles;
        let params = &self.params;
        let (pos, vel, rad, im) = (&p.position, &p.velocity, &p.radius, &p.inv_mass);
        self.films
            .par_chunks_mut(CHUNK)
            .zip(self.pairs.par_chunks(CHUNK))
            .for_each(|(slots, pairs)| {
                for (s, &(i, j)) in slots.iter_mut().zip(pairs) {
                    let (i, j) = (i as usize, j as usize);
                    *s = PairFilm::default();
                    if im[i] == 0.0 && im[j] == 0.0 {
                        continue;
                    }
                    let d = pos[j] - pos[i];
                    let dist = d.length();
                    if dist.is_nan() || dist <= 0.0 {
                        continue;
                    }
                    let gap = dist - rad[i] - rad[j];
                    let n = d / dist;
                    let u = (vel[j] - vel[i]).dot(n);
                    if let Some(c) = film(params, reduced_radius(rad[i], rad[j]), gap, u) {
                        *s = PairFilm { n, u, c };
                    }
                }
            });
    }

    /// The particle-wall films acting this step, in `(particle, wall, feature)` order. A vertex
    /// shared by two candidate features of one wall carries one film only: the start vertex
    /// belongs to the previous feature, the end vertex to the next one when the centre projects
    /// onto it.
    fn wall_films(&mut self, state: &State) {
        self.wall_films.clear();
        let p = &state.particles;
        let cand = &self.wall_candidates;
        let mut k = 0;
        while k < cand.len() {
            let (pi, wi, _) = cand[k];
            let mut end = k + 1;
            while end < cand.len() && cand[end].0 == pi && cand[end].1 == wi {
                end += 1;
            }
            let i = pi as usize;
            let wall = &state.walls.list[wi as usize];
            let x = p.position[i];
            let r = p.radius[i];
            if p.inv_mass[i] == 0.0 {
                k = end;
                continue;
            }
            let has = |g: u32| cand[k..end].iter().any(|c| c.2 == g);
            for c in &cand[k..end] {
                let f = c.2;
                let (s0, s1) = wall.feature(f);
                let ab = s1 - s0;
                let l2 = ab.length_squared();
                let t = if l2 > 0.0 {
                    ((x - s0).dot(ab) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if t == 0.0 && f > 0 && has(f - 1) {
                    continue;
                }
                if t == 1.0 && has(f + 1) {
                    let (n0, n1) = wall.feature(f + 1);
                    let nab = n1 - n0;
                    let nl2 = nab.length_squared();
                    let nt = if nl2 > 0.0 {
                        (x - n0).dot(nab) / nl2
                    } else {
                        0.0
                    };
                    if nt > 0.0 {
                        continue;
                    }
                }
                let cp = s0 + ab * t;
                let d = x - cp;
                let dist = d.length();
                if dist.is_nan() || dist <= 0.0 {
                    continue;
                }
                let n = d / dist;
                let u = (p.velocity[i] - wall.velocity_m_s).dot(n);
                if let Some(c) = film(&self.params, reduced_radius(r, f64::INFINITY), dist - r, u) {
                    self.wall_films.push(WallFilm {
                        particle: pi,
                        wall: wi,
                        n,
                        u,
                        c,
                    });
                }
            }
            k = end;
        }
    }
}

impl Stage for Lubrication {
    fn name(&self) -> &str {
        "lubrication"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Walls),
            Access::Accumulate(Field::Forces),
            Access::Accumulate(Field::WallReactions),
            Access::Accumulate(Field::Ledger),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        state.ledger.register(LUBRICATION);
        state.ledger.register(WALL_WORK);
        self.params.check().map_err(|message| StageError::Setup {
            stage: self.name().into(),
            message,
        })?;
        for (k, &r) in state.particles.radius.iter().enumerate() {
            if !(r > 0.0 && r.is_finite()) {
                return Err(StageError::Setup {
                    stage: self.name().into(),
                    message: format!("particle {k} has radius {r} m, valid range > 0 m"),
                });
            }
        }
        self.rebuild(state);
        Ok(())
    }

    /// `h_min / v_close`: in one step no pair may close by more than the minimum gap, with
    /// `v_close` the largest closing speed any pair can have (the two fastest free particles'
    /// speeds added, or the fastest particle's plus the fastest wall's). The implicit film is
    /// stable for any step; this bound keeps the gap resolved where the coefficient is largest, so
    /// that the film's dissipation converges with the step and a solid contact always begins
    /// with an overlap below `h_min` times the safety factor (no tunnelling into it). No bound
    /// when the fluid has no viscosity or nothing moves.
    fn stable_dt(&self, state: &State) -> Option<DtBound> {
        if self.params.viscosity_pa_s == 0.0 {
            return None;
        }
        let p = &state.particles;
        let (mut v1, mut v2, mut who) = (0.0f64, 0.0f64, usize::MAX);
        for i in 0..p.len() {
            if p.inv_mass[i] == 0.0 {
                continue;
            }
            let s = p.velocity[i].length();
            if s > v1 {
                v2 = v1;
                v1 = s;
                who = i;
            } else if s > v2 {
                v2 = s;
            }
        }
        let vw = state
            .walls
            .list
            .iter()
            .map(|w| w.velocity_m_s.length())
            .fold(0.0, f64::max);
        let v_close = v1 + v2.max(vw);
        if !(v_close > 0.0 && v_close.is_finite()) {
            return None;
        }
        Some(DtBound {
            dt_s: self.params.min_gap_m / v_close,
            reason: format!(
                "lubrication: gap resolution h_min / v_close at particle {who} (closing speed {v_close:.3e} m/s)"
            ),
        })
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        self.active = 0;
        if self.params.viscosity_pa_s == 0.0 {
            // No fluid resistance: leave the state untouched (bit for bit the dry scene).
            return Ok(());
        }
        if self.needs_rebuild(state) {
            self.rebuild(state);
        }
        let dt = state.clock.dt_s;
        let n = state.particles.len();
        self.pair_films(state);
        self.wall_films(state);
        // Films per particle: the mass split that keeps the sum of pairwise implicit dampers
        // dissipative (crate docs, "Several films on one body").
        self.counts.clear();
        self.counts.resize(n, 0);
        for (f, &(i, j)) in self.films.iter().zip(&self.pairs) {
            if f.c > 0.0 {
                self.counts[i as usize] += 1;
                self.counts[j as usize] += 1;
            }
        }
        for w in &self.wall_films {
            self.counts[w.particle as usize] += 1;
        }
        self.active = self.films.iter().filter(|f| f.c > 0.0).count() + self.wall_films.len();
        // Second pass: the implicit force of every pair film, into its slot; sum of lambda u^2.
        let p = &state.particles;
        let (im, counts) = (&p.inv_mass, &self.counts);
        let pair_work: Vec<f64> = self
            .pair_force
            .par_chunks_mut(CHUNK)
            .zip(self.films.par_chunks(CHUNK))
            .zip(self.pairs.par_chunks(CHUNK))
            .map(|((out, films), pairs)| {
                let mut work = 0.0;
                for ((o, f), &(i, j)) in out.iter_mut().zip(films).zip(pairs) {
                    if f.c > 0.0 {
                        let (i, j) = (i as usize, j as usize);
                        let w = counts[i] as f64 * im[i] + counts[j] as f64 * im[j];
                        let lambda = implicit_coefficient(f.c, dt, w);
                        *o = f.n * (-lambda * f.u);
                        work += lambda * f.u * f.u;
                    } else {
                        *o = DVec2::ZERO;
                    }
                }
                work
            })
            .collect();
        // Gather: each particle sums its pairs in increasing pair order.
        self.film_force.clear();
        self.film_force.resize(n, DVec2::ZERO);
        let (pf, adj) = (&self.pair_force, &self.adj);
        self.film_force
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(b, out)| {
                for (q, o) in out.iter_mut().enumerate() {
                    let a = b * CHUNK + q;
                    let mut f = DVec2::ZERO;
                    for &e in adj.of(a).as_slice() {
                        f += e.received(pf[e.pair()]);
                    }
                    *o = f;
                }
            });
        // Wall films, one after another.
        let mut work = pair_work.iter().sum::<f64>();
        let mut wall_work = 0.0;
        for wf in &self.wall_films {
            let i = wf.particle as usize;
            let lambda = implicit_coefficient(wf.c, dt, self.counts[i] as f64 * im[i]);
            let f = wf.n * (-lambda * wf.u);
            work += lambda * wf.u * wf.u;
            self.film_force[i] += f;
            let wall = &mut state.walls.list[wf.wall as usize];
            wall.reaction_n -= f;
            wall_work += f.dot(wall.velocity_m_s) * dt;
        }
        // Dissipated energy of the film kick: dt sum(lambda u^2) - dt^2/2 sum |F_i|^2 / m_i, the
        // kinetic energy the film alone removes in one leapfrog kick (walls at rest).
        let p = &mut state.particles;
        let kick: Vec<f64> = self
            .film_force
            .par_chunks(CHUNK)
            .zip(p.inv_mass.par_chunks(CHUNK))
            .map(|(f, im)| {
                f.iter()
                    .zip(im)
                    .map(|(f, im)| f.length_squared() * im)
                    .sum::<f64>()
            })
            .collect();
        let kick: f64 = kick.iter().sum();
        state
            .ledger
            .add(LUBRICATION, dt * work - 0.5 * dt * dt * kick);
        state.ledger.add(WALL_WORK, wall_work);
        // Add to the force accumulators (only where a film acts, so that a particle without one
        // keeps the exact bits of its force).
        p.force
            .par_chunks_mut(CHUNK)
            .zip(self.film_force.par_chunks(CHUNK))
            .for_each(|(acc, f)| {
                for (a, f) in acc.iter_mut().zip(f) {
                    if *f != DVec2::ZERO {
                        *a += *f;
                    }
                }
            });
        Ok(())
    }
}
