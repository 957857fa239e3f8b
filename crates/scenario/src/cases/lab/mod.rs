//! The lab cases of the bonded rock (`direct-tension`, `ucs`, `biaxial`, `brazilian`,
//! `notched-tension`): what
//! they share as scenario cases (the `rock` / `rock_file` and `specimen` blocks, their checks,
//! the specimen file of each seed, the outcome, metrics and series made from the tests).
//!
//! The tests themselves (specimen set-up, compression, direct tension, Brazilian) and the
//! measurements (chord modulus, statistics over seeds) are the lab library's, `hfdem-lab`;
//! the cases call it through [`super::with_lab`].

pub mod biaxial;
pub mod brazilian;
pub mod direct_tension;
pub mod notched_tension;
pub mod ucs;

use super::CaseContext;
use crate::error::ScenarioError;
use crate::format::{Check, FieldError, TopLevel, MAX_PARTICLES};
use crate::Origin;
pub use hfdem_lab::{Rock, TestResult};
use hfdem_specimen::GenesisParams;
use serde::{Deserialize, Serialize};
use std::hash::Hasher;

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

impl LabSpecimens {
    /// The specimen file of one seed (and diameter tag, mm), relative to `base_dir` (the
    /// scenario file's directory).
    pub fn file_for(
        &self,
        base_dir: &std::path::Path,
        seed: u64,
        d_mm: Option<f64>,
    ) -> std::path::PathBuf {
        let mut name = self.file.replace("{seed}", &seed.to_string());
        if let Some(d) = d_mm {
            name = name.replace("{d}", &format!("{d}"));
        }
        base_dir.join(name)
    }
}

/// The rock, genesis and seeds of a lab case (`prefix.rock`, `prefix.rock_file`,
/// `prefix.specimen`): a `rock_file` replaces the inline rock, so both at once are refused.
pub(crate) fn lab_checks(
    c: &mut Check,
    prefix: &str,
    rock: &Rock,
    rock_file: &Option<String>,
    sp: &LabSpecimens,
) {
    rock_checks(c, &format!("{prefix}.rock"), rock);
    if rock_file.is_some() && *rock != Rock::default() {
        c.unused(
            &format!("{prefix}.rock"),
            format!("{prefix}.rock: {prefix}.rock_file gives the rock and replaces it; remove one of the two"),
        );
    }
    specimen_checks(c, &format!("{prefix}.specimen"), sp);
}

/// A case that runs only the first seed of `sp` (at `path`) refuses more.
pub(crate) fn one_seed(c: &mut Check, path: &str, kind: &str, sp: &LabSpecimens) {
    if sp.seeds.len() > 1 {
        c.unused(
            &format!("{path}.seeds"),
            format!(
                "{path}.seeds: the {kind} case runs the first seed only ({} given); give one",
                sp.seeds.len()
            ),
        );
    }
}

/// `path.name`, or `name` for an empty `path` (a rock file's own fields).
fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// The fields of a rock at `path` (`setup.rock`; empty for a rock file).
pub(crate) fn rock_checks(c: &mut Check, path: &str, rock: &Rock) {
    c.positive(
        &join(path, "contact_modulus_pa"),
        rock.contact_modulus_pa,
        " Pa",
    );
    c.positive(
        &join(path, "contact_stiffness_ratio"),
        rock.contact_stiffness_ratio,
        "",
    );
    c.range(
        &join(path, "friction"),
        rock.friction,
        rock.friction >= 0.0,
        ">= 0",
    );
    c.positive(&join(path, "density_kg_m3"), rock.density_kg_m3, " kg/m^3");
    c.range(
        &join(path, "bond_gap_ratio"),
        rock.bond_gap_ratio,
        (0.0..=0.5).contains(&rock.bond_gap_ratio),
        "[0, 0.5]",
    );
    c.unit_interval(&join(path, "local_damping"), rock.local_damping);
    // the bonds library takes an infinite strength for a bond that never breaks; a scenario
    // holds finite numbers only, and a strength far above any stress does the same
    let b = &rock.bonds;
    for (name, v) in [
        ("tensile_strength_pa", b.tensile_strength_pa),
        ("shear_strength_pa", b.shear_strength_pa),
    ] {
        c.positive(
            &join(path, &format!("bonds.{name}")),
            v,
            " Pa, finite (for bonds that never break give a strength far above any stress, e.g. 1e30)",
        );
    }
    if let Err(hfdem_bonds::BondError::Parameter { name, value, range }) = b.validate() {
        c.error(
            join(path, &format!("bonds.{name}")),
            format!("{value}"),
            range.into(),
        );
    }
}

/// The specimens at `path` (`setup.specimen`): genesis, its size, seeds and file.
pub(crate) fn specimen_checks(c: &mut Check, path: &str, sp: &LabSpecimens) {
    let g = &sp.genesis;
    match g.validate() {
        Err(hfdem_specimen::GenesisError::Parameter {
            field,
            value,
            range,
        }) => c.error(format!("{path}.genesis.{field}"), format!("{value}"), range),
        Err(_) => {}
        Ok(()) => {
            let most = max_box_area_m2(g);
            c.range(
                &format!("{path}.genesis.width_m"),
                g.width_m,
                g.width_m * g.height_m <= most,
                &format!(
                    "> 4 R_max, and W x H <= {most:.4e} m^2 (here {:.4e} m^2): the box holds at least (1 - porosity) W H / (pi R_max^2) disks, at most {MAX_PARTICLES} allowed",
                    g.width_m * g.height_m
                ),
            );
        }
    }
    c.non_empty(&format!("{path}.seeds"), sp.seeds.len(), "seed");
    if sp.file.trim().is_empty() {
        c.error(
            format!("{path}.file"),
            "\"\"".into(),
            "a file path, e.g. \"specimens/ucs-{seed}.json\"".into(),
        );
    }
    if sp.seeds.len() > 1 && !sp.file.contains("{seed}") {
        c.error(
            format!("{path}.file"),
            format!("{:?}", sp.file),
            "a path with {seed} when there are several seeds".into(),
        );
    }
}

/// The largest genesis box, m^2, that holds at most [`MAX_PARTICLES`] disks: a box `W x H`
/// holds at least `(1 - porosity) W H / (pi R_max^2)` (every disk at most `R_max`).
pub(crate) fn max_box_area_m2(g: &GenesisParams) -> f64 {
    let r = g.radii.max_radius_m();
    MAX_PARTICLES as f64 * std::f64::consts::PI * r * r / (1.0 - g.porosity)
}

/// What a lab or hydraulic case does instead of the top-level block it does not use (the
/// `Case::instead` of these cases); `setup` is the dotted path of the block holding `rock` and
/// `specimen` (`setup`, or `setup.base` in the sweeps).
/// The quasi-static check of `ucs` and `biaxial`: the first seed of `spec` compressed again at
/// `fraction` of `strain_rate_1_s` (confined at `confinement_pa`, if any). `None` when the check
/// is off (`fraction` 0).
pub(super) fn slow_rerun(
    sc: &crate::format::Scenario,
    ctx: &mut CaseContext,
    rock: &Rock,
    spec: &LabSpecimens,
    confinement_pa: Option<f64>,
    strain_rate_1_s: f64,
    fraction: f64,
) -> Result<Option<(u64, TestResult)>, ScenarioError> {
    let (true, Some(&seed)) = (fraction > 0.0, spec.seeds.first()) else {
        return Ok(None);
    };
    let g = genesis_for(spec, seed);
    let path = specimen_path(ctx, spec, seed, None);
    let t = super::with_lab(sc, ctx, |run| {
        let sp = hfdem_lab::specimen(rock, &g, &path, None)?;
        hfdem_lab::compression(rock, sp, confinement_pa, fraction * strain_rate_1_s, run)
    })?;
    Ok(Some((seed, t)))
}

pub(super) fn default_rate_check_fraction() -> f64 {
    0.5
}

pub(super) fn default_rate_check_tolerance() -> f64 {
    0.05
}

/// The quasi-static check's fields (`ucs`, `biaxial`): a fraction in [0, 1) (0: no check), a
/// tolerance in (0, 1), refused with no check unless at its default.
pub(super) fn rate_check_checks(c: &mut Check, fraction: f64, tolerance: f64) {
    c.range(
        "setup.rate_check_fraction",
        fraction,
        (0.0..1.0).contains(&fraction),
        "[0, 1) (0: no check)",
    );
    c.range(
        "setup.rate_check_tolerance",
        tolerance,
        tolerance > 0.0 && tolerance < 1.0,
        "(0, 1)",
    );
    if fraction == 0.0 && tolerance != default_rate_check_tolerance() {
        c.unused(
            "setup.rate_check_tolerance",
            "setup.rate_check_tolerance: setup.rate_check_fraction 0 turns the quasi-static check off; remove it or set a fraction in (0, 1)".into(),
        );
    }
}

pub(crate) fn unused_note(block: TopLevel, setup: &str) -> String {
    match block {
        TopLevel::Seed => format!(
            "(each specimen is made from its own seed, {setup}.specimen.seeds); remove it or set {setup}.specimen.seeds"
        ),
        TopLevel::Gravity => "(the specimens are tested without gravity); remove it".into(),
        TopLevel::Material => format!(
            "(the particles' and walls' material follows {setup}.rock); remove it or set {setup}.rock.*"
        ),
        TopLevel::Contact => format!(
            "(its contacts follow {setup}.rock, with a Verlet skin of 0.2 R_min); remove it or set {setup}.rock.*"
        ),
        TopLevel::Integrator => format!(
            "(its local damping is {setup}.rock.local_damping); remove it or set {setup}.rock.local_damping"
        ),
        TopLevel::Time | TopLevel::RecordEverySteps => "(the case does not read it); remove it".into(),
    }
}

/// The rock of a lab case: `rock`, or the content of `rock_file` (relative to the scenario's
/// directory) when that is set.
pub fn resolve_rock(
    rock: &Rock,
    rock_file: &Option<String>,
    ctx: &CaseContext,
) -> Result<Rock, ScenarioError> {
    let Some(name) = rock_file else {
        return Ok(*rock);
    };
    let path = ctx.base_dir.join(name);
    let text = std::fs::read_to_string(&path).map_err(|e| ScenarioError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let r: Rock = ron::from_str(&text).map_err(|e| {
        ScenarioError::Setup(format!(
            "{}:{}:{}: setup.rock_file: {}",
            path.display(),
            e.span.start.line,
            e.span.start.col,
            e.code
        ))
    })?;
    // the file's rock gets the checks of an inline one (and every number must be finite)
    let mut errs = Vec::new();
    rock_checks(&mut Check::new(&mut errs), "", &r);
    let shown = path.display().to_string();
    crate::format::finite_first(&mut errs, &crate::format::non_finite(&r));
    if let Some(FieldError::Range {
        path: field,
        value,
        valid,
    }) = errs.into_iter().next()
    {
        let origin = match crate::error::locate(&text, &field) {
            Some((line, col)) => Origin::File {
                path: shown,
                line,
                col,
            },
            None => Origin::FileDefault(shown),
        };
        return Err(ScenarioError::Range {
            origin,
            path: field,
            value,
            valid,
        });
    }
    Ok(r)
}

/// The specimen file of one seed (and diameter tag), relative to the scenario's directory.
pub fn specimen_path(
    ctx: &CaseContext,
    sp: &LabSpecimens,
    seed: u64,
    d_mm: Option<f64>,
) -> std::path::PathBuf {
    sp.file_for(&ctx.base_dir, seed, d_mm)
}

/// The genesis of one seed.
pub fn genesis_for(sp: &LabSpecimens, seed: u64) -> GenesisParams {
    GenesisParams { seed, ..sp.genesis }
}

/// The rock (inline or from its file) and the bonded specimen of the first seed of `specimens`
/// (loaded from its file, or made and written there): the set-up of the one-seed cases that are
/// not lab tests (`darcy-permeability`, `thermal-expansion`).
pub fn first_specimen(
    rock: &Rock,
    rock_file: &Option<String>,
    specimens: &LabSpecimens,
    ctx: &CaseContext,
) -> Result<(Rock, hfdem_lab::Specimen), ScenarioError> {
    let rock = resolve_rock(rock, rock_file, ctx)?;
    let seed = specimens.seeds[0];
    let g = genesis_for(specimens, seed);
    let path = specimen_path(ctx, specimens, seed, None);
    let sp = hfdem_lab::specimen(&rock, &g, &path, None).map_err(crate::cases::lab_error)?;
    Ok((rock, sp))
}

/// Adds the outcome fields shared by the lab cases from their tests.
pub fn outcome_from(tests: &[&TestResult]) -> crate::report::CaseOutcome {
    let mut fp = String::new();
    for t in tests {
        fp.push_str(&t.fingerprint);
    }
    let last = tests.last().copied().cloned().unwrap_or_default();
    crate::report::CaseOutcome {
        steps: tests.iter().map(|t| t.steps).sum(),
        sim_time_s: tests.iter().map(|t| t.sim_time_s).sum(),
        particles: tests.iter().map(|t| t.particles).max().unwrap_or(0),
        dt_s: last.dt_s,
        dt_bound: last.dt_bound.clone(),
        fingerprint: if tests.len() == 1 {
            fp
        } else {
            let mut h = fnv::FnvHasher::default();
            h.write(fp.as_bytes());
            format!("{:016x}", h.finish())
        },
        ..Default::default()
    }
}

/// The specimens' resolution, `W / (2 R_mean)` (disks across the width): the 2D parallel-bond
/// macro properties depend on it (PFC practice: some tens across a lab specimen), so the lab
/// cases report it next to them.
pub fn resolution_metric(specimen: &LabSpecimens) -> crate::report::Metric {
    let g = &specimen.genesis;
    crate::report::Metric::info(
        "disks across the width W / (2 R_mean)",
        "-",
        g.width_m / (2.0 * g.radii.mean_radius_m()),
    )
}

/// The stress-strain curve of a test as a series.
pub fn curve_series(name: &str, title: String, t: &TestResult) -> crate::report::Series {
    crate::report::Series::new(
        name,
        title,
        ("axial strain", "-"),
        ("axial stress", "MPa"),
        t.curve
            .iter()
            .map(|p| (p.axial_strain, p.axial_stress_pa / 1e6))
            .collect(),
    )
    .subsampled(crate::report::MAX_SERIES_POINTS)
}
