//! The `FractureHeat` stage: the convective-conductive heat exchange between the fluid flowing
//! through the pore network's channels and the rock (the study's novel model, thesis ch. 2.6,
//! Eqs. 2.42-2.56), on the [`convection`](crate::convection) law.
//!
//! Each step, for every channel that moved fluid (the pore-network stage's
//! [`FluidHeatView`], [`hfdem_hydro::HydroParams::heat`] on): the fluid enters at the
//! temperature it carried (two-way coupling: the heat it moved over the volume it moved, the
//! temperature of the domain it left, T2.55) or at the held fluid temperature (one-way
//! coupling, the study's Fig. 4.1), the channel's two walls are isothermal at their particles'
//! temperatures of the step's start (T2.56: "particles temperatures represent constant surface
//! thermal boundary conditions"), and [`exchange`] gives the outlet temperature and each wall's
//! power. The walls' heat goes to the particles through [`HeatSources`] (the conduction stage
//! adds it at its next update); in two-way coupling the fluid's gain goes to the domain the
//! fluid flows into through [`FluidHeatInput`] (the pore-network stage adds it at the start of
//! its next step), or leaves with the outflow when the channel opens onto a drained edge. So
//! rock plus fluid keep their heat to rounding, less what the boundaries and the outflow carry
//! (`tests/fracture_heat.rs`).
//!
//! Per run it reports the largest channel Reynolds number, the largest ratio of the thermal
//! entrance length `0.05 Re Pr D_h` (T2.42) to the channel length (the fully developed
//! assumption wants it small), and the channels whose `Re` left the laminar range
//! ([`LAMINAR_REYNOLDS_LIMIT`]).
//!
//! Stability: the exchange is explicit in the wall temperatures; each wall's power changes
//! with its own temperature by at most `h L`, so the stage reports the bound
//! `m c / sum_channels h L` per particle (the channels that moved fluid in the last step).
//!
//! Phase Force: list it after the pore-network stage (it reads this step's [`PoreFluid`]) and
//! before the conduction stage (which takes its [`HeatSources`]). Reads [`PoreFluid`] and
//! [`ThermalState`]; accumulates [`HeatSources`]; writes [`FluidHeatInput`].

use hfdem_core::{Access, DataId, DtBound, Field, Phase, Stage, StageError, State};
use hfdem_hydro::{FluidHeatInput, FluidHeatView, PoreFluid};

use crate::convection::{
    entrance_length_m, exchange, heat_transfer_coefficient_w_m2_k, reynolds_prandtl, ChannelFlow,
    FluidThermal, LAMINAR_REYNOLDS_LIMIT,
};
use crate::data::{HeatSources, ThermalState};

/// How the fluid and the rock are coupled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coupling {
    /// The fluid carries its own temperature (advected by the pore-network stage) and gains or
    /// loses what the walls give or take.
    TwoWay,
    /// The fluid in every channel is at `fluid_kelvin` and keeps it: the rock exchanges heat
    /// with it, the fluid's heat is not changed (the study's Fig. 4.1).
    OneWay {
        /// The fluid's temperature, K (> 0).
        fluid_kelvin: f64,
    },
    /// The fluid stores no heat: each step its temperatures are the steady solution of the
    /// advection at this step's flows and wall temperatures (domains mix their inflows, each
    /// channel's exchange warms or cools its fluid on the way), the pore network's own heat
    /// tracer unused. For thermal steps far longer than the fluid's transit time (the study's
    /// ch. 4.2 block runs to a steady state over ~1e6 s), where the two-way coupling's explicit
    /// advection would need steps below the transit time of a pore. No borehole yet.
    QuasiSteady {
        /// Temperature of the fluid entering through drained edges, K (> 0).
        inflow_kelvin: f64,
    },
}

/// Parameters of [`FractureHeat`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FractureHeatParams {
    /// Thermal conductivity of the fluid `k_f`, W/(m K) (> 0; water at 20 C: 0.6).
    pub fluid_conductivity_w_m_k: f64,
    /// Density of the fluid, kg/m^3 (> 0), for the Reynolds and Prandtl numbers (its `rho c_p`
    /// is the pore-network stage's `heat.heat_capacity_j_m3_k`).
    pub fluid_density_kg_m3: f64,
    /// Viscosity of the fluid, Pa s (> 0), for the Reynolds and Prandtl numbers (the
    /// pore-network stage's `fluid.viscosity_pa_s`).
    pub fluid_viscosity_pa_s: f64,
    /// The coupling.
    pub coupling: Coupling,
}

/// What the stage has measured so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FractureHeatReadout {
    /// Heat the fluid took from the rock, J (negative: it gave heat).
    pub to_fluid_j: f64,
    /// Of that, the heat gained in channels that open onto a drained edge (it left with the
    /// outflow instead of entering a domain), J.
    pub to_outflow_j: f64,
    /// The largest channel Reynolds number `rho u D_h / mu` seen.
    pub max_reynolds: f64,
    /// The largest thermal entrance length over channel length, `0.05 Re Pr D_h / L`, seen.
    pub max_entrance_ratio: f64,
    /// Channel-steps whose Reynolds number exceeded [`LAMINAR_REYNOLDS_LIMIT`].
    pub turbulent_channel_steps: u64,
    /// Steps run.
    pub steps: u64,
}

/// The convective-conductive exchange between the fracture fluid and the rock (module doc).
#[derive(Debug, Clone)]
pub struct FractureHeat {
    params: FractureHeatParams,
    readout: FractureHeatReadout,
    /// Heat for each domain this step, J (scratch, published as [`FluidHeatInput`]).
    domain_j: Vec<f64>,
    /// `sum h L` over the channels of each particle in the last step, W/K.
    wall_hl: Vec<f64>,
    /// Heat for each particle this step, J (scratch, added to [`HeatSources`]).
    wall_j: Vec<f64>,
    /// Kahan compensations of the readout's `to_fluid_j` and `to_outflow_j`.
    comp: [f64; 2],
    /// Heat the fluid gained in each channel in the last step, J (the pore network's channel
    /// numbering of that step).
    channel_gain_j: Vec<f64>,
    /// Quasi-steady coupling: each domain's fluid temperature of the last step, K (NaN where no
    /// fluid came in), and the scratch of the march.
    steady_kelvin: Vec<f64>,
    march: March,
}

/// Scratch of the quasi-steady march (kept between steps).
#[derive(Debug, Clone, Default)]
struct March {
    /// Domains by decreasing pressure.
    order: Vec<u32>,
    /// Per domain: the channels it feeds (compressed rows).
    start: Vec<u32>,
    out: Vec<u32>,
    /// Per domain: heat and volume flowing in this step, J and m^3.
    in_heat: Vec<f64>,
    in_volume: Vec<f64>,
    fill: Vec<u32>,
}

impl FractureHeat {
    /// The stage with these parameters (checked when the pipeline is built).
    pub fn new(params: FractureHeatParams) -> Self {
        Self {
            params,
            readout: FractureHeatReadout::default(),
            domain_j: Vec::new(),
            wall_hl: Vec::new(),
            wall_j: Vec::new(),
            comp: [0.0; 2],
            channel_gain_j: Vec::new(),
            steady_kelvin: Vec::new(),
            march: March::default(),
        }
    }

    /// Quasi-steady coupling: each domain's fluid temperature in the last step, K (NaN where no
    /// fluid came in), in the pore network's domain numbering of that step.
    pub fn steady_kelvin(&self) -> &[f64] {
        &self.steady_kelvin
    }

    /// The exchange of channel `e` with the fluid entering at `inlet` K: the walls' heat into
    /// `wall_j`, their `h L` into `wall_hl`, the gain into `channel_gain_j` and the readout;
    /// returns the fluid's gain, J.
    #[allow(clippy::too_many_arguments)]
    fn channel(
        &mut self,
        e: usize,
        v: &FluidHeatView,
        kelvin: &[f64],
        fluid: &FluidThermal,
        dt: f64,
        inlet: f64,
        r: &mut FractureHeatReadout,
    ) -> f64 {
        let ch = ChannelFlow {
            aperture_m: v.aperture_m[e],
            length_m: v.length_m[e],
            flow_m3_s: v.moved_m3[e] / dt,
        };
        if !(ch.aperture_m > 0.0) {
            return 0.0;
        }
        let p = &self.params;
        let (i, j) = (v.wall_i[e] as usize, v.wall_j[e] as usize);
        let x = exchange(fluid, &ch, inlet, kelvin[i], kelvin[j]);
        let (qi, qj) = (x.from_i_w * dt, x.from_j_w * dt);
        self.wall_j[i] -= qi;
        self.wall_j[j] -= qj;
        let gain = qi + qj;
        self.channel_gain_j[e] = gain;
        kahan_add(&mut r.to_fluid_j, &mut self.comp[0], gain);
        let hl = heat_transfer_coefficient_w_m2_k(fluid, ch.aperture_m) * ch.length_m;
        self.wall_hl[i] += hl;
        self.wall_hl[j] += hl;
        let (re, pr) = reynolds_prandtl(fluid, &ch, p.fluid_density_kg_m3, p.fluid_viscosity_pa_s);
        r.max_reynolds = r.max_reynolds.max(re);
        r.max_entrance_ratio = r
            .max_entrance_ratio
            .max(entrance_length_m(re, pr, ch.aperture_m) / ch.length_m);
        if re > LAMINAR_REYNOLDS_LIMIT {
            r.turbulent_channel_steps += 1;
        }
        gain
    }

    /// The quasi-steady fluid temperatures: the domains in decreasing pressure (every flow runs
    /// from a higher to a lower pressure, so a domain's inflows are known when it is reached);
    /// each mixes what flows in, and each channel it feeds warms or cools that fluid by the
    /// exchange on its way to the next domain (or out of a drained edge). Fluid entering from a
    /// drained edge comes in at `inflow_kelvin`. The fluid stores no heat.
    #[allow(clippy::too_many_arguments)]
    fn march(
        &mut self,
        v: &FluidHeatView,
        pressure: &[f64],
        kelvin: &[f64],
        fluid: &FluidThermal,
        dt: f64,
        inflow_kelvin: f64,
        r: &mut FractureHeatReadout,
    ) {
        let nd = v.domain_heat_j.len();
        let rc = v.heat_capacity_j_m3_k;
        let mut m = std::mem::take(&mut self.march);
        m.order.clear();
        m.order.extend(0..nd as u32);
        m.order.sort_by(|&a, &b| {
            pressure[b as usize]
                .total_cmp(&pressure[a as usize])
                .then(a.cmp(&b))
        });
        // the channels each domain feeds
        m.start.clear();
        m.start.resize(nd + 1, 0);
        let up_of = |e: usize| -> u32 {
            if v.moved_m3[e] > 0.0 {
                v.domain_a[e]
            } else if v.moved_m3[e] < 0.0 {
                v.domain_b[e]
            } else {
                u32::MAX
            }
        };
        for e in 0..v.moved_m3.len() {
            let u = up_of(e);
            if u != u32::MAX {
                m.start[u as usize + 1] += 1;
            }
        }
        for d in 0..nd {
            m.start[d + 1] += m.start[d];
        }
        m.out.clear();
        m.out.resize(m.start[nd] as usize, 0);
        m.fill.clear();
        m.fill.extend_from_slice(&m.start[..nd]);
        for e in 0..v.moved_m3.len() {
            let u = up_of(e);
            if u != u32::MAX {
                m.out[m.fill[u as usize] as usize] = e as u32;
                m.fill[u as usize] += 1;
            }
        }
        m.in_heat.clear();
        m.in_heat.resize(nd, 0.0);
        m.in_volume.clear();
        m.in_volume.resize(nd, 0.0);
        // what comes in from the drained edges
        for e in 0..v.moved_m3.len() {
            if v.domain_b[e] == u32::MAX && v.moved_m3[e] < 0.0 {
                let vol = -v.moved_m3[e];
                let gain = self.channel(e, v, kelvin, fluid, dt, inflow_kelvin, r);
                let d = v.domain_a[e] as usize;
                m.in_heat[d] += rc * vol * inflow_kelvin + gain;
                m.in_volume[d] += vol;
            }
        }
        self.steady_kelvin.clear();
        self.steady_kelvin.resize(nd, f64::NAN);
        for k in 0..nd {
            let d = m.order[k] as usize;
            if m.in_volume[d] <= 0.0 {
                continue;
            }
            let t = m.in_heat[d] / (rc * m.in_volume[d]);
            self.steady_kelvin[d] = t;
            for q in m.start[d] as usize..m.start[d + 1] as usize {
                let e = m.out[q] as usize;
                let vol = v.moved_m3[e].abs();
                let gain = self.channel(e, v, kelvin, fluid, dt, t, r);
                let down = if v.moved_m3[e] > 0.0 {
                    v.domain_b[e]
                } else {
                    v.domain_a[e]
                };
                if down == u32::MAX {
                    kahan_add(&mut r.to_outflow_j, &mut self.comp[1], gain);
                } else {
                    m.in_heat[down as usize] += rc * vol * t + gain;
                    m.in_volume[down as usize] += vol;
                }
            }
        }
        self.march = m;
    }

    /// Heat the fluid gained in each channel in the last step, J per metre of depth
    /// (negative: it heated the walls), in the pore network's channel numbering of that step
    /// (`FluidHeatView`'s).
    pub fn channel_gain_j(&self) -> &[f64] {
        &self.channel_gain_j
    }

    /// What the stage has measured so far.
    pub fn readout(&self) -> &FractureHeatReadout {
        &self.readout
    }

    fn setup_error(message: String) -> StageError {
        StageError::Setup {
            stage: "fracture-heat".into(),
            message,
        }
    }
}

impl Stage for FractureHeat {
    fn name(&self) -> &str {
        "fracture-heat"
    }

    fn phase(&self) -> Phase {
        Phase::Force
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Data(DataId::of::<PoreFluid>())),
            // the temperatures of the step's start: the conduction stage, listed after, updates
            // them
            Access::ReadPrevious(Field::Data(DataId::of::<ThermalState>())),
            Access::Accumulate(Field::Data(DataId::of::<HeatSources>())),
            Access::Write(Field::Data(DataId::of::<FluidHeatInput>())),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        let p = &self.params;
        for (name, v, unit) in [
            (
                "fluid_conductivity_w_m_k",
                p.fluid_conductivity_w_m_k,
                "W/(m K)",
            ),
            ("fluid_density_kg_m3", p.fluid_density_kg_m3, "kg/m^3"),
            ("fluid_viscosity_pa_s", p.fluid_viscosity_pa_s, "Pa s"),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Self::setup_error(format!(
                    "{name} = {v}, valid range > 0 {unit}"
                )));
            }
        }
        let held = match p.coupling {
            Coupling::OneWay { fluid_kelvin } => Some(("OneWay fluid_kelvin", fluid_kelvin)),
            Coupling::QuasiSteady { inflow_kelvin } => {
                Some(("QuasiSteady inflow_kelvin", inflow_kelvin))
            }
            Coupling::TwoWay => None,
        };
        if let Some((name, t)) = held {
            if !(t > 0.0 && t.is_finite()) {
                return Err(Self::setup_error(format!(
                    "coupling {name} = {t}, valid range > 0 K"
                )));
            }
        }
        let n = state.particles.len();
        if state.resources.get::<HeatSources>().is_none() {
            state.resources.insert_particle_data(HeatSources {
                joules: vec![0.0; n],
            });
        }
        self.wall_hl = vec![0.0; n];
        self.readout = FractureHeatReadout::default();
        self.comp = [0.0; 2];
        Ok(())
    }

    fn stable_dt(&self, state: &State) -> Option<DtBound> {
        let t = state.resources.get::<ThermalState>()?;
        let p = &state.particles;
        let mut best: Option<(f64, usize)> = None;
        for (i, &hl) in self.wall_hl.iter().enumerate() {
            if hl > 0.0 && i < p.len() {
                let dt = p.mass[i] * t.specific_heat_j_kg_k[i] / hl;
                if best.is_none_or(|(b, _)| dt < b) {
                    best = Some((dt, i));
                }
            }
        }
        best.map(|(dt_s, i)| DtBound {
            dt_s,
            reason: format!("fracture-heat: m c / sum h L at particle {i}"),
        })
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let dt = state.clock.dt_s;
        let Some(view) = state
            .resources
            .get::<PoreFluid>()
            .and_then(|f| f.heat.as_ref().map(|h| (f.readout.step, h)))
        else {
            return Err(Self::setup_error(
                "no fluid heat to exchange with: list the PoreNetwork stage before this one, \
                 with HydroParams::heat set"
                    .into(),
            ));
        };
        let (hydro_step, v): (u64, &FluidHeatView) = view;
        let fl = state.resources.get::<PoreFluid>().expect("checked above");
        let readout_has_borehole = fl.readout.borehole_pressure_pa.is_some();
        let Some(th) = state.resources.get::<ThermalState>() else {
            return Err(Self::setup_error(
                "no ThermalState: list the Conduction stage (or insert the temperatures)".into(),
            ));
        };
        let p = self.params;
        let fluid = FluidThermal {
            conductivity_w_m_k: p.fluid_conductivity_w_m_k,
            heat_capacity_j_m3_k: v.heat_capacity_j_m3_k,
        };
        let nd = v.domain_heat_j.len();
        self.domain_j.clear();
        self.domain_j.resize(nd, 0.0);
        let n = th.kelvin.len();
        self.wall_hl.clear();
        self.wall_hl.resize(n, 0.0);
        self.wall_j.clear();
        self.wall_j.resize(n, 0.0);
        let mut r = self.readout;
        self.channel_gain_j.clear();
        self.channel_gain_j.resize(v.moved_m3.len(), 0.0);
        if dt > 0.0 {
            match p.coupling {
                Coupling::TwoWay | Coupling::OneWay { .. } => {
                    for e in 0..v.moved_m3.len() {
                        let moved = v.moved_m3[e];
                        if moved == 0.0 {
                            continue;
                        }
                        let inlet = match p.coupling {
                            Coupling::OneWay { fluid_kelvin } => fluid_kelvin,
                            _ => v.moved_heat_j[e] / (v.heat_capacity_j_m3_k * moved),
                        };
                        let gain = self.channel(e, v, &th.kelvin, &fluid, dt, inlet, &mut r);
                        if let Coupling::TwoWay = p.coupling {
                            // into the domain the fluid flows into, or out with a drained
                            // edge's outflow
                            let down = if moved > 0.0 {
                                v.domain_b[e]
                            } else {
                                v.domain_a[e]
                            };
                            if down == u32::MAX {
                                kahan_add(&mut r.to_outflow_j, &mut self.comp[1], gain);
                            } else {
                                self.domain_j[down as usize] += gain;
                            }
                        }
                    }
                }
                Coupling::QuasiSteady { inflow_kelvin } => {
                    if readout_has_borehole {
                        return Err(Self::setup_error(
                            "the QuasiSteady coupling takes no borehole yet (its injection would \
                             need the step's injected volume): use TwoWay"
                                .into(),
                        ));
                    }
                    self.march(
                        v,
                        &fl.domain_pressure_pa,
                        &th.kelvin,
                        &fluid,
                        dt,
                        inflow_kelvin,
                        &mut r,
                    );
                }
            }
        }
        r.steps += 1;
        self.readout = r;
        // the explicit exchange is stable while dt <= m c / sum h L at every wall
        let p = &state.particles;
        for (i, &hl) in self.wall_hl.iter().enumerate() {
            let mc = p.mass[i] * th.specific_heat_j_kg_k[i];
            if hl > 0.0 && dt * hl > mc {
                return Err(StageError::Unstable {
                    stage: "fracture-heat".into(),
                    step: state.clock.step,
                    time_s: state.clock.time_s,
                    location: format!("particle {i}"),
                    what: format!(
                        "the step {dt:e} s exceeds m c / sum h L = {:e} s of its channels' fluid film",
                        mc / hl
                    ),
                    advice: "lower the time step (the stage reports this bound once the fluid \
                             flows; a fixed step must stay below it)"
                        .into(),
                });
            }
        }
        let sources = state
            .resources
            .get_mut::<HeatSources>()
            .expect("inserted in setup");
        if sources.joules.len() != n {
            sources.joules.resize(n, 0.0);
        }
        for (s, &q) in sources.joules.iter_mut().zip(&self.wall_j) {
            *s += q;
        }
        let input = state.resources.get_or_insert_with(FluidHeatInput::default);
        input.step = hydro_step;
        input.joules.clone_from(&self.domain_j);
        Ok(())
    }
}

/// `sum += x` with Kahan compensation `comp` (the readout's totals add many small amounts).
fn kahan_add(sum: &mut f64, comp: &mut f64, x: f64) {
    let y = x - *comp;
    let t = *sum + y;
    *comp = (t - *sum) - y;
    *sum = t;
}
