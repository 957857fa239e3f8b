//! The pore-network stage: topology upkeep, domain volumes, channel conductances, the pressure
//! update and the pressure forces, with a mass ledger closed to rounding.

use crate::network::{key_pair, pair_key, FaceRole, Topology, NONE};
use crate::params::{BoreholeLoading, Boundary, FluidUpdate, HydroParams};
use crate::readout::{DomainView, HydroReadout, PoreFluid, UpdateUsed};
use crate::solve::SpdSystem;
use hfdem_core::{
    cross, series, Access, DVec2, DataId, DtBound, Field, Phase, Stage, StageError, State,
    BOND_THICKNESS_M,
};

/// Neumaier-compensated sum (the stored total is 10^3 times a run's injected volume).
fn compensated_sum(v: &[f64]) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for &x in v {
        let t = s + x;
        if s.abs() >= x.abs() {
            c += (s - t) + x;
        } else {
            c += (x - t) + s;
        }
        s = t;
    }
    s + c
}

/// The pore-network fluid stage (PFC2D fluid scheme with an implicit option); see the crate
/// documentation for the equations. Phase [`Phase::Force`], listed after the contact and bond
/// stages.
pub struct PoreNetwork {
    params: HydroParams,
    /// The running totals of the readout (published as [`PoreFluid::readout`]).
    readout: HydroReadout,
    /// Whether the next step makes a [`DomainView`] snapshot.
    snapshot_requested: bool,
    snapshot: Option<Vec<DomainView>>,
    started: bool,
    start_time_s: f64,
    topo: Topology,
    // candidate edges of this step
    cand_key: Vec<u64>,
    cand_contact: Vec<u32>,
    cand_bond: Vec<u32>,
    edge_contact: Vec<u32>,
    edge_bond: Vec<u32>,
    bond_keys: Vec<(u64, u32)>,
    crack_keys: Vec<u64>,
    open_cracks: Vec<u64>,
    seen_cracks: usize,
    // channels (per edge)
    chan_a: Vec<u32>,
    chan_b: Vec<u32>,
    chan_side: Vec<u8>,
    conductance: Vec<f64>,
    contact_point: Vec<DVec2>,
    /// Direction angle of each edge `i -> j`, tracked continuously between topology changes.
    edge_alpha: Vec<f64>,
    /// The edge vector `x_j - x_i` of the last step.
    edge_dir: Vec<DVec2>,
    edges: EdgeStatics,
    corners: Corners,
    // domains
    stored: Vec<f64>,
    /// Part of `stored` that entered through the borehole (a tracer, upwind-advected).
    injected_store: Vec<f64>,
    frac: Vec<f64>,
    volume: Vec<f64>,
    pressure: Vec<f64>,
    borehole: u32,
    // ledger
    injected: f64,
    /// Kahan compensations of the borehole store and of `injected`.
    source_comp: [f64; 2],
    outflow: f64,
    inflow: f64,
    released: f64,
    initial_stored: f64,
    // scratch
    sum_c: Vec<f64>,
    implicit: Vec<bool>,
    saturated: Vec<bool>,
    unknown: Vec<u32>,
    p_flux: Vec<f64>,
    gain: Vec<f64>,
    x: Vec<f64>,
    system: SpdSystem,
    last_min_dt: f64,
}

const SIDE_NONE: u8 = 255;

/// Per-edge constants of a topology (structure of arrays).
#[derive(Debug, Clone, Default)]
struct EdgeStatics {
    i: Vec<u32>,
    j: Vec<u32>,
    frac_i: Vec<f64>,
    radius_sum: Vec<f64>,
    f0: Vec<f64>,
    cond_coef: Vec<f64>,
}

impl EdgeStatics {
    fn clear(&mut self) {
        self.i.clear();
        self.j.clear();
        self.frac_i.clear();
        self.radius_sum.clear();
        self.f0.clear();
        self.cond_coef.clear();
    }
}

/// The corners of every domain, flattened: corner `k` sits at node `v[k]` between the
/// half-edges `u -> v` and `out[k]`; `back[k]` is `v -> u`.
#[derive(Debug, Clone, Default)]
struct Corners {
    start: Vec<u32>,
    u: Vec<u32>,
    v: Vec<u32>,
    back: Vec<u32>,
    out: Vec<u32>,
    half_r2: Vec<f64>,
}

impl Corners {
    fn clear(&mut self) {
        self.start.clear();
        self.u.clear();
        self.v.clear();
        self.back.clear();
        self.out.clear();
        self.half_r2.clear();
    }
}
const CG_TOL: f64 = 1e-13;

impl PoreNetwork {
    /// A stage with these parameters.
    pub fn new(params: HydroParams) -> Self {
        Self {
            params,
            readout: HydroReadout::default(),
            snapshot_requested: false,
            snapshot: None,
            started: false,
            start_time_s: 0.0,
            topo: Topology::default(),
            cand_key: Vec::new(),
            cand_contact: Vec::new(),
            cand_bond: Vec::new(),
            edge_contact: Vec::new(),
            edge_bond: Vec::new(),
            bond_keys: Vec::new(),
            crack_keys: Vec::new(),
            open_cracks: Vec::new(),
            seen_cracks: 0,
            chan_a: Vec::new(),
            chan_b: Vec::new(),
            chan_side: Vec::new(),
            conductance: Vec::new(),
            contact_point: Vec::new(),
            edge_alpha: Vec::new(),
            edge_dir: Vec::new(),
            edges: EdgeStatics::default(),
            corners: Corners::default(),
            stored: Vec::new(),
            injected_store: Vec::new(),
            frac: Vec::new(),
            volume: Vec::new(),
            pressure: Vec::new(),
            borehole: NONE,
            injected: 0.0,
            source_comp: [0.0; 2],
            outflow: 0.0,
            inflow: 0.0,
            released: 0.0,
            initial_stored: 0.0,
            sum_c: Vec::new(),
            implicit: Vec::new(),
            saturated: Vec::new(),
            unknown: Vec::new(),
            p_flux: Vec::new(),
            gain: Vec::new(),
            x: Vec::new(),
            system: SpdSystem::default(),
            last_min_dt: f64::INFINITY,
        }
    }

    /// The readout of the last step (the same as the state's [`PoreFluid::readout`]).
    pub fn readout(&self) -> &HydroReadout {
        &self.readout
    }

    /// Asks for a [`DomainView`] snapshot of the domains at the next step (made after that
    /// step's pressure update, on the positions it started from).
    pub fn request_snapshot(&mut self) {
        self.snapshot_requested = true;
    }

    /// Takes the snapshot asked for, once the step that made it has run.
    pub fn take_snapshot(&mut self) -> Option<Vec<DomainView>> {
        self.snapshot.take()
    }

    /// The parameters.
    pub fn params(&self) -> &HydroParams {
        &self.params
    }

    /// The current topology.
    pub fn topology(&self) -> &Topology {
        &self.topo
    }

    /// Domain pressures, Pa.
    pub fn pressures(&self) -> &[f64] {
        &self.pressure
    }

    /// Domain apparent volumes, m^3.
    pub fn volumes(&self) -> &[f64] {
        &self.volume
    }

    /// Domain fluid stores (volume at zero pressure), m^3.
    pub fn stored(&self) -> &[f64] {
        &self.stored
    }

    /// The borehole's domain, if any.
    pub fn borehole_domain(&self) -> Option<u32> {
        (self.borehole != NONE).then_some(self.borehole)
    }

    /// Sets the fluid store of domain `d` (tests and initial conditions), m^3; the ledger's
    /// initial store follows.
    pub fn set_stored(&mut self, d: usize, stored_m3: f64) {
        self.initial_stored += stored_m3 - self.stored[d];
        self.stored[d] = stored_m3;
        self.injected_store[d] = self.injected_store[d].min(stored_m3);
        let kf = self.params.fluid.bulk_modulus_pa;
        self.pressure[d] = pressure_of(stored_m3, self.volume[d], kf);
    }

    /// Builds the network from the state now (done by the first `run` too). Tests call it to
    /// inspect the network before a step.
    pub fn initialise(&mut self, state: &State) {
        self.refresh_bond_keys(state);
        self.collect_edges(state);
        self.topo = Topology::build(&state.particles.position, &self.cand_key);
        self.edge_contact.clone_from(&self.cand_contact);
        self.edge_bond.clone_from(&self.cand_bond);
        self.classify_channels(state);
        self.prepare_static(state);
        self.geometry(state);
        let kf = self.params.fluid.bulk_modulus_pa;
        let p0 = self.params.fluid.initial_pressure_pa;
        self.stored = self.volume.iter().map(|v| v * (1.0 + p0 / kf)).collect();
        self.borehole = NONE;
        if let Some(b) = &self.params.borehole {
            if let Some(d) = self
                .topo
                .domain_containing(&state.particles.position, b.centre_m)
            {
                self.borehole = d;
                let pb = match &b.loading {
                    BoreholeLoading::Rate {
                        initial_pressure_pa,
                        ..
                    } => *initial_pressure_pa,
                    other => other.pressure_at(0.0).unwrap_or(0.0),
                };
                self.stored[d as usize] = self.volume[d as usize] * (1.0 + pb / kf);
            }
        }
        self.injected_store = vec![0.0; self.stored.len()];
        if self.borehole != NONE {
            self.injected_store[self.borehole as usize] = self.stored[self.borehole as usize];
        }
        self.initial_stored = compensated_sum(&self.stored);
        self.pressure = self
            .stored
            .iter()
            .zip(&self.volume)
            .map(|(&s, &v)| pressure_of(s, v, kf))
            .collect();
        self.start_time_s = state.clock.time_s;
        self.started = true;
    }

    fn refresh_bond_keys(&mut self, state: &State) {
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
    fn collect_edges(&mut self, state: &State) {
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
            if kk == key {
                ik += 1;
            }
            self.cand_key.push(key);
            self.cand_contact.push(contact);
            self.cand_bond.push(bond);
        }
    }

    /// Channel ends of every edge of the current topology: two domains, a domain and a side of
    /// the exterior, or inert.
    fn classify_channels(&mut self, state: &State) {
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
    }

    /// The per-topology constants of the step loops: each edge's ends and radius terms, each
    /// domain's corners flattened (built after every topology change).
    fn prepare_static(&mut self, state: &State) {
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
    }

    /// Contact points, conductances and domain volumes at the current positions.
    fn geometry(&mut self, state: &State) {
        let p = &state.particles;
        let f = &self.params.fluid;
        let m = self.edges.i.len();
        self.contact_point.clear();
        self.conductance.clear();
        let c = &state.contacts;
        let b = &state.bonds;
        let w0 = f.initial_aperture_m;
        let e = &self.edges;
        for k in 0..m {
            let (i, j) = (e.i[k] as usize, e.j[k] as usize);
            let d = p.position[j] - p.position[i];
            let dist = d.length();
            self.contact_point.push(p.position[i] + d * e.frac_i[k]);
            // the edge turned by atan(x), x = (d_old x d) / (d_old . d): a series for the
            // small turns of a step (truncation below 1e-21 rad for |x| < 1e-3), atan2 else
            let prev = self.edge_dir[k];
            let (xc, xd) = (cross(prev, d), prev.dot(d));
            let mut alpha = if xd > 0.0 && xc.abs() < 1e-3 * xd {
                let x = xc / xd;
                let x2 = x * x;
                self.edge_alpha[k] + x * (1.0 - x2 * (1.0 / 3.0 - 0.2 * x2))
            } else {
                d.y.atan2(d.x)
            };
            if alpha.abs() > std::f64::consts::PI {
                alpha -= std::f64::consts::TAU * (alpha / std::f64::consts::TAU).round();
            }
            self.edge_alpha[k] = alpha;
            self.edge_dir[k] = d;
            let gap = dist - e.radius_sum[k];
            let kc = self.edge_contact[k];
            let kb = self.edge_bond[k];
            let aperture = if kb != NONE || gap <= 0.0 {
                // intact bond or touching: closing under the compressive normal force
                let mut fnc = 0.0;
                if kc != NONE && dist > 0.0 {
                    fnc += (c.force_on_j_n[kc as usize].dot(d) / dist).max(0.0);
                }
                if kb != NONE {
                    fnc += b.normal_force_n[kb as usize].max(0.0);
                }
                w0 * e.f0[k] / (e.f0[k] + fnc)
            } else {
                w0 + gap
            };
            self.conductance
                .push(aperture * aperture * aperture * e.cond_coef[k]);
        }
        let cs = &self.corners;
        let nd = cs.start.len().saturating_sub(1);
        self.volume.clear();
        const TAU: f64 = std::f64::consts::TAU;
        const PI: f64 = std::f64::consts::PI;
        for d in 0..nd {
            let (a, z) = (cs.start[d] as usize, cs.start[d + 1] as usize);
            let o = p.position[cs.u[a] as usize];
            let mut area2 = 0.0;
            let mut sectors = 0.0;
            for k in a..z {
                let (u, v) = (cs.u[k] as usize, cs.v[k] as usize);
                area2 += cross(p.position[u] - o, p.position[v] - o);
                // the interior angle at v: from the direction v -> w counter-clockwise to v -> u
                let (hb, ho) = (cs.back[k], cs.out[k]);
                let mut theta = self.edge_alpha[(hb >> 1) as usize]
                    - self.edge_alpha[(ho >> 1) as usize]
                    + PI * ((hb & 1) as f64 - (ho & 1) as f64);
                // branch-free wrap into (0, TAU] (adding or subtracting 0.0 keeps the bits:
                // -0.0 takes the TAU branch)
                theta += if theta <= 0.0 { TAU } else { 0.0 };
                theta += if theta <= 0.0 { TAU } else { 0.0 };
                theta -= if theta > TAU { TAU } else { 0.0 };
                sectors += theta * cs.half_r2[k];
            }
            let area = 0.5 * area2;
            self.volume
                .push((area - sectors).max(f.min_volume_fraction * area) * BOND_THICKNESS_M);
        }
    }

    /// Rebuilds the topology for the new edge set and moves the fluid: every new domain is
    /// linked to the old domains it overlaps (through shared half-edges, or the old corner a
    /// new edge splits); each linked group keeps its fluid, shared by volume.
    fn rebuild(&mut self, state: &State) {
        let pos = &state.particles.position;
        let old = std::mem::replace(&mut self.topo, Topology::build(pos, &self.cand_key));
        std::mem::swap(&mut self.edge_contact, &mut self.cand_contact);
        std::mem::swap(&mut self.edge_bond, &mut self.cand_bond);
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
        let mut v_new = vec![0.0f64; groups];
        let mut last_new = vec![NONE; groups];
        for od in 0..nold as u32 {
            if opened[od as usize] {
                self.released += self.stored[od as usize];
                continue;
            }
            let r = find(&mut parent, od) as usize;
            s_old[r] += self.stored[od as usize];
            i_old[r] += self.injected_store[od as usize];
        }
        for d in 0..nnew as u32 {
            let r = find(&mut parent, nold as u32 + d) as usize;
            v_new[r] += self.volume[d as usize];
            last_new[r] = d;
        }
        let mut stored = vec![0.0f64; nnew];
        let mut injected = vec![0.0f64; nnew];
        let mut given = vec![0.0f64; groups];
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
        }
        for r in 0..groups {
            if parent[r] == r as u32 && last_new[r] == NONE && s_old[r] != 0.0 {
                self.released += s_old[r];
            }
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

    fn explicit_sweep(&mut self, dt: f64, q_in: f64) {
        let kf = self.params.fluid.bulk_modulus_pa;
        for d in 0..self.stored.len() {
            self.p_flux[d] = self.pressure[d];
        }
        self.apply_fluxes(dt, q_in);
        for d in 0..self.stored.len() {
            self.pressure[d] = pressure_of(self.stored[d], self.volume[d], kf);
        }
    }

    /// Moves fluid along every channel with the pressures `p_flux`, and the source.
    /// The injected-fluid tracer moves upwind with the fraction each domain had at the start.
    fn apply_fluxes(&mut self, dt: f64, q_in: f64) {
        self.frac.clear();
        self.frac.extend(
            self.stored
                .iter()
                .zip(&self.injected_store)
                .map(|(&s, &i)| {
                    if s > 0.0 {
                        (i / s).clamp(0.0, 1.0)
                    } else {
                        0.0
                    }
                }),
        );
        for e in 0..self.chan_a.len() {
            let a = self.chan_a[e];
            if a == NONE {
                continue;
            }
            let c = self.conductance[e];
            let b = self.chan_b[e];
            if b != NONE {
                let q = c * (self.p_flux[a as usize] - self.p_flux[b as usize]) * dt;
                self.stored[a as usize] -= q;
                self.stored[b as usize] += q;
                let up = if q > 0.0 { a } else { b };
                let moved = q * self.frac[up as usize];
                self.injected_store[a as usize] -= moved;
                self.injected_store[b as usize] += moved;
            } else if let Boundary::Drained { pressure_pa } =
                self.params.boundaries.side(self.chan_side[e])
            {
                let q = c * (self.p_flux[a as usize] - pressure_pa) * dt;
                self.stored[a as usize] -= q;
                if q > 0.0 {
                    self.outflow += q;
                    self.injected_store[a as usize] -= q * self.frac[a as usize];
                } else {
                    self.inflow -= q;
                }
            }
        }
        if q_in != 0.0 {
            // the same small volume added to a large store every step rounds the same way
            // every time: compensated (Kahan) additions keep the ledger exact to rounding
            let dv = q_in * dt;
            if self.borehole != NONE {
                let b = self.borehole as usize;
                kahan_add(&mut self.stored[b], &mut self.source_comp[0], dv);
                self.injected_store[b] += dv;
            } else {
                self.released += dv;
            }
            kahan_add(&mut self.injected, &mut self.source_comp[1], dv);
        }
        for (i, &s) in self.injected_store.iter_mut().zip(&self.stored) {
            *i = i.clamp(0.0, s.max(0.0));
        }
    }

    /// Advances the fluid by `dt`; returns the update used and the sub-steps.
    fn advance(
        &mut self,
        state: &State,
        dt: f64,
    ) -> Result<(UpdateUsed, u32, usize, u32), StageError> {
        let kf = self.params.fluid.bulk_modulus_pa;
        let nd = self.stored.len();
        let elapsed = state.clock.time_s + dt - self.start_time_s;
        let (q_in, dirichlet) = match self.params.borehole.as_ref().map(|b| &b.loading) {
            Some(BoreholeLoading::Rate { flow_rate_m3_s, .. }) => (*flow_rate_m3_s, None),
            Some(l) => (0.0, l.pressure_at(elapsed)),
            None => (0.0, None),
        };
        let dir_d = if dirichlet.is_some() {
            self.borehole
        } else {
            NONE
        };
        let dirichlet = dirichlet.filter(|_| dir_d != NONE);
        // stable explicit step of each domain
        self.sum_c.clear();
        self.sum_c.resize(nd, 0.0);
        for e in 0..self.chan_a.len() {
            let a = self.chan_a[e];
            if a == NONE {
                continue;
            }
            let b = self.chan_b[e];
            let c = self.conductance[e];
            if b != NONE {
                self.sum_c[a as usize] += c;
                self.sum_c[b as usize] += c;
            } else if matches!(
                self.params.boundaries.side(self.chan_side[e]),
                Boundary::Drained { .. }
            ) {
                self.sum_c[a as usize] += c;
            }
        }
        // the smallest V / sum c, compared cross-multiplied (one division at the end)
        let (mut best_v, mut best_c) = (1.0f64, 0.0f64);
        for d in 0..nd {
            let (v, c) = (self.volume[d], self.sum_c[d]);
            if d as u32 != dir_d && c > 0.0 && v * best_c < best_v * c {
                (best_v, best_c) = (v, c);
            }
        }
        let min_dt = if best_c > 0.0 {
            best_v / (kf * best_c)
        } else {
            f64::INFINITY
        };
        self.last_min_dt = min_dt;
        let safety = self.params.explicit_safety;
        self.p_flux.clear();
        self.p_flux.resize(nd, 0.0);
        let mode = self.params.update;
        if let FluidUpdate::Explicit { max_substeps } = mode {
            for d in 0..nd {
                self.pressure[d] = pressure_of(self.stored[d], self.volume[d], kf);
            }
            let n = if min_dt.is_finite() {
                (dt / (safety * min_dt)).ceil().max(1.0)
            } else {
                1.0
            };
            if n > max_substeps as f64 {
                return Err(self.unstable(
                    state,
                    "explicit fluid step",
                    format!(
                        "the explicit update needs {n:.0} sub-steps (fluid step {min_dt:.3e} s x safety {safety} against the mechanical step {dt:.3e} s), more than max_substeps = {max_substeps}"
                    ),
                    "use update Auto or Implicit, raise max_substeps, or lower the fluid bulk modulus",
                ));
            }
            let n = n as u32;
            let h = dt / n as f64;
            for _ in 0..n {
                if let Some(pb) = dirichlet {
                    self.pressure[dir_d as usize] = pb;
                }
                self.explicit_sweep(h, q_in);
                self.hold_dirichlet(dir_d, dirichlet, kf);
            }
            return Ok((UpdateUsed::Explicit, n, 0, 0));
        }
        // implicit or mixed
        self.implicit.clear();
        self.saturated.clear();
        let mut n_imp = 0;
        for d in 0..nd {
            let imp = d as u32 != dir_d
                && match mode {
                    FluidUpdate::Implicit => true,
                    _ => dt * kf * self.sum_c[d] > safety * self.volume[d],
                };
            n_imp += imp as usize;
            self.implicit.push(imp);
            self.saturated.push(self.stored[d] >= self.volume[d]);
            // P^n of an explicit domain follows its store and this step's volume; an implicit
            // domain keeps its last pressure as the solver's first guess (recomputing it from
            // the store would amplify the solver's residual by dt K_f sum c / V)
            if !imp {
                self.pressure[d] = pressure_of(self.stored[d], self.volume[d], kf);
            }
        }
        for d in 0..nd {
            self.p_flux[d] = self.pressure[d];
        }
        if let Some(pb) = dirichlet {
            self.p_flux[dir_d as usize] = pb;
        }
        let mut iterations = 0;
        if n_imp > 0 {
            // an unsaturated region fills from its saturated rim one layer of domains per pass:
            // as many passes as it takes (bounded by the domain count)
            let mut converged = false;
            for _pass in 0..nd + 2 {
                iterations += self.solve_implicit(state, dt, q_in)?;
                // active set: saturated domains below zero pressure empty out; unsaturated ones
                // that would overfill become saturated
                let mut changed = false;
                let mut gain = std::mem::take(&mut self.gain);
                self.net_inflows(dt, q_in, &mut gain);
                for d in 0..nd {
                    if !self.implicit[d] {
                        continue;
                    }
                    if self.saturated[d] && self.p_flux[d] < 0.0 {
                        self.saturated[d] = false;
                        self.p_flux[d] = 0.0;
                        changed = true;
                    } else if !self.saturated[d] && self.stored[d] + gain[d] > self.volume[d] {
                        self.saturated[d] = true;
                        changed = true;
                    }
                }
                self.gain = gain;
                if !changed {
                    converged = true;
                    break;
                }
            }
            if !converged {
                return Err(self.unstable(
                    state,
                    "implicit pressure solve",
                    "the saturated / partly dry set of the domains did not settle".into(),
                    "lower the time step safety factor, or raise the viscosity or lower the fluid bulk modulus",
                ));
            }
        }
        self.apply_fluxes(dt, q_in);
        for d in 0..nd {
            self.pressure[d] = if self.implicit[d] && self.saturated[d] {
                // the solved pressure; the store carries the solver residual (a mass defect the
                // next step's right-hand side S^n - V takes up), so mass stays exact
                self.p_flux[d]
            } else {
                pressure_of(self.stored[d], self.volume[d], kf)
            };
        }
        self.hold_dirichlet(dir_d, dirichlet, kf);
        let used = if n_imp == 0 {
            UpdateUsed::Explicit
        } else if n_imp + (dir_d != NONE) as usize == nd {
            UpdateUsed::Implicit
        } else {
            UpdateUsed::Mixed
        };
        Ok((used, 1, n_imp, iterations))
    }

    /// A prescribed borehole pressure: its domain is set to it and the ledger books the fluid
    /// that took.
    fn hold_dirichlet(&mut self, dir_d: u32, dirichlet: Option<f64>, kf: f64) {
        if let (Some(pb), true) = (dirichlet, dir_d != NONE) {
            let d = dir_d as usize;
            let target = self.volume[d] * (1.0 + pb / kf);
            self.injected += target - self.stored[d];
            self.stored[d] = target;
            self.injected_store[d] = target;
            self.pressure[d] = pb;
        }
    }

    /// Net inflow of every domain in `dt` with the pressures `p_flux`, into `gain`.
    fn net_inflows(&self, dt: f64, q_in: f64, gain: &mut Vec<f64>) {
        gain.clear();
        gain.resize(self.stored.len(), 0.0);
        if self.borehole != NONE {
            gain[self.borehole as usize] += q_in * dt;
        }
        for e in 0..self.chan_a.len() {
            let (a, b) = (self.chan_a[e], self.chan_b[e]);
            if a == NONE {
                continue;
            }
            let c = self.conductance[e] * dt;
            if b != NONE {
                let q = c * (self.p_flux[a as usize] - self.p_flux[b as usize]);
                gain[a as usize] -= q;
                gain[b as usize] += q;
            } else if let Boundary::Drained { pressure_pa } =
                self.params.boundaries.side(self.chan_side[e])
            {
                gain[a as usize] += c * (pressure_pa - self.p_flux[a as usize]);
            }
        }
    }

    /// One backward-Euler solve over the implicit, saturated domains; the others are known.
    fn solve_implicit(&mut self, state: &State, dt: f64, q_in: f64) -> Result<u32, StageError> {
        let kf = self.params.fluid.bulk_modulus_pa;
        let nd = self.stored.len();
        self.unknown.clear();
        self.unknown.resize(nd, NONE);
        let mut n = 0u32;
        for d in 0..nd {
            if self.implicit[d] && self.saturated[d] {
                self.unknown[d] = n;
                n += 1;
            } else if self.implicit[d] {
                self.p_flux[d] = 0.0;
            }
        }
        if n == 0 {
            return Ok(0);
        }
        let sys = &mut self.system;
        sys.reset(n as usize);
        self.x.clear();
        self.x.resize(n as usize, 0.0);
        for d in 0..nd {
            let u = self.unknown[d];
            if u != NONE {
                sys.diag[u as usize] = self.volume[d] / kf;
                sys.rhs[u as usize] = self.stored[d] - self.volume[d]
                    + if d as u32 == self.borehole {
                        q_in * dt
                    } else {
                        0.0
                    };
                self.x[u as usize] = self.pressure[d];
            }
        }
        for e in 0..self.chan_a.len() {
            let a = self.chan_a[e];
            if a == NONE {
                continue;
            }
            let w = dt * self.conductance[e];
            let b = self.chan_b[e];
            let ua = self.unknown[a as usize];
            if b == NONE {
                if let Boundary::Drained { pressure_pa } =
                    self.params.boundaries.side(self.chan_side[e])
                {
                    if ua != NONE {
                        sys.diag[ua as usize] += w;
                        sys.rhs[ua as usize] += w * pressure_pa;
                    }
                }
                continue;
            }
            let ub = self.unknown[b as usize];
            match (ua != NONE, ub != NONE) {
                (true, true) => {
                    sys.diag[ua as usize] += w;
                    sys.diag[ub as usize] += w;
                    sys.couplings.push((ua, ub, w));
                }
                (true, false) => {
                    sys.diag[ua as usize] += w;
                    sys.rhs[ua as usize] += w * self.p_flux[b as usize];
                }
                (false, true) => {
                    sys.diag[ub as usize] += w;
                    sys.rhs[ub as usize] += w * self.p_flux[a as usize];
                }
                (false, false) => {}
            }
        }
        let max_iter = 20 * n as usize + 200;
        match sys.solve(&mut self.x, CG_TOL, 1.0, max_iter) {
            Ok(it) => {
                for d in 0..nd {
                    let u = self.unknown[d];
                    if u != NONE {
                        self.p_flux[d] = self.x[u as usize];
                    }
                }
                Ok(it)
            }
            Err(it) => Err(self.unstable(
                state,
                "implicit pressure solve",
                format!("conjugate gradients did not converge in {it} iterations over {n} domains"),
                "lower the time step safety factor, or raise the viscosity or lower the fluid bulk modulus to make the network less stiff",
            )),
        }
    }

    fn unstable(&self, state: &State, location: &str, what: String, advice: &str) -> StageError {
        StageError::Unstable {
            stage: self.name().to_string(),
            step: state.clock.step,
            time_s: state.clock.time_s,
            location: location.to_string(),
            what,
            advice: advice.to_string(),
        }
    }

    /// Pressure forces `F_v = P t R_cw(c_out - c_in)` on the particles around each domain: the
    /// pressure over the disk's arc inside the domain, whose ends are the contact points of the
    /// two channels at that corner; it passes through the centre (no torque) and the forces of a
    /// closed domain sum to zero.
    fn apply_pressure_forces(&self, state: &mut State) {
        let cs = &self.corners;
        let f = &mut state.particles.force;
        for d in 0..self.pressure.len() {
            let pr = self.pressure[d] * BOND_THICKNESS_M;
            if pr == 0.0 {
                continue;
            }
            for k in cs.start[d] as usize..cs.start[d + 1] as usize {
                let c_in = self.contact_point[(cs.back[k] >> 1) as usize];
                let c_out = self.contact_point[(cs.out[k] >> 1) as usize];
                let s = c_out - c_in;
                f[cs.v[k] as usize] += pr * DVec2::new(s.y, -s.x);
            }
        }
    }

    fn snapshot(&self, state: &State) -> Vec<DomainView> {
        let t = &self.topo;
        (0..t.domain_count() as u32)
            .map(|d| DomainView {
                polygon: t
                    .domain_half_edges(d)
                    .iter()
                    .map(|&h| state.particles.position[t.origin(h) as usize])
                    .collect(),
                pressure_pa: self.pressure[d as usize],
                volume_m3: self.volume[d as usize],
                stored_m3: self.stored[d as usize],
                injected_fraction: if self.stored[d as usize] > 0.0 {
                    (self.injected_store[d as usize] / self.stored[d as usize]).clamp(0.0, 1.0)
                } else {
                    0.0
                },
                borehole: d == self.borehole,
            })
            .collect()
    }

    /// The flow rate through the vertical line `x = x_m` in +x, m^3/s: the channels joining a
    /// domain whose centroid is left of the line to one right of it, with the pressures and
    /// conductances of the last step.
    pub fn flow_across_x(&self, state: &State, x_m: f64) -> f64 {
        let t = &self.topo;
        let xs: Vec<f64> = (0..t.domain_count() as u32)
            .map(|d| t.domain_centroid(&state.particles.position, d).x)
            .collect();
        let mut q = 0.0;
        for e in 0..self.chan_a.len() {
            let (a, b) = (self.chan_a[e], self.chan_b[e]);
            if a == NONE || b == NONE {
                continue;
            }
            let (xa, xb) = (xs[a as usize], xs[b as usize]);
            let flow =
                self.conductance[e] * (self.pressure[a as usize] - self.pressure[b as usize]);
            if xa < x_m && xb >= x_m {
                q += flow;
            } else if xb < x_m && xa >= x_m {
                q -= flow;
            }
        }
        q
    }

    /// Sum of the pressure forces of domain `d` (a closed domain gives zero), N.
    pub fn domain_force_sum(&self, d: u32) -> DVec2 {
        let t = &self.topo;
        let hs = t.domain_half_edges(d);
        let pr = self.pressure[d as usize];
        let mut sum = DVec2::ZERO;
        for (k, &h) in hs.iter().enumerate() {
            let hn = hs[(k + 1) % hs.len()];
            let s = self.contact_point[(hn >> 1) as usize] - self.contact_point[(h >> 1) as usize];
            sum += pr * BOND_THICKNESS_M * DVec2::new(s.y, -s.x);
        }
        sum
    }
}

/// `sum += x` with Kahan compensation `comp`.
#[inline]
fn kahan_add(sum: &mut f64, comp: &mut f64, x: f64) {
    let y = x - *comp;
    let t = *sum + y;
    *comp = (t - *sum) - y;
    *sum = t;
}

/// Pressure of a domain holding `stored` (fluid volume at zero pressure) in volume `volume`:
/// `P = K_f (S / V - 1)` when saturated, 0 when not (no suction; the domain is partly dry).
#[inline]
pub fn pressure_of(stored: f64, volume: f64, kf: f64) -> f64 {
    if stored > volume {
        kf * (stored / volume - 1.0)
    } else {
        0.0
    }
}

impl Stage for PoreNetwork {
    fn name(&self) -> &str {
        "pore-network"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Contacts),
            Access::Read(Field::Bonds),
            Access::Read(Field::Cracks),
            Access::Accumulate(Field::Forces),
            Access::Write(Field::Data(DataId::of::<PoreFluid>())),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        self.params
            .validate()
            .map_err(|message| StageError::Setup {
                stage: self.name().to_string(),
                message,
            })?;
        state.resources.get_or_insert_with(PoreFluid::default);
        Ok(())
    }

    fn stable_dt(&self, state: &State) -> Option<DtBound> {
        // the pressure of a saturated domain stiffens the skeleton: dF/dx ~ K_f s^2 / V per
        // corner; bound sqrt(m / (k_fluid + k_contacts)) per particle
        if !self.params.pressure_forces || !self.started {
            return None;
        }
        let p = &state.particles;
        let t = &self.topo;
        let kf = self.params.fluid.bulk_modulus_pa;
        let mut k = vec![0.0f64; p.len()];
        for d in 0..t.domain_count() as u32 {
            if self.stored[d as usize] < self.volume[d as usize] {
                continue;
            }
            let hs = t.domain_half_edges(d);
            for (idx, &h) in hs.iter().enumerate() {
                let hn = hs[(idx + 1) % hs.len()];
                let s =
                    self.contact_point[(hn >> 1) as usize] - self.contact_point[(h >> 1) as usize];
                k[t.target(h) as usize] +=
                    kf * s.length_squared() * BOND_THICKNESS_M / self.volume[d as usize];
            }
        }
        let mut best: Option<(f64, usize)> = None;
        for e in 0..t.edge_count() {
            let (i, j) = key_pair(t.edge_key[e]);
            let (i, j) = (i as usize, j as usize);
            let mi = state.materials[p.material[i] as usize].normal_stiffness_n_m;
            let mj = state.materials[p.material[j] as usize].normal_stiffness_n_m;
            let kc = series(mi, mj);
            k[i] += kc;
            k[j] += kc;
        }
        for (i, &ki) in k.iter().enumerate() {
            if ki > 0.0 && p.inv_mass[i] > 0.0 {
                let dt = (p.mass[i] / ki).sqrt();
                if best.is_none_or(|b| dt < b.0) {
                    best = Some((dt, i));
                }
            }
        }
        best.map(|(dt, i)| DtBound {
            dt_s: dt,
            reason: format!("pore-network: fluid-stiffened sqrt(m/k) at particle {i}"),
        })
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        if !self.started {
            self.initialise(state);
        }
        if state.cracks.len() != self.seen_cracks {
            self.refresh_bond_keys(state);
        }
        self.collect_edges(state);
        let rebuilt = self.cand_key != self.topo.edge_key;
        if rebuilt {
            self.rebuild(state);
        } else {
            std::mem::swap(&mut self.edge_contact, &mut self.cand_contact);
            std::mem::swap(&mut self.edge_bond, &mut self.cand_bond);
            self.geometry(state);
        }
        let dt = state.clock.dt_s;
        let (used, substeps, n_imp, iterations) = self.advance(state, dt)?;
        for d in 0..self.pressure.len() {
            let pr = self.pressure[d];
            if !pr.is_finite() || pr > 1e12 {
                let c = self
                    .topo
                    .domain_centroid(&state.particles.position, d as u32);
                return Err(self.unstable(
                    state,
                    &format!("domain {d} (at {:.4e}, {:.4e} m)", c.x, c.y),
                    format!("pressure {pr:.3e} Pa"),
                    "lower the time step safety factor or the fluid bulk modulus, or use the Implicit update",
                ));
            }
        }
        if self.params.pressure_forces {
            self.apply_pressure_forces(state);
        }
        let r = &mut self.readout;
        r.time_s = state.clock.time_s + dt;
        r.step = state.clock.step + 1;
        r.borehole_pressure_pa =
            (self.borehole != NONE).then(|| self.pressure[self.borehole as usize]);
        r.injected_m3 = self.injected;
        r.outflow_m3 = self.outflow;
        r.inflow_m3 = self.inflow;
        r.released_m3 = self.released;
        r.initial_stored_m3 = self.initial_stored;
        r.stored_m3 = compensated_sum(&self.stored);
        r.domains = self.stored.len();
        r.implicit_domains = n_imp;
        r.substeps = substeps;
        r.update = used;
        match used {
            UpdateUsed::Explicit => r.steps_by_update[0] += 1,
            UpdateUsed::Implicit => r.steps_by_update[1] += 1,
            UpdateUsed::Mixed => r.steps_by_update[2] += 1,
            UpdateUsed::None => {}
        }
        r.min_explicit_dt_s = self.last_min_dt;
        r.solver_iterations = iterations;
        r.rebuilds += rebuilt as u64;
        r.max_pressure_pa = self.pressure.iter().copied().fold(0.0, f64::max);
        if self.snapshot_requested {
            self.snapshot_requested = false;
            self.snapshot = Some(self.snapshot(state));
        }
        let fluid = state.resources.get_or_insert_with(PoreFluid::default);
        fluid.readout.clone_from(&self.readout);
        fluid.domain_pressure_pa.clone_from(&self.pressure);
        fluid.domain_volume_m3.clone_from(&self.volume);
        Ok(())
    }
}
