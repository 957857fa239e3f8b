//! The scenario file format (RON). Every field has a unit in its name where it has one; the
//! valid ranges are checked by [`Scenario::validate`]. See `docs/scenario-format.md`.

use hfdem_bonds::ParallelBondParams;
use hfdem_core::{DVec2, Material, ParticleShape};
use hfdem_specimen::GenesisParams;
use serde::{Deserialize, Serialize};

/// A scenario: the common physics settings plus the case-specific set-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// One line saying what the case checks.
    pub description: String,
    /// Seed of every random choice of the case.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Gravitational acceleration, m/s^2.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: DVec2,
    /// Particle (and wall) material.
    #[serde(default)]
    pub material: Material,
    /// Linear contact model settings.
    #[serde(default)]
    pub contact: ContactSettings,
    /// Integrator settings.
    #[serde(default)]
    pub integrator: IntegratorSettings,
    /// Time-step settings.
    #[serde(default)]
    pub time: TimeSettings,
    /// Recording interval in steps when the run is recorded (`--record`), >= 1.
    #[serde(default = "default_record_every")]
    pub record_every_steps: u64,
    /// The resolution ladder of `cargo xtask converge` (none: the case has no ladder).
    #[serde(default)]
    pub convergence: Option<Ladder>,
    /// The case and its own parameters.
    pub setup: Setup,
}

/// A ladder of resolutions for `cargo xtask converge`: the case runs once per level, and each
/// metric's relative error against its reference is reported against the wall time, with the
/// observed order of convergence in `parameter` between consecutive levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ladder {
    /// Dotted path of the resolution parameter h (e.g. `time.safety_factor`): its value in each
    /// level's resolved scenario is the h of the observed order
    /// `ln(e_k / e_(k+1)) / ln(h_k / h_(k+1))`.
    pub parameter: String,
    /// The levels, coarse to fine (at least 2).
    pub levels: Vec<Level>,
}

/// One level of a [`Ladder`]: `--set`-style assignments applied on top of the scenario, e.g.
/// `["time.safety_factor=0.004"]`.
pub type Level = Vec<String>;

fn default_record_every() -> u64 {
    1000
}

fn default_seed() -> u64 {
    1
}

fn default_gravity() -> DVec2 {
    DVec2::new(0.0, -9.81)
}

/// Linear contact settings (see `hfdem_particles::LinearContactParams`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactSettings {
    /// Normal viscous damping ratio beta in [0, 1).
    pub damping_ratio: f64,
    /// Shear viscous damping ratio in [0, 1).
    pub shear_damping_ratio: f64,
    /// Verlet skin in m (> 0), or null for 0.2 x the smallest radius.
    pub skin_m: Option<f64>,
}

impl Default for ContactSettings {
    fn default() -> Self {
        Self {
            damping_ratio: 0.0,
            shear_damping_ratio: 0.0,
            skin_m: None,
        }
    }
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorSettings {
    /// PFC local damping alpha in [0, 1).
    pub local_damping: f64,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        Self { local_damping: 0.0 }
    }
}

/// Time-step settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeSettings {
    /// Fraction of the critical step, in (0, 1].
    pub safety_factor: f64,
    /// A fixed step in s (> 0) instead of the automatic one.
    pub dt_s: Option<f64>,
    /// How often the automatic step is recomputed, in steps (>= 1).
    pub recompute_every_steps: u64,
}

impl Default for TimeSettings {
    fn default() -> Self {
        Self {
            safety_factor: 0.2,
            dt_s: None,
            recompute_every_steps: 100,
        }
    }
}

/// The study cases and their parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Setup {
    /// A particle dropped on a wall; restitution against `exp(-pi b / sqrt(1 - b^2))`.
    RestitutionDry(RestitutionDry),
    /// An oblique frictional collision of two particles; momentum and energy balance.
    CollisionPair(CollisionPair),
    /// Particles poured into a box and settled; packing fraction and coordination.
    GravityPacking(GravityPacking),
    /// A particle sliding, then rolling, down an inclined polyline wall.
    RoughWallSlide(RoughWallSlide),
    /// A sand sphere dropped on a wall through a viscous fluid; e(St) against the literature.
    RestitutionWet(RestitutionWet),
    /// Two spheres colliding head on in a viscous fluid; e against the binary Stokes number.
    TwoSphereCollision(TwoSphereCollision),
    /// A bonded specimen pulled apart by its grips: the direct tensile strength.
    DirectTension(DirectTension),
    /// A bonded specimen compressed between platens: UCS, Young's modulus, Poisson's ratio.
    Ucs(Ucs),
    /// Confined compression at several confinements: peak strengths and Mohr-Coulomb fit.
    Biaxial(Biaxial),
    /// A bonded disk split between platens: Brazilian strength, size effect, toughness.
    Brazilian(Brazilian),
    /// Steady flow through a bonded specimen: network permeability (Darcy), and the exact check
    /// on a hexagonal packing.
    DarcyPermeability(DarcyPermeability),
    /// Fluid injected into a borehole in confined bonded granite: breakdown and the fracture.
    Hydrofrac(Hydrofrac),
    /// The study's viscosity x aperture sweep of `Hydrofrac`, run in parallel.
    HydrofracViscosity(HydrofracViscosity),
    /// Borehole pressure ramps at several strain rates: initiation pressure against rate.
    HydrofracLoadingRate(HydrofracLoadingRate),
}

impl Setup {
    /// The variant name, as written in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            Setup::RestitutionDry(_) => "RestitutionDry",
            Setup::CollisionPair(_) => "CollisionPair",
            Setup::GravityPacking(_) => "GravityPacking",
            Setup::RoughWallSlide(_) => "RoughWallSlide",
            Setup::RestitutionWet(_) => "RestitutionWet",
            Setup::TwoSphereCollision(_) => "TwoSphereCollision",
            Setup::DirectTension(_) => "DirectTension",
            Setup::Ucs(_) => "Ucs",
            Setup::Biaxial(_) => "Biaxial",
            Setup::Brazilian(_) => "Brazilian",
            Setup::DarcyPermeability(_) => "DarcyPermeability",
            Setup::Hydrofrac(_) => "Hydrofrac",
            Setup::HydrofracViscosity(_) => "HydrofracViscosity",
            Setup::HydrofracLoadingRate(_) => "HydrofracLoadingRate",
        }
    }
}

/// `restitution-dry` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestitutionDry {
    /// Damping ratios to sweep, each in [0, 1).
    pub damping_ratios: Vec<f64>,
    /// Particle radius, m (> 0).
    pub radius_m: f64,
    /// Particle shape.
    pub shape: ParticleShape,
    /// Drop height above the wall, m (> 0): impact speed sqrt(2 g h).
    pub drop_height_m: f64,
    /// Relative error allowed on e for each damping ratio (> 0).
    pub tolerance: f64,
}

/// `collision-pair` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionPair {
    /// Radii of the two particles, m (> 0).
    pub radii_m: (f64, f64),
    /// Particle shape.
    pub shape: ParticleShape,
    /// Relative approach speed, m/s (> 0).
    pub approach_speed_m_s: f64,
    /// Impact angle between the approach direction and the line of centres, degrees in [0, 90).
    pub impact_angle_deg: f64,
    /// Initial spins of the two particles, rad/s.
    pub spins_rad_s: (f64, f64),
    /// Allowed relative error of linear and angular momentum (> 0).
    pub momentum_tolerance: f64,
    /// Allowed error of the energy balance, relative to the initial kinetic energy (> 0).
    pub energy_tolerance: f64,
}

/// `gravity-packing` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityPacking {
    /// Number of particles (>= 1).
    pub count: usize,
    /// Smallest radius R, m (> 0).
    pub min_radius_m: f64,
    /// Largest radius, m (>= min_radius_m); radii uniform in [R, R_max].
    pub max_radius_m: f64,
    /// Particle shape.
    pub shape: ParticleShape,
    /// Inner box width, in units of the mean diameter (> 2).
    pub box_width_diameters: f64,
    /// Settling time, s (> 0).
    pub settle_time_s: f64,
    /// The run stops early once the kinetic energy per particle is below this fraction of
    /// `m_mean g R_mean` (> 0).
    pub rest_energy_ratio: f64,
    /// Literature range of the packing fraction, (low, high).
    pub packing_fraction_range: (f64, f64),
    /// Literature range of the mean coordination number of non-rattlers, (low, high).
    pub coordination_range: (f64, f64),
}

/// `rough-wall-slide` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughWallSlide {
    /// Incline angle, degrees in (0, 90).
    pub incline_deg: f64,
    /// Particle radius, m (> 0).
    pub radius_m: f64,
    /// Particle shape.
    pub shape: ParticleShape,
    /// Initial down-slope speed with zero spin (so it first slides), m/s (>= 0).
    pub initial_speed_m_s: f64,
    /// Length of each polyline segment, m (> 0).
    pub segment_length_m: f64,
    /// Simulated time, s (> 0).
    pub duration_s: f64,
    /// Relative error allowed on each acceleration (> 0).
    pub tolerance: f64,
}

/// `restitution-wet` parameters: drops through a viscous fluid with the lubrication film
/// (`hfdem-lubrication`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestitutionWet {
    /// Particle radius a, m (> 0).
    pub radius_m: f64,
    /// Particle shape (the Stokes number and the film assume `Sphere`).
    pub shape: ParticleShape,
    /// Fluid viscosities mu to sweep, Pa s (at least one, each > 0).
    pub viscosities_pa_s: Vec<f64>,
    /// Impact Stokes numbers `St = m v / (6 pi mu a^2)` to drop at, for every viscosity (at least
    /// one, each > 0). The impact speed follows, and the drop height above the shell is
    /// `v^2 / (2 g)`.
    pub stokes_numbers: Vec<f64>,
    /// Largest impact speed run, m/s (> 0): a (viscosity, St) pair that needs more is skipped.
    pub max_impact_speed_m_s: f64,
    /// Fluid shell thickness delta, m (> 0): the film acts while the gap is below it.
    pub shell_thickness_m: f64,
    /// Minimum gap h_min (roughness scale), m, in (0, shell_thickness_m).
    pub min_gap_m: f64,
    /// Whether the film also resists separation.
    #[serde(default = "default_true")]
    pub film_on_separation: bool,
    /// Whether the fluid's drag (Schiller-Naumann) and buoyancy act on the sphere everywhere,
    /// besides the film (`hfdem_lubrication::QuiescentDrag`; default `false`: gravity and the film
    /// only). The sphere then still starts just outside its shell at the impact speed of its
    /// Stokes number, but that speed is no longer the `sqrt(2 g h)` of a drop from rest, the
    /// rebound height is not measured (drag slows the flight), and the film-theory metrics are
    /// shown, not judged (the theory leaves drag out).
    #[serde(default)]
    pub fluid_drag: bool,
    /// Fluid density `rho_f`, kg/m^3 (>= 0, below the particle density so that the sphere sinks;
    /// default 1000): the Reynolds number of the drag and the buoyancy. Used with `fluid_drag`.
    #[serde(default = "default_fluid_density")]
    pub fluid_density_kg_m3: f64,
    /// Bisection steps of the critical Stokes number per viscosity (0 to 40).
    pub critical_stokes_iterations: u32,
    /// Stokes numbers at which `e/e_dry` is reported against Legendre et al. (2006) (each > 0;
    /// each should be in `stokes_numbers`).
    pub compare_at_stokes: Vec<f64>,
    /// The collapse and the model-theory metrics are judged from this Stokes number up (> 0).
    pub judged_from_stokes: f64,
    /// Relative tolerance of `e/e_dry` and of the critical Stokes number against the model's
    /// rigid-sphere theory (> 0).
    pub theory_tolerance: f64,
    /// Largest spread `(max - min) / mean` of `e/e_dry` between viscosities at one St (> 0).
    pub collapse_tolerance: f64,
    /// Largest spread `(max - min) / mean` of the dry e over the impact speeds (> 0).
    pub dry_tolerance: f64,
    /// Largest difference between e from the rebound height and e from the velocities (> 0).
    pub height_velocity_tolerance: f64,
}

/// `two-sphere-collision` parameters: head-on collisions of two spheres through a viscous fluid
/// with the lubrication film (`hfdem-lubrication`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoSphereCollision {
    /// Radii of the two spheres, m (> 0).
    pub radii_m: (f64, f64),
    /// Particle shape (the Stokes number and the film assume `Sphere`).
    pub shape: ParticleShape,
    /// Fluid viscosities mu to sweep, Pa s (at least one, each > 0).
    pub viscosities_pa_s: Vec<f64>,
    /// Binary Stokes numbers `St = m* v / (6 pi mu R*^2)` to collide at, with the reduced mass
    /// `m*` and radius `R*` and the relative approach speed `v` (at least one, each > 0).
    pub stokes_numbers: Vec<f64>,
    /// Largest relative approach speed run, m/s (> 0): a pair that needs more is skipped.
    pub max_relative_speed_m_s: f64,
    /// Fluid shell thickness delta, m (> 0).
    pub shell_thickness_m: f64,
    /// Minimum gap h_min, m, in (0, shell_thickness_m).
    pub min_gap_m: f64,
    /// Whether the film also resists separation.
    #[serde(default = "default_true")]
    pub film_on_separation: bool,
    /// Whether the fluid's drag (Schiller-Naumann) acts on both spheres everywhere, besides the
    /// film (`hfdem_lubrication::QuiescentDrag`; default `false`). The spheres still start just
    /// outside the shell at the relative speed of their Stokes number; the film-theory metrics
    /// are then shown, not judged (the theory leaves drag out).
    #[serde(default)]
    pub fluid_drag: bool,
    /// Fluid density `rho_f`, kg/m^3 (>= 0; default 1000): the Reynolds number of the drag. Used
    /// with `fluid_drag`.
    #[serde(default = "default_fluid_density")]
    pub fluid_density_kg_m3: f64,
    /// Bisection steps of the critical Stokes number per viscosity (0 to 40).
    pub critical_stokes_iterations: u32,
    /// Stokes numbers at which `e/e_dry` is reported (each > 0; each should be in
    /// `stokes_numbers`).
    pub compare_at_stokes: Vec<f64>,
    /// Relative tolerance of `e/e_dry` and of the critical Stokes number against the film
    /// theory of the particle-wall case (> 0).
    pub theory_tolerance: f64,
    /// Largest spread `max - min` of `e/e_dry` between viscosities at one St (> 0).
    pub collapse_tolerance: f64,
}

/// The synthetic rock of the lab cases: particle contacts (PFC2D contact modulus) and parallel
/// bonds. The defaults are the thesis's granite (Table 2); the contact modulus, which the table
/// does not give, is taken equal to the bond modulus (as in Potyondy & Cundall 2004, where
/// `E_c = E_b`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rock {
    /// Contact modulus `E_c`, Pa (> 0): particle normal stiffness `k_n = 2 E_c t`.
    pub contact_modulus_pa: f64,
    /// Contact stiffness ratio `k_n / k_s` (> 0).
    pub contact_stiffness_ratio: f64,
    /// Particle friction coefficient (>= 0).
    pub friction: f64,
    /// Particle density, kg/m^3 (> 0).
    pub density_kg_m3: f64,
    /// The parallel bonds.
    pub bonds: ParallelBondParams,
    /// Pairs with a surface gap up to this fraction of the smallest radius are bonded, in
    /// [0, 0.5].
    pub bond_gap_ratio: f64,
    /// PFC local damping of the tests, in [0, 1) (0.7 for quasi-static tests).
    pub local_damping: f64,
}

impl Default for Rock {
    fn default() -> Self {
        Self {
            contact_modulus_pa: 7e9,
            contact_stiffness_ratio: 2.5,
            friction: 0.5,
            density_kg_m3: 2630.0,
            bonds: ParallelBondParams::default(),
            bond_gap_ratio: 1e-3,
            local_damping: 0.7,
        }
    }
}

/// The specimens of a lab case: one genesis per seed, each packing kept in its file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabSpecimens {
    /// Genesis parameters (its `seed` is replaced by each of `seeds`; for a Brazilian test the
    /// box is a square of side D, see the case).
    pub genesis: GenesisParams,
    /// Specimen file of each seed, relative to the scenario file's directory; `{seed}` is
    /// replaced by the seed (and `{d}` by the disk diameter in mm for the Brazilian case). A run
    /// loads the file when it exists (checking that it was made with this genesis) and writes it
    /// after genesis when not.
    pub file: String,
    /// Seeds, one specimen each (at least one): the macro properties are reported as mean and
    /// scatter over them.
    pub seeds: Vec<u64>,
}

/// `direct-tension` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectTension {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens.
    pub specimen: LabSpecimens,
    /// Axial strain rate of the grips, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Depth of each grip (the particles within it of the top and bottom faces), in units of
    /// the largest radius (> 0).
    pub grip_depth_radii: f64,
    /// The reference ratio `sigma_t / sigma_c` (the thesis: 4.37 MPa from 10 MPa, 0.437).
    pub reference_ratio: f64,
    /// Relative tolerance of the mean ratio against the reference (> 0).
    pub tolerance: f64,
}

/// `ucs` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ucs {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens.
    pub specimen: LabSpecimens,
    /// Axial strain rate of the platens, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Also pull each specimen apart (`direct-tension` with the grips below) and report
    /// `UCS / sigma_t`.
    pub with_tension: bool,
    /// Grip depth of that tension test, largest radii (> 0).
    pub grip_depth_radii: f64,
    /// The 2D parallel-bond range of `UCS / sigma_t` (`docs/physics.md#bonded-rock-lab-tests`: about 4-8), (low, high).
    pub ucs_over_tension_range: (f64, f64),
    /// Quasi-static check: the first seed is compressed again at this fraction of
    /// `strain_rate_1_s`, in (0, 1) (0: no check; default 0.5). Its UCS and E must agree with
    /// the first run within `rate_check_tolerance`, or the loading is too fast to be
    /// quasi-static.
    #[serde(default = "default_rate_check_fraction")]
    pub rate_check_fraction: f64,
    /// Relative tolerance of the quasi-static check, in (0, 1) (default 0.05).
    #[serde(default = "default_rate_check_tolerance")]
    pub rate_check_tolerance: f64,
}

fn default_rate_check_fraction() -> f64 {
    0.5
}

fn default_rate_check_tolerance() -> f64 {
    0.05
}

/// `biaxial` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Biaxial {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens.
    pub specimen: LabSpecimens,
    /// Axial strain rate of the platens, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Confining stresses, Pa (at least two, each > 0).
    pub confinements_pa: Vec<f64>,
}

/// `brazilian` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Brazilian {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock (e.g. written by `cargo xtask calibrate`), relative to the
    /// scenario file's directory; when set it replaces `rock`.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimens (the genesis box is replaced by a square of each diameter).
    pub specimen: LabSpecimens,
    /// Disk diameters D, m (each > 8 R_max); the size effect is fitted over D / R_mean.
    pub diameters_m: Vec<f64>,
    /// Platen closing rate over the diameter, 1/s (> 0).
    pub strain_rate_1_s: f64,
    /// Young's modulus for `K_Ic = sqrt(E G_c)`, Pa (the `ucs` case's E of the same rock;
    /// null: K_Ic is not reported).
    pub young_modulus_pa: Option<f64>,
    /// Reference exponent of the size effect `sigma_B ~ (D/R)^b` (the thesis's fit: -0.54).
    pub reference_size_exponent: f64,
}

/// The exact check of `darcy-permeability`: a regular hexagonal packing of equal bonded disks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HexCheck {
    /// Disks per row (>= 8).
    pub columns: usize,
    /// Rows (>= 4).
    pub rows: usize,
    /// Disk radius, m (> 0).
    pub radius_m: f64,
}

/// `darcy-permeability` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DarcyPermeability {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock, relative to the scenario file's directory.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimen (first seed).
    pub specimen: LabSpecimens,
    /// Fluid (its `initial_aperture_m` is replaced by each of `apertures_m`).
    #[serde(default)]
    pub fluid: hfdem_hydro::FluidParams,
    /// Initial apertures w0 to test, m (each > 0).
    pub apertures_m: Vec<f64>,
    /// Inlet minus outlet pressure, Pa (> 0); flow from left to right, top and bottom sealed.
    pub pressure_difference_pa: f64,
    /// The exact check.
    pub hex: HexCheck,
    /// Relative tolerance of the hexagonal packing's permeability against its closed form (> 0).
    pub hex_tolerance: f64,
    /// Largest relative mass-balance error (> 0).
    pub mass_tolerance: f64,
}

/// Where the tensile strength `T` of the breakdown references comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TensionSource {
    /// A given value.
    Given {
        /// T, Pa (> 0).
        tensile_strength_pa: f64,
    },
    /// A direct tension test of the same rock (the first seed of `specimen`).
    DirectTension {
        /// The tension specimens.
        specimen: LabSpecimens,
        /// Strain rate of the grips, 1/s (> 0).
        strain_rate_1_s: f64,
        /// Grip depth, largest radii (> 0).
        grip_depth_radii: f64,
    },
}

/// `hydrofrac` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hydrofrac {
    /// The rock.
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock, relative to the scenario file's directory.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The block (a square genesis box; the first seed).
    pub specimen: LabSpecimens,
    /// Borehole radius, m (> 2 R_max and < a quarter of the block).
    pub borehole_radius_m: f64,
    /// Vertical confining stress sigma_max, Pa (> 0).
    pub sigma_max_pa: f64,
    /// Horizontal confining stress sigma_min, Pa (> 0, <= sigma_max).
    pub sigma_min_pa: f64,
    /// The fluid.
    #[serde(default)]
    pub fluid: hfdem_hydro::FluidParams,
    /// Pressure update.
    #[serde(default)]
    pub update: hfdem_hydro::FluidUpdate,
    /// How the borehole is loaded.
    pub injection: hfdem_hydro::BoreholeLoading,
    /// Injection stops after this time at the latest, s (> 0).
    pub max_injection_time_s: f64,
    /// After the peak, the run stops once the borehole pressure has fallen by this fraction of
    /// it, in (0, 1).
    pub stop_pressure_drop: f64,
    /// The run also stops once the fracture tip is this fraction of the half block from the
    /// centre, in (0, 1].
    pub stop_tip_fraction: f64,
    /// Samples of the borehole pressure every this many steps (>= 1).
    pub sample_every_steps: u64,
    /// Source of T for the breakdown references.
    pub tension: TensionSource,
    /// Poisson's ratio for Haimson-Fairhurst, in [0, 0.5).
    pub poisson_ratio: f64,
    /// Biot coefficient for Haimson-Fairhurst, in [0, 1].
    pub biot_coefficient: f64,
    /// Relative tolerance of the breakdown pressure against Hubbert-Willis (> 0).
    pub breakdown_tolerance: f64,
    /// Largest angle between the crack cloud's axis and sigma_max, degrees (> 0).
    pub orientation_tolerance_deg: f64,
}

/// `hydrofrac-viscosity` parameters: every viscosity with every aperture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrofracViscosity {
    /// The case each point runs (its fluid viscosity and aperture replaced).
    pub base: Hydrofrac,
    /// Viscosities, Pa s (each > 0).
    pub viscosities_pa_s: Vec<f64>,
    /// Initial apertures w0, m (each >= 0).
    pub apertures_m: Vec<f64>,
}

/// `hydrofrac-loading-rate` parameters: pressure ramps `dP/dt = E eps_dot`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrofracLoadingRate {
    /// The case each rate runs (its injection replaced by a ramp).
    pub base: Hydrofrac,
    /// Strain rates, 1/s (each > 0).
    pub strain_rates_1_s: Vec<f64>,
    /// Pressure at the start of each ramp, Pa (>= 0).
    pub ramp_start_pa: f64,
    /// Young's modulus of the rock (the `ucs` case's), Pa (> 0): `dP/dt = E eps_dot`.
    pub young_modulus_pa: f64,
    /// Fracture toughness K_Ic for Kipp et al. (1980), Pa m^0.5 (> 0).
    pub fracture_toughness_pa_m05: f64,
    /// The study's initiation pressures `(rate, P)`, 1/s and Pa.
    pub reference_pressures: Vec<(f64, f64)>,
}

fn default_true() -> bool {
    true
}

fn default_fluid_density() -> f64 {
    1000.0
}

/// A field that fails validation: its dotted path, what is wrong and the valid range.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted path, e.g. `material.density_kg_m3`.
    pub path: String,
    /// The offending value.
    pub value: String,
    /// The valid range, e.g. `> 0 kg/m^3`.
    pub valid: String,
}

struct Check<'a>(&'a mut Vec<FieldError>);

impl Check<'_> {
    fn range(&mut self, path: &str, v: f64, ok: bool, valid: &str) {
        if !ok || !v.is_finite() {
            self.0.push(FieldError {
                path: path.into(),
                value: format!("{v}"),
                valid: valid.into(),
            });
        }
    }
    fn positive(&mut self, path: &str, v: f64, unit: &str) {
        self.range(path, v, v > 0.0, &format!("> 0{unit}"));
    }
    fn unit_interval(&mut self, path: &str, v: f64) {
        self.range(path, v, (0.0..1.0).contains(&v), "[0, 1)");
    }
}

/// The fluid fields of the immersed cases: a finite density >= 0, and a sphere when the drag
/// (a sphere's law) is on.
/// The rock, genesis and seeds of a lab case.
fn lab_checks(c: &mut Check, prefix: &str, rock: &Rock, sp: &LabSpecimens) {
    c.positive(
        &format!("{prefix}.rock.contact_modulus_pa"),
        rock.contact_modulus_pa,
        " Pa",
    );
    c.positive(
        &format!("{prefix}.rock.contact_stiffness_ratio"),
        rock.contact_stiffness_ratio,
        "",
    );
    c.range(
        &format!("{prefix}.rock.friction"),
        rock.friction,
        rock.friction >= 0.0,
        ">= 0",
    );
    c.positive(
        &format!("{prefix}.rock.density_kg_m3"),
        rock.density_kg_m3,
        " kg/m^3",
    );
    c.range(
        &format!("{prefix}.rock.bond_gap_ratio"),
        rock.bond_gap_ratio,
        (0.0..=0.5).contains(&rock.bond_gap_ratio),
        "[0, 0.5]",
    );
    c.unit_interval(&format!("{prefix}.rock.local_damping"), rock.local_damping);
    if let Err(hfdem_bonds::BondError::Parameter { name, value, range }) = rock.bonds.validate() {
        c.0.push(FieldError {
            path: format!("{prefix}.rock.bonds.{name}"),
            value: format!("{value}"),
            valid: range.into(),
        });
    }
    if let Err(hfdem_specimen::GenesisError::Parameter {
        field,
        value,
        range,
    }) = sp.genesis.validate()
    {
        c.0.push(FieldError {
            path: format!("{prefix}.specimen.genesis.{field}"),
            value: format!("{value}"),
            valid: range,
        });
    }
    if sp.seeds.is_empty() {
        c.0.push(FieldError {
            path: format!("{prefix}.specimen.seeds"),
            value: "[]".into(),
            valid: "at least one seed".into(),
        });
    }
    if sp.file.trim().is_empty() {
        c.0.push(FieldError {
            path: format!("{prefix}.specimen.file"),
            value: "\"\"".into(),
            valid: "a file path, e.g. \"specimens/ucs-{seed}.json\"".into(),
        });
    }
    if sp.seeds.len() > 1 && !sp.file.contains("{seed}") {
        c.0.push(FieldError {
            path: format!("{prefix}.specimen.file"),
            value: format!("{:?}", sp.file),
            valid: "a path with {seed} when there are several seeds".into(),
        });
    }
}

fn fluid_checks(c: &mut Check, fluid_drag: bool, rho_f: f64, shape: ParticleShape) {
    c.range(
        "setup.fluid_density_kg_m3",
        rho_f,
        rho_f >= 0.0,
        ">= 0 kg/m^3",
    );
    if fluid_drag && shape != ParticleShape::Sphere {
        c.0.push(FieldError {
            path: "setup.shape".into(),
            value: format!("{shape:?}"),
            valid: "Sphere when setup.fluid_drag is true (the drag law is a sphere's)".into(),
        });
    }
}

/// The fluid block of a hydraulic case, through the stage's own range checks.
fn fluid_param_checks(c: &mut Check, path: &str, f: &hfdem_hydro::FluidParams) {
    let p = hfdem_hydro::HydroParams::new(f.clone());
    if let Err(msg) = p.validate() {
        // the stage's message names the field (`fluid.x = v is outside ...`)
        let (field, rest) = msg.split_once(" = ").unwrap_or((&msg, ""));
        let field = field.trim_start_matches("fluid.");
        let (value, valid) = rest
            .split_once(" is outside the valid range ")
            .unwrap_or((rest, ""));
        c.0.push(FieldError {
            path: format!("{path}.{field}"),
            value: value.into(),
            valid: valid.into(),
        });
    }
}

/// The checks of a `Hydrofrac` set-up at `path`.
fn hydrofrac_checks(c: &mut Check, path: &str, s: &Hydrofrac) {
    lab_checks(c, path, &s.rock, &s.specimen);
    fluid_param_checks(c, &format!("{path}.fluid"), &s.fluid);
    let g = &s.specimen.genesis;
    let rmax = g.radii.max_radius_m();
    let side = g.width_m.min(g.height_m);
    c.range(
        &format!("{path}.borehole_radius_m"),
        s.borehole_radius_m,
        s.borehole_radius_m > 2.0 * rmax && s.borehole_radius_m < 0.25 * side,
        &format!(
            "({:.4e}, {:.4e}) m: more than 2 R_max, less than a quarter of the block",
            2.0 * rmax,
            0.25 * side
        ),
    );
    c.positive(&format!("{path}.sigma_max_pa"), s.sigma_max_pa, " Pa");
    c.range(
        &format!("{path}.sigma_min_pa"),
        s.sigma_min_pa,
        s.sigma_min_pa > 0.0 && s.sigma_min_pa <= s.sigma_max_pa,
        "(0, sigma_max_pa] Pa",
    );
    let mut hp = hfdem_hydro::HydroParams::new(s.fluid.clone());
    hp.borehole = Some(hfdem_hydro::Borehole {
        centre_m: DVec2::ZERO,
        loading: s.injection.clone(),
    });
    if let Err(msg) = hp.validate() {
        if msg.starts_with("borehole") {
            c.0.push(FieldError {
                path: format!("{path}.injection"),
                value: msg.clone(),
                valid: "see the message".into(),
            });
        }
    }
    c.positive(
        &format!("{path}.max_injection_time_s"),
        s.max_injection_time_s,
        " s",
    );
    c.range(
        &format!("{path}.stop_pressure_drop"),
        s.stop_pressure_drop,
        s.stop_pressure_drop > 0.0 && s.stop_pressure_drop < 1.0,
        "(0, 1)",
    );
    c.range(
        &format!("{path}.stop_tip_fraction"),
        s.stop_tip_fraction,
        s.stop_tip_fraction > 0.0 && s.stop_tip_fraction <= 1.0,
        "(0, 1]",
    );
    c.range(
        &format!("{path}.sample_every_steps"),
        s.sample_every_steps as f64,
        s.sample_every_steps >= 1,
        ">= 1",
    );
    match &s.tension {
        TensionSource::Given {
            tensile_strength_pa,
        } => c.positive(
            &format!("{path}.tension.tensile_strength_pa"),
            *tensile_strength_pa,
            " Pa",
        ),
        TensionSource::DirectTension {
            specimen,
            strain_rate_1_s,
            grip_depth_radii,
        } => {
            if specimen.seeds.is_empty() {
                c.0.push(FieldError {
                    path: format!("{path}.tension.specimen.seeds"),
                    value: "[]".into(),
                    valid: "at least one seed".into(),
                });
            }
            c.positive(
                &format!("{path}.tension.strain_rate_1_s"),
                *strain_rate_1_s,
                " 1/s",
            );
            c.positive(
                &format!("{path}.tension.grip_depth_radii"),
                *grip_depth_radii,
                "",
            );
        }
    }
    c.range(
        &format!("{path}.poisson_ratio"),
        s.poisson_ratio,
        (0.0..0.5).contains(&s.poisson_ratio),
        "[0, 0.5)",
    );
    c.range(
        &format!("{path}.biot_coefficient"),
        s.biot_coefficient,
        (0.0..=1.0).contains(&s.biot_coefficient),
        "[0, 1]",
    );
    c.positive(
        &format!("{path}.breakdown_tolerance"),
        s.breakdown_tolerance,
        "",
    );
    c.positive(
        &format!("{path}.orientation_tolerance_deg"),
        s.orientation_tolerance_deg,
        " deg",
    );
}

impl Scenario {
    /// All fields outside their valid range.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut errs = vec![];
        let mut c = Check(&mut errs);
        c.range(
            "gravity_m_s2",
            self.gravity_m_s2.length(),
            self.gravity_m_s2.is_finite(),
            "finite m/s^2",
        );
        let m = &self.material;
        c.positive("material.density_kg_m3", m.density_kg_m3, " kg/m^3");
        c.positive(
            "material.normal_stiffness_n_m",
            m.normal_stiffness_n_m,
            " N/m",
        );
        c.positive(
            "material.shear_stiffness_n_m",
            m.shear_stiffness_n_m,
            " N/m",
        );
        c.range("material.friction", m.friction, m.friction >= 0.0, ">= 0");
        c.unit_interval("contact.damping_ratio", self.contact.damping_ratio);
        c.unit_interval(
            "contact.shear_damping_ratio",
            self.contact.shear_damping_ratio,
        );
        if let Some(s) = self.contact.skin_m {
            c.positive("contact.skin_m", s, " m");
        }
        c.unit_interval("integrator.local_damping", self.integrator.local_damping);
        let t = &self.time;
        c.range(
            "time.safety_factor",
            t.safety_factor,
            t.safety_factor > 0.0 && t.safety_factor <= 1.0,
            "(0, 1]",
        );
        if let Some(dt) = t.dt_s {
            c.positive("time.dt_s", dt, " s");
        }
        c.range(
            "time.recompute_every_steps",
            t.recompute_every_steps as f64,
            t.recompute_every_steps >= 1,
            ">= 1",
        );
        c.range(
            "record_every_steps",
            self.record_every_steps as f64,
            self.record_every_steps >= 1,
            ">= 1",
        );
        if let Some(l) = &self.convergence {
            if l.parameter.trim().is_empty() {
                c.0.push(FieldError {
                    path: "convergence.parameter".into(),
                    value: "\"\"".into(),
                    valid: "a dotted path, e.g. time.safety_factor".into(),
                });
            }
            if l.levels.len() < 2 {
                c.0.push(FieldError {
                    path: "convergence.levels".into(),
                    value: format!("{} levels", l.levels.len()),
                    valid: "at least 2 levels".into(),
                });
            }
            for (k, level) in l.levels.iter().enumerate() {
                for (j, a) in level.iter().enumerate() {
                    if !a.contains('=') {
                        c.0.push(FieldError {
                            path: format!("convergence.levels[{k}][{j}]"),
                            value: format!("{a:?}"),
                            valid: "KEY=VALUE, e.g. time.safety_factor=0.004".into(),
                        });
                    }
                }
            }
        }
        match &self.setup {
            Setup::RestitutionDry(s) => {
                if s.damping_ratios.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.damping_ratios".into(),
                        value: "[]".into(),
                        valid: "at least one value in [0, 1)".into(),
                    });
                }
                for (k, &b) in s.damping_ratios.iter().enumerate() {
                    c.unit_interval(&format!("setup.damping_ratios[{k}]"), b);
                }
                c.positive("setup.radius_m", s.radius_m, " m");
                c.positive("setup.drop_height_m", s.drop_height_m, " m");
                c.positive("setup.tolerance", s.tolerance, "");
                c.range(
                    "gravity_m_s2",
                    self.gravity_m_s2.length(),
                    self.gravity_m_s2.length() > 0.0,
                    "non-zero (the drop needs gravity)",
                );
            }
            Setup::CollisionPair(s) => {
                c.positive("setup.radii_m.0", s.radii_m.0, " m");
                c.positive("setup.radii_m.1", s.radii_m.1, " m");
                c.positive("setup.approach_speed_m_s", s.approach_speed_m_s, " m/s");
                c.range(
                    "setup.impact_angle_deg",
                    s.impact_angle_deg,
                    (0.0..90.0).contains(&s.impact_angle_deg),
                    "[0, 90) degrees",
                );
                c.range("setup.spins_rad_s.0", s.spins_rad_s.0, true, "finite rad/s");
                c.range("setup.spins_rad_s.1", s.spins_rad_s.1, true, "finite rad/s");
                c.positive("setup.momentum_tolerance", s.momentum_tolerance, "");
                c.positive("setup.energy_tolerance", s.energy_tolerance, "");
            }
            Setup::GravityPacking(s) => {
                c.range("setup.count", s.count as f64, s.count >= 1, ">= 1");
                c.positive("setup.min_radius_m", s.min_radius_m, " m");
                c.range(
                    "setup.max_radius_m",
                    s.max_radius_m,
                    s.max_radius_m >= s.min_radius_m,
                    ">= setup.min_radius_m",
                );
                c.range(
                    "setup.box_width_diameters",
                    s.box_width_diameters,
                    s.box_width_diameters > 2.0,
                    "> 2",
                );
                c.positive("setup.settle_time_s", s.settle_time_s, " s");
                c.positive("setup.rest_energy_ratio", s.rest_energy_ratio, "");
                let (a, b) = s.packing_fraction_range;
                c.range(
                    "setup.packing_fraction_range",
                    a,
                    a > 0.0 && b >= a && b <= 1.0,
                    "0 < low <= high <= 1",
                );
                let (a, b) = s.coordination_range;
                c.range(
                    "setup.coordination_range",
                    a,
                    a > 0.0 && b >= a,
                    "0 < low <= high",
                );
                c.range(
                    "gravity_m_s2",
                    self.gravity_m_s2.length(),
                    self.gravity_m_s2.length() > 0.0,
                    "non-zero (particles are poured under gravity)",
                );
            }
            Setup::RoughWallSlide(s) => {
                c.range(
                    "setup.incline_deg",
                    s.incline_deg,
                    s.incline_deg > 0.0 && s.incline_deg < 90.0,
                    "(0, 90) degrees",
                );
                c.positive("setup.radius_m", s.radius_m, " m");
                c.range(
                    "setup.initial_speed_m_s",
                    s.initial_speed_m_s,
                    s.initial_speed_m_s >= 0.0,
                    ">= 0 m/s",
                );
                c.positive("setup.segment_length_m", s.segment_length_m, " m");
                c.positive("setup.duration_s", s.duration_s, " s");
                c.positive("setup.tolerance", s.tolerance, "");
                c.range(
                    "gravity_m_s2",
                    self.gravity_m_s2.length(),
                    self.gravity_m_s2.length() > 0.0,
                    "non-zero (the particle runs down under gravity)",
                );
                // Rolling without slip needs mu >= tan(t) k / (1 + k), k = I / (m r^2).
                let k = s.shape.inertia_kg_m2(1.0, 1.0);
                let need = s.incline_deg.to_radians().tan() * k / (1.0 + k);
                c.range(
                    "material.friction",
                    m.friction,
                    m.friction >= need,
                    &format!(">= tan(incline) I/(I + m r^2) = {need:.4}, so that the particle can roll without slip"),
                );
            }
            Setup::RestitutionWet(s) => {
                c.positive("setup.radius_m", s.radius_m, " m");
                if s.viscosities_pa_s.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.viscosities_pa_s".into(),
                        value: "[]".into(),
                        valid: "at least one value > 0 Pa s".into(),
                    });
                }
                for (k, &mu) in s.viscosities_pa_s.iter().enumerate() {
                    c.positive(&format!("setup.viscosities_pa_s[{k}]"), mu, " Pa s");
                }
                if s.stokes_numbers.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.stokes_numbers".into(),
                        value: "[]".into(),
                        valid: "at least one value > 0".into(),
                    });
                }
                for (k, &st) in s.stokes_numbers.iter().enumerate() {
                    c.positive(&format!("setup.stokes_numbers[{k}]"), st, "");
                }
                for (k, &st) in s.compare_at_stokes.iter().enumerate() {
                    c.positive(&format!("setup.compare_at_stokes[{k}]"), st, "");
                }
                c.positive("setup.max_impact_speed_m_s", s.max_impact_speed_m_s, " m/s");
                c.positive("setup.shell_thickness_m", s.shell_thickness_m, " m");
                c.range(
                    "setup.min_gap_m",
                    s.min_gap_m,
                    s.min_gap_m > 0.0 && s.min_gap_m < s.shell_thickness_m,
                    "(0, setup.shell_thickness_m) m",
                );
                c.range(
                    "setup.critical_stokes_iterations",
                    s.critical_stokes_iterations as f64,
                    s.critical_stokes_iterations <= 40,
                    "0 to 40",
                );
                fluid_checks(&mut c, s.fluid_drag, s.fluid_density_kg_m3, s.shape);
                if s.fluid_drag {
                    c.range(
                        "setup.fluid_density_kg_m3",
                        s.fluid_density_kg_m3,
                        s.fluid_density_kg_m3 < m.density_kg_m3,
                        &format!(
                            "below material.density_kg_m3 = {} kg/m^3 with fluid_drag (the sphere must sink back onto the wall)",
                            m.density_kg_m3
                        ),
                    );
                }
                c.positive("setup.judged_from_stokes", s.judged_from_stokes, "");
                c.positive("setup.theory_tolerance", s.theory_tolerance, "");
                c.positive("setup.collapse_tolerance", s.collapse_tolerance, "");
                c.positive("setup.dry_tolerance", s.dry_tolerance, "");
                c.positive(
                    "setup.height_velocity_tolerance",
                    s.height_velocity_tolerance,
                    "",
                );
                c.range(
                    "gravity_m_s2",
                    self.gravity_m_s2.length(),
                    self.gravity_m_s2.length() > 0.0,
                    "non-zero (the drop needs gravity)",
                );
            }
            Setup::TwoSphereCollision(s) => {
                c.positive("setup.radii_m.0", s.radii_m.0, " m");
                c.positive("setup.radii_m.1", s.radii_m.1, " m");
                if s.viscosities_pa_s.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.viscosities_pa_s".into(),
                        value: "[]".into(),
                        valid: "at least one value > 0 Pa s".into(),
                    });
                }
                for (k, &mu) in s.viscosities_pa_s.iter().enumerate() {
                    c.positive(&format!("setup.viscosities_pa_s[{k}]"), mu, " Pa s");
                }
                if s.stokes_numbers.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.stokes_numbers".into(),
                        value: "[]".into(),
                        valid: "at least one value > 0".into(),
                    });
                }
                for (k, &st) in s.stokes_numbers.iter().enumerate() {
                    c.positive(&format!("setup.stokes_numbers[{k}]"), st, "");
                }
                for (k, &st) in s.compare_at_stokes.iter().enumerate() {
                    c.positive(&format!("setup.compare_at_stokes[{k}]"), st, "");
                }
                c.positive(
                    "setup.max_relative_speed_m_s",
                    s.max_relative_speed_m_s,
                    " m/s",
                );
                c.positive("setup.shell_thickness_m", s.shell_thickness_m, " m");
                c.range(
                    "setup.min_gap_m",
                    s.min_gap_m,
                    s.min_gap_m > 0.0 && s.min_gap_m < s.shell_thickness_m,
                    "(0, setup.shell_thickness_m) m",
                );
                c.range(
                    "setup.critical_stokes_iterations",
                    s.critical_stokes_iterations as f64,
                    s.critical_stokes_iterations <= 40,
                    "0 to 40",
                );
                fluid_checks(&mut c, s.fluid_drag, s.fluid_density_kg_m3, s.shape);
                c.positive("setup.theory_tolerance", s.theory_tolerance, "");
                c.positive("setup.collapse_tolerance", s.collapse_tolerance, "");
            }
            Setup::DirectTension(s) => {
                lab_checks(&mut c, "setup", &s.rock, &s.specimen);
                c.positive("setup.strain_rate_1_s", s.strain_rate_1_s, " 1/s");
                c.positive("setup.grip_depth_radii", s.grip_depth_radii, "");
                c.positive("setup.reference_ratio", s.reference_ratio, "");
                c.positive("setup.tolerance", s.tolerance, "");
            }
            Setup::Ucs(s) => {
                lab_checks(&mut c, "setup", &s.rock, &s.specimen);
                c.positive("setup.strain_rate_1_s", s.strain_rate_1_s, " 1/s");
                c.positive("setup.grip_depth_radii", s.grip_depth_radii, "");
                let (a, b) = s.ucs_over_tension_range;
                c.range(
                    "setup.ucs_over_tension_range",
                    a,
                    a > 0.0 && b >= a,
                    "0 < low <= high",
                );
                c.range(
                    "setup.rate_check_fraction",
                    s.rate_check_fraction,
                    s.rate_check_fraction >= 0.0 && s.rate_check_fraction < 1.0,
                    "[0, 1) (0: no check)",
                );
                c.range(
                    "setup.rate_check_tolerance",
                    s.rate_check_tolerance,
                    s.rate_check_tolerance > 0.0 && s.rate_check_tolerance < 1.0,
                    "(0, 1)",
                );
            }
            Setup::Biaxial(s) => {
                lab_checks(&mut c, "setup", &s.rock, &s.specimen);
                c.positive("setup.strain_rate_1_s", s.strain_rate_1_s, " 1/s");
                if s.confinements_pa.len() < 2 {
                    c.0.push(FieldError {
                        path: "setup.confinements_pa".into(),
                        value: format!("{} values", s.confinements_pa.len()),
                        valid: "at least two confinements (the Mohr-Coulomb fit needs them)".into(),
                    });
                }
                for (k, &p) in s.confinements_pa.iter().enumerate() {
                    c.positive(&format!("setup.confinements_pa[{k}]"), p, " Pa");
                }
            }
            Setup::Brazilian(s) => {
                lab_checks(&mut c, "setup", &s.rock, &s.specimen);
                c.positive("setup.strain_rate_1_s", s.strain_rate_1_s, " 1/s");
                let rmax = s.specimen.genesis.radii.max_radius_m();
                if s.diameters_m.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.diameters_m".into(),
                        value: "[]".into(),
                        valid: "at least one diameter".into(),
                    });
                }
                for (k, &d) in s.diameters_m.iter().enumerate() {
                    c.range(
                        &format!("setup.diameters_m[{k}]"),
                        d,
                        d > 8.0 * rmax,
                        &format!("> 8 R_max = {:.4e} m", 8.0 * rmax),
                    );
                }
                if s.diameters_m.len() > 1 && !s.specimen.file.contains("{d}") {
                    c.0.push(FieldError {
                        path: "setup.specimen.file".into(),
                        value: format!("{:?}", s.specimen.file),
                        valid: "a path with {d} when there are several diameters".into(),
                    });
                }
                if let Some(e) = s.young_modulus_pa {
                    c.positive("setup.young_modulus_pa", e, " Pa");
                }
            }
            Setup::DarcyPermeability(s) => {
                lab_checks(&mut c, "setup", &s.rock, &s.specimen);
                fluid_param_checks(&mut c, "setup.fluid", &s.fluid);
                if s.apertures_m.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.apertures_m".into(),
                        value: "[]".into(),
                        valid: "at least one aperture > 0 m".into(),
                    });
                }
                for (k, &w) in s.apertures_m.iter().enumerate() {
                    c.range(
                        &format!("setup.apertures_m[{k}]"),
                        w,
                        w > 0.0 && w <= 1e-3,
                        "(0, 1e-3] m",
                    );
                }
                c.positive(
                    "setup.pressure_difference_pa",
                    s.pressure_difference_pa,
                    " Pa",
                );
                c.range(
                    "setup.hex.columns",
                    s.hex.columns as f64,
                    s.hex.columns >= 8,
                    ">= 8",
                );
                c.range("setup.hex.rows", s.hex.rows as f64, s.hex.rows >= 4, ">= 4");
                c.positive("setup.hex.radius_m", s.hex.radius_m, " m");
                c.positive("setup.hex_tolerance", s.hex_tolerance, "");
                c.positive("setup.mass_tolerance", s.mass_tolerance, "");
            }
            Setup::Hydrofrac(s) => hydrofrac_checks(&mut c, "setup", s),
            Setup::HydrofracViscosity(s) => {
                hydrofrac_checks(&mut c, "setup.base", &s.base);
                if s.viscosities_pa_s.is_empty() || s.apertures_m.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.viscosities_pa_s".into(),
                        value: format!("{} x {}", s.viscosities_pa_s.len(), s.apertures_m.len()),
                        valid: "at least one viscosity and one aperture".into(),
                    });
                }
                for (k, &m) in s.viscosities_pa_s.iter().enumerate() {
                    c.range(
                        &format!("setup.viscosities_pa_s[{k}]"),
                        m,
                        (1e-12..=1e4).contains(&m),
                        "1e-12 ..= 1e4 Pa s",
                    );
                }
                for (k, &w) in s.apertures_m.iter().enumerate() {
                    c.range(
                        &format!("setup.apertures_m[{k}]"),
                        w,
                        (0.0..=1e-3).contains(&w),
                        "0 ..= 1e-3 m",
                    );
                }
            }
            Setup::HydrofracLoadingRate(s) => {
                hydrofrac_checks(&mut c, "setup.base", &s.base);
                if s.strain_rates_1_s.is_empty() {
                    c.0.push(FieldError {
                        path: "setup.strain_rates_1_s".into(),
                        value: "[]".into(),
                        valid: "at least one rate > 0 1/s".into(),
                    });
                }
                for (k, &r) in s.strain_rates_1_s.iter().enumerate() {
                    c.positive(&format!("setup.strain_rates_1_s[{k}]"), r, " 1/s");
                }
                c.range(
                    "setup.ramp_start_pa",
                    s.ramp_start_pa,
                    s.ramp_start_pa >= 0.0,
                    ">= 0 Pa",
                );
                c.positive("setup.young_modulus_pa", s.young_modulus_pa, " Pa");
                c.positive(
                    "setup.fracture_toughness_pa_m05",
                    s.fracture_toughness_pa_m05,
                    " Pa m^0.5",
                );
            }
        }
        errs
    }
}
