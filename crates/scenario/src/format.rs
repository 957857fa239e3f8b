//! The scenario file format (RON): the top-level [`Scenario`], its common blocks
//! ([`ContactSettings`], [`IntegratorSettings`], [`TimeSettings`], [`Ladder`]) and the checks
//! ([`Check`], [`FieldError`]). Every field has a unit in its name where it has one; the valid
//! ranges are checked by [`Scenario::validate`]. See `docs/scenario-format.md`.
//!
//! Each case's own `setup` block (its parameter struct and its checks) lives in its module in
//! [`crate::cases`]; they are re-exported here (`format::Ucs`, `format::Rock`, ...) so that the
//! paths of earlier versions keep working.

use hfdem_core::{DVec2, Material};
use serde::{Deserialize, Serialize};

pub use crate::cases::dry::collision_pair::CollisionPair;
pub use crate::cases::dry::gravity_packing::GravityPacking;
pub use crate::cases::dry::restitution_dry::RestitutionDry;
pub use crate::cases::dry::rough_wall_slide::RoughWallSlide;
pub use crate::cases::hydro::darcy::{DarcyPermeability, HexCheck};
pub use crate::cases::hydro::hydrofrac::Hydrofrac;
pub use crate::cases::hydro::loading_rate::HydrofracLoadingRate;
pub use crate::cases::hydro::viscosity::HydrofracViscosity;
pub use crate::cases::hydro::TensionSource;
pub use crate::cases::lab::biaxial::Biaxial;
pub use crate::cases::lab::brazilian::Brazilian;
pub use crate::cases::lab::direct_tension::DirectTension;
pub use crate::cases::lab::ucs::Ucs;
pub use crate::cases::lab::{LabSpecimens, Rock};
pub use crate::cases::wet::restitution_wet::RestitutionWet;
pub use crate::cases::wet::two_sphere_collision::TwoSphereCollision;
pub use crate::cases::Setup;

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

/// A top-level setting of a [`Scenario`] that a case may or may not use. Each case declares the
/// ones it uses ([`crate::cases::Case::USES`]); a scenario that sets one of the others (gives it
/// a value other than its default) is rejected, so that no setting is silently ignored.
/// `description`, `setup` and `convergence` (read by `cargo xtask converge`, whose levels are
/// validated like any `--set`) apply to every case and are not listed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopLevel {
    /// `seed`.
    Seed,
    /// `gravity_m_s2`.
    Gravity,
    /// The `material` block.
    Material,
    /// The `contact` block.
    Contact,
    /// The `integrator` block.
    Integrator,
    /// The `time` block.
    Time,
    /// `record_every_steps`.
    RecordEverySteps,
}

impl TopLevel {
    /// Every top-level setting a case may leave unused.
    pub const ALL: [TopLevel; 7] = [
        TopLevel::Seed,
        TopLevel::Gravity,
        TopLevel::Material,
        TopLevel::Contact,
        TopLevel::Integrator,
        TopLevel::Time,
        TopLevel::RecordEverySteps,
    ];

    /// Its dotted path, as written in a file or a `--set`.
    pub fn path(self) -> &'static str {
        match self {
            TopLevel::Seed => "seed",
            TopLevel::Gravity => "gravity_m_s2",
            TopLevel::Material => "material",
            TopLevel::Contact => "contact",
            TopLevel::Integrator => "integrator",
            TopLevel::Time => "time",
            TopLevel::RecordEverySteps => "record_every_steps",
        }
    }

    /// How an error names it: `contact block`, `seed`.
    pub fn label(self) -> String {
        match self {
            TopLevel::Material | TopLevel::Contact | TopLevel::Integrator | TopLevel::Time => {
                format!("{} block", self.path())
            }
            _ => format!("`{}`", self.path()),
        }
    }

    /// Whether `sc` sets it: gives it a value other than its default (serde's defaults make
    /// a block left out equal to its default, so a block written with its default values counts
    /// as not set).
    pub fn is_set(self, sc: &Scenario) -> bool {
        match self {
            TopLevel::Seed => sc.seed != default_seed(),
            TopLevel::Gravity => sc.gravity_m_s2 != default_gravity(),
            TopLevel::Material => sc.material != Material::default(),
            TopLevel::Contact => sc.contact != ContactSettings::default(),
            TopLevel::Integrator => sc.integrator != IntegratorSettings::default(),
            TopLevel::Time => sc.time != TimeSettings::default(),
            TopLevel::RecordEverySteps => sc.record_every_steps != default_record_every(),
        }
    }
}

/// A field that fails validation.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldError {
    /// A value outside its valid range.
    Range {
        /// Dotted path, e.g. `material.density_kg_m3`.
        path: String,
        /// The offending value.
        value: String,
        /// The valid range, e.g. `> 0 kg/m^3`.
        valid: String,
    },
    /// A setting the case does not use, given a value other than its default.
    Unused {
        /// Dotted path, e.g. `contact` (a whole block) or `contact.damping_ratio`.
        path: String,
        /// What the case does instead and what to set, e.g. `contact: the ucs case does not use
        /// the top-level contact block (...); remove it or set setup.rock.*`.
        message: String,
    },
}

impl FieldError {
    /// The dotted path of the field.
    pub fn path(&self) -> &str {
        match self {
            FieldError::Range { path, .. } | FieldError::Unused { path, .. } => path,
        }
    }
}

/// Collects the [`FieldError`]s of a scenario. The cases' `validate` (see
/// [`crate::cases::Case`]) add theirs with the dotted path a user would write in `--set`.
pub struct Check<'a>(&'a mut Vec<FieldError>);

impl Check<'_> {
    /// `v` at `path` must satisfy `ok` (and be finite); `valid` says what is accepted.
    pub fn range(&mut self, path: &str, v: f64, ok: bool, valid: &str) {
        if !ok || !v.is_finite() {
            self.error(path.into(), format!("{v}"), valid.into());
        }
    }
    /// `v` at `path` must be > 0; `unit` follows the bound (`" m"`).
    pub fn positive(&mut self, path: &str, v: f64, unit: &str) {
        self.range(path, v, v > 0.0, &format!("> 0{unit}"));
    }
    /// `v` at `path` must lie in [0, 1).
    pub fn unit_interval(&mut self, path: &str, v: f64) {
        self.range(path, v, (0.0..1.0).contains(&v), "[0, 1)");
    }
    /// A field out of range that the checks above cannot express (a list, a relation).
    pub fn error(&mut self, path: String, value: String, valid: String) {
        self.0.push(FieldError::Range { path, value, valid });
    }
    /// A setting at `path` that the case does not use; `message` says so and what to set instead.
    pub fn unused(&mut self, path: &str, message: String) {
        self.0.push(FieldError::Unused {
            path: path.into(),
            message,
        });
    }
}

impl Scenario {
    /// All fields outside their valid range, then every top-level setting the case does not
    /// use but the scenario sets, then the case's own checks.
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
                c.error(
                    "convergence.parameter".into(),
                    "\"\"".into(),
                    "a dotted path, e.g. time.safety_factor".into(),
                );
            }
            if l.levels.len() < 2 {
                c.error(
                    "convergence.levels".into(),
                    format!("{} levels", l.levels.len()),
                    "at least 2 levels".into(),
                );
            }
            for (k, level) in l.levels.iter().enumerate() {
                for (j, a) in level.iter().enumerate() {
                    if !a.contains('=') {
                        c.error(
                            format!("convergence.levels[{k}][{j}]"),
                            format!("{a:?}"),
                            "KEY=VALUE, e.g. time.safety_factor=0.004".into(),
                        );
                    }
                }
            }
        }
        self.setup.validate(self, &mut c);
        errs
    }
}
