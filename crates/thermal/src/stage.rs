//! The `Conduction` stage: heat conduction through the pipes of the contact/bond graph
//! (thesis Eqs. 2.28-2.31), explicit or backward Euler, with held-temperature and given-flux
//! boundaries.
//!
//! ## The backward-Euler system
//!
//! Backward Euler of thesis Eq. 2.28 over a step `dt`:
//!
//! ```text
//! (m_i c_i / dt) T_i' + sum_p G_p (T_i' - T_j') = (m_i c_i / dt) T_i + Q_v,i     (free i)
//! T_i' = T_held,i                                                                (held i)
//! ```
//!
//! A held particle's row is a Dirichlet row: its unknown is known, so its couplings move to the
//! right-hand sides of its free neighbours (`+ G_p T_held`), and the matrix stays symmetric: a
//! positive diagonal `m c / dt` plus a network Laplacian over the free particles, symmetric
//! positive definite. It is assembled here (`Conduction::backward_euler`, one unknown per
//! particle, the free-free pipes as couplings in pipe order) and solved by the sparse Cholesky
//! of `hfdem-sparse` ([`DirectSolver`], approximate-minimum-degree ordering, sequential): the
//! ordering and the symbolic factorisation are kept while the couplings' pattern (the
//! free-free pipes, in pipe order) is unchanged, and only the numeric factorisation is redone
//! each step. The unknowns are not keyed, so a changed pattern gets a fresh ordering.

use std::cell::RefCell;

use hfdem_core::{Access, DataId, DtBound, Field, Phase, Stage, StageError, State};
use hfdem_sparse::{DirectError, DirectSolver, SpdSystem};

use crate::boundary::{BoundaryKind, ThermalBoundary};
use crate::data::HeatSources;
use crate::data::ThermalState;
use crate::pipes::{pipe_conductance_w_k, reservoir_step_bound_s, uniform_eta_k_per_w_m, PipeList};
use crate::{FROM_FLUID, HELD, SUPPLIED};

/// The volume `V` of thesis Eq. 2.39 (an area times the 1 m depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpecimenArea {
    /// The bounding box of the disks (`min(x - R)` to `max(x + R)` on each axis), as built.
    BoundingBox,
    /// This area, m^2 (> 0), for example the inner area of a specimen's walls.
    GivenM2(f64),
}

/// How the resistance per unit length `eta` of the pipes is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PipeResistance {
    /// One `eta` for every pipe, from a target macroscopic conductivity `k` and the pipes
    /// present when the pipeline is built: `eta = sum_p L_p / (2 V k)` (thesis Eq. 2.39,
    /// [`crate::pipes::uniform_eta_k_per_w_m`]), the usual PFC2D choice. `eta` then stays
    /// fixed (a material constant): pipes that appear or vanish later change the conductance.
    FromConductivity {
        /// Target conductivity `k`, W/(m K) (> 0; granite at 200 C: 3, thesis Table 3).
        conductivity_w_m_k: f64,
        /// The volume of Eq. 2.39.
        area: SpecimenArea,
    },
    /// This `eta` for every pipe, K/(W m) (> 0).
    Uniform {
        /// Resistance per unit length, K/(W m).
        eta_k_per_w_m: f64,
    },
}

/// How the reservoirs are advanced over a thermal step (see the crate doc for when each
/// applies).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// Forward Euler (thesis Eq. 2.31, PFC2D): explicit, stable while the thermal step is at
    /// most `min_i m_i c_i / sum_p G_p`; the stage reports that bound (divided by
    /// [`ConductionParams::every_steps`]) to the pipeline.
    #[default]
    ForwardEuler,
    /// Backward Euler: `(m c / dt) T' + sum_p G_p (T_i' - T_j') = (m c / dt) T + Q_v`, solved by
    /// the sparse Cholesky of `hfdem-sparse` (faer, the symbolic analysis kept while the pipes
    /// between free particles are unchanged), unconditionally stable and free of overshoot (an
    /// M-matrix: no new extremum) at any step, first order in the step. The stage reports no
    /// step bound: give the step (`TimeStepControl::Fixed`) in a thermal-only pipeline (mechanics
    /// frozen), or let the mechanical stages set it.
    BackwardEuler,
}

/// Parameters of [`Conduction`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConductionParams {
    /// Pipe resistance.
    pub resistance: PipeResistance,
    /// Temperature of every particle when the state holds no [`ThermalState`], K (> 0).
    pub initial_kelvin: f64,
    /// Specific heat of every particle when the state holds no [`ThermalState`], J/(kg K)
    /// (> 0; granite: 1050, thesis Table 3).
    pub specific_heat_j_kg_k: f64,
    /// Boundary conditions, applied in this order (a particle in two held sets ends at the
    /// later one's temperature); every other particle is insulated.
    pub boundaries: Vec<ThermalBoundary>,
    /// Whether a pair whose bond broke (in the crack log) conducts nothing even while the two
    /// particles touch. `false` (PFC2D): a closed crack conducts through its contact; an open
    /// crack (neither bond nor contact) never conducts.
    pub cracks_insulate: bool,
    /// Reservoir update.
    pub scheme: Scheme,
    /// Sub-cycling: the reservoirs are updated every `every_steps` pipeline steps (>= 1), over
    /// the sum of those steps (`n dt` at a fixed step), from the positions, contacts and bonds
    /// of the step that updates; on the other steps the stage does nothing. With forward Euler
    /// the reported bound is `min_i m_i c_i / sum_p G_p / every_steps`, so that the thermal
    /// step `every_steps * dt` stays within the stable bound.
    pub every_steps: u32,
}

impl Default for ConductionParams {
    fn default() -> Self {
        Self {
            resistance: PipeResistance::FromConductivity {
                conductivity_w_m_k: 3.0,
                area: SpecimenArea::BoundingBox,
            },
            initial_kelvin: 293.15,
            specific_heat_j_kg_k: 1050.0,
            boundaries: Vec::new(),
            cracks_insulate: false,
            scheme: Scheme::ForwardEuler,
            every_steps: 1,
        }
    }
}

/// Heat conduction between the particles' heat reservoirs through thermal pipes (PFC2D
/// thermal option; thesis ch. 2.5, Eqs. 2.28-2.31), explicit or backward Euler.
///
/// Each update (every step, or every [`ConductionParams::every_steps`] steps over their summed
/// duration `dt`): the pipes are gathered (every touching contact and intact bond,
/// [`PipeList::gather`]), each carries `Q_p = (T_i - T_j) / (eta L_p)` (Eq. 2.29), and each
/// reservoir is advanced ([`Scheme`]) by forward Euler,
/// `T_i <- T_i + dt (-sum_p Q_p + Q_v,i) / (m_i c_i)` (Eqs. 2.28, 2.30, 2.31), the given fluxes
/// entering as `Q_v`, the held particles reset to their temperatures afterwards; or by backward
/// Euler, the same balance at the new temperatures, held particles as Dirichlet rows. With
/// forward Euler the step bound is `min_i m_i c_i / sum_p G_p` over the particles that are not
/// held ([`reservoir_step_bound_s`]), divided by `every_steps`, reported to the pipeline in
/// `stable_dt`; backward Euler reports none.
///
/// Phase Force: list it after `LinearContact` and `ParallelBonds` (it reads their contact and
/// bond lists of this step). Reads the positions, contacts, bonds (and the crack log when
/// cracks insulate); writes [`ThermalState`]; books [`HELD`] and [`SUPPLIED`].
#[derive(Debug, Clone)]
pub struct Conduction {
    params: ConductionParams,
    eta_k_per_w_m: f64,
    pipes: PipeList,
    /// Net power into each particle this step, W (scratch).
    net_w: Vec<f64>,
    /// The particles of each boundary.
    sets: Vec<Vec<u32>>,
    /// Whether each particle is held (excluded from the step bound).
    held: Vec<bool>,
    /// Heat each boundary put into the particles so far, J.
    boundary_heat_j: Vec<f64>,
    /// The boundary holding each particle (the last held set it is in), `u32::MAX` if free.
    held_by: Vec<u32>,
    /// Pipeline steps since the last update, and their summed duration, s.
    pending_steps: u32,
    pending_s: f64,
    /// Updates done.
    updates: u64,
    /// Backward Euler: the system, its solution and the solver.
    system: SpdSystem,
    solution: Vec<f64>,
    cholesky: DirectSolver,
    /// Scratch of `stable_dt` (which takes `&self`): the pipes' conductances summed per
    /// particle, W/K.
    g_sum_w_k: RefCell<Vec<f64>>,
    /// The [`HeatSources`] taken for this update, J per particle (scratch).
    source_j: Vec<f64>,
    /// Whether the state held [`HeatSources`] at this update (otherwise `source_j` is stale
    /// and not added).
    has_sources: bool,
}

impl Conduction {
    /// The stage with these parameters (checked when the pipeline is built).
    pub fn new(params: ConductionParams) -> Self {
        Self {
            params,
            eta_k_per_w_m: f64::NAN,
            pipes: PipeList::default(),
            net_w: Vec::new(),
            sets: Vec::new(),
            held: Vec::new(),
            boundary_heat_j: Vec::new(),
            held_by: Vec::new(),
            pending_steps: 0,
            pending_s: 0.0,
            updates: 0,
            system: SpdSystem::default(),
            solution: Vec::new(),
            cholesky: DirectSolver::default(),
            g_sum_w_k: RefCell::new(Vec::new()),
            source_j: Vec::new(),
            has_sources: false,
        }
    }

    /// Reservoir updates done so far (one every `every_steps` pipeline steps).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Symbolic analyses of the backward-Euler system done so far (one at the first update,
    /// then one each time the pattern of pipes between free particles changes).
    pub fn symbolic_analyses(&self) -> u64 {
        self.cholesky.analyses
    }

    /// The parameters.
    pub fn params(&self) -> &ConductionParams {
        &self.params
    }

    /// The pipes' resistance per unit length `eta`, K/(W m) (set when the pipeline is built).
    pub fn eta_k_per_w_m(&self) -> f64 {
        self.eta_k_per_w_m
    }

    /// The pipes of the last update (or of the set-up).
    pub fn pipes(&self) -> &PipeList {
        &self.pipes
    }

    /// The particles of boundary `b` (indices, increasing), as resolved at set-up.
    pub fn boundary_particles(&self, b: usize) -> &[u32] {
        &self.sets[b]
    }

    /// Heat each boundary has put into the particles so far, J per metre of depth (negative
    /// where it drew heat out), in the order of `params.boundaries`.
    pub fn boundary_heat_j(&self) -> &[f64] {
        &self.boundary_heat_j
    }

    fn bad(message: String) -> StageError {
        StageError::Setup {
            stage: "thermal-conduction".into(),
            message,
        }
    }
}

fn positive(name: &str, v: f64, unit: &str) -> Result<(), StageError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Conduction::bad(format!(
            "{name} = {v}, valid range > 0 {unit}"
        )))
    }
}

impl Stage for Conduction {
    fn name(&self) -> &str {
        "thermal-conduction"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        let mut a = vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Contacts),
            Access::Read(Field::Bonds),
            Access::Write(Field::Data(DataId::of::<ThermalState>())),
            // takes and zeroes the heat other stages left for the particles
            Access::Write(Field::Data(DataId::of::<HeatSources>())),
            Access::Accumulate(Field::Ledger),
        ];
        if self.params.cracks_insulate {
            a.push(Access::Read(Field::Cracks));
        }
        a
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        let n = state.particles.len();
        let p = &self.params;
        // the reservoirs: given, or uniform
        let t = match state.resources.remove::<ThermalState>() {
            Some(t) => t,
            None => {
                positive("initial_kelvin", p.initial_kelvin, "K")?;
                positive("specific_heat_j_kg_k", p.specific_heat_j_kg_k, "J/(kg K)")?;
                ThermalState::uniform(n, p.initial_kelvin, p.specific_heat_j_kg_k)
            }
        };
        if t.specific_heat_j_kg_k.len() != t.kelvin.len() {
            return Err(Self::bad(format!(
                "ThermalState has {} temperatures but {} specific heats",
                t.kelvin.len(),
                t.specific_heat_j_kg_k.len()
            )));
        }
        if t.kelvin.len() == n {
            for i in 0..n {
                positive(&format!("temperature of particle {i}"), t.kelvin[i], "K")?;
                positive(
                    &format!("specific heat of particle {i}"),
                    t.specific_heat_j_kg_k[i],
                    "J/(kg K)",
                )?;
            }
        }
        // a wrong length is reported by the pipeline (ParticleDataLength)
        state.resources.insert_particle_data(t);
        // the pipes present now, and eta
        self.pipes.gather(
            &state.contacts,
            &state.bonds,
            &state.cracks,
            &state.particles.position,
            p.cracks_insulate,
        );
        self.eta_k_per_w_m = match p.resistance {
            PipeResistance::Uniform { eta_k_per_w_m } => {
                positive("eta_k_per_w_m", eta_k_per_w_m, "K/(W m)")?;
                eta_k_per_w_m
            }
            PipeResistance::FromConductivity {
                conductivity_w_m_k,
                area,
            } => {
                positive("conductivity_w_m_k", conductivity_w_m_k, "W/(m K)")?;
                let area_m2 = match area {
                    SpecimenArea::GivenM2(a) => {
                        positive("area (GivenM2)", a, "m^2")?;
                        a
                    }
                    SpecimenArea::BoundingBox => bounding_box_area_m2(state),
                };
                if self.pipes.is_empty() || !(area_m2 > 0.0) {
                    return Err(Self::bad(format!(
                        "no thermal pipe (no touching or bonded pair) among {n} particles: \
                         eta cannot be set from a conductivity; give PipeResistance::Uniform"
                    )));
                }
                uniform_eta_k_per_w_m(conductivity_w_m_k, area_m2, self.pipes.total_length_m())
            }
        };
        // the boundaries
        if p.every_steps == 0 {
            return Err(Self::bad(
                "every_steps = 0, valid range >= 1 (pipeline steps per thermal update)".into(),
            ));
        }
        self.sets.clear();
        self.held = vec![false; n];
        self.held_by = vec![u32::MAX; n];
        for (b, bc) in p.boundaries.iter().enumerate() {
            let set = bc
                .particles
                .resolve(state)
                .map_err(|m| Self::bad(format!("boundary {b}: {m}")))?;
            if set.is_empty() {
                return Err(Self::bad(format!(
                    "boundary {b}: its set holds no particle"
                )));
            }
            match bc.kind {
                BoundaryKind::HeldKelvin(k) => {
                    positive(&format!("boundary {b}: held temperature"), k, "K")?;
                    for &i in &set {
                        self.held[i as usize] = true;
                        self.held_by[i as usize] = b as u32;
                    }
                }
                BoundaryKind::PowerWPerM(q) => {
                    if !q.is_finite() {
                        return Err(Self::bad(format!(
                            "boundary {b}: power = {q} W/m, valid range finite"
                        )));
                    }
                }
            }
            self.sets.push(set);
        }
        self.boundary_heat_j = vec![0.0; p.boundaries.len()];
        self.net_w = vec![0.0; n];
        self.solution = vec![0.0; n];
        self.pending_steps = 0;
        self.pending_s = 0.0;
        state.ledger.register(HELD);
        state.ledger.register(SUPPLIED);
        state.ledger.register(FROM_FLUID);
        self.source_j = vec![0.0; n];
        Ok(())
    }

    fn stable_dt(&self, state: &State) -> Option<DtBound> {
        if self.params.scheme == Scheme::BackwardEuler {
            return None;
        }
        let p = &state.particles;
        let t = state.resources.get::<ThermalState>()?;
        let n = p.len();
        let mut g_sum = self.g_sum_w_k.borrow_mut();
        g_sum.clear();
        g_sum.resize(n, 0.0);
        for k in 0..self.pipes.len() {
            let g = pipe_conductance_w_k(self.eta_k_per_w_m, self.pipes.length_m[k]);
            g_sum[self.pipes.i[k] as usize] += g;
            g_sum[self.pipes.j[k] as usize] += g;
        }
        let mut best: Option<(f64, usize)> = None;
        for i in 0..n {
            if self.held.get(i).copied().unwrap_or(false) {
                continue;
            }
            let dt = reservoir_step_bound_s(p.mass[i] * t.specific_heat_j_kg_k[i], g_sum[i]);
            if dt.is_finite() && best.is_none_or(|(b, _)| dt < b) {
                best = Some((dt, i));
            }
        }
        let n_sub = self.params.every_steps.max(1);
        best.map(|(dt_s, i)| DtBound {
            dt_s: dt_s / n_sub as f64,
            reason: if n_sub == 1 {
                format!("thermal-conduction: m c / sum G at particle {i}")
            } else {
                format!(
                    "thermal-conduction: m c / sum G at particle {i}, over {n_sub} sub-cycled steps"
                )
            },
        })
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        // sub-cycling: update every `every_steps` steps, over their summed duration
        self.pending_steps += 1;
        self.pending_s += state.clock.dt_s;
        if self.pending_steps < self.params.every_steps {
            return Ok(());
        }
        let dt = self.pending_s;
        self.pending_steps = 0;
        self.pending_s = 0.0;
        // the heat other stages left since the last update
        let from_fluid_j = match state.resources.get_mut::<HeatSources>() {
            Some(s) if s.joules.len() == self.source_j.len() => {
                self.source_j.copy_from_slice(&s.joules);
                s.joules.fill(0.0);
                self.has_sources = true;
                self.source_j.iter().sum::<f64>()
            }
            _ => {
                self.has_sources = false;
                0.0
            }
        };
        self.pipes.gather(
            &state.contacts,
            &state.bonds,
            &state.cracks,
            &state.particles.position,
            self.params.cracks_insulate,
        );
        let (held_j, supplied_j) = match self.params.scheme {
            Scheme::ForwardEuler => self.forward_euler(state, dt),
            Scheme::BackwardEuler => self.backward_euler(state, dt)?,
        };
        self.updates += 1;
        let t = state
            .resources
            .get::<ThermalState>()
            .expect("inserted in setup");
        if let Some(i) = t.kelvin.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(StageError::Unstable {
                stage: "thermal-conduction".into(),
                step: state.clock.step,
                time_s: state.clock.time_s,
                location: format!("particle {i}"),
                what: format!("temperature {} K", t.kelvin[i]),
                advice: format!(
                    "the thermal step {dt:e} s exceeds the conduction bound m c / sum G: use \
                     TimeStepControl::Auto, a smaller fixed step, fewer sub-cycled steps, or \
                     Scheme::BackwardEuler"
                ),
            });
        }
        state.ledger.add(HELD, held_j);
        state.ledger.add(SUPPLIED, supplied_j);
        state.ledger.add(FROM_FLUID, from_fluid_j);
        Ok(())
    }
}

impl Conduction {
    /// Given fluxes and the heat other stages left (the source `Q_v` of Eq. 2.28) into `net`,
    /// their heat over `dt` booked per boundary; returns the heat the given fluxes supplied, J.
    fn add_fluxes(&mut self, net: &mut [f64], dt: f64) -> f64 {
        if self.has_sources {
            for (n, &j) in net.iter_mut().zip(&self.source_j) {
                *n += j / dt;
            }
        }
        let mut supplied_j = 0.0;
        for (b, bc) in self.params.boundaries.iter().enumerate() {
            if let BoundaryKind::PowerWPerM(q) = bc.kind {
                let set = &self.sets[b];
                let each = q / set.len() as f64;
                for &i in set {
                    net[i as usize] += each;
                }
                let heat = each * dt * set.len() as f64;
                self.boundary_heat_j[b] += heat;
                supplied_j += heat;
            }
        }
        supplied_j
    }

    /// Forward Euler over `dt` (Eqs. 2.29-2.31), the held particles reset afterwards; returns
    /// the heat held and supplied, J.
    fn forward_euler(&mut self, state: &mut State, dt: f64) -> (f64, f64) {
        let p = &state.particles;
        let t = state
            .resources
            .get_mut::<ThermalState>()
            .expect("inserted in setup");
        let eta = self.eta_k_per_w_m;
        let mut net = std::mem::take(&mut self.net_w);
        net.fill(0.0);
        // pipe powers (Eq. 2.29), out of i into j; each pipe's one value is taken from one end
        // and given to the other, so the exchange is antisymmetric to the bit
        let pipes = &self.pipes;
        for k in 0..pipes.len() {
            let (i, j) = (pipes.i[k] as usize, pipes.j[k] as usize);
            let q = (t.kelvin[i] - t.kelvin[j]) / (eta * pipes.length_m[k]);
            net[i] -= q;
            net[j] += q;
        }
        let supplied_j = self.add_fluxes(&mut net, dt);
        // forward Euler (Eq. 2.31)
        for i in 0..net.len() {
            t.kelvin[i] += dt * net[i] / (p.mass[i] * t.specific_heat_j_kg_k[i]);
        }
        self.net_w = net;
        // held temperatures: the heat the reset takes is booked
        let mut held_j = 0.0;
        for (b, bc) in self.params.boundaries.iter().enumerate() {
            if let BoundaryKind::HeldKelvin(kelvin) = bc.kind {
                let mut heat = 0.0;
                for &i in &self.sets[b] {
                    let i = i as usize;
                    heat += p.mass[i] * t.specific_heat_j_kg_k[i] * (kelvin - t.kelvin[i]);
                    t.kelvin[i] = kelvin;
                }
                self.boundary_heat_j[b] += heat;
                held_j += heat;
            }
        }
        (held_j, supplied_j)
    }

    /// Backward Euler over `dt` ([`Scheme::BackwardEuler`], the system of the module doc): held
    /// particles are Dirichlet rows (their couplings moved to the free neighbours' right-hand
    /// sides), solved by the shared sparse Cholesky ([`DirectSolver`]); the solution's pipe
    /// powers then update the reservoirs in flux form. Each held boundary books the change of
    /// its particles' heat less what flowed into them (pipes and given flux), as the explicit
    /// update does, so that `sum m c (T - T_0) = HELD + SUPPLIED` to round-off.
    fn backward_euler(&mut self, state: &mut State, dt: f64) -> Result<(f64, f64), StageError> {
        let n = state.particles.len();
        let mut net = std::mem::take(&mut self.net_w);
        net.fill(0.0);
        let supplied_j = self.add_fluxes(&mut net, dt);
        let p = &state.particles;
        let t = state
            .resources
            .get_mut::<ThermalState>()
            .expect("inserted in setup");
        let eta = self.eta_k_per_w_m;
        let sys = &mut self.system;
        sys.reset(n);
        for i in 0..n {
            let c = p.mass[i] * t.specific_heat_j_kg_k[i] / dt;
            sys.diag[i] = c;
            sys.rhs[i] = match self.held_by[i] {
                u32::MAX => c * t.kelvin[i] + net[i],
                b => c * held_kelvin(&self.params.boundaries, b),
            };
        }
        let pipes = &self.pipes;
        for k in 0..pipes.len() {
            let (i, j) = (pipes.i[k] as usize, pipes.j[k] as usize);
            let g = pipe_conductance_w_k(eta, pipes.length_m[k]);
            match (self.held_by[i], self.held_by[j]) {
                (u32::MAX, u32::MAX) => {
                    sys.diag[i] += g;
                    sys.diag[j] += g;
                    sys.couplings.push((i as u32, j as u32, g));
                }
                (u32::MAX, bj) => {
                    sys.diag[i] += g;
                    sys.rhs[i] += g * held_kelvin(&self.params.boundaries, bj);
                }
                (bi, u32::MAX) => {
                    sys.diag[j] += g;
                    sys.rhs[j] += g * held_kelvin(&self.params.boundaries, bi);
                }
                _ => {}
            }
        }
        let mut x = std::mem::take(&mut self.solution);
        let solved = self.cholesky.solve(&self.system, &mut x);
        if let Err(e) = solved {
            self.solution = x;
            self.net_w = net;
            return Err(StageError::Unstable {
                stage: "thermal-conduction".into(),
                step: state.clock.step,
                time_s: state.clock.time_s,
                location: "backward-Euler system".into(),
                what: match e {
                    DirectError::NotPositiveDefinite => "not positive definite".into(),
                    DirectError::Symbolic(m) => format!("symbolic analysis failed: {m}"),
                },
                advice: "check the masses, specific heats and the step (all > 0)".into(),
            });
        }
        // the update in flux form: the pipe powers at the new temperatures (held ones at their
        // temperature) are taken from one end and given to the other, and each free reservoir
        // gains dt times its net power, so the heat is conserved to the round-off of the sums,
        // as in the explicit update, not only to the solve's residual (the two updates differ
        // by that residual times dt / (m c); without this step a proptest case lost 1.2e-12 of
        // its heat)
        for i in 0..n {
            if self.held_by[i] != u32::MAX {
                x[i] = held_kelvin(&self.params.boundaries, self.held_by[i]);
            }
        }
        for k in 0..pipes.len() {
            let (i, j) = (pipes.i[k] as usize, pipes.j[k] as usize);
            let q = (x[i] - x[j]) / (eta * pipes.length_m[k]);
            net[i] -= q;
            net[j] += q;
        }
        // held particles: the change of their heat less what flowed in (pipes and flux)
        let mut held_j = 0.0;
        for i in 0..n {
            let c = p.mass[i] * t.specific_heat_j_kg_k[i];
            match self.held_by[i] {
                u32::MAX => t.kelvin[i] += dt * net[i] / c,
                b => {
                    let heat = c * (x[i] - t.kelvin[i]) - dt * net[i];
                    self.boundary_heat_j[b as usize] += heat;
                    held_j += heat;
                    t.kelvin[i] = x[i];
                }
            }
        }
        self.solution = x;
        self.net_w = net;
        Ok((held_j, supplied_j))
    }
}

/// The temperature held boundary `b` holds, K.
fn held_kelvin(boundaries: &[ThermalBoundary], b: u32) -> f64 {
    match boundaries[b as usize].kind {
        BoundaryKind::HeldKelvin(k) => k,
        BoundaryKind::PowerWPerM(_) => unreachable!("held_by names held boundaries"),
    }
}

/// Area of the disks' bounding box, m^2.
fn bounding_box_area_m2(state: &State) -> f64 {
    let p = &state.particles;
    let (mut lo, mut hi) = (
        hfdem_core::DVec2::splat(f64::INFINITY),
        hfdem_core::DVec2::splat(f64::NEG_INFINITY),
    );
    for i in 0..p.len() {
        let r = hfdem_core::DVec2::splat(p.radius[i]);
        lo = lo.min(p.position[i] - r);
        hi = hi.max(p.position[i] + r);
    }
    let d = hi - lo;
    d.x * d.y
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::boundary::ParticleSet;
    use hfdem_core::{Pipeline, StageList, TimeStepControl};

    /// A hexagonal (triangular) lattice of `nx` by `ny` disks of radius `r`, touching
    /// neighbours bonded; rows along x, every other one shifted by `r` (the integration tests'
    /// lattice, `tests/common`).
    pub(crate) fn hex_block(nx: usize, ny: usize, r: f64) -> State {
        crate::test_common::hex_lattice(nx, ny, r, 1e7, |_, _| false)
    }

    fn row(nx: usize, r: usize) -> ParticleSet {
        ParticleSet::List(((r * nx) as u32..((r + 1) * nx) as u32).collect())
    }

    #[test]
    fn eta_from_k_on_the_hexagonal_lattice_has_its_closed_form() {
        // Infinite hexagonal lattice, spacing L: per node 3 pipes and the cell area
        // sqrt(3)/2 L^2, so Eq. 2.39 gives eta = 3 L / (2 (sqrt(3)/2) L^2 k) = sqrt(3) / (k L).
        // Independently: a gradient g normal to the rows (spacing h = sqrt(3)/2 L) drives
        // 2 pipes per length L between two rows, each G g h, so q = (2 / L) G g h = sqrt(3) G g
        // and k_eff = sqrt(3) G = sqrt(3) / (eta L): the same k.
        let (k, l) = (3.0, 2e-3);
        let eta = uniform_eta_k_per_w_m(k, 3f64.sqrt() / 2.0 * l * l, 3.0 * l);
        assert!((eta * k * l / 3f64.sqrt() - 1.0).abs() < 1e-14, "{eta}");
    }

    #[test]
    fn a_hexagonal_block_conducts_the_closed_form_flux() {
        // Held bottom and top rows; the linear field is the exact steady state even at the
        // free sides (every node's up and down neighbours are symmetric), and the power
        // between two rows is (2 nx - 1) G dT_row, i.e. k_eff = sqrt(3) / (eta L) over the
        // width (nx - 1/2) L.
        let (nx, ny, r, k) = (6, 7, 1e-3, 3.0);
        let l = 2.0 * r;
        let eta = 3f64.sqrt() / (k * l);
        let mut state = hex_block(nx, ny, r);
        let params = ConductionParams {
            resistance: PipeResistance::Uniform { eta_k_per_w_m: eta },
            initial_kelvin: 350.0,
            boundaries: vec![
                ThermalBoundary::held(row(nx, 0), 300.0),
                ThermalBoundary::held(row(nx, ny - 1), 400.0),
            ],
            ..Default::default()
        };
        let mut stages = StageList::new();
        let key = stages.add(Conduction::new(params));
        let control = TimeStepControl::Auto {
            safety_factor: 0.9,
            every_steps: 1000,
        };
        let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
        assert!(state.clock.dt_bound.contains("thermal-conduction"));
        pipe.run_steps(&mut state, 6000).unwrap();
        let before = pipe.get(key).boundary_heat_j()[1];
        let t0 = state.clock.time_s;
        pipe.run_steps(&mut state, 100).unwrap();
        let power = (pipe.get(key).boundary_heat_j()[1] - before) / (state.clock.time_s - t0);
        let h = 3f64.sqrt() / 2.0 * l;
        let g = 100.0 / ((ny - 1) as f64 * h);
        let k_eff = power / ((nx as f64 - 0.5) * l * g);
        assert!((k_eff / k - 1.0).abs() < 1e-9, "k_eff = {k_eff} W/(m K)");
        // and the interior is linear in y
        let t = &state.resources.get::<ThermalState>().unwrap().kelvin;
        for rr in 0..ny {
            let exact = 300.0 + 100.0 * rr as f64 / (ny - 1) as f64;
            for c in 0..nx {
                assert!((t[rr * nx + c] - exact).abs() < 1e-8, "row {rr}");
            }
        }
    }

    #[test]
    fn the_step_bound_is_reported_and_is_m_c_over_sum_g() {
        let (nx, ny, r) = (5, 5, 1e-3);
        let mut state = hex_block(nx, ny, r);
        let eta = 100.0;
        let c = 1050.0;
        let mut stages = StageList::new();
        stages.add(Conduction::new(ConductionParams {
            resistance: PipeResistance::Uniform { eta_k_per_w_m: eta },
            specific_heat_j_kg_k: c,
            ..Default::default()
        }));
        let control = TimeStepControl::Auto {
            safety_factor: 1.0,
            every_steps: 10,
        };
        let pipe = Pipeline::build(stages, control, &mut state).unwrap();
        // an interior node has 6 pipes of length 2r
        let m = state.particles.mass[0];
        let expected = m * c / (6.0 / (eta * 2.0 * r));
        assert!((state.clock.dt_s / expected - 1.0).abs() < 1e-12);
        assert!(
            state
                .clock
                .dt_bound
                .starts_with("thermal-conduction: m c / sum G at particle"),
            "{}",
            state.clock.dt_bound
        );
        assert_eq!(pipe.min_bound(&state).unwrap().dt_s, state.clock.dt_s);
        // a fixed step above it is refused when the pipeline is built
        let mut stages = StageList::new();
        stages.add(Conduction::new(ConductionParams {
            resistance: PipeResistance::Uniform { eta_k_per_w_m: eta },
            ..Default::default()
        }));
        let e = Pipeline::build(stages, TimeStepControl::Fixed(2.0 * expected), &mut state);
        assert!(e.is_err());
    }

    #[test]
    fn a_given_flux_heats_an_insulated_block_at_its_rate() {
        let (nx, ny, r) = (4, 4, 1e-3);
        let mut state = hex_block(nx, ny, r);
        let mut stages = StageList::new();
        let key = stages.add(Conduction::new(ConductionParams {
            boundaries: vec![ThermalBoundary::flux(row(nx, 0), 2.5)],
            ..Default::default()
        }));
        let control = TimeStepControl::Auto {
            safety_factor: 0.5,
            every_steps: 100,
        };
        let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
        pipe.run_steps(&mut state, 500).unwrap();
        let t = state.resources.get::<ThermalState>().unwrap();
        let gained = t.heat_content_j(&state.particles)
            - ThermalState::uniform(nx * ny, 293.15, 1050.0).heat_content_j(&state.particles);
        let supplied = 2.5 * state.clock.time_s;
        assert!(
            (gained / supplied - 1.0).abs() < 1e-9,
            "{gained} vs {supplied}"
        );
        assert!((state.ledger.value(crate::SUPPLIED) / supplied - 1.0).abs() < 1e-12);
        assert!((pipe.get(key).boundary_heat_j()[0] / supplied - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_parameters_are_refused_with_their_range() {
        let cases = [
            (
                PipeResistance::FromConductivity {
                    conductivity_w_m_k: -1.0,
                    area: SpecimenArea::BoundingBox,
                },
                293.0,
                "conductivity_w_m_k = -1, valid range > 0 W/(m K)",
            ),
            (
                PipeResistance::Uniform { eta_k_per_w_m: 1.0 },
                -5.0,
                "initial_kelvin = -5, valid range > 0 K",
            ),
        ];
        for (resistance, kelvin, message) in cases {
            let mut state = hex_block(3, 3, 1e-3);
            let mut stages = StageList::new();
            stages.add(Conduction::new(ConductionParams {
                resistance,
                initial_kelvin: kelvin,
                ..Default::default()
            }));
            let e = Pipeline::build(stages, TimeStepControl::Fixed(1e-6), &mut state)
                .unwrap_err()
                .to_string();
            assert!(e.contains(message), "{e}");
        }
    }

    #[test]
    fn zero_steps_per_update_is_refused() {
        let mut state = hex_block(3, 3, 1e-3);
        let mut stages = StageList::new();
        stages.add(Conduction::new(ConductionParams {
            every_steps: 0,
            ..Default::default()
        }));
        let e = Pipeline::build(stages, TimeStepControl::Fixed(1e-6), &mut state)
            .unwrap_err()
            .to_string();
        assert!(e.contains("every_steps = 0, valid range >= 1"), "{e}");
    }
}
