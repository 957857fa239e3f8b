//! Thermal pipes: the pipe law as pure functions, the pipe resistance from a macroscopic
//! conductivity, and the list of this step's pipes gathered from the contact list, the bond
//! list and the crack log.
//!
//! Units in 2D: a disk of radius `R` is a cylinder 1 m deep, its mass `rho pi R^2 * 1 m` (as
//! `hfdem_core::Particles` stores it); a pipe's power `Q` is then the power through that 1 m
//! slab, W, that is W per metre of depth, and `eta` is in K/(W m).

use hfdem_core::{BondList, ContactList, CrackLog, DVec2};

/// Pipe law (Cundall, PFC2D thermal option; thesis Eq. 2.29): the power carried by a pipe of
/// length `L` and resistance per unit length `eta` between reservoirs whose temperatures
/// differ by `dT`, `Q = dT / (eta L)`, W (per metre of depth), flowing from the hotter end.
///
/// `delta_t_k` is `T_i - T_j`: a positive result flows out of `i` into `j`.
pub fn pipe_power_w(delta_t_k: f64, eta_k_per_w_m: f64, length_m: f64) -> f64 {
    delta_t_k / (eta_k_per_w_m * length_m)
}

/// Conductance of a pipe, `G = 1 / (eta L)`, W/K (per metre of depth): `Q = G dT`.
pub fn pipe_conductance_w_k(eta_k_per_w_m: f64, length_m: f64) -> f64 {
    1.0 / (eta_k_per_w_m * length_m)
}

/// Explicit stable step of one reservoir (thesis Eq. 2.31 is forward Euler):
/// `dt <= m c / sum_p G_p`, s, over the pipes `p` of the reservoir.
///
/// Forward Euler on `m c dT/dt = -sum_p G_p (T - T_p)` gives
/// `T' = (1 - dt sum G / (m c)) T + dt sum G_p T_p / (m c)`: with `dt <= m c / sum G` every new
/// temperature is a convex combination of the old ones (no new extremum, so no overshoot past
/// a held temperature), and by Gershgorin the largest rate of the network is at most
/// `2 max(sum G / (m c))`, so the update is also stable (`dt <= 2 / lambda_max`). Infinite for
/// a reservoir without pipes.
pub fn reservoir_step_bound_s(heat_capacity_j_k: f64, conductance_sum_w_k: f64) -> f64 {
    if conductance_sum_w_k > 0.0 {
        heat_capacity_j_k / conductance_sum_w_k
    } else {
        f64::INFINITY
    }
}

/// Uniform pipe resistance per unit length for a target isotropic conductivity (thesis
/// Eq. 2.39, after Eq. 2.38), K/(W m).
///
/// Eq. 2.38 gives the conductivity tensor of a pipe network in a volume `V` under a uniform
/// temperature gradient, `k_ij = (1 / V) sum_p n_i n_j L_p / eta_p` (`n` the unit vector of
/// pipe `p`). Its isotropic part is half its trace, and `n_1^2 + n_2^2 = 1`, so
/// `k = (k_11 + k_22) / 2 = (1 / (2 V)) sum_p L_p / eta_p` (the extracted seed text prints
/// `(k11 k12)`, the subscripts of `k_22` garbled; the trace is what the derivation gives).
/// With one `eta` for every pipe: `eta = sum_p L_p / (2 V k)`.
///
/// Dimensions: `Q = dT / (eta L)` makes `eta` K/(W m) for `Q` in W; `L / eta` is then
/// W m^2 / K and, divided by `V` in m^3 (the area times the 1 m depth), W/(m K), a
/// conductivity. Here `V` is `area_m2 * 1 m`, and the power is per metre of depth.
///
/// The relation assumes that the mean gradient holds in every pipe (an affine temperature
/// field). That is exact on a regular lattice with a centre of symmetry at every node (the
/// hexagonal lattice of the unit tests). In an infinite random network the true field relaxes
/// away from the affine one and, by Thomson's principle, conducts less; in a small specimen
/// the sample's own scatter dominates: `tests/effective_conductivity.rs` measures
/// `k_eff / k` = 0.985, 1.005, 0.979 on three 40 x 40 mm specimens (about 360 disks); at
/// 20 x 20 mm (about 90 disks) five seeds gave 0.975 to 1.064.
pub fn uniform_eta_k_per_w_m(conductivity_w_m_k: f64, area_m2: f64, sum_length_m: f64) -> f64 {
    sum_length_m / (2.0 * area_m2 * conductivity_w_m_k)
}

/// Index pair key, `i < j`.
fn pair_key(i: u32, j: u32) -> u64 {
    ((i as u64) << 32) | j as u64
}

/// This step's thermal pipes, one per touching or bonded pair, in increasing `(i, j)` order
/// (a structure of arrays, rebuilt in place every step without allocating once grown).
#[derive(Debug, Clone, Default)]
pub struct PipeList {
    /// First particle of each pipe.
    pub i: Vec<u32>,
    /// Second particle (`i < j`).
    pub j: Vec<u32>,
    /// Pipe length `L`, the distance between the two centres, m.
    pub length_m: Vec<f64>,
    /// Sorted keys of the broken pairs (from the crack log), when cracks insulate.
    crack_keys: Vec<u64>,
    /// Cracks already read into `crack_keys`.
    seen_cracks: usize,
}

impl PipeList {
    /// Number of pipes.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// Whether there is no pipe.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Sum of the pipe lengths, m, in pipe order.
    pub fn total_length_m(&self) -> f64 {
        let mut sum = 0.0;
        for &l in &self.length_m {
            sum += l;
        }
        sum
    }

    /// Gathers the pipes: every contact with `overlap_m > 0` and every intact bond, merged by
    /// pair (both lists are sorted by `(i, j)`; a bonded pair that touches has one pipe).
    /// When `cracks_insulate`, a pair whose bond broke (in the crack log) has no pipe even
    /// while it touches; otherwise a closed crack conducts through its contact, as in PFC2D,
    /// and an open crack (no bond, no contact) never conducts.
    pub fn gather(
        &mut self,
        contacts: &ContactList,
        bonds: &BondList,
        cracks: &CrackLog,
        position: &[DVec2],
        cracks_insulate: bool,
    ) {
        if cracks_insulate && cracks.len() > self.seen_cracks {
            for c in cracks.since(self.seen_cracks) {
                let (a, b) = (c.particles[0], c.particles[1]);
                self.crack_keys.push(pair_key(a.min(b), a.max(b)));
            }
            self.crack_keys.sort_unstable();
            self.crack_keys.dedup();
            self.seen_cracks = cracks.len();
        }
        self.i.clear();
        self.j.clear();
        self.length_m.clear();
        let (ci, cj, ov) = (&contacts.i[..], &contacts.j[..], &contacts.overlap_m[..]);
        let nc = ci.len().min(cj.len()).min(ov.len());
        let nb = bonds.len();
        let (mut ic, mut ib) = (0usize, 0usize);
        let next_contact = |mut k: usize| {
            while k < nc && ov[k] <= 0.0 {
                k += 1;
            }
            k
        };
        let next_bond = |mut k: usize| {
            while k < nb && !bonds.intact[k] {
                k += 1;
            }
            k
        };
        ic = next_contact(ic);
        ib = next_bond(ib);
        let mut ik = 0usize;
        loop {
            let kc = if ic < nc {
                pair_key(ci[ic], cj[ic])
            } else {
                u64::MAX
            };
            let kb = if ib < nb {
                pair_key(bonds.i[ib], bonds.j[ib])
            } else {
                u64::MAX
            };
            let key = kc.min(kb);
            if key == u64::MAX {
                break;
            }
            if kc == key {
                ic = next_contact(ic + 1);
            }
            let bonded = kb == key;
            if bonded {
                ib = next_bond(ib + 1);
            }
            if cracks_insulate && !bonded {
                while ik < self.crack_keys.len() && self.crack_keys[ik] < key {
                    ik += 1;
                }
                if ik < self.crack_keys.len() && self.crack_keys[ik] == key {
                    continue;
                }
            }
            let (a, b) = ((key >> 32) as u32, key as u32);
            self.i.push(a);
            self.j.push(b);
            self.length_m
                .push(position[b as usize].distance(position[a as usize]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hfdem_core::{BondSpec, Crack};

    #[test]
    fn the_pipe_law_is_dt_over_eta_l_and_flows_from_hot_to_cold() {
        // eta = 2 K/(W m), L = 0.5 m: resistance 1 K/W, so 10 K drive 10 W
        assert_eq!(pipe_power_w(10.0, 2.0, 0.5), 10.0);
        assert_eq!(pipe_power_w(-10.0, 2.0, 0.5), -10.0);
        assert_eq!(pipe_conductance_w_k(2.0, 0.5), 1.0);
        assert_eq!(pipe_power_w(0.0, 2.0, 0.5), 0.0);
        // a longer pipe conducts less, in proportion
        assert_eq!(pipe_power_w(10.0, 2.0, 1.0), 5.0);
    }

    #[test]
    fn the_step_bound_is_m_c_over_the_sum_of_conductances() {
        assert_eq!(reservoir_step_bound_s(790.0, 4.0), 197.5);
        assert_eq!(reservoir_step_bound_s(790.0, 0.0), f64::INFINITY);
    }

    #[test]
    fn eta_from_k_follows_t2_39() {
        // k = sum L / (2 V eta): 3 pipes of 1 mm in 1 mm^2 at k = 3 W/(m K)
        let eta = uniform_eta_k_per_w_m(3.0, 1e-6, 3e-3);
        assert!((eta - 3e-3 / (2.0 * 1e-6 * 3.0)).abs() < 1e-9 * eta);
        let k_back = 3e-3 / (2.0 * 1e-6 * eta);
        assert!((k_back / 3.0 - 1.0).abs() < 1e-15);
    }

    fn bond(i: u32, j: u32) -> BondSpec {
        BondSpec {
            i,
            j,
            radius_m: 1e-3,
            normal_stiffness_pa_m: 1e12,
            shear_stiffness_pa_m: 1e12,
            tensile_strength_pa: 1e6,
            shear_strength_pa: 1e6,
            moment_contribution: 1.0,
        }
    }

    #[test]
    fn pipes_are_touching_or_bonded_pairs_and_cracks_insulate_when_asked() {
        let pos: Vec<DVec2> = (0..5).map(|k| DVec2::new(k as f64, 0.0)).collect();
        let mut contacts = ContactList::default();
        // (0,1) touching, (1,2) within the skin only, (3,4) touching
        for (i, j, ov) in [(0u32, 1u32, 1e-6), (1, 2, -1e-6), (3, 4, 2e-6)] {
            contacts.i.push(i);
            contacts.j.push(j);
            contacts.overlap_m.push(ov);
            contacts.shear_force_n.push(DVec2::ZERO);
            contacts.force_on_j_n.push(DVec2::ZERO);
            contacts.torque_n_m.push([0.0; 2]);
        }
        let mut bonds = BondList::default();
        for (i, j) in [(0, 1), (2, 3), (3, 4)] {
            bonds.push(bond(i, j));
        }
        let mut cracks = CrackLog::default();
        let mut pipes = PipeList::default();
        pipes.gather(&contacts, &bonds, &cracks, &pos, true);
        assert_eq!(pipes.i, [0, 2, 3]);
        assert_eq!(pipes.j, [1, 3, 4]);
        assert_eq!(pipes.length_m, [1.0, 1.0, 1.0]);
        // the bond (3,4) breaks; the pair still touches
        bonds.intact[2] = false;
        cracks.push(Crack::tensile(DVec2::new(3.5, 0.0), 1e-3, 0.0, [3, 4]));
        let mut closed = PipeList::default();
        closed.gather(&contacts, &bonds, &cracks, &pos, false);
        assert_eq!(closed.i, [0, 2, 3], "a closed crack conducts (PFC2D)");
        pipes.gather(&contacts, &bonds, &cracks, &pos, true);
        assert_eq!(pipes.i, [0, 2], "a crack insulates when asked");
        // the bond (2,3) breaks and they do not touch: an open crack, no pipe either way
        bonds.intact[1] = false;
        closed.gather(&contacts, &bonds, &cracks, &pos, false);
        assert_eq!(closed.i, [0, 3]);
    }
}
