//! The pressure update of the pore network: explicit sub-steps, backward Euler (Jacobi-CG), or
//! mixed (explicit where stable, implicit in the stiff domains), with the mass ledger.

use super::*;

impl PoreNetwork {
    pub(super) fn explicit_sweep(&mut self, dt: f64, q_in: f64) {
        self.p_flux.copy_from_slice(&self.pressure);
        self.apply_fluxes(dt, q_in);
        self.pressures_from_stores();
    }

    /// `P = pressure_of(S, V)` in every domain, in parallel over fixed chunks of domains.
    pub(super) fn pressures_from_stores(&mut self) {
        let kf = self.params.fluid.bulk_modulus_pa;
        let par = self.parallel(self.chan_a.len());
        let (stored, volume) = (&self.stored[..], &self.volume[..]);
        for_chunks(&mut self.pressure, DOMAIN_CHUNK, par, |d0, ps| {
            for (q, p) in ps.iter_mut().enumerate() {
                *p = pressure_of(stored[d0 + q], volume[d0 + q], kf);
            }
        });
    }

    /// Moves fluid along every channel with the pressures `p_flux`, and the source.
    /// The injected-fluid tracer moves upwind with the fraction each domain had at the start.
    pub(super) fn apply_fluxes(&mut self, dt: f64, q_in: f64) {
        // the fluid's heat moves first, from the stores before this (sub-)step
        self.advect_heat(dt, q_in);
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
        // each domain gathers its channels in edge order (the order of the sequential scatter),
        // in parallel over fixed chunks of domains
        let par = self.parallel(self.chan_a.len());
        let (dc, chan_a, chan_b, chan_side) =
            (&self.dom_chan, &self.chan_a, &self.chan_b, &self.chan_side);
        let (cond, p_flux, frac) = (&self.conductance, &self.p_flux, &self.frac);
        let bounds = &self.params.boundaries;
        for_chunks2(
            &mut self.stored,
            &mut self.injected_store,
            DOMAIN_CHUNK,
            par,
            |d0, stored, injected| {
                for (q, (stored, injected)) in
                    stored.iter_mut().zip(injected.iter_mut()).enumerate()
                {
                    let d = d0 + q;
                    let (mut s, mut inj) = (*stored, *injected);
                    for &en in &dc.entry[dc.start[d] as usize..dc.start[d + 1] as usize] {
                        let e = (en >> 1) as usize;
                        let (a, b) = (chan_a[e], chan_b[e]);
                        let c = cond[e];
                        if b != NONE {
                            let q = c * (p_flux[a as usize] - p_flux[b as usize]) * dt;
                            let up = if q > 0.0 { a } else { b };
                            let moved = q * frac[up as usize];
                            if en & 1 == 0 {
                                s -= q;
                                inj -= moved;
                            } else {
                                s += q;
                                inj += moved;
                            }
                        } else if let Boundary::Drained { pressure_pa } = bounds.side(chan_side[e])
                        {
                            let q = c * (p_flux[a as usize] - pressure_pa) * dt;
                            s -= q;
                            if q > 0.0 {
                                inj -= q * frac[a as usize];
                            }
                        }
                    }
                    (*stored, *injected) = (s, inj);
                }
            },
        );
        // what crossed the drained edges, summed in edge order
        for &e in &self.exterior_chan {
            let e = e as usize;
            if let Boundary::Drained { pressure_pa } = bounds.side(chan_side[e]) {
                let q = cond[e] * (p_flux[chan_a[e] as usize] - pressure_pa) * dt;
                if q > 0.0 {
                    self.outflow += q;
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
                self.released_injected += dv;
            }
            kahan_add(&mut self.injected, &mut self.source_comp[1], dv);
        }
        for (i, &s) in self.injected_store.iter_mut().zip(&self.stored) {
            *i = i.clamp(0.0, s.max(0.0));
        }
    }

    /// Advances the fluid by `dt`; returns the update used and the sub-steps.
    pub(super) fn advance(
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
        self.sum_c.resize(nd, 0.0);
        {
            let (dc, chan_b, chan_side) = (&self.dom_chan, &self.chan_b, &self.chan_side);
            let (cond, bounds) = (&self.conductance, &self.params.boundaries);
            let par = self.parallel(self.chan_a.len());
            for_chunks(&mut self.sum_c, DOMAIN_CHUNK, par, |d0, sums| {
                for (q, sum) in sums.iter_mut().enumerate() {
                    let d = d0 + q;
                    let mut acc = 0.0;
                    for &en in &dc.entry[dc.start[d] as usize..dc.start[d + 1] as usize] {
                        let e = (en >> 1) as usize;
                        if chan_b[e] != NONE
                            || matches!(bounds.side(chan_side[e]), Boundary::Drained { .. })
                        {
                            acc += cond[e];
                        }
                    }
                    *sum = acc;
                }
            });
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
            self.pressures_from_stores();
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
        {
            let par = self.parallel(self.chan_a.len());
            let (implicit, saturated) = (&self.implicit[..], &self.saturated[..]);
            let (p_flux, stored, volume) = (&self.p_flux[..], &self.stored[..], &self.volume[..]);
            for_chunks(&mut self.pressure, DOMAIN_CHUNK, par, |d0, ps| {
                for (q, p) in ps.iter_mut().enumerate() {
                    let d = d0 + q;
                    *p = if implicit[d] && saturated[d] {
                        // the solved pressure; the store carries the solver residual (a mass
                        // defect the next step's right-hand side S^n - V takes up), so mass
                        // stays exact
                        p_flux[d]
                    } else {
                        pressure_of(stored[d], volume[d], kf)
                    };
                }
            });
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
    pub(super) fn hold_dirichlet(&mut self, dir_d: u32, dirichlet: Option<f64>, kf: f64) {
        if let (Some(pb), true) = (dirichlet, dir_d != NONE) {
            let d = dir_d as usize;
            let target = self.volume[d] * (1.0 + pb / kf);
            let before = self.stored[d];
            self.heat_dirichlet(d, target - before, before);
            self.injected += target - self.stored[d];
            self.stored[d] = target;
            self.injected_store[d] = target;
            self.pressure[d] = pb;
        }
    }

    /// Net inflow of every domain in `dt` with the pressures `p_flux`, into `gain` (a gather per
    /// domain, like [`Self::apply_fluxes`]).
    pub(super) fn net_inflows(&self, dt: f64, q_in: f64, gain: &mut Vec<f64>) {
        gain.resize(self.stored.len(), 0.0);
        let (dc, chan_a, chan_b, chan_side) =
            (&self.dom_chan, &self.chan_a, &self.chan_b, &self.chan_side);
        let (cond, p_flux, bounds) = (&self.conductance, &self.p_flux, &self.params.boundaries);
        let borehole = self.borehole as usize;
        let par = self.parallel(chan_a.len());
        for_chunks(gain, DOMAIN_CHUNK, par, |d0, gains| {
            for (q, gain) in gains.iter_mut().enumerate() {
                let d = d0 + q;
                let mut g = 0.0;
                if d == borehole {
                    g += q_in * dt;
                }
                for &en in &dc.entry[dc.start[d] as usize..dc.start[d + 1] as usize] {
                    let e = (en >> 1) as usize;
                    let (a, b) = (chan_a[e], chan_b[e]);
                    let c = cond[e] * dt;
                    if b != NONE {
                        let q = c * (p_flux[a as usize] - p_flux[b as usize]);
                        if en & 1 == 0 {
                            g -= q;
                        } else {
                            g += q;
                        }
                    } else if let Boundary::Drained { pressure_pa } = bounds.side(chan_side[e]) {
                        g += c * (pressure_pa - p_flux[a as usize]);
                    }
                }
                *gain = g;
            }
        });
    }

    /// One backward-Euler solve over the implicit, saturated domains; the others are known.
    pub(super) fn solve_implicit(
        &mut self,
        state: &State,
        dt: f64,
        q_in: f64,
    ) -> Result<u32, StageError> {
        let kf = self.params.fluid.bulk_modulus_pa;
        let nd = self.stored.len();
        self.unknown.clear();
        self.unknown.resize(nd, NONE);
        self.unknown_domain.clear();
        let mut n = 0u32;
        for d in 0..nd {
            if self.implicit[d] && self.saturated[d] {
                self.unknown[d] = n;
                self.unknown_domain.push(d as u32);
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
        // conjugate gradients within a budget, else (and for a while after) sparse Cholesky
        if self.direct_hold == 0 {
            let max_iter = CG_BUDGET.min(20 * n as usize + 200);
            if let Ok(it) = sys.solve(&mut self.x, CG_TOL, 1.0, max_iter) {
                self.take_solution();
                return Ok(it);
            }
            self.direct_hold = DIRECT_HOLD_SOLVES;
        }
        self.direct_hold -= 1;
        self.readout.direct_solves += 1;
        let solved = self
            .direct
            .solve_keyed(&self.system, Some(&self.unknown_domain), &mut self.x);
        self.readout.direct_analyses = self.direct.analyses;
        self.readout.direct_orderings = self.direct.orderings;
        match solved {
            Ok(()) => {
                self.take_solution();
                Ok(0)
            }
            Err(e) => Err(self.unstable(
                state,
                "implicit pressure solve",
                format!("the sparse Cholesky of the {n} stiff domains failed ({e:?}) after conjugate gradients did not converge in {CG_BUDGET} iterations"),
                "lower the time step safety factor, or raise the viscosity or lower the fluid bulk modulus to make the network less stiff",
            )),
        }
    }

    /// Copies the implicit solve's unknowns into `p_flux`.
    fn take_solution(&mut self) {
        for d in 0..self.unknown.len() {
            let u = self.unknown[d];
            if u != NONE {
                self.p_flux[d] = self.x[u as usize];
            }
        }
    }
}
