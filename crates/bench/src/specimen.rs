//! The "bonded specimen" benchmark workload of `docs/benchmarks.md#3-bonded-specimen` (`cargo xtask bench`, bonded rows).
//!
//! | item | value ([`BondedSpecimenConfig::default`]) |
//! |---|---|
//! | tile | one genesis packing ([`hfdem_specimen::generate`]) of a 130 x 132 mm box: radii uniform in 0.8-1.328 mm (`R_max / R_min = 1.66`), porosity 0.16, isotropic stress 0.1 MPa (stress tolerance 5 %, the benchmark does not need the PFC 1 %), seed 1; about 4,000 disks (a larger tile does not settle its servo within genesis's step limit) |
//! | specimen | `nx x ny` copies of the tile, mirrored in turn about each shared side ([`tile_mirrored`]), so that a disk pressed on a tile wall meets its own image across the seam; 5 x 5 tiles (650 x 660 mm) for N = 10^5 |
//! | order | disks sorted into horizontal strips of one largest diameter, by `x` within a strip ([`sort_into_strips`]; LIGGGHTS sorts its atoms spatially by default too) |
//! | rock | the default granite of the lab cases: contact modulus 7 GPa (`k_n = 2 E_c t`), `k_n / k_s` 2.5, friction 0.5, 2630 kg/m3; the thesis parallel bonds ([`ParallelBondParams::default`]) at every pair within `1e-3 R_min`, seed 1; disks left without a bond removed |
//! | confinement | four walls, each axis servo-controlled ([`AxisControl::Servo`]) to the tile's genesis stress, 0.1 MPa |
//! | integration | leapfrog with PFC local damping 0.7, automatic step at 0.5 of the bound, recomputed every 100 steps; every disk starts with a small deterministic velocity (`1e-3 m/s (sin 1.3 q, cos 0.7 q)`), so the specimen vibrates elastically and no bond breaks |
//!
//! Genesis of a tile takes minutes, so [`BondedSpecimen::build`] loads the tile from a specimen
//! file when there is one ([`load_or_generate`]) and writes it otherwise.

use hfdem_bonds::{
    install_bonds_removing_loose, InstallOptions, ParallelBondParams, ParallelBonds,
};
use hfdem_core::{DVec2, Material, Pipeline, StageList, State, TimeStepControl, BOND_THICKNESS_M};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use hfdem_specimen::{
    load_or_generate, sort_into_strips, tile_mirrored, AxisControl, FrameWalls, GenesisParams,
    GenesisPhase, LoadFrame, RadiusDistribution, SpecimenSource,
};
use std::path::Path;

/// Parameters of the bonded benchmark specimen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondedSpecimenConfig {
    /// Genesis of the tile.
    pub tile: GenesisParams,
    /// Tiles along x and along y.
    pub tiles: [usize; 2],
    /// Contact modulus `E_c`, Pa: particle `k_n = 2 E_c t`.
    pub contact_modulus_pa: f64,
    /// `k_n / k_s` of the particles.
    pub contact_stiffness_ratio: f64,
    /// Particle friction coefficient.
    pub friction: f64,
    /// Pairs with a gap up to this fraction of `R_min` are bonded.
    pub bond_gap_ratio: f64,
    /// The parallel bonds.
    pub bonds: ParallelBondParams,
    /// Confining stress held by the servo walls on both axes, Pa.
    pub confinement_pa: f64,
    /// Amplitude of the initial velocities, m/s.
    pub velocity_m_s: f64,
    /// PFC local damping of the integrator, in [0, 1).
    pub local_damping: f64,
    /// Safety factor of the automatic time step, in (0, 1].
    pub safety_factor: f64,
}

impl Default for BondedSpecimenConfig {
    fn default() -> Self {
        Self {
            tile: GenesisParams {
                width_m: 0.13,
                height_m: 0.132,
                radii: RadiusDistribution::default(),
                stress_tolerance: 0.05,
                ..GenesisParams::default()
            },
            tiles: [5, 5],
            contact_modulus_pa: 7e9,
            contact_stiffness_ratio: 2.5,
            friction: 0.5,
            bond_gap_ratio: 1e-3,
            bonds: ParallelBondParams::default(),
            confinement_pa: 0.1e6,
            velocity_m_s: 1e-3,
            local_damping: 0.7,
            safety_factor: 0.5,
        }
    }
}

impl BondedSpecimenConfig {
    /// The default specimen with about `n` disks: the number of tiles closest to `n` over the
    /// tile's expected count (at least one), in the most nearly square arrangement of the
    /// 130 x 132 mm tiles. Fails for `n < 1000`, naming the count.
    pub fn for_count(n: usize) -> Result<Self, String> {
        if n < 1000 {
            return Err(format!(
                "the bonded specimen is built from genesis tiles of about 4,000 disks; {n} is \
                 below the least count, 1000"
            ));
        }
        let c = Self::default();
        let per_tile = c.expected_tile_count();
        let k = ((n as f64 / per_tile).round() as usize).max(1);
        let mut best = (k, 1);
        let mut best_err = f64::INFINITY;
        for ny in 1..=k {
            if !k.is_multiple_of(ny) {
                continue;
            }
            let nx = k / ny;
            let err = ((nx as f64 * c.tile.width_m) / (ny as f64 * c.tile.height_m))
                .ln()
                .abs();
            if err < best_err {
                best = (nx, ny);
                best_err = err;
            }
        }
        Ok(Self {
            tiles: [best.0, best.1],
            ..c
        })
    }

    /// Expected disks of one tile: `(1 - n) W H / (pi E[R^2])`.
    pub fn expected_tile_count(&self) -> f64 {
        let r = &self.tile.radii;
        let (a, b) = (r.min_radius_m, r.max_radius_m());
        // E[R^2] of the uniform law (the normal one is close enough for a count)
        let r2 = (a * a + a * b + b * b) / 3.0;
        (1.0 - self.tile.porosity) * self.tile.width_m * self.tile.height_m
            / (std::f64::consts::PI * r2)
    }

    fn material(&self) -> Material {
        let kn = 2.0 * self.contact_modulus_pa * BOND_THICKNESS_M;
        Material {
            density_kg_m3: self.tile.density_kg_m3,
            normal_stiffness_n_m: kn,
            shear_stiffness_n_m: kn / self.contact_stiffness_ratio,
            friction: self.friction,
        }
    }
}

/// The bonded specimen with its pipeline (linear contact, parallel bonds, leapfrog, servo walls).
pub struct BondedSpecimen {
    /// The state: disks, bonds, contacts, walls.
    pub state: State,
    /// Its pipeline.
    pub pipeline: Pipeline,
    /// Whether the tile was loaded from its file or generated.
    pub tile_source: SpecimenSource,
    /// Disks of one tile.
    pub tile_disks: usize,
    /// Kinetic energy when built, J.
    pub initial_kinetic_energy_j: f64,
}

impl std::fmt::Debug for BondedSpecimen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BondedSpecimen")
            .field("particles", &self.state.particles.len())
            .field("bonds", &self.state.bonds.len())
            .finish()
    }
}

impl BondedSpecimen {
    /// Builds the specimen, with the tile's packing at `tile_path` (loaded when the file exists
    /// and was made with `config.tile`, generated and written otherwise). `progress` is told
    /// about genesis.
    pub fn build(
        config: &BondedSpecimenConfig,
        tile_path: &Path,
        progress: impl FnMut(GenesisPhase, f64),
    ) -> Result<Self, String> {
        Self::build_with(config, tile_path, progress, Vec::new())
    }

    /// [`Self::build`] with `extra` stages listed after the bond stage (another physics timed on
    /// the same specimen: the thermal benchmark adds the conduction stage).
    pub fn build_with(
        config: &BondedSpecimenConfig,
        tile_path: &Path,
        progress: impl FnMut(GenesisPhase, f64),
        extra: Vec<Box<dyn hfdem_core::Stage>>,
    ) -> Result<Self, String> {
        let [nx, ny] = config.tiles;
        if nx < 1 || ny < 1 {
            return Err(format!("tiles = {nx} x {ny}, valid range >= 1 x 1"));
        }
        let (tile, tile_source) =
            load_or_generate(tile_path, &config.tile, progress).map_err(|e| e.to_string())?;
        let mut packing = tile_mirrored(&tile, nx, ny);
        sort_into_strips(&mut packing);
        let mat = config.material();
        let wall = Material {
            friction: 0.0,
            ..mat
        };
        let mut s = State::new(vec![mat, wall]);
        s.gravity_m_s2 = DVec2::ZERO;
        packing.push_into(&mut s, 0, config.tile.density_kg_m3);
        let opts = InstallOptions {
            gap_tolerance_m: config.bond_gap_ratio * s.particles.min_radius(),
            seed: config.tile.seed,
        };
        install_bonds_removing_loose(&mut s, &config.bonds, &opts).map_err(|e| e.to_string())?;
        for q in 0..s.particles.len() {
            let a = q as f64;
            s.particles.velocity[q] =
                DVec2::new((a * 1.3).sin(), (a * 0.7).cos()) * config.velocity_m_s;
        }
        let lo = packing.box_low_m;
        let hi = lo + packing.box_size_m;
        let rmax = s.particles.max_radius();
        let walls = FrameWalls::add_box(&mut s, lo, hi, 4.0 * rmax, 1);
        let mut stages = StageList::new();
        stages.add(LinearContact::new(LinearContactParams {
            skin_m: 0.2 * s.particles.min_radius(),
            ..Default::default()
        }));
        stages.add(ParallelBonds::new());
        for st in extra {
            stages.push(st);
        }
        stages.add(Leapfrog {
            local_damping: config.local_damping,
            ..Default::default()
        });
        let frame = stages.add(LoadFrame::new(walls, packing.box_size_m));
        let control = TimeStepControl::Auto {
            safety_factor: config.safety_factor,
            every_steps: 100,
        };
        let mut pipeline = Pipeline::build(stages, control, &mut s).map_err(|e| e.to_string())?;
        // the walls may move by 0.2 % of the smallest radius per step at most
        let cap = 0.002 * s.particles.min_radius() / s.clock.dt_s.max(1e-300);
        for axis in 0..2 {
            pipeline.get_mut(frame).set(
                axis,
                AxisControl::Servo {
                    stress_pa: config.confinement_pa,
                    max_speed_m_s: cap,
                },
            );
        }
        Ok(Self {
            initial_kinetic_energy_j: s.kinetic_energy_j(),
            tile_disks: tile.disks.len(),
            state: s,
            pipeline,
            tile_source,
        })
    }

    /// Neighbour-list rebuilds of the contact stage so far.
    pub fn rebuilds(&self) -> u64 {
        self.pipeline
            .find::<LinearContact>()
            .map_or(0, LinearContact::rebuilds)
    }

    /// Kinetic energy now over the kinetic energy when built.
    pub fn kinetic_energy_ratio(&self) -> f64 {
        self.state.kinetic_energy_j() / self.initial_kinetic_energy_j
    }

    /// Intact bonds per disk.
    pub fn bonds_per_particle(&self) -> f64 {
        self.state.bonds.intact_count() as f64 / self.state.particles.len() as f64
    }

    /// Particle-particle pairs in the contact list per disk.
    pub fn pairs_per_particle(&self) -> f64 {
        self.state.contacts.len() as f64 / self.state.particles.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn for_count_picks_tiles_near_the_count() {
        let c = BondedSpecimenConfig::for_count(100_000).unwrap();
        assert_eq!(c.tiles, [5, 5]);
        assert_eq!(
            BondedSpecimenConfig::for_count(4_000).unwrap().tiles,
            [1, 1]
        );
        assert_eq!(
            BondedSpecimenConfig::for_count(16_000).unwrap().tiles,
            [2, 2]
        );
        assert!(BondedSpecimenConfig::for_count(10).is_err());
    }
}
