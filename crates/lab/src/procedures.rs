//! The specimen set-up and the compression and direct tension procedures.
//!
//! Each test takes a bonded [`Specimen`] (from [`specimen`]) and loads it quasi-statically with
//! local damping (PFC practice): walls of a [`LoadFrame`] for compression, fixed grip particles
//! for tension. Stresses are per unit thickness `t = 1 m` (PFC2D).

use crate::measure::chord;
use crate::rock::{rock_material, wall_material, Rock};
use crate::{LabError, LabRun};
use hfdem_bonds::{install_bonds_removing_loose, write_crack_csv, InstallOptions, ParallelBonds};
use hfdem_core::{series, state_fingerprint, DVec2, Pipeline, StageList, State, BOND_THICKNESS_M};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use hfdem_specimen::{
    load_or_generate, read_frame, AxisControl, FrameWalls, GenesisParams, LoadFrame, Packing,
    SpecimenSource,
};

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

/// Loads or makes the packing of `genesis` at `path`, keeps the particles for which `keep`
/// says so (a disk cut from the packing), and bonds them.
pub fn specimen(
    rock: &Rock,
    genesis: &GenesisParams,
    path: &std::path::Path,
    keep: Option<&dyn Fn(DVec2, f64) -> bool>,
) -> Result<Specimen, LabError> {
    let (packing, source) =
        load_or_generate(path, genesis, |_, _| {}).map_err(|e| LabError::Setup(e.to_string()))?;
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
    let bond_error = |e: hfdem_bonds::BondError| LabError::Setup(format!("setup.rock.bonds: {e}"));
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
    /// Fills the end-of-test fields from the final `state` (crack counts, steps, time,
    /// particles, step, fingerprint, crack CSV) and the chord modulus and Poisson's ratio of the
    /// curve between 25 % and 50 % of `peak_pa`.
    pub fn finish(&mut self, state: &State) {
        let counts = state.cracks.counts();
        self.tensile_cracks = counts.tensile;
        self.shear_cracks = counts.shear;
        self.steps = state.clock.step;
        self.sim_time_s = state.clock.time_s;
        self.particles = state.particles.len();
        self.dt_s = state.clock.dt_s;
        self.dt_bound = state.clock.dt_bound.clone();
        self.fingerprint = state_fingerprint(state);
        let mut buf = Vec::new();
        write_crack_csv(&mut buf, state.cracks.all()).expect("writing to memory");
        self.cracks_csv = String::from_utf8(buf).expect("utf-8");
        // chord modulus and Poisson's ratio between 25 % and 50 % of the peak, before it
        let (young, poisson) = chord(&self.curve, self.peak_pa, 0.0);
        self.young_pa = young;
        self.poisson = poisson;
    }
}

/// Mean coordinate `axis` (0: x, 1: y) of the particles `band` (a strain gauge).
pub fn band_mean(s: &State, band: &[usize], axis: usize) -> f64 {
    band.iter()
        .map(|&i| s.particles.position[i][axis])
        .sum::<f64>()
        / band.len().max(1) as f64
}

/// The speed cap of a seating servo: 0.2 % of the smallest radius per step.
pub fn servo_speed_cap(min_radius_m: f64, dt_s: f64) -> f64 {
    0.002 * min_radius_m / dt_s
}

fn run_block(pipe: &mut Pipeline, state: &mut State, n: u64) -> Result<(), LabError> {
    Ok(pipe.run_steps(state, n)?)
}

/// Samples per test curve and the step budget.
pub const SAMPLE_EVERY: u64 = 20;

/// The loading stops once the stress has fallen below this fraction of the peak after it.
pub const POST_PEAK_FRACTION: f64 = 0.7;

/// Largest axial strain of a test (it stops there even without failure).
pub const MAX_STRAIN: f64 = 0.03;

/// A compression test between platens: unconfined (`confinement_pa = None`, no side walls) or
/// biaxial (side walls servo-controlled to the confinement). The strains come from the mean
/// centres of the particle bands within 3 R_max of each face. The platens first seat at a small stress
/// (the confinement, or the genesis stress), then close at `strain_rate H0`.
pub fn compression(
    rock: &Rock,
    mut sp: Specimen,
    confinement_pa: Option<f64>,
    strain_rate: f64,
    run: &mut LabRun,
) -> Result<TestResult, LabError> {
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
    let mut pipe = run.pipeline(state, stages)?;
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
        (run.progress)((axial / (2.0 * peak_strain.max(1e-4))).min(1.0));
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
    rock: &Rock,
    mut sp: Specimen,
    grip_depth_radii: f64,
    strain_rate: f64,
    run: &mut LabRun,
) -> Result<TestResult, LabError> {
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
    let mut pipe = run.pipeline(state, stages)?;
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
        (run.progress)((strain / (2.0 * peak_strain.max(1e-5))).min(1.0));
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
