//! The heat the pore fluid carries ([`crate::FluidHeat`]), when the stage has it: each domain's
//! heat `H_d` moves upwind with the fluid (`q H_up / S_up` along a channel, the store's heat
//! density of the domain it leaves), enters with the borehole's fluid at the injection
//! temperature and through drained edges at their inflow temperature, leaves through drained
//! edges at the temperature of the domain it leaves, and is shared by volume in merges and
//! splits like the fluid (`topology.rs`). Nothing here runs when `params.heat` is `None`, so
//! the fluid's own bits do not depend on it.
//!
//! Upwind advection at the start-of-(sub-)step densities is bounded (each domain's new heat
//! density is a convex combination of its own and its upstream neighbours') while no domain
//! sends out more than its store in one (sub-)step; the largest such fraction is reported as
//! `max_courant`, and a step beyond 1 stops the run.

use super::*;
use crate::readout::{FluidHeatInput, FluidHeatView};

impl PoreNetwork {
    /// The heat of every domain at the start: the stores at the initial temperature, the
    /// borehole's at the injection temperature.
    pub(super) fn heat_init(&mut self) {
        let Some(h) = self.params.heat else {
            return;
        };
        self.heat = self
            .stored
            .iter()
            .map(|s| s * h.heat_capacity_j_m3_k * h.initial_kelvin)
            .collect();
        if self.borehole != NONE {
            let b = self.borehole as usize;
            self.heat[b] = self.stored[b] * h.heat_capacity_j_m3_k * h.injection_kelvin;
        }
        self.heat_ledger = crate::FluidHeatLedger {
            initial_j: compensated_sum(&self.heat),
            ..Default::default()
        };
    }

    /// Adds the heat another stage left for the domains after hydro step `self.readout.step`
    /// (numbered as that step's topology), once.
    pub(super) fn apply_heat_input(&mut self, state: &State) {
        if self.params.heat.is_none() || self.heat_input_applied == Some(self.readout.step) {
            return;
        }
        if let Some(input) = state.resources.get::<FluidHeatInput>() {
            if input.step == self.readout.step && input.joules.len() == self.heat.len() {
                for (h, &j) in self.heat.iter_mut().zip(&input.joules) {
                    *h += j;
                }
                self.heat_ledger.added_j += compensated_sum(&input.joules);
                self.heat_input_applied = Some(self.readout.step);
            }
        }
    }

    /// Clears the per-step channel sums (the start of a step's fluid update).
    pub(super) fn heat_step_start(&mut self) {
        if self.params.heat.is_none() {
            return;
        }
        let m = self.chan_a.len();
        self.chan_moved.clear();
        self.chan_moved.resize(m, 0.0);
        self.chan_heat.clear();
        self.chan_heat.resize(m, 0.0);
        self.heat_courant = 0.0;
    }

    /// Moves the heat with the fluxes of one (sub-)step of `dt` at the pressures `p_flux` and
    /// the borehole source `q_in`, from the stores before the step (call before the stores
    /// change). Sequential, in domain order and, within a domain, in edge order.
    pub(super) fn advect_heat(&mut self, dt: f64, q_in: f64) {
        let Some(hp) = self.params.heat else {
            return;
        };
        let rc = hp.heat_capacity_j_m3_k;
        if !hp.advect {
            // the channels' flows only
            let bounds = &self.params.boundaries;
            for e in 0..self.chan_a.len() {
                let (a, b) = (self.chan_a[e] as usize, self.chan_b[e]);
                let c = self.conductance[e];
                self.chan_moved[e] += if b != NONE {
                    c * (self.p_flux[a] - self.p_flux[b as usize]) * dt
                } else if let Boundary::Drained { pressure_pa } = bounds.side(self.chan_side[e]) {
                    c * (self.p_flux[a] - pressure_pa) * dt
                } else {
                    0.0
                };
            }
            return;
        }
        let nd = self.stored.len();
        self.heat_density.clear();
        self.heat_density
            .extend(
                self.stored
                    .iter()
                    .zip(&self.heat)
                    .map(|(&s, &h)| if s > 0.0 { h / s } else { 0.0 }),
            );
        let inflow_density = rc * hp.drained_inflow_kelvin;
        let bounds = &self.params.boundaries;
        // per channel: the volume and heat it moves from a to b in this (sub-)step
        let m = self.chan_a.len();
        self.heat_q.clear();
        self.heat_h.clear();
        for e in 0..m {
            let (a, b) = (self.chan_a[e] as usize, self.chan_b[e]);
            let c = self.conductance[e];
            let (q, density) = if b != NONE {
                let q = c * (self.p_flux[a] - self.p_flux[b as usize]) * dt;
                let up = if q > 0.0 { a } else { b as usize };
                (q, self.heat_density[up])
            } else if let Boundary::Drained { pressure_pa } = bounds.side(self.chan_side[e]) {
                let q = c * (self.p_flux[a] - pressure_pa) * dt;
                (
                    q,
                    if q > 0.0 {
                        self.heat_density[a]
                    } else {
                        inflow_density
                    },
                )
            } else {
                (0.0, 0.0)
            };
            self.heat_q.push(q);
            self.heat_h.push(q * density);
            self.chan_moved[e] += q;
            self.chan_heat[e] += q * density;
        }
        // per domain: gather its channels in edge order
        let dc = &self.dom_chan;
        let mut courant = self.heat_courant;
        for d in 0..nd {
            let (mut h, mut out) = (self.heat[d], 0.0);
            for &en in &dc.entry[dc.start[d] as usize..dc.start[d + 1] as usize] {
                let e = (en >> 1) as usize;
                let (q, moved) = (self.heat_q[e], self.heat_h[e]);
                if en & 1 == 0 {
                    h -= moved;
                    out += q.max(0.0);
                } else {
                    h += moved;
                    out += (-q).max(0.0);
                }
            }
            self.heat[d] = h;
            if self.stored[d] > 0.0 {
                courant = courant.max(out / self.stored[d]);
            } else if out > 0.0 {
                courant = f64::INFINITY;
            }
        }
        self.heat_courant = courant;
        // the drained edges' heat, in edge order
        for &e in &self.exterior_chan {
            let e = e as usize;
            if let Boundary::Drained { .. } = bounds.side(self.chan_side[e]) {
                let moved = self.heat_h[e];
                // compensated: a run adds many small amounts to a large total
                if moved > 0.0 {
                    kahan_add(
                        &mut self.heat_ledger.outflow_j,
                        &mut self.heat_comp[0],
                        moved,
                    );
                } else {
                    kahan_add(
                        &mut self.heat_ledger.inflow_j,
                        &mut self.heat_comp[1],
                        -moved,
                    );
                }
            }
        }
        if q_in != 0.0 {
            let dh = q_in * dt * rc * hp.injection_kelvin;
            if self.borehole != NONE {
                self.heat[self.borehole as usize] += dh;
            } else {
                self.heat_ledger.released_j += dh;
            }
            kahan_add(&mut self.heat_ledger.injected_j, &mut self.heat_comp[2], dh);
        }
    }

    /// A prescribed borehole pressure changed the borehole's store by `dv`: fluid at the
    /// injection temperature went in (or, for `dv < 0`, fluid at the domain's temperature left).
    pub(super) fn heat_dirichlet(&mut self, d: usize, dv: f64, stored_before: f64) {
        let Some(hp) = self.params.heat else {
            return;
        };
        let dh = if dv >= 0.0 {
            dv * hp.heat_capacity_j_m3_k * hp.injection_kelvin
        } else if stored_before > 0.0 {
            dv * self.heat[d] / stored_before
        } else {
            0.0
        };
        self.heat[d] += dh;
        self.heat_ledger.injected_j += dh;
    }

    /// Writes the heat view of this step into `fluid`.
    pub(super) fn publish_heat(&self, fluid: &mut PoreFluid) {
        let Some(hp) = self.params.heat else {
            fluid.heat = None;
            return;
        };
        let v = fluid.heat.get_or_insert_with(FluidHeatView::default);
        v.heat_capacity_j_m3_k = hp.heat_capacity_j_m3_k;
        v.domain_heat_j.clone_from(&self.heat);
        v.domain_stored_m3.clone_from(&self.stored);
        v.wall_i.clone_from(&self.edges.i);
        v.wall_j.clone_from(&self.edges.j);
        v.domain_a.clone_from(&self.chan_a);
        v.domain_b.clone_from(&self.chan_b);
        v.aperture_m.clear();
        v.aperture_m.extend(
            self.conductance
                .iter()
                .zip(&self.edges.cond_coef)
                .map(|(&c, &k)| if k > 0.0 { (c / k).cbrt() } else { 0.0 }),
        );
        v.length_m.clone_from(&self.edges.radius_sum);
        v.moved_m3.clone_from(&self.chan_moved);
        v.moved_heat_j.clone_from(&self.chan_heat);
        v.max_courant = self.heat_courant;
        v.ledger = self.heat_ledger;
    }
}
