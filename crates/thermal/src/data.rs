//! The per-particle thermal data of the state: temperature and specific heat of each heat
//! reservoir (one reservoir at the centre of each particle).

use hfdem_core::{hash_f64s, ParticleData, Particles, Resource};

/// Heat reservoirs at the particle centres, indexed like `state.particles` (one entry per
/// particle): a resource of the state, kept as per-particle data (it follows
/// `State::retain_particles`, and `Pipeline::build` checks its length).
///
/// The reservoir of particle `i` holds the heat `m_i c_i T_i`, with `m_i` the particle's mass
/// (`state.particles.mass`, per metre of depth for a disk) and `c_i` its specific heat.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ThermalState {
    /// Temperature `T_i` of each particle, K (> 0).
    pub kelvin: Vec<f64>,
    /// Specific heat at constant volume `c_v,i` of each particle, J/(kg K) (> 0).
    pub specific_heat_j_kg_k: Vec<f64>,
}

impl ThermalState {
    /// `n` particles at `kelvin`, all with the specific heat `specific_heat_j_kg_k`.
    pub fn uniform(n: usize, kelvin: f64, specific_heat_j_kg_k: f64) -> Self {
        Self {
            kelvin: vec![kelvin; n],
            specific_heat_j_kg_k: vec![specific_heat_j_kg_k; n],
        }
    }

    /// Heat held by the reservoirs, `sum_i m_i c_i T_i`, J (per metre of depth for disks),
    /// summed in particle order.
    pub fn heat_content_j(&self, particles: &Particles) -> f64 {
        let mut sum = 0.0;
        for i in 0..self.kelvin.len() {
            sum += particles.mass[i] * self.specific_heat_j_kg_k[i] * self.kelvin[i];
        }
        sum
    }
}

impl Resource for ThermalState {
    // the temperatures are part of the state's fingerprint
    fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
        hash_f64s(h, &self.kelvin);
        hash_f64s(h, &self.specific_heat_j_kg_k);
    }
}

impl ParticleData for ThermalState {
    fn len(&self) -> usize {
        // the stage's setup checks that the specific heats have the same length
        self.kelvin.len()
    }

    fn retain(&mut self, keep: &[bool]) {
        let mut k = 0;
        self.kelvin.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        let mut k = 0;
        self.specific_heat_j_kg_k.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
}

/// Heat for the particles' reservoirs from other stages (the convective exchange with the
/// fracture fluid, [`crate::FractureHeat`]), J per particle, accumulated since the conduction
/// stage's last update: that stage adds it as the source `Q_v` of its next update (over the
/// update's duration), books it in [`crate::FROM_FLUID`], and zeroes it. Per-particle data
/// (it follows `State::retain_particles`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeatSources {
    /// Heat to add to each particle, J (negative: to take out).
    pub joules: Vec<f64>,
}

impl Resource for HeatSources {
    fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
        hash_f64s(h, &self.joules);
    }
}

impl ParticleData for HeatSources {
    fn len(&self) -> usize {
        self.joules.len()
    }

    fn retain(&mut self, keep: &[bool]) {
        let mut k = 0;
        self.joules.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
}
