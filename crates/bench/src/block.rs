//! A bonded hexagonal block for kernel benchmarks (the criterion bench `bonded_step`). The
//! bonded rows of `cargo xtask bench` time the genesis specimen of `docs/benchmarks.md#3-bonded-specimen` instead
//! ([`crate::specimen`]).
//!
//! | item | value (see [`BondedBlockConfig::for_count`]) |
//! |---|---|
//! | particles | equal disks, radius 1 mm, 2650 kg/m3, in a hexagonal block ([`HexBlock`]) of `columns x rows = N` (the most nearly square factorisation with `columns >= rows`; 400 x 250 for N = 10^5) |
//! | bonds | every touching pair (gap tolerance `1e-9 R`), the thesis granite ([`ParallelBondParams::default`]: E_b 7 GPa, kn/ks 2.5, 10 / 30 MPa), seed 1: three bonds per disk |
//! | contact | linear, 7 GN/m normal and 2.8 GN/m shear per material (series mix), friction 0.5, no dashpot, Verlet skin 0.2 R |
//! | integration | leapfrog with PFC local damping 0.7, automatic step at 0.5 of the bond-plus-contact bound, recomputed every 100 steps |
//! | loading | none: no gravity, no walls; every disk starts with a small deterministic velocity (`1e-3 m/s (sin 1.3 q, cos 0.7 q)`), so the block vibrates elastically and no bond breaks |
//!
//! A lattice bonds every inner disk to six neighbours (three bonds per disk, coordination 6),
//! where a genesis specimen has about two bonds per disk (coordination about 4): per particle it
//! is somewhat harder than a rock specimen, never easier. It needs no genesis, so a row of
//! 10^5 particles is built in a fraction of a second.
//!
//! ```
//! use hfdem_bench::block::{BondedBlock, BondedBlockConfig};
//! let mut b = BondedBlock::build(BondedBlockConfig::for_count(1200).unwrap()).unwrap();
//! b.pipeline.run_steps(&mut b.state, 10).unwrap();
//! assert_eq!(b.state.cracks.len(), 0);
//! ```

use hfdem_bonds::specimen::HexBlock;
use hfdem_bonds::{install_bonds, InstallOptions, ParallelBondParams, ParallelBonds};
use hfdem_core::{DVec2, Material, Pipeline, Stage, State, TimeStepControl};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};

/// Parameters of the bonded block; [`BondedBlockConfig::for_count`] gives the benchmark's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondedBlockConfig {
    /// Disks per row.
    pub columns: usize,
    /// Rows.
    pub rows: usize,
    /// Disk radius, m.
    pub radius_m: f64,
    /// Disk density, kg/m3.
    pub density_kg_m3: f64,
    /// Amplitude of the initial velocities, m/s.
    pub velocity_m_s: f64,
    /// PFC local damping of the integrator, in [0, 1).
    pub local_damping: f64,
    /// Safety factor of the automatic time step, in (0, 1].
    pub safety_factor: f64,
}

impl BondedBlockConfig {
    /// The benchmark block of exactly `n` disks: `columns x rows = n` with `rows` the largest
    /// divisor of `n` not above `sqrt(n)`. Fails for `n < 2` or when `n` has no factorisation
    /// with `columns <= 100 rows` (a prime `n`, for instance), naming the count.
    pub fn for_count(n: usize) -> Result<Self, String> {
        if n < 2 {
            return Err(format!("a bonded block needs at least 2 disks, got {n}"));
        }
        let mut rows = (n as f64).sqrt() as usize;
        while rows > 1 && !n.is_multiple_of(rows) {
            rows -= 1;
        }
        let columns = n / rows;
        if columns > 100 * rows {
            return Err(format!(
                "{n} disks make no block of rows x columns with columns <= 100 rows \
                 (best {columns} x {rows}); choose a count like 10^4 or 10^5"
            ));
        }
        Ok(Self {
            columns,
            rows,
            radius_m: 1e-3,
            density_kg_m3: 2650.0,
            velocity_m_s: 1e-3,
            local_damping: 0.7,
            safety_factor: 0.5,
        })
    }

    /// Number of disks.
    pub fn count(&self) -> usize {
        self.columns * self.rows
    }
}

/// The bonded block with its pipeline (linear contact, parallel bonds, leapfrog).
pub struct BondedBlock {
    /// The state: disks, bonds, contacts.
    pub state: State,
    /// Its pipeline.
    pub pipeline: Pipeline,
    /// Kinetic energy when built, J.
    pub initial_kinetic_energy_j: f64,
}

impl std::fmt::Debug for BondedBlock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BondedBlock")
            .field("particles", &self.state.particles.len())
            .field("bonds", &self.state.bonds.len())
            .finish()
    }
}

impl BondedBlock {
    /// Builds the block, installs the bonds and the pipeline (all stages, or the bonds and the
    /// integrator only with [`BondedBlock::build_without_contact`]).
    pub fn build(config: BondedBlockConfig) -> Result<Self, String> {
        Self::build_with(config, true)
    }

    /// As [`BondedBlock::build`], without the linear contact stage (the bond stage alone).
    pub fn build_without_contact(config: BondedBlockConfig) -> Result<Self, String> {
        Self::build_with(config, false)
    }

    fn build_with(c: BondedBlockConfig, with_contact: bool) -> Result<Self, String> {
        if c.columns < 1 || c.rows < 1 || c.count() < 2 {
            return Err(format!(
                "a bonded block needs at least 2 disks, got {} x {}",
                c.columns, c.rows
            ));
        }
        let pos = |x: f64| x > 0.0 && x.is_finite();
        if !pos(c.radius_m) || !pos(c.density_kg_m3) {
            return Err(format!(
                "radius_m = {} and density_kg_m3 = {}: valid range > 0, finite",
                c.radius_m, c.density_kg_m3
            ));
        }
        if !(c.velocity_m_s >= 0.0 && c.velocity_m_s.is_finite()) {
            return Err(format!(
                "velocity_m_s = {}, valid range >= 0, finite",
                c.velocity_m_s
            ));
        }
        let mut s = State::new(vec![Material {
            density_kg_m3: c.density_kg_m3,
            normal_stiffness_n_m: 7e9,
            shear_stiffness_n_m: 2.8e9,
            friction: 0.5,
        }]);
        s.gravity_m_s2 = DVec2::ZERO;
        HexBlock {
            columns: c.columns,
            rows: c.rows,
            radius_m: c.radius_m,
            origin: DVec2::ZERO,
            material: 0,
        }
        .push(&mut s, c.density_kg_m3);
        for q in 0..s.particles.len() {
            let a = q as f64;
            s.particles.velocity[q] = DVec2::new((a * 1.3).sin(), (a * 0.7).cos()) * c.velocity_m_s;
        }
        let opts = InstallOptions {
            gap_tolerance_m: 1e-9 * c.radius_m,
            seed: 1,
        };
        install_bonds(&mut s, &ParallelBondParams::default(), &opts).map_err(|e| e.to_string())?;
        let mut stages: Vec<Box<dyn Stage>> = vec![];
        if with_contact {
            stages.push(Box::new(LinearContact::new(LinearContactParams {
                skin_m: 0.2 * c.radius_m,
                ..Default::default()
            })));
        }
        stages.push(Box::new(ParallelBonds::new()));
        stages.push(Box::new(Leapfrog {
            local_damping: c.local_damping,
            ..Default::default()
        }));
        let control = TimeStepControl::Auto {
            safety_factor: c.safety_factor,
            every_steps: 100,
        };
        let pipeline = Pipeline::build(stages, control, &mut s).map_err(|e| e.to_string())?;
        Ok(Self {
            initial_kinetic_energy_j: s.kinetic_energy_j(),
            state: s,
            pipeline,
        })
    }

    /// Neighbour-list rebuilds of the contact stage so far (0 without it).
    pub fn rebuilds(&self) -> u64 {
        self.pipeline
            .find::<LinearContact>()
            .map_or(0, LinearContact::rebuilds)
    }

    /// Kinetic energy now over the kinetic energy when built.
    pub fn kinetic_energy_ratio(&self) -> f64 {
        self.state.kinetic_energy_j() / self.initial_kinetic_energy_j
    }

    /// Bonds per disk (intact ones).
    pub fn bonds_per_particle(&self) -> f64 {
        self.state.bonds.intact_count() as f64 / self.state.particles.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn for_count_factorises_and_rejects_bad_counts() {
        let c = BondedBlockConfig::for_count(100_000).unwrap();
        assert_eq!((c.columns, c.rows), (400, 250));
        assert_eq!(
            BondedBlockConfig::for_count(10_000).unwrap().count(),
            10_000
        );
        assert!(BondedBlockConfig::for_count(1).is_err());
        assert!(BondedBlockConfig::for_count(10_007).is_err()); // prime
    }

    #[test]
    fn the_block_has_three_bonds_per_inner_disk_and_stays_elastic() {
        let config = BondedBlockConfig::for_count(600).unwrap();
        let (c, r) = (config.columns, config.rows);
        assert_eq!((c, r), (25, 24));
        let mut b = BondedBlock::build(config).unwrap();
        // 3 per disk minus the boundary: (c-1) r + (r-1)(2c-1) for a hexagonal block.
        assert_eq!(b.state.bonds.len(), (c - 1) * r + (r - 1) * (2 * c - 1));
        b.pipeline.run_steps(&mut b.state, 50).unwrap();
        assert_eq!(b.state.cracks.len(), 0);
    }
}
