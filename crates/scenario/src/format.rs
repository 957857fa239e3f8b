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

mod finite;
pub(crate) use finite::non_finite;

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

/// The most particles a scenario may ask for: `gravity-packing`'s `count`, the disks a genesis
/// box is expected to hold, the hexagonal packing of `darcy-permeability`. Ten million disks take
/// a few GB (about 120 bytes each in the particle arrays, more in the neighbour and contact
/// lists), generous for a 2D run on a workstation; a larger value is refused before anything is
/// allocated.
pub const MAX_PARTICLES: usize = 10_000_000;

/// The valid range of a relative tolerance (an error relative to a reference or a scale).
pub const RELATIVE_TOLERANCE: &str =
    "(0, 1]: a relative error; 0 passes only an exact floating-point result, and at 1 (100 %) the check already judges almost nothing";

/// Collects the [`FieldError`]s of a scenario. The cases' `validate` (see
/// [`crate::cases::Case`]) add theirs with the dotted path a user would write in `--set`.
pub struct Check<'a>(&'a mut Vec<FieldError>);

impl<'a> Check<'a> {
    /// A check that adds its errors to `errs`.
    pub(crate) fn new(errs: &'a mut Vec<FieldError>) -> Self {
        Check(errs)
    }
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
    /// `v` at `path` may be any finite number; `unit` follows (`" rad/s"`).
    pub fn finite(&mut self, path: &str, v: f64, unit: &str) {
        self.range(path, v, true, &format!("finite{unit}"));
    }
    /// A relative tolerance at `path`: in (0, 1] ([`RELATIVE_TOLERANCE`]).
    pub fn relative_tolerance(&mut self, path: &str, v: f64) {
        self.range(path, v, v > 0.0 && v <= 1.0, RELATIVE_TOLERANCE);
    }
    /// A count (an integer field) at `path` in `[lo, hi]`; `valid` says so and why.
    pub fn count(&mut self, path: &str, n: u64, lo: u64, hi: u64, valid: &str) {
        if n < lo || n > hi {
            self.error(path.into(), n.to_string(), valid.into());
        }
    }
    /// A range `(low, high)` at `path`: both finite, `0 < low < high <= hi` (`valid` says so).
    /// A zero-width range could only pass an exact value. A non-finite end is named by its own
    /// path (`path.0`, `path.1`).
    pub fn interval(&mut self, path: &str, (low, high): (f64, f64), hi: f64, valid: &str) {
        if !low.is_finite() || !high.is_finite() {
            let (k, v) = if low.is_finite() { (1, high) } else { (0, low) };
            self.error(format!("{path}.{k}"), format!("{v}"), valid.into());
        } else if !(low > 0.0 && low < high && high <= hi) {
            self.error(path.into(), format!("({low}, {high})"), valid.into());
        }
    }
    /// A list at `path` with at least `min` (1 or 2) entries; `what` names them (`"seeds"`).
    pub fn at_least(&mut self, path: &str, len: usize, min: usize, what: &str) {
        if len < min {
            let value = if len == 0 {
                "[]".to_string()
            } else {
                format!("{len} entries")
            };
            let n = match min {
                1 => "one".to_string(),
                2 => "two".to_string(),
                n => n.to_string(),
            };
            self.error(path.into(), value, format!("at least {n} {what}"));
        }
    }
    /// A list at `path` with at least one entry; `what` names one (`"seed"`).
    pub fn non_empty(&mut self, path: &str, len: usize, what: &str) {
        self.at_least(path, len, 1, what);
    }
    /// A list of at least `min` values at `path`, each satisfying `ok` (and finite); `valid` says
    /// what one value may be (`"in [0, 1)"`, `"> 0 Pa s"`). Entries are named `path[k]`.
    pub fn list(
        &mut self,
        path: &str,
        values: &[f64],
        min: usize,
        ok: impl Fn(f64) -> bool,
        valid: &str,
    ) {
        let what = if min == 1 { "value" } else { "values" };
        self.at_least(path, values.len(), min, &format!("{what}, each {valid}"));
        for (k, &v) in values.iter().enumerate() {
            self.range(&format!("{path}[{k}]"), v, ok(v), valid);
        }
    }
    /// A non-empty list of values > 0 at `path`; `unit` follows the bound (`" Pa s"`).
    pub fn positive_list(&mut self, path: &str, values: &[f64], unit: &str) {
        self.list(path, values, 1, |v| v > 0.0, &format!("> 0{unit}"));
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

/// Adds to `errs` an error for each non-finite number of `bad` (`(path, value)`, from
/// [`non_finite`]) that no error names yet, and puts the errors about non-finite numbers first
/// (they cause whatever else they touch), keeping the order within each group.
pub(crate) fn finite_first(errs: &mut Vec<FieldError>, bad: &[(String, f64)]) {
    for (path, v) in bad {
        if !errs.iter().any(|e| related(e.path(), path)) {
            errs.push(FieldError::Range {
                path: path.clone(),
                value: format!("{v}"),
                valid: "a finite number (NaN and infinities are refused)".into(),
            });
        }
    }
    errs.sort_by_key(|e| !bad.iter().any(|(p, _)| related(e.path(), p)));
}

/// A dotted path in one spelling, `[k]` as `.k`.
fn dotted(p: &str) -> String {
    p.replace('[', ".").replace(']', "")
}

/// Whether paths `a` and `b` name the same field, or one holds the other.
fn related(a: &str, b: &str) -> bool {
    let (a, b) = (dotted(a), dotted(b));
    a == b || b.starts_with(&format!("{a}.")) || a.starts_with(&format!("{b}."))
}

impl Scenario {
    /// All fields outside their valid range, then every top-level setting the case does not
    /// use but the scenario sets, then the case's own checks; the errors about a non-finite
    /// number (NaN, infinity) first, with one for every such number anywhere in the scenario.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut errs = vec![];
        let mut c = Check(&mut errs);
        c.finite("gravity_m_s2.0", self.gravity_m_s2.x, " m/s^2");
        c.finite("gravity_m_s2.1", self.gravity_m_s2.y, " m/s^2");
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
        // Every number must be finite, whether or not a check above reads it: a non-finite value
        // that no check reported is refused here by its path, and the errors about non-finite
        // values come first (they cause whatever else they touch).
        finite_first(&mut errs, &finite::non_finite(self));
        errs
    }
}
