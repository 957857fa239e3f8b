//! What the pore network publishes: the [`PoreFluid`] resource of the state (its readout, mass
//! ledger and per-domain pressures and volumes after each step) and the [`DomainView`] snapshot.

use hfdem_core::{DVec2, Resource};

/// Which update advanced the fluid in the last step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpdateUsed {
    /// Not run yet.
    #[default]
    None,
    /// Explicit everywhere (with `substeps` sub-steps).
    Explicit,
    /// Backward Euler everywhere.
    Implicit,
    /// Explicit in some domains, backward Euler in the stiff ones.
    Mixed,
}

impl UpdateUsed {
    /// Name for reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Explicit => "explicit",
            Self::Implicit => "implicit",
            Self::Mixed => "mixed",
        }
    }
}

/// One domain in a snapshot of the network.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainView {
    /// The polygon of particle centres around it.
    pub polygon: Vec<DVec2>,
    /// Pressure, Pa.
    pub pressure_pa: f64,
    /// Apparent volume, m^3.
    pub volume_m3: f64,
    /// Fluid volume at zero pressure (mass / reference density), m^3.
    pub stored_m3: f64,
    /// Fraction of its fluid that came in through the borehole (the injected fluid's front is
    /// where this falls off), 0..=1.
    pub injected_fraction: f64,
    /// Whether this is the borehole.
    pub borehole: bool,
}

/// What the stage reports after each step (the `readout` of [`PoreFluid`]).
#[derive(Debug, Clone, Default)]
pub struct HydroReadout {
    /// Time of the last update, s.
    pub time_s: f64,
    /// Step of the last update.
    pub step: u64,
    /// Borehole pressure, Pa (None without a borehole or once it opened to the exterior).
    pub borehole_pressure_pa: Option<f64>,
    /// Fluid injected through the borehole so far, m^3 (t = 1 m).
    pub injected_m3: f64,
    /// Fluid out through drained edges so far, m^3.
    pub outflow_m3: f64,
    /// Fluid in through drained edges so far, m^3.
    pub inflow_m3: f64,
    /// Fluid of domains that merged with the exterior (a crack reaching a sealed edge), m^3.
    pub released_m3: f64,
    /// The borehole fluid among [`Self::released_m3`] (the injected-fluid tracer: the
    /// borehole's initial fill and everything injected), m^3. The rest is the pore fluid the
    /// rock held from the start.
    pub released_injected_m3: f64,
    /// Particles enclosed in a domain without being part of its walls (floaters and small
    /// islands), whose disks are taken out of that domain's volume, at the last topology change.
    pub enclosed_particles: usize,
    /// Fluid stored in the domains at the start, m^3.
    pub initial_stored_m3: f64,
    /// Fluid stored now, m^3.
    pub stored_m3: f64,
    /// Domains now.
    pub domains: usize,
    /// Domains advanced by backward Euler in the last step.
    pub implicit_domains: usize,
    /// Sub-steps of the explicit update in the last step.
    pub substeps: u32,
    /// The update used in the last step.
    pub update: UpdateUsed,
    /// Steps in which each update was used: explicit, implicit, mixed.
    pub steps_by_update: [u64; 3],
    /// Smallest explicit stable step of a domain in the last step, s.
    pub min_explicit_dt_s: f64,
    /// Conjugate-gradient iterations of the last step (all active-set passes).
    pub solver_iterations: u32,
    /// Implicit solves so far done by the sparse Cholesky (conjugate gradients over their
    /// iteration budget, or within the hold after such a fallback).
    pub direct_solves: u64,
    /// Symbolic analyses (ordering and symbolic factorisation) of those direct solves: one per
    /// change of the system's pattern.
    pub direct_analyses: u64,
    /// Of those analyses, the ones that computed a fresh approximate-minimum-degree ordering
    /// (the others carried the last elimination order over by domain).
    pub direct_orderings: u64,
    /// Topology rebuilds so far.
    pub rebuilds: u64,
    /// Largest domain pressure, Pa.
    pub max_pressure_pa: f64,
}

impl HydroReadout {
    /// The fluid the ledger cannot account for,
    /// `initial + injected + inflow - outflow - released - stored`, m^3 (0 for exact
    /// conservation).
    pub fn mass_balance_residual_m3(&self) -> f64 {
        self.initial_stored_m3 + self.injected_m3 + self.inflow_m3
            - self.outflow_m3
            - self.released_m3
            - self.stored_m3
    }

    /// Relative mass-balance error: [`Self::mass_balance_residual_m3`] over all the fluid the
    /// run handled, `initial + injected + inflow`. In an injection the initial store dwarfs the
    /// injected volume (about 1e3 times in the `hydrofrac` case), so judge
    /// [`Self::mass_balance_error_over_injected`] there.
    pub fn mass_balance_error(&self) -> f64 {
        let scale = (self.initial_stored_m3 + self.injected_m3.abs() + self.inflow_m3).max(1e-300);
        self.mass_balance_residual_m3() / scale
    }

    /// Mass-balance error over the injected volume alone (NaN before anything was injected):
    /// the error that matters for the fluid an injection puts in.
    pub fn mass_balance_error_over_injected(&self) -> f64 {
        if self.injected_m3 == 0.0 {
            return f64::NAN;
        }
        self.mass_balance_residual_m3() / self.injected_m3.abs()
    }
}

/// The pore fluid as the [`PoreNetwork`](crate::PoreNetwork) left it after its last step: a
/// resource of the state (`state.resources.get::<PoreFluid>()`), written by the stage
/// (`Access::Write(Field::Data(DataId::of::<PoreFluid>()))`) and read by drivers, reports and
/// other physics (a heat model of the fracture fluid, say). Domain `d` is the `d`-th face of the
/// stage's current topology; the numbering changes when the topology is rebuilt.
#[derive(Debug, Clone, Default)]
pub struct PoreFluid {
    /// Borehole pressure, mass ledger, update and solver statistics.
    pub readout: HydroReadout,
    /// Pressure of each domain, Pa.
    pub domain_pressure_pa: Vec<f64>,
    /// Apparent volume of each domain, m^3 (t = 1 m).
    pub domain_volume_m3: Vec<f64>,
    /// The fluid's heat, when the stage carries it ([`crate::HydroParams::heat`]).
    pub heat: Option<FluidHeatView>,
}

/// The heat of the pore fluid after a step, and what each channel carried during it: what the
/// convective exchange of `hfdem-thermal` reads. Per-channel arrays are indexed by the channel
/// (edge) number of the stage's current topology, per-domain ones by the domain number.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FluidHeatView {
    /// Volumetric heat capacity `rho_f c_p` of the fluid, J/(m^3 K).
    pub heat_capacity_j_m3_k: f64,
    /// Heat of each domain's fluid, J (per metre of depth).
    pub domain_heat_j: Vec<f64>,
    /// Fluid store of each domain (volume at zero pressure), m^3; its temperature is
    /// `domain_heat_j / (heat_capacity_j_m3_k domain_stored_m3)`.
    pub domain_stored_m3: Vec<f64>,
    /// The two wall particles `(i, j)` of each channel.
    pub wall_i: Vec<u32>,
    /// See [`Self::wall_i`].
    pub wall_j: Vec<u32>,
    /// The domains on either side of each channel, `a` and `b` (`u32::MAX` for `b`: the
    /// exterior, a specimen edge).
    pub domain_a: Vec<u32>,
    /// See [`Self::domain_a`].
    pub domain_b: Vec<u32>,
    /// Aperture of each channel in this step, m.
    pub aperture_m: Vec<f64>,
    /// Length of each channel, `R_i + R_j`, m.
    pub length_m: Vec<f64>,
    /// Fluid volume (store) the channel moved from `a` to `b` in the step (negative: from `b`
    /// to `a`), m^3, summed over the step's sub-steps.
    pub moved_m3: Vec<f64>,
    /// Heat the fluid carried with that volume (upwind: at the temperature of the domain it
    /// left, or of the drained edge's inflow), J.
    pub moved_heat_j: Vec<f64>,
    /// The largest fraction of its store a domain sent out in one (sub-)step of this step:
    /// upwind advection is bounded (no new extremum) while it stays at most 1.
    pub max_courant: f64,
    /// Heat ledger of the fluid, J: at the start, injected at the borehole, carried out and in
    /// through drained edges, released (with fluid that left the network), added by other
    /// stages ([`crate::FluidHeatInput`]).
    pub ledger: FluidHeatLedger,
}

/// The fluid's heat ledger, J per metre of depth: at every step the domains hold
/// `initial + injected - outflow + inflow - released + added` to rounding.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FluidHeatLedger {
    /// Heat of the fluid at the start.
    pub initial_j: f64,
    /// Heat the borehole put in with its fluid.
    pub injected_j: f64,
    /// Heat that left through drained edges.
    pub outflow_j: f64,
    /// Heat that came in through drained edges.
    pub inflow_j: f64,
    /// Heat of fluid that left the network otherwise (a domain opened to a sealed edge).
    pub released_j: f64,
    /// Heat other stages added to the domains.
    pub added_j: f64,
}

impl FluidHeatLedger {
    /// What the domains should hold, J.
    pub fn expected_j(&self) -> f64 {
        self.initial_j + self.injected_j - self.outflow_j + self.inflow_j - self.released_j
            + self.added_j
    }
}

/// Heat for the pore fluid's domains from another stage (the convective exchange), J per
/// domain, numbered as the [`PoreFluid`] of hydro step `step` (its `readout.step`). The
/// pore-network stage adds it at the start of its next step, before any topology change, once.
/// The writer declares `Access::Write(Field::Data(DataId::of::<FluidHeatInput>()))`; the
/// pore-network stage, listed before it, reads the previous step's (`Access::ReadPrevious`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FluidHeatInput {
    /// The hydro step whose domain numbering `joules` uses.
    pub step: u64,
    /// Heat to add to each domain, J.
    pub joules: Vec<f64>,
}

impl Resource for FluidHeatInput {
    fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
        h.write_u64(self.step);
        hfdem_core::hash_f64s(h, &self.joules);
    }
}

impl Resource for PoreFluid {
    /// The domain pressures and volumes, and the ledger and step counters of the readout.
    fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
        use hfdem_core::hash_f64s;
        hash_f64s(h, &self.domain_pressure_pa);
        hash_f64s(h, &self.domain_volume_m3);
        let r = &self.readout;
        hash_f64s(
            h,
            &[
                r.time_s,
                r.borehole_pressure_pa.unwrap_or(f64::NAN),
                r.injected_m3,
                r.outflow_m3,
                r.inflow_m3,
                r.released_m3,
                r.initial_stored_m3,
                r.stored_m3,
                r.max_pressure_pa,
            ],
        );
        if let Some(heat) = &self.heat {
            hash_f64s(h, &heat.domain_heat_j);
            hash_f64s(h, &heat.moved_heat_j);
            let l = heat.ledger;
            hash_f64s(
                h,
                &[
                    l.initial_j,
                    l.injected_j,
                    l.outflow_j,
                    l.inflow_j,
                    l.released_j,
                    l.added_j,
                ],
            );
        }
        h.write_u64(r.step);
        h.write_u64(r.domains as u64);
        h.write_u64(r.rebuilds);
        for n in r.steps_by_update {
            h.write_u64(n);
        }
    }
}
