//! A physics stage with per-particle data of its own, written outside `hfdem-core`: the worked
//! example of `docs/adding-physics.md`.
//!
//! Each particle carries a temperature `T_i` (a [`Temperature`] resource of the state) and
//! exchanges heat with a surrounding medium at `T_inf` by Newton's law of cooling,
//! `m_i c dT_i/dt = -h A_i (T_i - T_inf)`, that is `dT_i/dt = -(T_i - T_inf) / tau_i` with the
//! time constant `tau_i = m_i c / (h A_i)` (a lumped body: Biot number small). The stage advances
//! it exactly over a step, `T_i <- T_inf + (T_i - T_inf) exp(-dt / tau_i)`, so it is stable for
//! any step and bounds none, and books the heat the particles gain, `sum m_i c dT_i`, in the
//! ledger account [`CONVECTED`] (kind heat).
//!
//! Run it with `cargo run --example ambient_cooling`; `cargo test --example ambient_cooling`
//! (part of `cargo test --workspace`) runs its tests.

use hfdem::core::{
    Access, DVec2, DataId, EnergyAccount, Field, Material, ParticleData, ParticleShape,
    ParticleSpec, Particles, Phase, Pipeline, Resource, Stage, StageError, StageList, State,
    TimeStepControl,
};
use hfdem::particles::{Gravity, Leapfrog, LinearContact, LinearContactParams};

/// Particle temperatures, K, indexed like `state.particles` (one per particle).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Temperature {
    /// Temperature of each particle, K.
    pub kelvin: Vec<f64>,
}

impl Resource for Temperature {
    // the temperatures are part of the state's fingerprint
    fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
        hfdem::core::hash_f64s(h, &self.kelvin);
    }
}

/// One temperature per particle: it follows the particles when some are removed
/// (`State::retain_particles`), and the pipeline checks its length when it is built.
impl ParticleData for Temperature {
    fn len(&self) -> usize {
        self.kelvin.len()
    }

    fn retain(&mut self, keep: &[bool]) {
        let mut k = 0;
        self.kelvin.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
}

/// Heat the particles gained from the medium, J (negative while they cool).
pub const CONVECTED: EnergyAccount = EnergyAccount::heat("convected_j");

/// Newton cooling of every particle towards the medium's temperature (see the file's docs).
/// Reads the particles' radii and masses; writes [`Temperature`]; books [`CONVECTED`].
pub struct AmbientCooling {
    /// Temperature of the medium, K (> 0).
    pub ambient_k: f64,
    /// Heat transfer coefficient h, W/(m^2 K) (>= 0).
    pub transfer_w_m2_k: f64,
    /// Specific heat capacity c of the particles, J/(kg K) (> 0).
    pub heat_capacity_j_kg_k: f64,
}

impl AmbientCooling {
    /// Exchange area of particle `i`, m^2: a disk's rim (t = 1 m) or a sphere's surface.
    fn area_m2(p: &Particles, i: usize) -> f64 {
        let r = p.radius[i];
        match p.shape[i] {
            ParticleShape::Disk => 2.0 * std::f64::consts::PI * r * 1.0,
            ParticleShape::Sphere => 4.0 * std::f64::consts::PI * r * r,
        }
    }
}

impl Stage for AmbientCooling {
    fn name(&self) -> &str {
        "ambient-cooling"
    }

    fn phase(&self) -> Phase {
        Phase::Integrate
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Write(Field::Data(DataId::of::<Temperature>())),
            Access::Accumulate(Field::Ledger),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        let bad = |message: String| StageError::Setup {
            stage: "ambient-cooling".into(),
            message,
        };
        if !(self.ambient_k > 0.0 && self.ambient_k.is_finite()) {
            return Err(bad(format!(
                "ambient_k = {}, valid range > 0 K",
                self.ambient_k
            )));
        }
        if !(self.transfer_w_m2_k >= 0.0 && self.transfer_w_m2_k.is_finite()) {
            return Err(bad(format!(
                "transfer_w_m2_k = {}, valid range >= 0 W/(m^2 K)",
                self.transfer_w_m2_k
            )));
        }
        if !(self.heat_capacity_j_kg_k > 0.0 && self.heat_capacity_j_kg_k.is_finite()) {
            return Err(bad(format!(
                "heat_capacity_j_kg_k = {}, valid range > 0 J/(kg K)",
                self.heat_capacity_j_kg_k
            )));
        }
        // per-particle data: one temperature per particle, at the medium's unless given; kept
        // as ParticleData, so the pipeline checks its length once every stage is set up
        let n = state.particles.len();
        let t = state
            .resources
            .remove::<Temperature>()
            .unwrap_or(Temperature {
                kelvin: vec![self.ambient_k; n],
            });
        state.resources.insert_particle_data(t);
        state.ledger.register(CONVECTED);
        Ok(())
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let dt = state.clock.dt_s;
        let c = self.heat_capacity_j_kg_k;
        let mut gained_j = 0.0;
        // disjoint parts of the state: the particles are read while the resource is written
        let p = &state.particles;
        let t = state
            .resources
            .get_mut::<Temperature>()
            .expect("inserted in setup");
        for (i, ti) in t.kelvin.iter_mut().enumerate() {
            let m = p.mass[i];
            let tau = m * c / (self.transfer_w_m2_k * Self::area_m2(p, i));
            let new = self.ambient_k + (*ti - self.ambient_k) * (-dt / tau).exp();
            gained_j += m * c * (new - *ti);
            *ti = new;
        }
        state.ledger.add(CONVECTED, gained_j);
        Ok(())
    }
}

/// A column of hot grains settling under gravity in a cold box; returns the state after `steps`.
fn hot_grains(steps: u64) -> (State, Pipeline) {
    let mut state = State::new(vec![Material::default()]);
    state.gravity_m_s2 = DVec2::new(0.0, -9.81);
    state.walls.push(hfdem::core::Wall::segment(
        DVec2::new(-0.01, 0.0),
        DVec2::new(0.01, 0.0),
        0,
    ));
    for k in 0..5 {
        let spec = ParticleSpec {
            position: DVec2::new(0.0, 1.2e-3 + 2.1e-3 * k as f64),
            velocity: DVec2::ZERO,
            spin: 0.0,
            radius_m: 1e-3,
            material: 0,
            shape: ParticleShape::Disk,
            fixed: false,
        };
        state.particles.push(spec, 2650.0);
    }
    // the grains start hot: insert the temperatures before the pipeline is built
    state.resources.insert_particle_data(Temperature {
        kelvin: vec![573.0; 5],
    });
    let mut stages = StageList::new();
    stages.add(Gravity);
    stages.add(LinearContact::new(LinearContactParams {
        normal_damping_ratio: 0.3,
        ..Default::default()
    }));
    stages.add(Leapfrog::default());
    stages.add(AmbientCooling {
        ambient_k: 293.0,
        transfer_w_m2_k: 50.0,
        heat_capacity_j_kg_k: 790.0,
    });
    let control = TimeStepControl::Auto {
        safety_factor: 0.2,
        every_steps: 100,
    };
    let mut pipe = Pipeline::build(stages, control, &mut state).expect("a valid scene");
    pipe.run_steps(&mut state, steps).expect("a stable run");
    (state, pipe)
}

fn main() {
    let (state, _) = hot_grains(20_000);
    let t = state.resources.get::<Temperature>().unwrap();
    println!(
        "after {:.4} s: T = {:.3?} K; heat gained {:.4e} J (ledger account `{}`)",
        state.clock.time_s,
        t.kelvin,
        state.ledger.value(CONVECTED),
        CONVECTED.name
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grains_cool_exactly_as_newton_says_and_the_heat_is_booked() {
        let (state, _) = hot_grains(2000);
        let t = &state.resources.get::<Temperature>().unwrap().kelvin;
        let (c, h) = (790.0, 50.0);
        let m = state.particles.mass[0];
        let tau = m * c / (h * 2.0 * std::f64::consts::PI * 1e-3);
        let exact = 293.0 + (573.0 - 293.0) * (-state.clock.time_s / tau).exp();
        for &ti in t {
            assert!((ti / exact - 1.0).abs() < 1e-9, "{ti} K against {exact} K");
        }
        // heat balance: what the ledger booked is what the particles' enthalpy lost
        let enthalpy: f64 = t.iter().map(|&ti| m * c * (ti - 573.0)).sum();
        let booked = state.ledger.value(CONVECTED);
        assert!(booked < 0.0);
        assert!(
            (booked / enthalpy - 1.0).abs() < 1e-9,
            "{booked} vs {enthalpy}"
        );
        assert_eq!(state.ledger.heat_j(), booked);
    }

    #[test]
    fn temperatures_follow_the_particles_that_are_kept() {
        let (mut state, _) = hot_grains(10);
        let before = state.resources.get::<Temperature>().unwrap().kelvin.clone();
        state.retain_particles(&[true, false, true, false, true]);
        let after = &state.resources.get::<Temperature>().unwrap().kelvin;
        assert_eq!(after, &[before[0], before[2], before[4]]);
        assert_eq!(state.particles.len(), 3);
    }

    #[test]
    fn a_temperature_list_of_the_wrong_length_is_refused() {
        let mut state = State::new(vec![Material::default()]);
        state.resources.insert(Temperature {
            kelvin: vec![300.0],
        });
        let stages: Vec<Box<dyn Stage>> = vec![Box::new(AmbientCooling {
            ambient_k: 293.0,
            transfer_w_m2_k: 50.0,
            heat_capacity_j_kg_k: 790.0,
        })];
        let e = Pipeline::build(stages, TimeStepControl::Fixed(1e-3), &mut state).unwrap_err();
        assert!(
            e.to_string()
                .contains("per-particle data Temperature has 1 values for 0 particles"),
            "{e}"
        );
    }
}
