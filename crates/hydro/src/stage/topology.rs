//! Topology upkeep of the pore network: this step's edges (touching contacts, intact bonds,
//! broken pairs still close), the channel ends of every edge, the per-edge constants, domain
//! volumes and channel conductances each step, and the rebuild after an edge-set change that
//! moves the fluid through merges and splits.

use super::*;

/// Largest graph component, in particles, that counts as enclosed in a pore when it is not the
/// one bounded by the exterior (a pore of a dense packing holds a few particles at most).
const MAX_ENCLOSED_COMPONENT: usize = 32;
/// Wall nodes nearest to an enclosed particle whose domains are searched for the one holding it.
const NEAREST_WALL_NODES: usize = 6;

/// Buffers of [`PoreNetwork::locate_enclosed_solids`], reused at every rebuild (a growing
/// fracture rebuilds the network nearly every step).
#[derive(Debug, Clone, Default)]
pub(super) struct EnclosedScratch {
    /// Union-find parent of each node.
    comp: Vec<u32>,
    /// Nodes of each component (at its root).
    size: Vec<u32>,
    /// Particles enclosed in a pore, candidates.
    candidates: Vec<u32>,
    /// Nodes with edges.
    walled: Vec<u32>,
    /// Grid cell starts of `binned` (CSR) and the fill cursor.
    start: Vec<u32>,
    fill: Vec<u32>,
    /// `walled`, sorted by grid cell.
    binned: Vec<u32>,
    nearest: Vec<(f64, u32)>,
}

impl PoreNetwork {
    pub(super) fn refresh_bond_keys(&mut self, state: &State) {
        let b = &state.bonds;
        self.bond_keys.clear();
        for k in 0..b.len() {
            if b.intact[k] {
                self.bond_keys.push((pair_key(b.i[k], b.j[k]), k as u32));
            }
        }
        self.bond_keys.sort_unstable();
        let cracks = state.cracks.all();
        for c in &cracks[self.seen_cracks.min(cracks.len())..] {
            self.crack_keys
                .push(pair_key(c.particles[0], c.particles[1]));
        }
        self.crack_keys.sort_unstable();
        self.crack_keys.dedup();
        self.seen_cracks = cracks.len();
    }

    /// This step's edges: touching contacts, intact bonds, broken bonds with a small gap; a
    /// three-way merge of sorted lists.
    pub(super) fn collect_edges(&mut self, state: &State) {
        let c = &state.contacts;
        let p = &state.particles;
        let ratio = 0.5 * self.params.fluid.open_crack_max_gap_ratio;
        // the broken pairs still close enough to be channels (few)
        self.open_cracks.clear();
        for &key in &self.crack_keys {
            let (i, j) = key_pair(key);
            let (i, j) = (i as usize, j as usize);
            let rs = p.radius[i] + p.radius[j];
            if (p.position[j] - p.position[i]).length() - rs < ratio * rs {
                self.open_cracks.push(key);
            }
        }
        self.cand_key.clear();
        self.cand_contact.clear();
        self.cand_bond.clear();
        self.cand_crack.clear();
        let (ci, cj, ov) = (&c.i[..], &c.j[..], &c.overlap_m[..]);
        let bonds = &self.bond_keys[..];
        let cracks = &self.open_cracks[..];
        let (nc, nb, nk) = (ci.len(), bonds.len(), cracks.len());
        let (mut ic, mut ib, mut ik) = (0usize, 0usize, 0usize);
        while ic < nc && ov[ic] <= 0.0 {
            ic += 1;
        }
        loop {
            let kc = if ic < nc {
                pair_key(ci[ic], cj[ic])
            } else {
                u64::MAX
            };
            let kb = if ib < nb { bonds[ib].0 } else { u64::MAX };
            let kk = if ik < nk { cracks[ik] } else { u64::MAX };
            let key = kc.min(kb).min(kk);
            if key == u64::MAX {
                break;
            }
            let mut contact = NONE;
            let mut bond = NONE;
            if kc == key {
                contact = ic as u32;
                ic += 1;
                while ic < nc && ov[ic] <= 0.0 {
                    ic += 1;
                }
            }
            if kb == key {
                bond = bonds[ib].1;
                ib += 1;
            }
            let broken = kk == key;
            if broken {
                ik += 1;
            }
            self.cand_key.push(key);
            self.cand_contact.push(contact);
            self.cand_bond.push(bond);
            self.cand_crack.push(broken);
        }
    }

    /// Channel ends of every edge of the current topology: two domains, a domain and a side of
    /// the exterior, or inert.
    pub(super) fn classify_channels(&mut self, state: &State) {
        let t = &self.topo;
        let m = t.edge_count();
        let p = &state.particles.position;
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for x in p {
            lo = lo.min(*x);
            hi = hi.max(*x);
        }
        self.chan_a.clear();
        self.chan_b.clear();
        self.chan_side.clear();
        for e in 0..m as u32 {
            let (ra, rb) = (t.role_of(2 * e), t.role_of(2 * e + 1));
            let (a, b, side) = match (ra, rb) {
                (FaceRole::Domain(a), FaceRole::Domain(b)) if a != b => (a, b, SIDE_NONE),
                (FaceRole::Domain(a), FaceRole::Exterior)
                | (FaceRole::Exterior, FaceRole::Domain(a)) => {
                    let (i, j) = key_pair(t.edge_key[e as usize]);
                    let mid = 0.5 * (p[i as usize] + p[j as usize]);
                    let d = [mid.x - lo.x, hi.x - mid.x, mid.y - lo.y, hi.y - mid.y];
                    let mut side = 0u8;
                    for k in 1..4 {
                        if d[k] < d[side as usize] {
                            side = k as u8;
                        }
                    }
                    (a, NONE, side)
                }
                _ => (NONE, NONE, SIDE_NONE),
            };
            self.chan_a.push(a);
            self.chan_b.push(b);
            self.chan_side.push(side);
        }
        // the channels of each domain in increasing edge order (a counting sort), and those to
        // the exterior
        let nd = t.domain_count();
        let dc = &mut self.dom_chan;
        dc.start.clear();
        dc.start.resize(nd + 1, 0);
        self.exterior_chan.clear();
        for e in 0..m {
            let (a, b) = (self.chan_a[e], self.chan_b[e]);
            if a == NONE {
                continue;
            }
            dc.start[a as usize + 1] += 1;
            if b != NONE {
                dc.start[b as usize + 1] += 1;
            } else {
                self.exterior_chan.push(e as u32);
            }
        }
        for d in 0..nd {
            dc.start[d + 1] += dc.start[d];
        }
        dc.entry.clear();
        dc.entry.resize(dc.start[nd] as usize, 0);
        // `fill[d]`: the next free entry of domain d (scratch borrowed from `unknown`)
        let fill = &mut self.unknown;
        fill.clear();
        fill.extend_from_slice(&dc.start[..nd]);
        for e in 0..m as u32 {
            let (a, b) = (self.chan_a[e as usize], self.chan_b[e as usize]);
            if a == NONE {
                continue;
            }
            dc.entry[fill[a as usize] as usize] = e << 1;
            fill[a as usize] += 1;
            if b != NONE {
                dc.entry[fill[b as usize] as usize] = (e << 1) | 1;
                fill[b as usize] += 1;
            }
        }
    }

    /// The per-topology constants of the step loops: each edge's ends and radius terms, each
    /// domain's corners flattened (built after every topology change).
    pub(super) fn prepare_static(&mut self, state: &State) {
        let p = &state.particles;
        let f = &self.params.fluid;
        let t = &self.topo;
        let m = t.edge_count();
        let e = &mut self.edges;
        e.clear();
        for k in 0..m {
            let (i, j) = key_pair(t.edge_key[k]);
            let (ri, rj) = (p.radius[i as usize], p.radius[j as usize]);
            e.i.push(i);
            e.j.push(j);
            e.frac_i.push(ri / (ri + rj));
            e.radius_sum.push(ri + rj);
            e.f0.push(f.half_closure_stress_pa * (ri + rj) * BOND_THICKNESS_M);
            e.cond_coef
                .push(BOND_THICKNESS_M / (12.0 * f.viscosity_pa_s * (ri + rj)));
        }
        // exact edge angles after a topology change; the steps in between track them
        self.edge_dir.clear();
        self.edge_alpha.clear();
        for k in 0..m {
            let d = p.position[e.j[k] as usize] - p.position[e.i[k] as usize];
            self.edge_dir.push(d);
            self.edge_alpha.push(d.y.atan2(d.x));
        }
        let c = &mut self.corners;
        c.clear();
        for d in 0..t.domain_count() as u32 {
            c.start.push(c.u.len() as u32);
            let hs = t.domain_half_edges(d);
            let n = hs.len();
            for k in 0..n {
                let h = hs[k];
                let hn = hs[if k + 1 == n { 0 } else { k + 1 }];
                let v = t.target(h);
                c.u.push(t.origin(h));
                c.v.push(v);
                c.back.push(h ^ 1);
                c.out.push(hn);
                c.half_r2
                    .push(0.5 * p.radius[v as usize] * p.radius[v as usize]);
            }
        }
        c.start.push(c.u.len() as u32);
        // each particle's corners in increasing corner index (a counting sort over `v`)
        let np = p.len();
        c.at.resize(np + 1, 0);
        for &v in &c.v {
            c.at[v as usize + 1] += 1;
        }
        for i in 0..np {
            c.at[i + 1] += c.at[i];
        }
        c.of_particle.resize(c.v.len(), 0);
        c.domain.resize(c.v.len(), 0);
        let fill = &mut self.unknown;
        fill.clear();
        fill.extend_from_slice(&c.at[..np]);
        for d in 0..c.start.len() - 1 {
            for k in c.start[d]..c.start[d + 1] {
                let v = c.v[k as usize] as usize;
                c.of_particle[fill[v] as usize] = k;
                c.domain[fill[v] as usize] = d as u32;
                fill[v] += 1;
            }
        }
        self.locate_enclosed_solids(state);
    }

    /// Finds the particles that sit inside a domain without being part of its walls: those
    /// without edges (floaters) and those of small components of the graph (islands of at most
    /// [`MAX_ENCLOSED_COMPONENT`] particles) other than the one bounded by the exterior. Their
    /// disks are solid, not pore space: the domain around them loses their area (otherwise a
    /// floater that touches the wall, and so becomes a corner, would shrink the pore volume in
    /// one step and send its pressure to GPa). The pores inside an island with cycles stay
    /// domains of their own; the pair overlaps inside an island are ignored (of order 1e-3 of
    /// its area).
    fn locate_enclosed_solids(&mut self, state: &State) {
        let p = &state.particles;
        let t = &self.topo;
        let n = p.len();
        let nd = t.domain_count();
        self.enclosed_solid_m2.clear();
        self.enclosed_solid_m2.resize(nd, 0.0);
        self.enclosed_particles = 0;
        let EnclosedScratch {
            comp,
            size,
            candidates,
            walled,
            start,
            fill,
            binned,
            nearest,
        } = &mut self.enclosed_scratch;
        comp.clear();
        comp.extend(0..n as u32);
        fn root(c: &mut [u32], mut x: u32) -> u32 {
            while c[x as usize] != x {
                c[x as usize] = c[c[x as usize] as usize];
                x = c[x as usize];
            }
            x
        }
        for &k in &t.edge_key {
            let (i, j) = key_pair(k);
            let (a, b) = (root(comp, i), root(comp, j));
            if a != b {
                comp[a.max(b) as usize] = a.min(b);
            }
        }
        let Some(h) = t.exterior_half_edges().next() else {
            return;
        };
        let main = root(comp, t.origin(h));
        size.clear();
        size.resize(n, 0);
        for i in 0..n as u32 {
            let r = root(comp, i);
            size[r as usize] += 1;
        }
        candidates.clear();
        for i in 0..n as u32 {
            let c = root(comp, i);
            if c != main && size[c as usize] as usize <= MAX_ENCLOSED_COMPONENT {
                candidates.push(i);
            }
        }
        if candidates.is_empty() {
            return;
        }
        // the wall nodes (nodes with edges) binned on a grid of cells 4 R_max wide
        walled.clear();
        walled.extend((0..n as u32).filter(|&v| t.degree(v) > 0));
        let r_max = p.radius.iter().copied().fold(0.0, f64::max);
        let h = 4.0 * r_max;
        let (lo, hi) = walled.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), &v| {
                (
                    lo.min(p.position[v as usize]),
                    hi.max(p.position[v as usize]),
                )
            },
        );
        let nx = (((hi.x - lo.x) / h) as usize + 1).max(1);
        let ny = (((hi.y - lo.y) / h) as usize + 1).max(1);
        let cell_of = |x: DVec2| -> (usize, usize) {
            let cx = (((x.x - lo.x) / h).max(0.0) as usize).min(nx - 1);
            let cy = (((x.y - lo.y) / h).max(0.0) as usize).min(ny - 1);
            (cx, cy)
        };
        start.clear();
        start.resize(nx * ny + 1, 0);
        for &v in walled.iter() {
            let (cx, cy) = cell_of(p.position[v as usize]);
            start[cy * nx + cx + 1] += 1;
        }
        for k in 0..nx * ny {
            start[k + 1] += start[k];
        }
        fill.clone_from(start);
        binned.clear();
        binned.resize(walled.len(), 0);
        for &v in walled.iter() {
            let (cx, cy) = cell_of(p.position[v as usize]);
            let c = cy * nx + cx;
            binned[fill[c] as usize] = v;
            fill[c] += 1;
        }
        for &i in candidates.iter() {
            let ci = root(comp, i);
            let x = p.position[i as usize];
            nearest.clear();
            let (cx, cy) = cell_of(x);
            for gy in cy.saturating_sub(1)..(cy + 2).min(ny) {
                for gx in cx.saturating_sub(1)..(cx + 2).min(nx) {
                    let c = gy * nx + gx;
                    for &v in &binned[start[c] as usize..start[c + 1] as usize] {
                        if root(comp, v) == ci {
                            continue;
                        }
                        let d2 = (p.position[v as usize] - x).length_squared();
                        if nearest.len() < NEAREST_WALL_NODES || d2 < nearest[nearest.len() - 1].0 {
                            // ties broken by node index: the same nodes whatever the bin order
                            let at = nearest.partition_point(|e| (e.0, e.1) <= (d2, v));
                            nearest.insert(at, (d2, v));
                            nearest.truncate(NEAREST_WALL_NODES);
                        }
                    }
                }
            }
            // the smallest domain around the nearest nodes whose polygon holds the centre
            let mut best: Option<(u32, f64)> = None;
            for &(_, v) in nearest.iter() {
                for d in t.domains_at(v) {
                    let (inside, area) = t.domain_polygon_contains(&p.position, d, x);
                    if inside && best.is_none_or(|b| area.abs() < b.1) {
                        best = Some((d, area.abs()));
                    }
                }
            }
            if let Some((d, _)) = best {
                let r = p.radius[i as usize];
                self.enclosed_solid_m2[d as usize] += std::f64::consts::PI * r * r;
                self.enclosed_particles += 1;
            }
        }
    }

    /// Contact points, conductances and domain volumes at the current positions: per edge, then
    /// per domain, each in parallel over fixed chunks (every value depends on its own edge or
    /// domain only, so the bits do not depend on the threads).
    pub(super) fn geometry(&mut self, state: &State) {
        let p = &state.particles;
        let f = &self.params.fluid;
        let m = self.edges.i.len();
        let par = self.parallel(m);
        self.contact_point.resize(m, DVec2::ZERO);
        self.conductance.resize(m, 0.0);
        let c = &state.contacts;
        let b = &state.bonds;
        let w0 = f.initial_aperture_m;
        // a broken bond's channel: at least the residual aperture (open even when w0 = 0)
        let w_broken = w0.max(f.broken_aperture_m);
        let e = &self.edges;
        let (edge_contact, edge_bond) = (&self.edge_contact[..], &self.edge_bond[..]);
        let edge_crack = &self.edge_crack[..];
        // edge k: its contact point and conductance; tracks its direction and angle
        let edge = |k: usize, dir: &mut DVec2, angle: &mut f64| -> (DVec2, f64) {
            let (i, j) = (e.i[k] as usize, e.j[k] as usize);
            let d = p.position[j] - p.position[i];
            let dist = d.length();
            let contact_point = p.position[i] + d * e.frac_i[k];
            // the edge turned by atan(x), x = (d_old x d) / (d_old . d): a series for the
            // small turns of a step (truncation below 1e-21 rad for |x| < 1e-3), atan2 else
            let prev = *dir;
            let (xc, xd) = (cross(prev, d), prev.dot(d));
            let mut alpha = if xd > 0.0 && xc.abs() < 1e-3 * xd {
                let x = xc / xd;
                let x2 = x * x;
                *angle + x * (1.0 - x2 * (1.0 / 3.0 - 0.2 * x2))
            } else {
                d.y.atan2(d.x)
            };
            if alpha.abs() > std::f64::consts::PI {
                alpha -= std::f64::consts::TAU * (alpha / std::f64::consts::TAU).round();
            }
            *angle = alpha;
            *dir = d;
            let gap = dist - e.radius_sum[k];
            let kc = edge_contact[k];
            let kb = edge_bond[k];
            let w = if edge_crack[k] { w_broken } else { w0 };
            let aperture = if kb != NONE || gap <= 0.0 {
                // intact bond or touching: closing under the compressive normal force
                let mut fnc = 0.0;
                if kc != NONE && dist > 0.0 {
                    fnc += (c.force_on_j_n[kc as usize].dot(d) / dist).max(0.0);
                }
                if kb != NONE {
                    fnc += b.normal_force_n[kb as usize].max(0.0);
                }
                w * e.f0[k] / (e.f0[k] + fnc)
            } else {
                w + gap
            };
            (
                contact_point,
                aperture * aperture * aperture * e.cond_coef[k],
            )
        };
        let edge_chunk = |k0: usize,
                          points: &mut [DVec2],
                          conductance: &mut [f64],
                          angles: &mut [f64],
                          dirs: &mut [DVec2]| {
            for (q, (((point, g), angle), dir)) in points
                .iter_mut()
                .zip(conductance.iter_mut())
                .zip(angles.iter_mut())
                .zip(dirs.iter_mut())
                .enumerate()
            {
                (*point, *g) = edge(k0 + q, dir, angle);
            }
        };
        if par {
            self.contact_point
                .par_chunks_mut(EDGE_CHUNK)
                .zip(self.conductance.par_chunks_mut(EDGE_CHUNK))
                .zip(self.edge_alpha.par_chunks_mut(EDGE_CHUNK))
                .zip(self.edge_dir.par_chunks_mut(EDGE_CHUNK))
                .enumerate()
                .for_each(|(n, (((pt, g), al), dr))| edge_chunk(n * EDGE_CHUNK, pt, g, al, dr));
        } else {
            edge_chunk(
                0,
                &mut self.contact_point,
                &mut self.conductance,
                &mut self.edge_alpha,
                &mut self.edge_dir,
            );
        }
        let cs = &self.corners;
        let nd = cs.start.len().saturating_sub(1);
        self.volume.resize(nd, 0.0);
        const TAU: f64 = std::f64::consts::TAU;
        const PI: f64 = std::f64::consts::PI;
        let edge_alpha = &self.edge_alpha[..];
        let min_fraction = f.min_volume_fraction;
        let enclosed = &self.enclosed_solid_m2[..];
        for_chunks(&mut self.volume, DOMAIN_CHUNK, par, |d0, volumes| {
            for (q, volume) in volumes.iter_mut().enumerate() {
                let d = d0 + q;
                let (a, z) = (cs.start[d] as usize, cs.start[d + 1] as usize);
                let o = p.position[cs.u[a] as usize];
                let mut area2 = 0.0;
                let mut sectors = 0.0;
                for k in a..z {
                    let (u, v) = (cs.u[k] as usize, cs.v[k] as usize);
                    area2 += cross(p.position[u] - o, p.position[v] - o);
                    // the interior angle at v: from the direction v -> w counter-clockwise to
                    // v -> u
                    let (hb, ho) = (cs.back[k], cs.out[k]);
                    let mut theta = edge_alpha[(hb >> 1) as usize] - edge_alpha[(ho >> 1) as usize]
                        + PI * ((hb & 1) as f64 - (ho & 1) as f64);
                    // branch-free wrap into (0, TAU] (adding or subtracting 0.0 keeps the bits:
                    // -0.0 takes the TAU branch)
                    theta += if theta <= 0.0 { TAU } else { 0.0 };
                    theta += if theta <= 0.0 { TAU } else { 0.0 };
                    theta -= if theta > TAU { TAU } else { 0.0 };
                    sectors += theta * cs.half_r2[k];
                }
                let area = 0.5 * area2;
                *volume =
                    (area - sectors - enclosed[d]).max(min_fraction * area) * BOND_THICKNESS_M;
            }
        });
    }

    /// Rebuilds the topology for the new edge set and moves the fluid: every new domain is
    /// linked to the old domains it overlaps (through shared half-edges, or the old corner a
    /// new edge splits); each linked group keeps its fluid, shared by volume.
    pub(super) fn rebuild(&mut self, state: &State) {
        let pos = &state.particles.position;
        let old = std::mem::replace(&mut self.topo, Topology::build(pos, &self.cand_key));
        std::mem::swap(&mut self.edge_contact, &mut self.cand_contact);
        std::mem::swap(&mut self.edge_bond, &mut self.cand_bond);
        std::mem::swap(&mut self.edge_crack, &mut self.cand_crack);
        self.classify_channels(state);
        self.prepare_static(state);
        self.geometry(state);
        let (nold, nnew) = (old.domain_count(), self.topo.domain_count());
        // an old domain with a side now on the exterior has opened to the outside: its fluid
        // leaves the network (drained edge) or is released (sealed edge) instead of being pushed
        // into whatever new domain shares a corner with it
        let mut opened = vec![false; nold];
        for (od, flag) in opened.iter_mut().enumerate() {
            *flag = old.domain_half_edges(od as u32).iter().any(|&h| {
                self.topo
                    .find_half_edge(old.origin(h), old.target(h))
                    .is_some_and(|nh| self.topo.role_of(nh) == FaceRole::Exterior)
            });
        }
        let mut parent: Vec<u32> = (0..(nold + nnew) as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                parent[x as usize] = parent[parent[x as usize] as usize];
                x = parent[x as usize];
            }
            x
        }
        for d in 0..nnew as u32 {
            for &h in self.topo.domain_half_edges(d) {
                let (u, v) = (self.topo.origin(h), self.topo.target(h));
                let role = match old.find_half_edge(u, v) {
                    Some(oh) => Some(old.role_of(oh)),
                    None => {
                        let dir = pos[v as usize] - pos[u as usize];
                        old.role_at_corner(u, dir.y.atan2(dir.x)).or_else(|| {
                            let back = -dir;
                            old.role_at_corner(v, back.y.atan2(back.x))
                        })
                    }
                };
                if let Some(FaceRole::Domain(od)) =
                    role.filter(|r| !matches!(r, FaceRole::Domain(od) if opened[*od as usize]))
                {
                    let (ra, rb) = (find(&mut parent, od), find(&mut parent, nold as u32 + d));
                    if ra != rb {
                        parent[ra.max(rb) as usize] = ra.min(rb);
                    }
                }
            }
        }
        // totals per group
        let groups = nold + nnew;
        let mut s_old = vec![0.0f64; groups];
        let mut i_old = vec![0.0f64; groups];
        let with_heat = !self.heat.is_empty();
        let mut h_old = vec![0.0f64; if with_heat { groups } else { 0 }];
        let mut v_new = vec![0.0f64; groups];
        let mut last_new = vec![NONE; groups];
        for od in 0..nold as u32 {
            if opened[od as usize] {
                self.released += self.stored[od as usize];
                self.released_injected += self.injected_store[od as usize];
                if with_heat {
                    self.heat_ledger.released_j += self.heat[od as usize];
                }
                continue;
            }
            let r = find(&mut parent, od) as usize;
            s_old[r] += self.stored[od as usize];
            i_old[r] += self.injected_store[od as usize];
            if with_heat {
                h_old[r] += self.heat[od as usize];
            }
        }
        for d in 0..nnew as u32 {
            let r = find(&mut parent, nold as u32 + d) as usize;
            v_new[r] += self.volume[d as usize];
            last_new[r] = d;
        }
        let mut stored = vec![0.0f64; nnew];
        let mut injected = vec![0.0f64; nnew];
        let mut given = vec![0.0f64; groups];
        let mut heat = vec![0.0f64; if with_heat { nnew } else { 0 }];
        let mut heat_given = vec![0.0f64; if with_heat { groups } else { 0 }];
        for d in 0..nnew as u32 {
            let r = find(&mut parent, nold as u32 + d) as usize;
            let share = self.volume[d as usize] / v_new[r];
            injected[d as usize] = i_old[r] * share;
            if last_new[r] == d {
                stored[d as usize] = s_old[r] - given[r];
            } else {
                let s = s_old[r] * share;
                stored[d as usize] = s;
                given[r] += s;
            }
            if with_heat {
                // like the store: shared by volume, the last new domain of the group takes the
                // remainder, so the heat is kept to rounding
                if last_new[r] == d {
                    heat[d as usize] = h_old[r] - heat_given[r];
                } else {
                    let h = h_old[r] * share;
                    heat[d as usize] = h;
                    heat_given[r] += h;
                }
            }
        }
        for r in 0..groups {
            if parent[r] == r as u32 && last_new[r] == NONE && s_old[r] != 0.0 {
                self.released += s_old[r];
                self.released_injected += i_old[r];
            }
            if with_heat && parent[r] == r as u32 && last_new[r] == NONE {
                self.heat_ledger.released_j += h_old[r];
            }
        }
        if with_heat {
            self.heat = heat;
        }
        // the borehole: the largest new domain of its group
        if self.borehole != NONE && opened[self.borehole as usize] {
            self.borehole = NONE;
        }
        if self.borehole != NONE {
            let r = find(&mut parent, self.borehole);
            let mut best = NONE;
            for d in 0..nnew as u32 {
                if find(&mut parent, nold as u32 + d) == r
                    && (best == NONE || self.volume[d as usize] > self.volume[best as usize])
                {
                    best = d;
                }
            }
            self.borehole = best;
        }
        self.stored = stored;
        self.injected_store = injected;
        self.source_comp[0] = 0.0;
        let kf = self.params.fluid.bulk_modulus_pa;
        self.pressure = self
            .stored
            .iter()
            .zip(&self.volume)
            .map(|(&s, &v)| pressure_of(s, v, kf))
            .collect();
    }
}
