//! The lab cases of the bonded rock (`direct-tension`, `ucs`, `biaxial`, `brazilian`): the
//! specimen set-up they share, the three test procedures, and the statistics over seeds.
//!
//! Each test loads (or makes, by genesis) one packed specimen per seed
//! (`hfdem_specimen::load_or_generate`), puts it into a fresh state with the rock's contact
//! material, bonds it (`hfdem_bonds::install_bonds_removing_loose`), and loads it quasi-statically with local
//! damping (PFC practice): walls of a [`LoadFrame`] for compression, fixed grip particles for
//! tension. Stresses are per unit thickness `t = 1 m` (PFC2D).

pub mod biaxial;
pub mod brazilian;
pub mod direct_tension;
pub mod ucs;

use super::{build, pipeline_error, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use hfdem_bonds::ParallelBondParams;
use hfdem_bonds::{install_bonds_removing_loose, write_crack_csv, InstallOptions, ParallelBonds};
use hfdem_core::{
    fingerprint, series, DVec2, Material, Pipeline, StageList, State, BOND_THICKNESS_M,
};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use hfdem_specimen::{
    load_or_generate, read_frame, AxisControl, FrameWalls, GenesisParams, LoadFrame, Packing,
    SpecimenSource,
};
use serde::{Deserialize, Serialize};
use std::hash::Hasher;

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

/// The rock, genesis and seeds of a lab case.
/// The rock, genesis and seeds of a lab case.
pub(crate) fn lab_checks(c: &mut Check, prefix: &str, rock: &Rock, sp: &LabSpecimens) {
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
        c.error(
            format!("{prefix}.rock.bonds.{name}"),
            format!("{value}"),
            range.into(),
        );
    }
    if let Err(hfdem_specimen::GenesisError::Parameter {
        field,
        value,
        range,
    }) = sp.genesis.validate()
    {
        c.error(
            format!("{prefix}.specimen.genesis.{field}"),
            format!("{value}"),
            range,
        );
    }
    if sp.seeds.is_empty() {
        c.error(
            format!("{prefix}.specimen.seeds"),
            "[]".into(),
            "at least one seed".into(),
        );
    }
    if sp.file.trim().is_empty() {
        c.error(
            format!("{prefix}.specimen.file"),
            "\"\"".into(),
            "a file path, e.g. \"specimens/ucs-{seed}.json\"".into(),
        );
    }
    if sp.seeds.len() > 1 && !sp.file.contains("{seed}") {
        c.error(
            format!("{prefix}.specimen.file"),
            format!("{:?}", sp.file),
            "a path with {seed} when there are several seeds".into(),
        );
    }
}

/// What a lab or hydraulic case does instead of the top-level block it does not use (the
/// `Case::instead` of these cases); `setup` is the dotted path of the block holding `rock` and
/// `specimen` (`setup`, or `setup.base` in the sweeps).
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
    if let Err(e) = r.bonds.validate() {
        return Err(ScenarioError::Setup(format!(
            "{}: bonds: {e}",
            path.display()
        )));
    }
    Ok(r)
}

/// The particle material of a rock (PFC2D contact modulus: `k_n = 2 E_c t`).
pub fn rock_material(rock: &Rock) -> Material {
    let kn = 2.0 * rock.contact_modulus_pa * BOND_THICKNESS_M;
    Material {
        density_kg_m3: rock.density_kg_m3,
        normal_stiffness_n_m: kn,
        shear_stiffness_n_m: kn / rock.contact_stiffness_ratio,
        friction: rock.friction,
    }
}

/// The wall material of the tests: as stiff as the particles, frictionless (smooth platens).
pub fn wall_material(rock: &Rock) -> Material {
    Material {
        friction: 0.0,
        ..rock_material(rock)
    }
}

/// A specimen ready for a test: the bonded state and its packing.
pub struct Specimen {
    /// The state: particles (material 0), bonds; walls are added by the test (material 1).
    pub state: State,
    /// The packing it came from (box, porosity, genesis stress).
    pub packing: Packing,
    /// Whether the packing was loaded or generated.
    pub source: SpecimenSource,
    /// Bonds installed.
    pub bonds: usize,
}

/// The specimen file of one seed (and diameter tag), relative to the scenario's directory.
pub fn specimen_path(
    ctx: &CaseContext,
    sp: &LabSpecimens,
    seed: u64,
    d_mm: Option<f64>,
) -> std::path::PathBuf {
    let mut name = sp.file.replace("{seed}", &seed.to_string());
    if let Some(d) = d_mm {
        name = name.replace("{d}", &format!("{d}"));
    }
    ctx.base_dir.join(name)
}

/// Loads or makes the packing of `genesis` at `path`, keeps the particles for which `keep`
/// says so (a disk cut from the packing), and bonds them.
pub fn specimen(
    rock: &Rock,
    genesis: &GenesisParams,
    path: &std::path::Path,
    keep: Option<&dyn Fn(DVec2, f64) -> bool>,
) -> Result<Specimen, ScenarioError> {
    let (packing, source) = load_or_generate(path, genesis, |_, _| {})
        .map_err(|e| ScenarioError::Setup(e.to_string()))?;
    let mut state = State::new(vec![rock_material(rock), wall_material(rock)]);
    state.gravity_m_s2 = DVec2::ZERO;
    packing.push_into(&mut state, 0, rock.density_kg_m3);
    if let Some(keep) = keep {
        let p = &state.particles;
        let mask: Vec<bool> = (0..p.len())
            .map(|i| keep(p.position[i], p.radius[i]))
            .collect();
        state.particles.retain(&mask);
    }
    let rmin = state.particles.min_radius();
    let opts = InstallOptions {
        gap_tolerance_m: rock.bond_gap_ratio * rmin,
        seed: genesis.seed,
    };
    let bond_error =
        |e: hfdem_bonds::BondError| ScenarioError::Setup(format!("setup.rock.bonds: {e}"));
    // particles left without a bond (floaters of genesis, grains cut loose at a disk's rim) are
    // loose debris, not rock: they are removed and the rest bonded again
    let (report, _) =
        install_bonds_removing_loose(&mut state, &rock.bonds, &opts).map_err(bond_error)?;
    Ok(Specimen {
        state,
        packing,
        source,
        bonds: report.bonds,
    })
}

/// The mechanics of a bonded test: linear contact, parallel bonds, leapfrog with the rock's
/// local damping, and the load frame when there is one.
pub fn bonded_stages(rock: &Rock, state: &State) -> StageList {
    let rmin = state.particles.min_radius();
    let mut stages = StageList::new();
    stages.add(LinearContact::new(LinearContactParams {
        skin_m: 0.2 * rmin,
        ..Default::default()
    }));
    stages.add(ParallelBonds::new());
    stages.add(Leapfrog {
        local_damping: rock.local_damping,
        ..Leapfrog::default()
    });
    stages
}

/// Elastic strain energy of the particle contacts, J: `Fn^2 / (2 kn) + Fs^2 / (2 ks)` per
/// touching pair (the rock material mixed with itself; wall contacts are not counted).
pub fn contact_energy_j(state: &State, rock: &Rock) -> f64 {
    let m = rock_material(rock);
    let kn = series(m.normal_stiffness_n_m, m.normal_stiffness_n_m);
    let ks = series(m.shear_stiffness_n_m, m.shear_stiffness_n_m);
    let c = &state.contacts;
    let mut e = 0.0;
    for k in 0..c.len() {
        let d = c.overlap_m[k];
        if d > 0.0 {
            e += 0.5 * kn * d * d + 0.5 * c.shear_force_n[k].length_squared() / ks;
        }
    }
    e
}

/// One point of a loading curve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadPoint {
    /// Axial strain (compression or extension positive, as the test loads), -.
    pub axial_strain: f64,
    /// Axial stress (the test's sense positive), Pa.
    pub axial_stress_pa: f64,
    /// Lateral strain (expansion positive), -.
    pub lateral_strain: f64,
    /// Cracks so far.
    pub cracks: u64,
}

/// What one test measured.
#[derive(Debug, Clone, Default)]
pub struct TestResult {
    /// Peak axial stress, Pa.
    pub peak_pa: f64,
    /// Young's modulus from the chord between 25 % and 50 % of the peak, Pa (NaN when the
    /// curve does not cross both).
    pub young_pa: f64,
    /// Poisson's ratio over the same chord (NaN when not measured).
    pub poisson: f64,
    /// The loading curve.
    pub curve: Vec<LoadPoint>,
    /// Tensile and shear cracks at the end.
    pub tensile_cracks: u64,
    /// Shear cracks at the end.
    pub shear_cracks: u64,
    /// Steps run.
    pub steps: u64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Particles.
    pub particles: usize,
    /// Last step, s.
    pub dt_s: f64,
    /// What set it.
    pub dt_bound: String,
    /// Fingerprint of the final state.
    pub fingerprint: String,
    /// The crack CSV of the run.
    pub cracks_csv: String,
}

impl TestResult {
    fn finish(&mut self, state: &State) {
        let counts = state.cracks.counts();
        self.tensile_cracks = counts.tensile;
        self.shear_cracks = counts.shear;
        self.steps = state.clock.step;
        self.sim_time_s = state.clock.time_s;
        self.particles = state.particles.len();
        self.dt_s = state.clock.dt_s;
        self.dt_bound = state.clock.dt_bound.clone();
        self.fingerprint = fingerprint(&state.particles);
        let mut buf = Vec::new();
        write_crack_csv(&mut buf, state.cracks.all()).expect("writing to memory");
        self.cracks_csv = String::from_utf8(buf).expect("utf-8");
        // chord modulus and Poisson's ratio between 25 % and 50 % of the peak, before it
        let (young, poisson) = chord(&self.curve, self.peak_pa, 0.0);
        self.young_pa = young;
        self.poisson = poisson;
    }
}

/// The chord between 25 % and 50 % of the peak of `stress - offset` on the rising curve:
/// `(d stress / d axial, d lateral / d axial)`.
pub fn chord(curve: &[LoadPoint], peak: f64, offset: f64) -> (f64, f64) {
    let top = peak - offset;
    let at = |frac: f64| -> Option<LoadPoint> {
        let level = frac * top;
        for w in curve.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (sa, sb) = (a.axial_stress_pa - offset, b.axial_stress_pa - offset);
            if sa < level && sb >= level {
                let f = (level - sa) / (sb - sa);
                return Some(LoadPoint {
                    axial_strain: a.axial_strain + f * (b.axial_strain - a.axial_strain),
                    axial_stress_pa: level + offset,
                    lateral_strain: a.lateral_strain + f * (b.lateral_strain - a.lateral_strain),
                    cracks: a.cracks,
                });
            }
        }
        None
    };
    match (at(0.25), at(0.5)) {
        (Some(a), Some(b)) if b.axial_strain > a.axial_strain => {
            let de = b.axial_strain - a.axial_strain;
            (
                (b.axial_stress_pa - a.axial_stress_pa) / de,
                (b.lateral_strain - a.lateral_strain) / de,
            )
        }
        _ => (f64::NAN, f64::NAN),
    }
}

/// Mean coordinate `axis` (0: x, 1: y) of the particles `band` (a strain gauge).
fn band_mean(s: &State, band: &[usize], axis: usize) -> f64 {
    band.iter()
        .map(|&i| s.particles.position[i][axis])
        .sum::<f64>()
        / band.len().max(1) as f64
}

/// The speed cap of a seating servo: 0.2 % of the smallest radius per step.
pub(crate) fn servo_speed_cap(min_radius_m: f64, dt_s: f64) -> f64 {
    0.002 * min_radius_m / dt_s
}

fn run_block(pipe: &mut Pipeline, state: &mut State, n: u64) -> Result<(), ScenarioError> {
    pipe.run_steps(state, n).map_err(pipeline_error)
}

/// Samples per test curve and the step budget.
pub(crate) const SAMPLE_EVERY: u64 = 20;

/// The loading stops once the stress has fallen below this fraction of the peak after it.
pub(crate) const POST_PEAK_FRACTION: f64 = 0.7;

/// Largest axial strain of a test (it stops there even without failure).
pub(crate) const MAX_STRAIN: f64 = 0.03;

/// A compression test between platens: unconfined (`confinement_pa = None`, no side walls) or
/// biaxial (side walls servo-controlled to the confinement). The strains come from the mean
/// centres of the particle bands within 3 R_max of each face. The platens first seat at a small stress
/// (the confinement, or the genesis stress), then close at `strain_rate H0`.
pub fn compression(
    sc: &Scenario,
    rock: &Rock,
    mut sp: Specimen,
    confinement_pa: Option<f64>,
    strain_rate: f64,
    ctx: &mut CaseContext,
) -> Result<TestResult, ScenarioError> {
    let state = &mut sp.state;
    let lo = sp.packing.box_low_m;
    let size = sp.packing.box_size_m;
    let hi = lo + size;
    let walls = match confinement_pa {
        Some(_) => FrameWalls::add_box(state, lo, hi, 0.25 * size.max_element(), 1),
        None => FrameWalls::add_platens(
            state,
            lo.x - 0.5 * size.x,
            hi.x + 0.5 * size.x,
            lo.y,
            hi.y,
            1,
        ),
    };
    // the outer columns, for the lateral strain of an unconfined test
    let rmax = state.particles.max_radius();
    let p = &state.particles;
    let left: Vec<usize> = (0..p.len())
        .filter(|&i| p.position[i].x < lo.x + 3.0 * rmax)
        .collect();
    let right: Vec<usize> = (0..p.len())
        .filter(|&i| p.position[i].x > hi.x - 3.0 * rmax)
        .collect();
    let bottom: Vec<usize> = (0..p.len())
        .filter(|&i| p.position[i].y < lo.y + 3.0 * rmax)
        .collect();
    let top: Vec<usize> = (0..p.len())
        .filter(|&i| p.position[i].y > hi.y - 3.0 * rmax)
        .collect();
    let width_now = |s: &State| band_mean(s, &right, 0) - band_mean(s, &left, 0);
    // strains from the outer particle bands (gauges), not from the walls: a wall's position also
    // holds the compliance of its contacts (several % of the specimen's)
    let height_now = |s: &State| band_mean(s, &top, 1) - band_mean(s, &bottom, 1);
    let mut stages = bonded_stages(rock, state);
    let frame = stages.add(LoadFrame::new(walls, size));
    let mut pipe = build(sc, state, stages, ctx)?;
    let dt = state.clock.dt_s;
    let rmin = sp.packing.min_radius_m();
    let max_speed = servo_speed_cap(rmin, dt);
    // seating
    let seat = confinement_pa.unwrap_or(0.5 * sp.packing.stress_pa.y.max(1.0));
    if confinement_pa.is_some() {
        pipe.get_mut(frame).set(
            0,
            AxisControl::Servo {
                stress_pa: seat,
                max_speed_m_s: max_speed,
            },
        );
    }
    pipe.get_mut(frame).set(
        1,
        AxisControl::Servo {
            stress_pa: seat,
            max_speed_m_s: max_speed,
        },
    );
    let mut settled = 0;
    for _ in 0..400 {
        run_block(&mut pipe, state, 50)?;
        let r = read_frame(state, &walls, size).stress_pa;
        let ok_y = (r.y / seat - 1.0).abs() < 0.02;
        let ok_x = confinement_pa.is_none() || (r.x / seat - 1.0).abs() < 0.02;
        settled = if ok_x && ok_y { settled + 1 } else { 0 };
        if settled >= 3 {
            break;
        }
    }
    // loading
    let h0 = read_frame(state, &walls, size).size_m.y;
    let g0 = height_now(state);
    let w0 = width_now(state);
    pipe.get_mut(frame).set(
        1,
        AxisControl::Close {
            closing_speed_m_s: strain_rate * h0,
        },
    );
    let mut res = TestResult::default();
    let mut peak = f64::NEG_INFINITY;
    let mut peak_strain = 0.0;
    loop {
        run_block(&mut pipe, state, SAMPLE_EVERY)?;
        let r = read_frame(state, &walls, size);
        let axial = (g0 - height_now(state)) / g0;
        let w = width_now(state);
        let pt = LoadPoint {
            axial_strain: axial,
            axial_stress_pa: r.stress_pa.y,
            lateral_strain: (w - w0) / w0,
            cracks: state.cracks.len() as u64,
        };
        res.curve.push(pt);
        if pt.axial_stress_pa > peak {
            peak = pt.axial_stress_pa;
            peak_strain = axial;
        }
        ctx.progress((axial / (2.0 * peak_strain.max(1e-4))).min(1.0));
        if (axial > peak_strain * 1.02
            && pt.axial_stress_pa < POST_PEAK_FRACTION * peak
            && !state.cracks.is_empty())
            || axial > MAX_STRAIN
        {
            break;
        }
    }
    res.peak_pa = peak;
    res.finish(state);
    if let Some(s3) = confinement_pa {
        // the deviator's chord for a confined test
        let (e, nu) = chord(&res.curve, peak, s3);
        res.young_pa = e;
        res.poisson = nu;
    }
    Ok(res)
}

/// A direct tension test: the particles within `grip_depth` of the top and the bottom face are
/// fixed grips, first held while the specimen settles free of its genesis walls, then pulled
/// apart at `strain_rate H0`. The tensile stress is the mean force of the two grips over the
/// width.
pub fn direct_tension(
    sc: &Scenario,
    rock: &Rock,
    mut sp: Specimen,
    grip_depth_radii: f64,
    strain_rate: f64,
    ctx: &mut CaseContext,
) -> Result<TestResult, ScenarioError> {
    let state = &mut sp.state;
    let lo = sp.packing.box_low_m;
    let size = sp.packing.box_size_m;
    let depth = grip_depth_radii * state.particles.max_radius();
    let p = &state.particles;
    let bottom: Vec<usize> = (0..p.len())
        .filter(|&i| p.position[i].y < lo.y + depth)
        .collect();
    let top: Vec<usize> = (0..p.len())
        .filter(|&i| p.position[i].y > lo.y + size.y - depth)
        .collect();
    for &i in bottom.iter().chain(&top) {
        state.particles.fix(i, DVec2::ZERO);
    }
    let stages = bonded_stages(rock, state);
    let mut pipe = build(sc, state, stages, ctx)?;
    // settle free of the genesis walls
    run_block(&mut pipe, state, 2000)?;
    let v = 0.5 * strain_rate * size.y;
    for &i in &bottom {
        state.particles.velocity[i] = DVec2::new(0.0, -v);
    }
    for &i in &top {
        state.particles.velocity[i] = DVec2::new(0.0, v);
    }
    let grip_force = |s: &State| -> f64 {
        let f_top: f64 = top.iter().map(|&i| s.particles.force[i].y).sum();
        let f_bottom: f64 = bottom.iter().map(|&i| s.particles.force[i].y).sum();
        // the specimen pulls the top grip down and the bottom grip up
        0.5 * (f_bottom - f_top)
    };
    let t0 = state.clock.time_s;
    let mut res = TestResult::default();
    let mut peak = f64::NEG_INFINITY;
    let mut peak_strain = 0.0;
    loop {
        run_block(&mut pipe, state, SAMPLE_EVERY)?;
        let strain = 2.0 * v * (state.clock.time_s - t0) / size.y;
        let pt = LoadPoint {
            axial_strain: strain,
            axial_stress_pa: grip_force(state) / (size.x * BOND_THICKNESS_M),
            lateral_strain: 0.0,
            cracks: state.cracks.len() as u64,
        };
        res.curve.push(pt);
        if pt.axial_stress_pa > peak {
            peak = pt.axial_stress_pa;
            peak_strain = strain;
        }
        ctx.progress((strain / (2.0 * peak_strain.max(1e-5))).min(1.0));
        if (strain > peak_strain * 1.02
            && pt.axial_stress_pa < (1.0 - POST_PEAK_FRACTION) * peak
            && !state.cracks.is_empty())
            || strain > MAX_STRAIN
        {
            break;
        }
    }
    res.peak_pa = peak;
    res.finish(state);
    res.poisson = f64::NAN;
    Ok(res)
}

/// Mean and sample standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// Least-squares line `y = a + b x`: `(a, b)`.
pub fn fit_line(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let b = sxy / sxx;
    (my - b * mx, b)
}

/// The genesis of one seed.
pub fn genesis_for(sp: &LabSpecimens, seed: u64) -> GenesisParams {
    GenesisParams { seed, ..sp.genesis }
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
