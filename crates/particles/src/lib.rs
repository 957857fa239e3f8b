//! # hfdem-particles: particles and contacts
//!
//! The dry DEM engine: what moves the particles of every hfdem scene.
//!
//! | stage | phase | model | source |
//! |---|---|---|---|
//! | [`LinearContact`] | Force | linear spring, series stiffness, incremental shear with Coulomb slip, viscous dashpots | thesis T2.3-T2.8; PFC2D linear model |
//! | [`Gravity`] | Force | body force `m g` | thesis T2.1 |
//! | [`Leapfrog`] | Integrate | central-difference translation and rotation, PFC local damping | thesis T2.1-T2.2; Cundall 1987 |
//!
//! Broad phase ([`neighbors`]): an O(N) cell grid builds a Verlet list with a skin, rebuilt only
//! when a particle has moved more than half the skin. Walls are segments or parry2d polylines
//! (queried through the polyline's BVH). The pure pair function [`law::linear_pair`] is the whole
//! contact law, shared by particle-particle and particle-wall contacts. The stage runs the
//! particle pairs through a vector form of it (internal; the same bits), the one of
//! [`pair_kernel`] unless [`LinearContact::with_kernel`] names another ([`PairKernel`]).
//!
//! Reads and writes in the shared [`hfdem_core::State`]: see each stage's docs. In short, the
//! contact stage owns `state.contacts` and accumulates forces; the integrator owns kinematics.
//!
//! ```
//! use hfdem_core::*;
//! use hfdem_particles::*;
//! let mut state = State::new(vec![Material::default()]);
//! state.gravity_m_s2 = DVec2::new(0.0, -9.81);
//! let spec = ParticleSpec { position: DVec2::new(0.0, 2e-3), velocity: DVec2::ZERO, spin: 0.0,
//!     radius_m: 1e-3, material: 0, shape: ParticleShape::Sphere, fixed: false };
//! state.particles.push(spec, 2650.0);
//! state.walls.push(Wall::segment(DVec2::new(-1.0, 0.0), DVec2::new(1.0, 0.0), 0));
//! let mut pipeline = dry_pipeline(LinearContactParams::default(), Leapfrog::default(),
//!     TimeStepControl::Auto { safety_factor: 0.2, every_steps: 100 }, &mut state).unwrap();
//! pipeline.run_steps(&mut state, 1000).unwrap();
//! assert!(state.particles.position[0].y < 2e-3);
//! ```
#![warn(missing_docs)]

mod contact;
pub mod energy;
mod integrate;
pub mod law;
pub mod neighbors;

/// A seeded generator of uniform numbers in [0, 1) for the unit tests (a 64-bit linear
/// congruential generator: tests need repeatable inputs, not statistical quality).
#[cfg(test)]
pub(crate) fn test_uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Particles per parallel task of the contact stage's pair loop: a task evaluates the pairs
/// whose first particle is in its block, and a particle with a partner in an earlier block is
/// gathered in a second pass. For the tests that must span several blocks; no API promise.
#[doc(hidden)]
pub use contact::BLOCK as PAIR_BLOCK_PARTICLES;
pub use contact::{LinearContact, LinearContactParams, WallContacts};
pub use energy::{DAMPING, FRICTION, LOCAL_DAMPING, WALL_WORK};
/// The choice of pair-kernel form (the same bits in every form; for benchmarks), shared with
/// the bond kernel of `hfdem-bonds`: see [`hfdem_kernels`].
pub use hfdem_kernels::{pair_kernel, PairKernel, UnsupportedKernel, PAIR_KERNEL_ENV};
pub use integrate::{Gravity, Leapfrog};

use hfdem_core::{Pipeline, PipelineError, Stage, State, TimeStepControl};

/// The standard dry scene: gravity, linear contact, leapfrog.
pub fn dry_pipeline(
    contact: LinearContactParams,
    integrator: Leapfrog,
    control: TimeStepControl,
    state: &mut State,
) -> Result<Pipeline, PipelineError> {
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(Gravity),
        Box::new(LinearContact::new(contact)),
        Box::new(integrator),
    ];
    Pipeline::build(stages, control, state)
}

/// Worker threads of the rayon pool the stages run on (the current pool when called inside
/// `ThreadPool::install`).
pub fn current_threads() -> usize {
    rayon::current_num_threads()
}
