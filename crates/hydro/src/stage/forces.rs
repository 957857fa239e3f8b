//! What the pore network gives back to the particles and to drivers: the pressure forces on the
//! particles around each domain, the domain snapshot, and flow measurements.

use super::*;

impl PoreNetwork {
    /// Pressure forces `F_v = P t R_cw(c_out - c_in)` on the particles around each domain: the
    /// pressure over the disk's arc inside the domain, whose ends are the contact points of the
    /// two channels at that corner; it passes through the centre (no torque) and the forces of a
    /// closed domain sum to zero.
    ///
    /// Each particle gathers its corners in increasing corner index and adds them one by one:
    /// the order, and so the bits, of the scatter over the domains, on any thread count.
    pub(super) fn apply_pressure_forces(&self, state: &mut State) {
        let cs = &self.corners;
        let (pressure, contact_point) = (&self.pressure[..], &self.contact_point[..]);
        let par = self.parallel(self.chan_a.len());
        let f = &mut state.particles.force;
        let n = f.len().min(cs.at.len().saturating_sub(1));
        for_chunks(&mut f[..n], PARTICLE_CHUNK, par, |i0, forces| {
            for (q, fi) in forces.iter_mut().enumerate() {
                let i = i0 + q;
                for m in cs.at[i] as usize..cs.at[i + 1] as usize {
                    let pr = pressure[cs.domain[m] as usize] * BOND_THICKNESS_M;
                    if pr == 0.0 {
                        continue;
                    }
                    let k = cs.of_particle[m] as usize;
                    let c_in = contact_point[(cs.back[k] >> 1) as usize];
                    let c_out = contact_point[(cs.out[k] >> 1) as usize];
                    let s = c_out - c_in;
                    *fi += pr * DVec2::new(s.y, -s.x);
                }
            }
        });
    }

    pub(super) fn snapshot(&self, state: &State) -> Vec<DomainView> {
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
