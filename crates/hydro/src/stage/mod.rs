//! The pore-network stage: topology upkeep, domain volumes, channel conductances, the pressure
//! update and the pressure forces, with a mass ledger closed to rounding. This file holds the
//! stage itself (its data, set-up, step bound and step); the four jobs of a step live in
//! `topology` (edges, channels, volumes, rebuilds), `pressure` (the pressure update),
//! `forces` (pressure forces, snapshots, flow measurements), and `crate::readout` (what it
//! publishes).
//!
//! ## Threads
//! The per-edge geometry (contact points, edge angles, apertures, conductances), the per-domain
//! volumes, the per-domain flux sums (the explicit step bound, the fluid moved along the
//! channels, the net inflows of the active set) and the pressures from the stores run in parallel over fixed chunks of
//! [`EDGE_CHUNK`] edges and [`DOMAIN_CHUNK`] domains, on the calling rayon pool. No float sum
//! crosses a chunk: every edge value is computed from that edge alone, and every domain
//! *gathers* its channels in increasing edge order, the order in which the sequential scatter
//! over the edges added them, so the bits are those of the sequential loops whatever the thread
//! count or the chunking. A network of fewer than [`PARALLEL_MIN_EDGES`] edges runs the same
//! code on the calling thread, as does any network on a pool of one thread. The global sums stay
//! sequential: the boundary outflow and inflow (in edge order), the compensated ledger sums, the
//! borehole source, and the conjugate-gradient solve of the stiff domains (its dot products are
//! ordered sums over the unknowns). The pressure forces run over fixed chunks of
//! [`PARTICLE_CHUNK`] particles, each particle adding its corners' forces one by one in the
//! order of the sequential scatter over the domains, so their bits do not depend on the threads
//! either.

mod forces;
mod heat;
mod pressure;
mod topology;
use topology::EnclosedScratch;

use crate::network::{key_pair, pair_key, FaceRole, Topology, NONE};
use crate::params::{BoreholeLoading, Boundary, FluidUpdate, HydroParams};
use crate::readout::{DomainView, HydroReadout, PoreFluid, UpdateUsed};
use crate::solve::{DirectSolver, SpdSystem};
use rayon::prelude::*;

use hfdem_core::{
    cross, series, Access, DVec2, DataId, DtBound, Field, Phase, Stage, StageError, State,
    BOND_THICKNESS_M,
};

/// Edges per task of the parallel per-edge loops (a fixed length: the task boundaries depend on
/// the edge count only).
pub const EDGE_CHUNK: usize = 256;
/// Domains per task of the parallel per-domain loops.
pub const DOMAIN_CHUNK: usize = 128;
/// Particles per task of the parallel pressure forces.
pub const PARTICLE_CHUNK: usize = 256;
/// By default networks with fewer edges run their loops on the calling thread
/// ([`PoreNetwork::with_parallel_min_edges`] changes it); the result bits are the same either
/// way. At the `hydrofrac` case's 1,400 edges the pool's start-up and waits cost more than they
/// save (measured on a loaded 2-core host: `docs/benchmarks.md`, section 4).
pub const PARALLEL_MIN_EDGES: usize = 4096;

/// Runs `f(first index, chunk)` over `out` in chunks of `chunk`, in parallel when `par`. `f`
/// must compute each element from its own inputs only, so that the chunking cannot change a
/// bit.
fn for_chunks<T: Send>(out: &mut [T], chunk: usize, par: bool, f: impl Fn(usize, &mut [T]) + Sync) {
    if par {
        out.par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(c, s)| f(c * chunk, s));
    } else {
        f(0, out);
    }
}

/// [`for_chunks`] over two slices of the same length, chunked alike.
fn for_chunks2<T: Send, U: Send>(
    a: &mut [T],
    b: &mut [U],
    chunk: usize,
    par: bool,
    f: impl Fn(usize, &mut [T], &mut [U]) + Sync,
) {
    debug_assert_eq!(a.len(), b.len());
    if par {
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(c, (x, y))| f(c * chunk, x, y));
    } else {
        f(0, a, b);
    }
}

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
    /// Whether the candidate edge is a broken bond (a crack's pair).
    cand_crack: Vec<bool>,
    edge_contact: Vec<u32>,
    edge_bond: Vec<u32>,
    edge_crack: Vec<bool>,
    bond_keys: Vec<(u64, u32)>,
    crack_keys: Vec<u64>,
    open_cracks: Vec<u64>,
    seen_cracks: usize,
    // channels (per edge)
    chan_a: Vec<u32>,
    chan_b: Vec<u32>,
    chan_side: Vec<u8>,
    /// The channels of each domain, in increasing edge order (the order of the gathers).
    dom_chan: DomainChannels,
    /// The channels from a domain to the exterior, in increasing edge order.
    exterior_chan: Vec<u32>,
    conductance: Vec<f64>,
    contact_point: Vec<DVec2>,
    /// Direction angle of each edge `i -> j`, tracked continuously between topology changes.
    edge_alpha: Vec<f64>,
    /// The edge vector `x_j - x_i` of the last step.
    edge_dir: Vec<DVec2>,
    edges: EdgeStatics,
    corners: Corners,
    /// Per domain: the disk area of the particles enclosed in it without being part of its
    /// walls (floaters, small islands), m^2; subtracted from its volume.
    enclosed_solid_m2: Vec<f64>,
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
    /// The borehole fluid (injected-fluid tracer) among `released`, m^3.
    released_injected: f64,
    /// Particles found enclosed in a domain at the last topology change.
    enclosed_particles: usize,
    initial_stored: f64,
    // scratch
    /// Scratch of `locate_enclosed_solids`, kept between rebuilds.
    enclosed_scratch: EnclosedScratch,
    sum_c: Vec<f64>,
    implicit: Vec<bool>,
    saturated: Vec<bool>,
    unknown: Vec<u32>,
    /// The domain of each unknown of the implicit system (the direct solver's keys).
    unknown_domain: Vec<u32>,
    p_flux: Vec<f64>,
    gain: Vec<f64>,
    x: Vec<f64>,
    system: SpdSystem,
    /// Sparse Cholesky of the implicit system, used when conjugate gradients exceed
    /// [`CG_BUDGET`] iterations.
    direct: DirectSolver,
    /// Solves left that go straight to the direct solver after a fallback.
    direct_hold: u32,
    last_min_dt: f64,
    /// Networks with fewer edges run the chunked loops on the calling thread.
    parallel_min_edges: usize,
    // the fluid's heat (`heat.rs`; empty unless `params.heat`)
    /// Heat of each domain's fluid, J.
    heat: Vec<f64>,
    /// Scratch: each domain's heat per unit store at the start of a (sub-)step, J/m^3.
    heat_density: Vec<f64>,
    /// Scratch: each channel's volume and heat moved in a (sub-)step.
    heat_q: Vec<f64>,
    heat_h: Vec<f64>,
    /// Each channel's volume and heat moved from `a` to `b` over the step.
    chan_moved: Vec<f64>,
    chan_heat: Vec<f64>,
    heat_ledger: crate::FluidHeatLedger,
    /// Kahan compensations of the ledger's outflow, inflow and injected heat.
    heat_comp: [f64; 3],
    /// The largest fraction of its store a domain sent out in one (sub-)step of this step.
    heat_courant: f64,
    /// The hydro step whose [`crate::FluidHeatInput`] was added last.
    heat_input_applied: Option<u64>,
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

/// The channels of every domain, flattened (compressed rows): the entries of domain `d` are
/// `entry[start[d]..start[d + 1]]`, each `e << 1 | end` for channel `e` of which `d` is end
/// `a` (0) or `b` (1), in increasing `e`.
#[derive(Debug, Clone, Default)]
struct DomainChannels {
    start: Vec<u32>,
    entry: Vec<u32>,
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
    /// Each particle's corners (`of_particle[at[i]..at[i + 1]]`) in increasing corner index,
    /// that is in the domain-major order of a scatter over the domains, with their domains: the
    /// pressure forces gather them per particle.
    at: Vec<u32>,
    of_particle: Vec<u32>,
    domain: Vec<u32>,
}

impl Corners {
    fn clear(&mut self) {
        self.start.clear();
        self.u.clear();
        self.v.clear();
        self.back.clear();
        self.out.clear();
        self.half_r2.clear();
        self.at.clear();
        self.of_particle.clear();
        self.domain.clear();
    }
}
const CG_TOL: f64 = 1e-13;
/// Conjugate-gradient iterations tried before the implicit solve falls back to the sparse
/// Cholesky (about the cost of one factorisation of a few thousand planar-network domains).
const CG_BUDGET: usize = 200;
/// After a fallback, this many solves go straight to the direct solver before conjugate
/// gradients are tried again (the stiffness changes slowly from step to step).
const DIRECT_HOLD_SOLVES: u32 = 50;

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
            cand_crack: Vec::new(),
            edge_contact: Vec::new(),
            edge_bond: Vec::new(),
            edge_crack: Vec::new(),
            bond_keys: Vec::new(),
            crack_keys: Vec::new(),
            open_cracks: Vec::new(),
            seen_cracks: 0,
            chan_a: Vec::new(),
            chan_b: Vec::new(),
            chan_side: Vec::new(),
            dom_chan: DomainChannels::default(),
            exterior_chan: Vec::new(),
            conductance: Vec::new(),
            contact_point: Vec::new(),
            edge_alpha: Vec::new(),
            edge_dir: Vec::new(),
            edges: EdgeStatics::default(),
            corners: Corners::default(),
            enclosed_solid_m2: Vec::new(),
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
            released_injected: 0.0,
            enclosed_particles: 0,
            initial_stored: 0.0,
            enclosed_scratch: EnclosedScratch::default(),
            sum_c: Vec::new(),
            implicit: Vec::new(),
            saturated: Vec::new(),
            unknown: Vec::new(),
            unknown_domain: Vec::new(),
            p_flux: Vec::new(),
            gain: Vec::new(),
            x: Vec::new(),
            system: SpdSystem::default(),
            direct: DirectSolver::default(),
            direct_hold: 0,
            last_min_dt: f64::INFINITY,
            parallel_min_edges: PARALLEL_MIN_EDGES,
            heat: Vec::new(),
            heat_density: Vec::new(),
            heat_q: Vec::new(),
            heat_h: Vec::new(),
            chan_moved: Vec::new(),
            chan_heat: Vec::new(),
            heat_ledger: crate::FluidHeatLedger::default(),
            heat_comp: [0.0; 3],
            heat_courant: 0.0,
            heat_input_applied: None,
        }
    }

    /// The same stage with the chunked loops going to the rayon pool from `edges` edges on
    /// (default [`PARALLEL_MIN_EDGES`]; 0: always, `usize::MAX`: never). Only the speed
    /// changes, never a bit of the result.
    pub fn with_parallel_min_edges(mut self, edges: usize) -> Self {
        self.parallel_min_edges = edges;
        self
    }

    /// Whether the loops over a network of `edges` edges go to the rayon pool.
    fn parallel(&self, edges: usize) -> bool {
        edges >= self.parallel_min_edges && rayon::current_num_threads() > 1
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

    /// Replaces the borehole's loading from now on: the loading's clock restarts at the
    /// current time (`t = 0` of a ramp or a staged schedule is now). The borehole keeps the
    /// fluid it holds, so a [`BoreholeLoading::Rate`] continues from the borehole's present
    /// pressure once the network has started (its `initial_pressure_pa` sets the start of a
    /// network that has not; a driver that pressurises first passes the pressure it reached).
    /// Does nothing without a borehole.
    pub fn set_loading(&mut self, state: &State, loading: BoreholeLoading) {
        if let Some(b) = self.params.borehole.as_mut() {
            b.loading = loading;
            self.start_time_s = state.clock.time_s;
        }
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
        if !self.heat.is_empty() && self.stored[d] > 0.0 {
            // the fluid keeps its temperature
            let h = self.heat[d] * stored_m3 / self.stored[d];
            self.heat_ledger.initial_j += h - self.heat[d];
            self.heat[d] = h;
        }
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
        self.edge_crack.clone_from(&self.cand_crack);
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
        self.heat_init();
        self.start_time_s = state.clock.time_s;
        self.started = true;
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
        let mut a = vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Contacts),
            Access::Read(Field::Bonds),
            Access::Read(Field::Cracks),
            Access::Accumulate(Field::Forces),
            Access::Write(Field::Data(DataId::of::<PoreFluid>())),
        ];
        if self.params.heat.is_some() {
            // the heat the exchange stage (listed after) left in the previous step
            a.push(Access::ReadPrevious(Field::Data(DataId::of::<
                crate::FluidHeatInput,
            >())));
        }
        a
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
        // heat left by another stage for the domains of the last step, before they renumber
        self.apply_heat_input(state);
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
            std::mem::swap(&mut self.edge_crack, &mut self.cand_crack);
            self.geometry(state);
        }
        let dt = state.clock.dt_s;
        self.heat_step_start();
        let (used, substeps, n_imp, iterations) = self.advance(state, dt)?;
        if self.params.heat.is_some() && self.heat_courant > 1.0 {
            return Err(self.unstable(
                state,
                "fluid heat advection",
                format!(
                    "a domain sent out {:.3} times its fluid store in one step: upwind heat advection is unbounded",
                    self.heat_courant
                ),
                "lower the time step (time.dt_s or the safety factor) until every domain sends out at most its store per step",
            ));
        }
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
        r.released_injected_m3 = self.released_injected;
        r.enclosed_particles = self.enclosed_particles;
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
        self.publish_heat(fluid);
        Ok(())
    }
}
