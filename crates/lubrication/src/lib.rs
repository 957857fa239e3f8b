//! # hfdem-lubrication: immersed collisions through a lubrication film
//!
//! Proppant in a fracturing fluid collides through a thin film of fluid: the film dissipates
//! energy, and at low Stokes number particles stop instead of rebounding. This crate provides the
//! [`Lubrication`] stage (phase `Force`), which adds the squeeze-film force to the dry DEM of
//! `hfdem-particles`: list it next to `LinearContact` in the same scene. The [`QuiescentDrag`]
//! stage (phase `Force`, listed after the other force stages) adds the drag and buoyancy of a
//! sphere moving through the fluid at rest, for immersed scenes that want the fluid's resistance
//! outside the film too (module [`drag`]).
//!
//! | stage | phase | model | source |
//! |---|---|---|---|
//! | [`Lubrication`] | Force | squeeze film `F = -6 pi mu R*^2 v_n / max(h, h_min)` for `0 < h < delta`, integrated as a backward-Euler damper | thesis T2.9-T2.11 (`docs/physics.md#squeeze-film`); regularisation as LAMMPS `pair_style lubricate` (inner cut-off) |
//! | [`QuiescentDrag`] | Force | `F = -3 pi mu d v f(Re)`, `f = 1` (Stokes) or `max(1 + 0.15 Re^0.687, 0.44 Re/24)`, `Re = rho_f abs(v) d / mu`; buoyancy `-rho_f V g`; backward Euler at the end-of-step velocity | Stokes 1851; Schiller & Naumann 1933 (thesis T2.19; `docs/physics.md#drag-and-buoyancy`) |
//!
//! ## The model
//!
//! Each particle carries a fluid shell of thickness `delta` (`shell_thickness_m`). While the
//! surface gap `h` of two particles, or of a particle and a wall, is in `(0, delta)`, a force acts
//! along the line of centres (against a wall: along the line from the closest wall point to the
//! centre):
//!
//! ```text
//! F = -c v_n n,   c = 6 pi mu R*^2 / h_eff,   h_eff = max(h, h_min)
//! R* = R1 R2 / (R1 + R2) (particle-particle),   R* = a (particle-wall)
//! ```
//!
//! with `v_n` the normal relative velocity (positive when the gap opens) and `mu` the dynamic
//! viscosity. This is the leading (squeeze) term of the lubrication resistance of two spheres
//! (Reynolds lubrication theory; Brenner 1961 for a sphere and a plane; the `A_sq` term of Ball &
//! Melrose 1997 used by LAMMPS `pair_style lubricate`).
//!
//! **Regularisation.** The `1/h` singularity would forbid contact in finite time. Below `h_min`
//! (`min_gap_m`, the roughness scale of the surfaces) the coefficient is held at its value at
//! `h_min`: `h_eff = max(h, h_min)`, a constant coefficient once the gap is below the roughness.
//! This is the inner cut-off of LAMMPS `pair_style lubricate` ("if less than the minimum gap use
//! the minimum gap instead", `src/FLD/pair_lubricate.cpp`) and the roughness cut-off of the
//! immersed-collision models of Yang & Hunt (2006, Phys. Fluids 18:121506) and Kempe & Fröhlich
//! (2012, J. Fluid Mech. 709:445); DEM lubrication models with a cut-off gap interval are those
//! of Zhang, Noda & Horio (2005, Powder Technol. 158:92) and Tomac & Gutierrez (2013, Granular
//! Matter 15:759). The study's notes suggest `h_min = 1e-3..1e-2 R` (`docs/physics.md#squeeze-film`).
//!
//! **Solid contact.** At `h <= 0` the film stops and the solid contact (the linear spring and
//! optional dashpot of `LinearContact`, listed in the same scene) acts; friction is mobilised
//! there only. The film force is purely normal and central: it never carries friction or torque.
//! Keeping the film off during overlap makes the wet restitution independent of the contact
//! stiffness (an unphysical parameter at that scale), as in Kempe & Fröhlich (2012), whose
//! lubrication force is zero for a negative gap.
//!
//! **Separation.** The squeeze film resists opening as much as closing (`acts_on_separation`,
//! default `true`). With `false` only approaching pairs feel it (a crude model of a cavitating
//! film).
//!
//! ## Integration: the implicit damper
//!
//! The film is a damper whose coefficient grows like `1/h`: an explicit update would be unstable
//! once `c dt / m* > 2` and could reverse the approach velocity. The stage therefore applies the
//! backward-Euler solution of the isolated pair damper `m* du/dt = -c u`:
//!
//! ```text
//! F = -lambda u n,   lambda = c / (1 + c dt / m*),   m* = m1 m2 / (m1 + m2)  (m* = m against a wall)
//! ```
//!
//! which gives the pair, alone, the relative normal velocity `u / (1 + c dt / m*)` after the
//! leapfrog kick: smaller in magnitude, never of the other sign, for any step and any viscosity.
//! For large `c dt / m*` it tends to `F = -m* u / dt` (the film stops the approach in one step)
//! and, with a steady load `F_ext`, to the overdamped velocity `F_ext / c` (backward Euler is
//! L-stable), which is the correct creeping limit.
//!
//! **Why it is dissipative.** Alone in one step, the pair's kinetic energy changes by
//! `m*/2 (u'^2 - u^2)` with `|u'| < |u|`. The energy booked is exactly that loss:
//! `dt lambda u^2 (1 - dt lambda / (2 m*)) >= 0`, because `dt lambda / m* = x / (1 + x) < 1` with
//! `x = c dt / m*`.
//!
//! **Several films on one body.** A particle squeezed between several surfaces would, with each
//! pair treated in isolation, receive several impulses that can together overshoot (two films of
//! large `c dt / m` opposing one motion would reverse it). The stage therefore splits each body's
//! mass among its `n_b` films this step (the mass splitting of parallel contact solvers, Tonge,
//! Benevolenski & Voroshilov 2012, ACM Trans. Graph. 31:105): pair `k` uses
//! `w_k = n_a / m_a + n_b / m_b` in place of `1/m*`. With `u_k` the impulse of film `k` and `G` the
//! film normals, the kinetic-energy change of the kick is `-2 p^T L^{-1} p + p^T G M^-1 G^T p`
//! (`p = dt lambda u`, `L = diag(dt lambda_k)`), and Cauchy-Schwarz over the films of each body gives
//! `p^T G M^-1 G^T p <= sum_k w_k p_k^2 <= p^T L^{-1} p`: the change is at most
//! `-p^T L^{-1} p <= 0`. The split is exact for one film per body (the formula above).
//!
//! **Energy booked.** The ledger account [`LUBRICATION`] (`lubrication_j`, dissipated) gets
//! `dt sum_k lambda_k u_k^2 - dt^2/2 sum_i |F_i|^2 / m_i`, the kinetic energy the film impulses
//! alone remove in the kick (with walls at rest; the work of moving walls goes to
//! `hfdem_particles::WALL_WORK`).
//!
//! ## Step bound
//!
//! The implicit film is stable for any step, so the bound it reports is one of resolution:
//! `dt <= h_min / v_close`, with `v_close` the largest closing speed any pair can have (the two
//! fastest particles' speeds added, or the fastest particle's and the fastest wall's). Multiplied
//! by the pipeline's safety factor, no gap closes by more than that fraction of `h_min` in one step,
//! so the gap is sampled finely where the coefficient is largest (the film's dissipation
//! `int c(h) dh` converges with the step), and a solid contact always starts from an overlap below
//! `h_min` times the factor (a particle never tunnels through the film into a deep overlap, or
//! through a wall). Without viscosity, or when nothing moves, the film reports no bound.
//!
//! The bound follows the speeds, so it relaxes while a colliding pair stops at full compression.
//! With `TimeStepControl::Auto` recomputed every few steps the step then changes inside the solid
//! contact, and `Leapfrog` applies the new step to the half-step velocity of the old one, which
//! costs the contact its second order: in `restitution-wet` a recompute every 10 steps shifted
//! `e/e_dry` by -0.8 % at St = 1000. Impact studies therefore choose the step once, at the
//! approach speed (`recompute_every_steps` very large); granular flows, whose speeds change
//! slowly against the recompute interval, are not concerned.
//!
//! ## Cost
//!
//! `cargo bench -p hfdem-lubrication --bench film`: one step of a dense immersed packing of 10^4
//! spheres (three films per particle), with and without the film, and the film stage alone.
//!
//! ## Neighbours and walls
//!
//! The stage keeps its own Verlet list (`hfdem_particles::neighbors::NeighborGrid` with the skin
//! `delta + margin`) and its own wall candidates, so it composes with `LinearContact` without
//! touching it. Walls are segments and parry2d polylines; at a vertex shared by two candidate
//! features only one film acts (the start vertex belongs to the previous feature, the end vertex
//! to the next one when the centre projects onto it).
//!
//! ## Dimensionless groups
//!
//! Impact Stokes number `St = m v / (6 pi mu a^2)` (binary: `m*`, `R*`). In this model a rigid sphere
//! crossing the film loses the velocity `L v / St`, `L = 1 + ln(delta / h_min)`, on the way in and
//! again on the way out ([`film::rigid_sphere_log_factor`]).
//!
//! ```
//! use hfdem_core::*;
//! use hfdem_lubrication::{Lubrication, LubricationParams};
//! use hfdem_particles::{Gravity, Leapfrog, LinearContact, LinearContactParams};
//! let mut state = State::new(vec![Material::default()]);
//! state.gravity_m_s2 = DVec2::new(0.0, -9.81);
//! let a = 4e-4;
//! let film = LubricationParams { viscosity_pa_s: 0.01, shell_thickness_m: 0.1 * a,
//!     min_gap_m: 1e-3 * a, ..Default::default() };
//! let spec = ParticleSpec { position: DVec2::new(0.0, a + 0.099 * a),
//!     velocity: DVec2::new(0.0, -0.05), spin: 0.0, radius_m: a, material: 0,
//!     shape: ParticleShape::Sphere, fixed: false };
//! state.particles.push(spec, 2650.0);
//! state.walls.push(Wall::segment(DVec2::new(-1e-2, 0.0), DVec2::new(1e-2, 0.0), 0));
//! let stages: Vec<Box<dyn Stage>> = vec![
//!     Box::new(Gravity),
//!     Box::new(LinearContact::new(LinearContactParams::default())),
//!     Box::new(Lubrication::new(film)),
//!     Box::new(Leapfrog::default()),
//! ];
//! let control = TimeStepControl::Auto { safety_factor: 0.2, every_steps: 10 };
//! let mut pipeline = Pipeline::build(stages, control, &mut state).unwrap();
//! pipeline.run_steps(&mut state, 2000).unwrap();
//! // St = 2 a rho v / (9 mu) ~ 1: the film stops the sphere before it can touch the wall
//! assert!(state.particles.position[0].y > a);
//! assert!(state.ledger.value(hfdem_lubrication::LUBRICATION) > 0.0);
//! ```
#![warn(missing_docs)]

pub mod drag;
pub mod film;
mod stage;

pub use drag::{DragLaw, QuiescentDrag, QuiescentDragParams, FLUID_DRAG};
pub use film::LubricationParams;
pub use stage::{Lubrication, LUBRICATION};
