//! PFC-style material genesis (Potyondy & Cundall 2004, sec. 3.1; `docs/physics.md#genesis`):
//!
//! 1. **fill**: radii drawn from the distribution until their area is `(1 - n) W H` (`n` the
//!    target porosity), placed at half size at random non-overlapping positions in the box;
//! 2. **expand**: the radii grow to full size in steps, the assembly (frictionless, local
//!    damping 0.7) relaxing after each;
//! 3. **isotropic stress**: the small stress `sigma_0` (a "locked-in" stress that makes the
//!    packing dense and every contact loaded) is installed. The packing after expansion carries
//!    far more (tens of MPa: the target porosity is denser than the frictionless packing jams
//!    at). With [`StressInstall::Servo`] (the default) the four walls, under servo control,
//!    back off until the stress is within tolerance of `sigma_0` with the packing in
//!    equilibrium. With [`StressInstall::Shrink`] the radii of all particles shrink by one
//!    factor per round, walls held, until the stress is within 1.2 `sigma_0` (Potyondy &
//!    Cundall 2004, sec. 3.1, step 2: the radii "are changed uniformly"), and the servo walls
//!    then finish; [`StressInstall::ShrinkDirect`] takes the floaters up straight from the
//!    shrunk packing (the servo walls finish at the end of step 4);
//! 4. **floaters**: particles with fewer than `min_contacts` particle contacts grow in steps of
//!    2 % (at most to 1.5 times their drawn radius) until they have enough, as in PFC's floater
//!    elimination; the stress is then brought back to `sigma_0` as in step 3, the servo walls
//!    finishing with both axes in tolerance and the packing in equilibrium.
//!
//! Why `Shrink`: walls that back off from tens of MPa unload the box from its edges. A box of
//! a few thousand disks or more then flows for a long time (its stress stays anisotropic and its
//! unbalanced force ratio above 1e-2 for 2e5 steps: 4,660 disks fail after 190 s) and never
//! meets the equilibrium criterion. Shrinking unloads every contact at once and the packing keeps
//! its structure: the study's fine 30 x 60 cm block (18,631 disks) takes 113,550 steps, about
//! 195 s of one core with `Shrink`, and 44,550 steps, about 80 s, with `ShrinkDirect` (release
//! build; `docs/benchmarks.md`, "Genesis speed"). At the end the
//! shrinks (1-3 % of the radii in all) are undone by scaling the whole packing, positions,
//! radii and box, by the inverse factor: with `k_n = 2 E_c t` a 2D packing's stresses do not
//! depend on its length scale, so it keeps its stress and the drawn radii, in a box a little
//! larger than `W x H` (as walls that back off leave it).
//!
//! The two give packings of the same porosity, coordination (3.3-3.4 contacts per disk) and
//! floater fraction (12-13 %), but not the same rock: on the study's 5 lab specimens
//! (285 disks, 12 across) `Shrink` gave UCS 12.0 MPa against 9.3 and sigma_t 3.65 against
//! 3.80 MPa, and on 3 hydrofrac blocks breakdown pressures 0.6-2.5 MPa higher; at 23 disks
//! across the two agree to 3 digits (UCS 11.69 MPa, sigma_t 3.43 MPa). The study's cases keep
//! `Servo`,
//! the protocol their references were checked with.
//!
//! Two things make `ShrinkDirect` cheaper than `Shrink` (it came with specimen file version 2;
//! `Shrink` and `Servo` packings are those of version 1, bit for bit, and keep every measured
//! figure of the hydraulic and lab cases; `ShrinkDirect` makes other packings of the same
//! criteria, so a case moves to it only with its figures measured again):
//!
//! - no servo between the shrink and floater elimination. Floaters grow with the walls held,
//!   which takes the packing from `sigma_0` back to about 200 `sigma_0` (20 MPa in the fine
//!   block), so the equilibrium at `sigma_0` that a servo there waited for (43,650 steps of the
//!   fine block: a frictionless packing creeps towards it) did not survive into the specimen.
//!   The stress, its tolerance and the equilibrium are required once, at the end, as before;
//!   the floaters are counted on the shrunk packing (within 1.2 `sigma_0`, relaxed);
//! - the time step at [`SHRINK_SAFETY_FACTOR`] (0.8, PFC's default) instead of 0.5 of the
//!   bound `min sqrt(m_i / sum k_n)`. That bound has a margin of its own: for the normal
//!   springs Gershgorin's theorem gives the leapfrog's limit `2 / omega_max >= sqrt(2)
//!   sqrt(m_i / sum k_n)`; the shear springs (`k_s = k_n / 2.5`) and the rotations take part
//!   of it, and genesis has no friction or dashpots. The bound is recomputed every 50 steps as
//!   before; the fine block and the tests' boxes run stably at 0.8. `Servo` and `Shrink` keep
//!   0.5, so their packings keep their bits.
//!
//! Bonds are not part of the packing: they are installed on the loaded packing by the test that
//! uses it (`hfdem_bonds::install_bonds`), so one packing serves every bond calibration.
//! Everything is seeded: the same parameters give the same packing bits on any thread count.
//!
//! Contact stiffness during genesis: the particles get the PFC2D contact-modulus stiffness
//! `k_n = 2 E_c t` (`t = 1 m`, so that two particles in series give `E_c t`), `k_s = k_n / 2.5`,
//! no friction; the walls get the same `k_n`.

use crate::frame::{read_frame, AxisControl, FrameWalls, LoadFrame};
use crate::radii::RadiusDistribution;
use hfdem_core::{
    DVec2, Material, ParticleShape, ParticleSpec, Pipeline, StageKey, StageList, State,
    TimeStepControl, BOND_THICKNESS_M,
};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How genesis brings the packing after expansion (tens of MPa) down to the isotropic stress
/// `sigma_0` (module docs, step 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum StressInstall {
    /// The four walls, under servo control, back off until the packing carries `sigma_0` in
    /// equilibrium (`docs/physics.md#genesis`, step 3: a small isotropic stress installed by servo walls).
    /// Boxes of a few thousand disks do not settle this way (2,051 did, 4,660 did not): use
    /// `Shrink`.
    #[default]
    Servo,
    /// The radii of all particles shrink by one factor per round, walls held, to within
    /// 1.2 `sigma_0` (Potyondy & Cundall 2004, sec. 3.1, step 2: the radii "are changed
    /// uniformly"); the servo walls then install `sigma_0` in equilibrium, floater elimination
    /// follows, and a second shrink and the servo walls finish. Settles boxes of any size; the
    /// shrinks are undone at the end by scaling the whole packing. The packings of every
    /// hydraulic figure in `docs/physics.md` were made this way (specimen file version 1).
    Shrink,
    /// `Shrink` without the servo between the first shrink and floater elimination (Potyondy &
    /// Cundall's order: stress, then floaters) and at 0.8 of the step bound instead of 0.5
    /// (module docs): the study's fine block in 44,550 steps instead of 113,550, a different
    /// packing of the same criteria (porosity, final stress and equilibrium, floaters).
    ShrinkDirect,
}

/// Genesis parameters of a rectangular specimen (SI units). Disk specimens (Brazilian tests)
/// are cut from a square packing by the test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GenesisParams {
    /// Box width `W`, m (> 4 R_max).
    pub width_m: f64,
    /// Box height `H`, m (> 4 R_max).
    pub height_m: f64,
    /// Radius distribution.
    pub radii: RadiusDistribution,
    /// Target porosity after expansion `n`, in [0.08, 0.5] (PFC2D rock: 0.16).
    pub porosity: f64,
    /// Isotropic stress installed by the servo walls, Pa (> 0; PFC: about 1 % of the UCS).
    pub isotropic_stress_pa: f64,
    /// How the isotropic stress is installed (module docs, step 3).
    pub stress_install: StressInstall,
    /// Relative tolerance of the installed stress on each axis, in (0, 0.2].
    pub stress_tolerance: f64,
    /// Least number of particle contacts of a non-floater (0 to 6; PFC: 3).
    pub min_contacts: u32,
    /// Contact modulus `E_c` of genesis, Pa (> 0): particle `k_n = 2 E_c t`.
    pub contact_modulus_pa: f64,
    /// Particle density, kg/m^3 (> 0).
    pub density_kg_m3: f64,
    /// Seed of the radii and the positions.
    pub seed: u64,
}

impl Default for GenesisParams {
    fn default() -> Self {
        Self {
            width_m: 0.05,
            height_m: 0.1,
            radii: RadiusDistribution::default(),
            porosity: 0.16,
            isotropic_stress_pa: 0.1e6,
            stress_install: StressInstall::Servo,
            stress_tolerance: 0.01,
            min_contacts: 3,
            contact_modulus_pa: 7e9,
            density_kg_m3: 2630.0,
            seed: 1,
        }
    }
}

/// Errors of genesis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenesisError {
    /// A parameter is outside its valid range.
    #[error("genesis.{field} = {value}, valid range {range}")]
    Parameter {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Valid range.
        range: String,
    },
    /// The particles could not be placed at half size.
    #[error("genesis could not place particle {index} of {count} without overlap after {attempts} attempts; raise genesis.porosity or enlarge the box")]
    Placement {
        /// Index of the particle that found no room.
        index: usize,
        /// Particles to place.
        count: usize,
        /// Attempts made.
        attempts: usize,
    },
    /// The dynamics failed (an unstable run).
    #[error("genesis, {phase}: {message}")]
    Dynamics {
        /// Which phase.
        phase: &'static str,
        /// The pipeline's diagnostic.
        message: String,
    },
    /// The servo did not reach the isotropic stress in equilibrium.
    #[error("genesis, servo: the stress did not settle at {target_pa:.4e} Pa within {steps} steps (last sigma_x = {sx:.4e}, sigma_y = {sy:.4e} Pa, unbalanced force ratio {unbalanced:.2e}, needed < 1e-2); {advice}")]
    Servo {
        /// Target stress.
        target_pa: f64,
        /// Steps run.
        steps: u64,
        /// Last x stress.
        sx: f64,
        /// Last y stress.
        sy: f64,
        /// Last unbalanced force ratio.
        unbalanced: f64,
        /// What to change, for the criterion that failed.
        advice: &'static str,
    },
}

/// One disk of a packing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PackedDisk {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub r: f64,
}

/// A packed specimen: the disks under the installed isotropic stress and the box that held them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Packing {
    /// Lower-left corner of the box (the inner faces of the left and bottom walls), m.
    pub box_low_m: DVec2,
    /// Box size at the end of genesis, m.
    pub box_size_m: DVec2,
    /// Porosity of the box, `1 - sum(pi r^2) / (W H)`.
    pub porosity: f64,
    /// Stress on the x and y walls at the end, Pa.
    pub stress_pa: DVec2,
    /// Particles left with fewer than `min_contacts` particle contacts.
    pub floaters: usize,
    /// Such particles before floater elimination (after the isotropic stress; 0 in files
    /// written before it was recorded).
    #[serde(default)]
    pub floaters_before_elimination: usize,
    /// Mechanical steps genesis took.
    pub steps: u64,
    /// The disks.
    pub disks: Vec<PackedDisk>,
}

impl Packing {
    /// Adds the disks to `state` (at rest, material `material`, density `density_kg_m3`);
    /// returns the index of the first.
    pub fn push_into(&self, state: &mut State, material: u16, density_kg_m3: f64) -> usize {
        let first = state.particles.len();
        state.particles.reserve(self.disks.len());
        for d in &self.disks {
            state.particles.push(
                ParticleSpec {
                    position: DVec2::new(d.x, d.y),
                    velocity: DVec2::ZERO,
                    spin: 0.0,
                    radius_m: d.r,
                    material,
                    shape: ParticleShape::Disk,
                    fixed: false,
                },
                density_kg_m3,
            );
        }
        first
    }

    /// Smallest radius of the disks, m.
    pub fn min_radius_m(&self) -> f64 {
        self.disks.iter().map(|d| d.r).fold(f64::INFINITY, f64::min)
    }
}

/// Phases reported to the progress callback of [`generate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GenesisPhase {
    /// Radius expansion.
    Expand,
    /// Isotropic stress installation.
    Servo,
    /// Floater elimination.
    Floaters,
}

fn param(field: &'static str, value: f64, ok: bool, range: &str) -> Result<(), GenesisError> {
    if ok {
        Ok(())
    } else {
        Err(GenesisError::Parameter {
            field,
            value,
            range: range.to_string(),
        })
    }
}

impl GenesisParams {
    /// Checks every field against its valid range.
    pub fn validate(&self) -> Result<(), GenesisError> {
        let r = &self.radii;
        param(
            "radii.min_radius_m",
            r.min_radius_m,
            r.min_radius_m > 0.0 && r.min_radius_m.is_finite(),
            "> 0 m",
        )?;
        param(
            "radii.radius_ratio",
            r.radius_ratio,
            (1.0..=10.0).contains(&r.radius_ratio),
            "[1, 10]",
        )?;
        let min_side = 4.0 * r.max_radius_m();
        let side = format!("> 4 R_max = {min_side:.4e} m");
        param(
            "width_m",
            self.width_m,
            self.width_m > min_side && self.width_m.is_finite(),
            &side,
        )?;
        param(
            "height_m",
            self.height_m,
            self.height_m > min_side && self.height_m.is_finite(),
            &side,
        )?;
        param(
            "porosity",
            self.porosity,
            (0.08..=0.5).contains(&self.porosity),
            "[0.08, 0.5]",
        )?;
        param(
            "isotropic_stress_pa",
            self.isotropic_stress_pa,
            self.isotropic_stress_pa > 0.0 && self.isotropic_stress_pa.is_finite(),
            "> 0 Pa",
        )?;
        param(
            "stress_tolerance",
            self.stress_tolerance,
            self.stress_tolerance > 0.0 && self.stress_tolerance <= 0.2,
            "(0, 0.2]",
        )?;
        param(
            "min_contacts",
            self.min_contacts as f64,
            self.min_contacts <= 6,
            "0 to 6",
        )?;
        param(
            "contact_modulus_pa",
            self.contact_modulus_pa,
            self.contact_modulus_pa > 0.0 && self.contact_modulus_pa.is_finite(),
            "> 0 Pa",
        )?;
        param(
            "density_kg_m3",
            self.density_kg_m3,
            self.density_kg_m3 > 0.0 && self.density_kg_m3.is_finite(),
            "> 0 kg/m^3",
        )?;
        Ok(())
    }

    /// The particle material of genesis (no friction).
    pub fn material(&self) -> Material {
        let kn = 2.0 * self.contact_modulus_pa * BOND_THICKNESS_M;
        Material {
            density_kg_m3: self.density_kg_m3,
            normal_stiffness_n_m: kn,
            shear_stiffness_n_m: kn / 2.5,
            friction: 0.0,
        }
    }
}

/// Radii at full size, drawn until their area reaches `(1 - n) W H`, largest first.
fn draw_radii(p: &GenesisParams, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let target = (1.0 - p.porosity) * p.width_m * p.height_m;
    let mut radii = Vec::new();
    let mut area = 0.0;
    while area < target {
        let r = p.radii.sample(rng);
        area += std::f64::consts::PI * r * r;
        radii.push(r);
    }
    radii.sort_by(|a, b| b.total_cmp(a));
    radii
}

/// Random sequential placement at `scale` of the full radii without overlap.
fn place(
    p: &GenesisParams,
    radii: &[f64],
    scale: f64,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<DVec2>, GenesisError> {
    let cell = 2.0 * scale * p.radii.max_radius_m();
    let nx = ((p.width_m / cell).ceil() as usize).max(1);
    let ny = ((p.height_m / cell).ceil() as usize).max(1);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut pos: Vec<DVec2> = Vec::with_capacity(radii.len());
    let attempts = 20_000;
    for (k, &r0) in radii.iter().enumerate() {
        let r = scale * r0;
        let mut placed = false;
        for _ in 0..attempts {
            let c = DVec2::new(
                rng.random_range(r..p.width_m - r),
                rng.random_range(r..p.height_m - r),
            );
            let (cx, cy) = (
                ((c.x / cell) as usize).min(nx - 1),
                ((c.y / cell) as usize).min(ny - 1),
            );
            let mut free = true;
            'cells: for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    for &q in &grid[gy * nx + gx] {
                        let q = q as usize;
                        if pos[q].distance(c) < r + scale * radii[q] {
                            free = false;
                            break 'cells;
                        }
                    }
                }
            }
            if free {
                grid[cy * nx + cx].push(k as u32);
                pos.push(c);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(GenesisError::Placement {
                index: k,
                count: radii.len(),
                attempts,
            });
        }
    }
    Ok(pos)
}

/// Mean net force on the free particles over the mean contact force (PFC's "mean unbalanced
/// force ratio"); 0 when nothing touches. The mean contact force is taken over the force
/// carriers between particles: every touching contact and every intact parallel bond (a bonded
/// touching pair counts twice, once per carrier; a packing without bonds is unchanged). Read
/// after a step (the forces of that step).
pub fn unbalanced_force_ratio(state: &State) -> f64 {
    let p = &state.particles;
    let c = &state.contacts;
    let (mut fc, mut nc) = (0.0, 0usize);
    for k in 0..c.len() {
        if c.overlap_m[k] > 0.0 {
            fc += c.force_on_j_n[k].length();
            nc += 1;
        }
    }
    let b = &state.bonds;
    for k in 0..b.len() {
        if b.intact[k] {
            fc += b.force_on_j_n[k].length();
            nc += 1;
        }
    }
    if nc == 0 {
        return 0.0;
    }
    let (mut fp, mut np) = (0.0, 0usize);
    for i in 0..p.len() {
        if p.inv_mass[i] > 0.0 {
            fp += p.force[i].length();
            np += 1;
        }
    }
    (fp / np.max(1) as f64) / (fc / nc as f64)
}

/// Particle-particle contacts (overlapping pairs) of each particle, from the contact list.
pub fn contact_counts(state: &State) -> Vec<u32> {
    let mut n = vec![0u32; state.particles.len()];
    let c = &state.contacts;
    for k in 0..c.len() {
        if c.overlap_m[k] > 0.0 {
            n[c.i[k] as usize] += 1;
            n[c.j[k] as usize] += 1;
        }
    }
    n
}

/// PFC local damping of every genesis phase.
const GENESIS_LOCAL_DAMPING: f64 = 0.7;

/// Safety factor of the automatic time step of a [`StressInstall::Servo`] or
/// [`StressInstall::Shrink`] genesis (the default of the pipeline's examples and the
/// scenarios).
const SERVO_SAFETY_FACTOR: f64 = 0.5;

/// Safety factor of the automatic time step of a [`StressInstall::ShrinkDirect`] genesis
/// (module docs): PFC's default fraction of the critical step.
pub const SHRINK_SAFETY_FACTOR: f64 = 0.8;

impl StressInstall {
    /// Safety factor of the automatic time step genesis runs with (module docs).
    pub fn safety_factor(self) -> f64 {
        match self {
            StressInstall::Servo | StressInstall::Shrink => SERVO_SAFETY_FACTOR,
            StressInstall::ShrinkDirect => SHRINK_SAFETY_FACTOR,
        }
    }

    /// Whether the servo walls also install `sigma_0` before floater elimination (module docs,
    /// steps 3 and 4): `Servo` and `Shrink` do; `ShrinkDirect` goes from its shrink to the
    /// floaters, and its servo walls run once, at the end.
    pub fn servo_before_floaters(self) -> bool {
        self != StressInstall::ShrinkDirect
    }

    /// Whether the radii shrink uniformly to the stress (`Shrink`, `ShrinkDirect`).
    pub fn shrinks(self) -> bool {
        self != StressInstall::Servo
    }
}

/// Most rounds of the uniform shrink (each lowers the stress about 2.5 times: 25 rounds come
/// down from 1e10 x the target).
const SHRINK_ROUNDS: usize = 25;

struct Run {
    state: State,
    walls: FrameWalls,
    /// The frame's controls for the next pipeline.
    controls: [AxisControl; 2],
    /// The frame stage of the pipeline last built.
    frame: Option<StageKey<LoadFrame>>,
    steps: u64,
    skin_m: f64,
    /// Product of the shrink factors so far (1 before any shrink).
    shrunk: f64,
    /// Safety factor of the automatic time step ([`StressInstall::safety_factor`]).
    safety_factor: f64,
}

impl Run {
    fn pipeline(&mut self, phase: &'static str) -> Result<Pipeline, GenesisError> {
        let mut stages = StageList::new();
        stages.add(LinearContact::new(LinearContactParams {
            skin_m: self.skin_m,
            ..Default::default()
        }));
        stages.add(Leapfrog {
            local_damping: GENESIS_LOCAL_DAMPING,
            ..Leapfrog::default()
        });
        self.frame =
            Some(stages.add(LoadFrame::new(self.walls, DVec2::ZERO).with_controls(self.controls)));
        let control = TimeStepControl::Auto {
            safety_factor: self.safety_factor,
            every_steps: 50,
        };
        Pipeline::build(stages, control, &mut self.state).map_err(|e| GenesisError::Dynamics {
            phase,
            message: e.to_string(),
        })
    }

    fn steps(
        &mut self,
        pipe: &mut Pipeline,
        n: u64,
        phase: &'static str,
    ) -> Result<(), GenesisError> {
        pipe.run_steps(&mut self.state, n)
            .map_err(|e| GenesisError::Dynamics {
                phase,
                message: e.to_string(),
            })?;
        self.steps += n;
        Ok(())
    }

    /// Runs in blocks until the unbalanced force ratio is below `ratio` (at least `min` steps,
    /// at most `max`).
    fn relax(
        &mut self,
        pipe: &mut Pipeline,
        ratio: f64,
        min: u64,
        max: u64,
        phase: &'static str,
    ) -> Result<(), GenesisError> {
        let block = 100;
        let mut done = 0;
        while done < max {
            self.steps(pipe, block, phase)?;
            done += block;
            if done >= min && unbalanced_force_ratio(&self.state) < ratio {
                break;
            }
        }
        Ok(())
    }

    /// Runs `block` steps and returns the sum of their wall stresses `(sigma_x, sigma_y)`, Pa
    /// (callers average it: one step's reading rattles with the particles).
    fn stress_sum(
        &mut self,
        pipe: &mut Pipeline,
        block: u64,
        phase: &'static str,
    ) -> Result<DVec2, GenesisError> {
        let mut s = DVec2::ZERO;
        for _ in 0..block {
            self.steps(pipe, 1, phase)?;
            s += read_frame(&self.state, &self.walls, DVec2::ZERO).stress_pa;
        }
        Ok(s)
    }

    /// Step 3a (module docs): walls held, shrinks every radius by one factor per round until
    /// the packing carries less than 1.2 `sigma_0` (the servo walls do the rest), for at most
    /// [`SHRINK_ROUNDS`] rounds. Does nothing to a packing that already carries less.
    fn shrink_to_stress(
        &mut self,
        p: &GenesisParams,
        phase: &'static str,
    ) -> Result<(), GenesisError> {
        let target = p.isotropic_stress_pa;
        self.controls = [AxisControl::Hold; 2];
        for _ in 0..SHRINK_ROUNDS {
            let mut pipe = self.pipeline(phase)?;
            self.relax(&mut pipe, 1e-2, 200, 4000, phase)?;
            let block = 50;
            let sum = self.stress_sum(&mut pipe, block, phase)?;
            let sigma = 0.5 * (sum.x + sum.y) / block as f64;
            if sigma < 1.2 * target {
                break;
            }
            // m: mean overlap over mean centre distance of the particle contacts. Scaling every
            // radius by f lowers each overlap by (1 - f) (r_i + r_j), so f = 1 - m takes the
            // mean overlap to zero. The round removes 0.9 of the excess over the target's share
            // of it; the packing re-settles and carries about 0.4 of the stress it had, so a
            // few rounds reach the target from above without overshooting into a loose packing.
            let (c, pr) = (&self.state.contacts, &self.state.particles);
            let (mut overlap, mut reach) = (0.0, 0.0);
            for k in 0..c.len() {
                if c.overlap_m[k] > 0.0 {
                    overlap += c.overlap_m[k];
                    reach += pr.radius[c.i[k] as usize] + pr.radius[c.j[k] as usize];
                }
            }
            if reach <= 0.0 {
                break;
            }
            let m = overlap / reach;
            let f = 1.0 - 0.9 * m * (1.0 - target / sigma);
            for i in 0..self.state.particles.len() {
                let r = self.state.particles.radius[i] * f;
                self.state.particles.set_radius(i, r, p.density_kg_m3);
            }
            self.shrunk *= f;
        }
        Ok(())
    }

    /// Puts both axes of the frame in `pipe` under the isotropic servo to `sigma_0`.
    fn set_servo(&mut self, pipe: &mut Pipeline, p: &GenesisParams) {
        // at most 0.2 % of the smallest radius per step at the walls
        let max_rate = 0.004 * p.radii.min_radius_m
            / (self.state.clock.dt_s.max(1e-300) * p.width_m.max(p.height_m));
        self.controls = [AxisControl::ServoMean {
            stress_pa: p.isotropic_stress_pa,
            max_strain_rate_1_s: max_rate,
        }; 2];
        if let Some(frame) = self.frame {
            let f = pipe.get_mut(frame);
            for (axis, &c) in self.controls.iter().enumerate() {
                f.set(axis, c);
            }
        }
    }

    /// Servo to the isotropic stress until both axes are within tolerance and the assembly is
    /// in equilibrium.
    fn servo(
        &mut self,
        pipe: &mut Pipeline,
        p: &GenesisParams,
        max: u64,
    ) -> Result<(), GenesisError> {
        self.set_servo(pipe, p);
        let target = p.isotropic_stress_pa;
        let block = 50;
        let mut done = 0;
        let mut calm = 0;
        loop {
            // the block's mean stress: one step's reading rattles with the particles
            let s = self.stress_sum(pipe, block, "servo")? / block as f64;
            done += block;
            let unbalanced = unbalanced_force_ratio(&self.state);
            let stress_ok = (0.5 * (s.x + s.y) / target - 1.0).abs() < p.stress_tolerance;
            let ok = stress_ok && unbalanced < 1e-2;
            calm = if ok { calm + 1 } else { 0 };
            // settled: in tolerance at four checks in a row
            if calm >= 4 {
                break;
            }
            if done >= max {
                return Err(GenesisError::Servo {
                    target_pa: target,
                    steps: done,
                    sx: s.x,
                    sy: s.y,
                    unbalanced,
                    advice: if stress_ok {
                        // seen with Servo in boxes of a few thousand disks and more
                        "the stress is within genesis.stress_tolerance but the packing is not in \
                         equilibrium: the frictionless packing still flows; set \
                         genesis.stress_install = Shrink (settles boxes of any size), or generate \
                         a smaller box and tile it (hfdem_specimen::tile_mirrored)"
                    } else {
                        "raise genesis.stress_tolerance or lower genesis.isotropic_stress_pa"
                    },
                });
            }
        }
        Ok(())
    }
}

/// Runs genesis (see the module docs). `progress(phase, fraction)` is called as it goes.
pub fn generate(
    p: &GenesisParams,
    mut progress: impl FnMut(GenesisPhase, f64),
) -> Result<Packing, GenesisError> {
    p.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let radii = draw_radii(p, &mut rng);
    let start_scale = 0.5;
    let pos = place(p, &radii, start_scale, &mut rng)?;
    let mut state = State::new(vec![p.material(), p.material()]);
    state.gravity_m_s2 = DVec2::ZERO;
    for (c, &r) in pos.iter().zip(&radii) {
        state.particles.push(
            ParticleSpec {
                position: *c,
                velocity: DVec2::ZERO,
                spin: 0.0,
                radius_m: start_scale * r,
                material: 0,
                shape: ParticleShape::Disk,
                fixed: false,
            },
            p.density_kg_m3,
        );
    }
    let walls = FrameWalls::add_box(
        &mut state,
        DVec2::ZERO,
        DVec2::new(p.width_m, p.height_m),
        0.25 * p.width_m.max(p.height_m),
        1,
    );
    let mut run = Run {
        state,
        walls,
        controls: [AxisControl::default(); 2],
        frame: None,
        steps: 0,
        skin_m: 0.2 * p.radii.min_radius_m,
        shrunk: 1.0,
        safety_factor: p.stress_install.safety_factor(),
    };
    // 2. expansion, in 12 geometric steps
    let increments = 12;
    for k in 1..=increments {
        let s = start_scale * (1.0 / start_scale).powf(k as f64 / increments as f64);
        for (i, &r) in radii.iter().enumerate() {
            run.state.particles.set_radius(i, s * r, p.density_kg_m3);
        }
        let mut pipe = run.pipeline("expansion")?;
        run.relax(&mut pipe, 1e-2, 200, 4000, "expansion")?;
        progress(GenesisPhase::Expand, k as f64 / increments as f64);
    }
    // 3. isotropic stress: servo walls, or a uniform shrink (whose servo walls run once, at the
    // end of step 4: module docs)
    if p.stress_install.shrinks() {
        run.shrink_to_stress(p, "isotropic stress (shrink)")?;
    }
    if p.stress_install.servo_before_floaters() {
        let mut pipe = run.pipeline("servo")?;
        run.servo(&mut pipe, p, 200_000)?;
    }
    progress(GenesisPhase::Servo, 1.0);
    // 4. floater elimination
    // (from the radii after the shrink; the cap is 1.5 x the drawn radius, shrunk as the rest)
    let mut grown: Vec<f64> = run.state.particles.radius.clone();
    let cap = 1.5 * run.shrunk;
    let rounds = 25;
    // the walls stand still while floaters grow (step 3's means bring the stress back
    // afterwards)
    run.controls = [AxisControl::Hold; 2];
    let floaters_before = contact_counts(&run.state)
        .iter()
        .filter(|&&c| c < p.min_contacts)
        .count();
    for round in 0..rounds {
        let counts = contact_counts(&run.state);
        let mut changed = false;
        for i in 0..grown.len() {
            if counts[i] < p.min_contacts && grown[i] < cap * radii[i] {
                grown[i] = (grown[i] * 1.02).min(cap * radii[i]);
                run.state.particles.set_radius(i, grown[i], p.density_kg_m3);
                changed = true;
            }
        }
        if !changed {
            break;
        }
        let mut pipe = run.pipeline("floater elimination")?;
        run.relax(&mut pipe, 1e-2, 200, 2000, "floater elimination")?;
        progress(GenesisPhase::Floaters, (round + 1) as f64 / rounds as f64);
    }
    if p.stress_install.shrinks() {
        run.shrink_to_stress(p, "floater elimination (shrink)")?;
    }
    let mut pipe = run.pipeline("servo")?;
    run.servo(&mut pipe, p, 200_000)?;
    progress(GenesisPhase::Floaters, 1.0);
    let counts = contact_counts(&run.state);
    let floaters = counts.iter().filter(|&&c| c < p.min_contacts).count();
    let reading = read_frame(&run.state, &run.walls, DVec2::ZERO);
    let st = &run.state;
    let left = st.walls.list[walls.x.unwrap().low as usize].feature(0).0.x;
    let bottom = st.walls.list[walls.y.unwrap().low as usize].feature(0).0.y;
    let area: f64 = st
        .particles
        .radius
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum();
    // undo the shrinks by scaling the whole packing (positions about the lower-left corner,
    // radii, box) by 1 / shrunk: in 2D with k_n = 2 E_c t a contact's force scales with the
    // length and the lengths it spreads over with it, so every stress stays as it is and the
    // radii are the drawn ones again; the box ends larger than W x H, as walls that back off
    // leave it. (Nothing to undo, and no bit changed, without a shrink.)
    let low = DVec2::new(left, bottom);
    let unit = 1.0 / run.shrunk;
    let scale = |v: DVec2| {
        if run.shrunk == 1.0 {
            v
        } else {
            low + (v - low) * unit
        }
    };
    let scale_len = |r: f64| if run.shrunk == 1.0 { r } else { r * unit };
    let size = DVec2::new(scale_len(reading.size_m.x), scale_len(reading.size_m.y));
    let area = scale_len(scale_len(area));
    Ok(Packing {
        box_low_m: low,
        box_size_m: size,
        porosity: 1.0 - area / (size.x * size.y),
        stress_pa: reading.stress_pa,
        floaters,
        floaters_before_elimination: floaters_before,
        steps: run.steps,
        disks: (0..st.particles.len())
            .map(|i| {
                let c = scale(st.particles.position[i]);
                PackedDisk {
                    x: c.x,
                    y: c.y,
                    r: scale_len(st.particles.radius[i]),
                }
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Servo` and `Shrink` keep the step and the servo before the floaters of specimen
    /// version 1 (their packings keep their bits); `ShrinkDirect` runs at PFC's 0.8, below
    /// the leapfrog's limit for the normal springs, `sqrt(2)` in units of the per-particle
    /// bound `sqrt(m / sum k_n)` (module docs), and goes from the shrink to the floaters.
    #[test]
    fn each_install_has_its_step_and_its_servo() {
        for kept in [StressInstall::Servo, StressInstall::Shrink] {
            assert_eq!(kept.safety_factor(), 0.5);
            assert!(kept.servo_before_floaters());
        }
        assert!(!StressInstall::Servo.shrinks());
        let direct = StressInstall::ShrinkDirect;
        assert_eq!(direct.safety_factor(), SHRINK_SAFETY_FACTOR);
        assert!(direct.safety_factor() > 0.5 && direct.safety_factor() < 2f64.sqrt());
        assert!(!direct.servo_before_floaters());
        assert!(direct.shrinks() && StressInstall::Shrink.shrinks());
    }
}
