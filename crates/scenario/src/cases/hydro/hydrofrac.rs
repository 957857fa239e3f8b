//! `hydrofrac`: fluid injected into a borehole in bonded granite under biaxial confinement
//! (sigma_max vertical, sigma_min horizontal), the pore network carrying it into the cracks it
//! opens.
//!
//! References: Hubbert & Willis (1957) for an impermeable rock,
//! `P_b = 3 sigma_min - sigma_max + T - P0` (T1.9); Haimson & Fairhurst (1967) for a penetrating
//! fluid,
//! `P_b = (3 sigma_min - sigma_max + T - 2 eta P0) / (2 (1 - eta))`,
//! `eta = alpha (1 - 2 nu) / (2 (1 - nu))` (the form of Zoback, Reservoir Geomechanics, eq. 7.6);
//! `T` from a direct tension test of the same rock. The fracture should grow parallel to
//! sigma_max.

use super::{
    arms, crack_axis, extent_along, final_fingerprint, fluid_param_checks, inject,
    injection_checks, span_along, stress_map, tensile_strength, tip_speed, update_checks,
    Injection, TensionSource,
};
use crate::cases::lab::{lab_checks, specimen_checks, LabSpecimens, Rock};
use crate::cases::{Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, Metric, OutputFile, Series, MAX_SERIES_POINTS};
use hfdem_bonds::write_crack_csv;
use hfdem_core::CrackKind;
use serde::{Deserialize, Serialize};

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
    /// Confining stress along x (the left and right walls), Pa (> 0, compression positive).
    pub sigma_x_pa: f64,
    /// Confining stress along y (the bottom and top walls), Pa (> 0). The larger of the two is
    /// sigma_max: the fracture should grow along its axis.
    pub sigma_y_pa: f64,
    /// How the block is brought to its start state before injection (equilibrium criteria, the
    /// easing of the borehole to its start pressure).
    pub start: StartProtocol,
    /// The fluid.
    #[serde(default)]
    pub fluid: hfdem_hydro::FluidParams,
    /// Pressure update.
    #[serde(default)]
    pub update: hfdem_hydro::FluidUpdate,
    /// How the borehole is loaded (required; the `hydrofrac-loading-rate` sweep sets its own
    /// ramps and refuses it).
    #[serde(default)]
    pub injection: Option<hfdem_hydro::BoreholeLoading>,
    /// Injection stops after this time at the latest, s (> 0; required, and refused by the
    /// `hydrofrac-loading-rate` sweep, which derives it from each ramp).
    #[serde(default)]
    pub max_injection_time_s: Option<f64>,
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
    /// Poisson's ratio for Haimson-Fairhurst, in [0, 0.5) (required by the cases that report
    /// Haimson-Fairhurst, refused by `hydrofrac-loading-rate`).
    #[serde(default)]
    pub poisson_ratio: Option<f64>,
    /// Biot coefficient for Haimson-Fairhurst, in [0, 1] (as `poisson_ratio`).
    #[serde(default)]
    pub biot_coefficient: Option<f64>,
    /// Relative tolerance of the breakdown pressure against Hubbert-Willis, in (0, 1] (required;
    /// the sweeps judge other figures and refuse it).
    #[serde(default)]
    pub breakdown_tolerance: Option<f64>,
    /// Largest angle between the crack cloud's axis and sigma_max, degrees, in (0, 90]
    /// (required; the sweeps judge other figures and refuse it).
    #[serde(default)]
    pub orientation_tolerance_deg: Option<f64>,
}

/// The start state of an injection: confinement to equilibrium, then the borehole eased to
/// its start pressure and held to equilibrium again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartProtocol {
    /// Confinement (and the hold after the easing) ends once the mean unbalanced force over
    /// the mean contact and bond force is below this ratio (PFC's equilibrium criterion), in
    /// (0, 1e-2].
    pub unbalanced_force_ratio: f64,
    /// ... and both wall stresses are within this relative tolerance of their targets, in
    /// (0, 0.1].
    pub wall_stress_tolerance: f64,
    /// Largest number of steps of the confinement, and of the hold (>= 1000); not meeting the
    /// criteria within it is an error that says what to change.
    pub max_steps: u64,
    /// The borehole pressure eases from the pore pressure to the loading's start pressure
    /// (a rate's `initial_pressure_pa`, a ramp's `start_pa`; a staged schedule starts from the
    /// pore pressure and is not eased) over this time, s (> 0).
    pub ease_s: f64,
    /// Cracks allowed before injection (confinement, easing and hold), >= 0; more fail the
    /// case's start-state check.
    #[serde(default)]
    pub max_start_cracks: u64,
    /// Largest servo wall speed, as the fraction of the smallest radius a wall may move per
    /// step, in (0, 0.01] (default 1e-4: a wall at speed `v` sends a stress wave `rho c v` into
    /// the rock, and the lab tests' 0.002 cracked the bonds at the walls).
    #[serde(default = "default_wall_speed")]
    pub wall_speed_radii_per_step: f64,
}

/// 1e-4 R_min per step: about 0.6 m/s for the `hydrofrac` block (R_min 0.8 mm, dt 1.3e-7 s).
/// A wall that starts at speed `v` sends a stress wave of `rho c v` into the rock (`c` the P
/// wave speed, about 1,700 m/s here): 0.6 m/s is 2.7 MPa against the bonds' 10 MPa. The lab
/// tests' 0.002 (12 m/s, 54 MPa) cracked the bonds at the walls within 60 steps.
fn default_wall_speed() -> f64 {
    1e-4
}

impl Hydrofrac {
    /// The larger confining stress sigma_max, Pa.
    pub fn sigma_max_pa(&self) -> f64 {
        self.sigma_x_pa.max(self.sigma_y_pa)
    }
    /// The smaller confining stress sigma_min, Pa.
    pub fn sigma_min_pa(&self) -> f64 {
        self.sigma_x_pa.min(self.sigma_y_pa)
    }
    /// The direction of sigma_max (x or y; y when the two are equal).
    pub fn sigma_max_direction(&self) -> hfdem_core::DVec2 {
        if self.sigma_x_pa > self.sigma_y_pa {
            hfdem_core::DVec2::X
        } else {
            hfdem_core::DVec2::Y
        }
    }
}

impl Case for Hydrofrac {
    const KIND: &'static str = "hydrofrac";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block, "setup")
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        hydrofrac_checks(c, "setup", self);
        required(c, "setup", self, &ALL_FIELDS);
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// The optional fields of [`Hydrofrac`] that a case either needs or replaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Field {
    /// `injection`.
    Injection,
    /// `max_injection_time_s`.
    MaxInjectionTime,
    /// `breakdown_tolerance`.
    BreakdownTolerance,
    /// `orientation_tolerance_deg`.
    OrientationTolerance,
    /// `poisson_ratio`.
    PoissonRatio,
    /// `biot_coefficient`.
    BiotCoefficient,
}

/// Every optional field of [`Hydrofrac`].
pub(crate) const ALL_FIELDS: [Field; 6] = [
    Field::Injection,
    Field::MaxInjectionTime,
    Field::BreakdownTolerance,
    Field::OrientationTolerance,
    Field::PoissonRatio,
    Field::BiotCoefficient,
];

impl Field {
    fn name(self) -> &'static str {
        match self {
            Field::Injection => "injection",
            Field::MaxInjectionTime => "max_injection_time_s",
            Field::BreakdownTolerance => "breakdown_tolerance",
            Field::OrientationTolerance => "orientation_tolerance_deg",
            Field::PoissonRatio => "poisson_ratio",
            Field::BiotCoefficient => "biot_coefficient",
        }
    }
    fn is_given(self, s: &Hydrofrac) -> bool {
        match self {
            Field::Injection => s.injection.is_some(),
            Field::MaxInjectionTime => s.max_injection_time_s.is_some(),
            Field::BreakdownTolerance => s.breakdown_tolerance.is_some(),
            Field::OrientationTolerance => s.orientation_tolerance_deg.is_some(),
            Field::PoissonRatio => s.poisson_ratio.is_some(),
            Field::BiotCoefficient => s.biot_coefficient.is_some(),
        }
    }
    fn example(self) -> &'static str {
        match self {
            Field::Injection => {
                "a loading, e.g. Rate(flow_rate_m3_s: 1e-4, initial_pressure_pa: 6e6)"
            }
            Field::MaxInjectionTime => "> 0 s",
            Field::BreakdownTolerance => "(0, 1]",
            Field::OrientationTolerance => "(0, 90] deg",
            Field::PoissonRatio => "[0, 0.5)",
            Field::BiotCoefficient => "[0, 1]",
        }
    }
}

/// Each of `fields` must be given in `s` (at `path`).
pub(crate) fn required(c: &mut Check, path: &str, s: &Hydrofrac, fields: &[Field]) {
    for &f in fields {
        if !f.is_given(s) {
            c.error(
                format!("{path}.{}", f.name()),
                "missing".into(),
                f.example().into(),
            );
        }
    }
}

/// Each of `fields` is replaced or not read by the sweep `kind`: given in `s` (at `path`), it is
/// refused with `why`.
pub(crate) fn refused(
    c: &mut Check,
    path: &str,
    s: &Hydrofrac,
    kind: &str,
    fields: &[(Field, &str)],
) {
    for &(f, why) in fields {
        if f.is_given(s) {
            let at = format!("{path}.{}", f.name());
            let message = format!("{at}: the {kind} case does not read it ({why}); remove it");
            c.unused(&at, message);
        }
    }
}

/// Hubbert-Willis breakdown (the Kirsch initiation) `3 sigma_min - sigma_max + T`, Pa, with zero
/// initial pore pressure.
pub fn hubbert_willis(s: &Hydrofrac, t: f64) -> f64 {
    3.0 * s.sigma_min_pa() - s.sigma_max_pa() + t
}

/// Haimson-Fairhurst breakdown with zero initial pore pressure, Pa (NaN without
/// `poisson_ratio` and `biot_coefficient`, which the cases that report it require).
pub fn haimson_fairhurst(s: &Hydrofrac, t: f64) -> f64 {
    let (Some(nu), Some(alpha)) = (s.poisson_ratio, s.biot_coefficient) else {
        return f64::NAN;
    };
    let eta = alpha * (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu));
    hubbert_willis(s, t) / (2.0 * (1.0 - eta))
}

/// What the analysis of one injection found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FractureFigures {
    /// Breakdown: the peak of a borehole pressure that rose, with a fracture grown from the
    /// borehole wall, Pa (NaN when the pressure never rose above its start or no fracture grew
    /// from the borehole).
    pub breakdown_pa: f64,
    /// Whether the borehole pressure rose above its first sample (by more than 0.1 %).
    pub pressure_rose: bool,
    /// Borehole pressure at the first crack of the borehole fracture, Pa.
    pub initiation_pa: f64,
    /// Angle between the borehole fracture's axis and sigma_max, degrees (NaN: fewer than 3
    /// cracks).
    pub angle_to_sigma_max_deg: f64,
    /// Tip-to-tip length of the borehole fracture, m.
    pub length_m: f64,
    /// Tip-to-tip extent of the wet domains along the fracture, m.
    pub wetted_length_m: f64,
    /// Tips of the fracture (2: two wings, 1: one).
    pub tips: usize,
    /// Tip speed, m/s.
    pub speed_m_s: f64,
    /// Arms of the crack pattern (2: one straight fracture).
    pub arms: usize,
    /// Tensile cracks of the injection (all of them).
    pub tensile: u64,
    /// Shear cracks of the injection (all of them).
    pub shear: u64,
    /// Cracks of the borehole fracture.
    pub fracture_cracks: u64,
    /// Cracks of the injection away from the borehole fracture.
    pub cracks_elsewhere: u64,
    /// Drop of the borehole pressure from its peak to the end, fraction of the peak.
    pub pressure_drop: f64,
    /// Pressure at the end over the pressure at breakdown minus 1 (rising: > 0).
    pub final_over_peak: f64,
    /// Wall time from the start of the confinement to the breakdown sample, s (NaN without a
    /// breakdown; a run time, not a result).
    pub breakdown_wall_s: f64,
}

/// Largest mass-balance error over the injected volume: round-off of the pressure solves
/// accumulated over the run (measured 2e-10 on the default case).
pub const MASS_BALANCE_TOLERANCE: f64 = 1e-9;

/// Measures the fracture an injection left.
pub fn analyse(inj: &Injection) -> FractureFigures {
    let all = inj.injection_cracks();
    let member = inj.fracture_membership();
    let cracks: Vec<hfdem_core::Crack> = all
        .iter()
        .zip(&member)
        .filter(|(_, &m)| m)
        .map(|(c, _)| *c)
        .collect();
    let centre = inj.centre;
    let dir = inj.sigma_max_direction;
    let (axis, mean, angle) = match crack_axis(&cracks) {
        Some((axis, mean, _)) => (axis, mean, axis.dot(dir).abs().min(1.0).acos().to_degrees()),
        None => (dir, centre, f64::NAN),
    };
    let band = 4.0 * inj.r_max_m;
    let length = extent_along(
        cracks.iter().map(|c| c.location_m),
        mean,
        axis,
        f64::INFINITY,
    );
    let wetted = span_along(
        super::wet_domain_centroids(&inj.domains, inj.wet_pressure_pa),
        mean,
        axis,
        band,
    );
    let tensile = all.iter().filter(|c| c.kind == CrackKind::Tensile).count() as u64;
    let finite: Vec<&super::Sample> = inj
        .samples
        .iter()
        .filter(|p| p.pressure_pa.is_finite())
        .collect();
    let first = finite.first().map_or(f64::NAN, |p| p.pressure_pa);
    let peak = finite
        .iter()
        .map(|p| p.pressure_pa)
        .fold(f64::NEG_INFINITY, f64::max);
    let peak_wall_s = finite
        .iter()
        .find(|p| p.pressure_pa == peak)
        .map_or(f64::NAN, |p| p.wall_s);
    let rose = peak > first * (1.0 + 1e-3);
    let initiation = inj
        .samples
        .iter()
        .find(|p| p.fracture > 0)
        .map_or(f64::NAN, |p| p.pressure_pa);
    let last = finite.last().map_or(0.0, |p| p.pressure_pa);
    FractureFigures {
        // a pressure that never rose, or no fracture from the borehole: no breakdown
        breakdown_pa: if rose && !cracks.is_empty() {
            peak
        } else {
            f64::NAN
        },
        pressure_rose: rose,
        initiation_pa: initiation,
        angle_to_sigma_max_deg: angle,
        length_m: length,
        wetted_length_m: wetted,
        tips: super::tips_along(&cracks, centre, axis),
        speed_m_s: tip_speed(&cracks, centre),
        arms: arms(
            &cracks,
            centre,
            inj.borehole_radius_m + 1.5 * inj.r_max_m,
            3,
        ),
        tensile,
        shear: all.len() as u64 - tensile,
        fracture_cracks: cracks.len() as u64,
        cracks_elsewhere: (all.len() - cracks.len()) as u64,
        pressure_drop: (peak - last) / peak,
        final_over_peak: last / peak - 1.0,
        breakdown_wall_s: if rose && !cracks.is_empty() {
            peak_wall_s
        } else {
            f64::NAN
        },
    }
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &Hydrofrac,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let resolved = Hydrofrac {
        rock: crate::cases::lab::resolve_rock(&s.rock, &s.rock_file, ctx)?,
        rock_file: None,
        ..s.clone()
    };
    let s = &resolved;
    let t = tensile_strength(sc, &s.rock, &s.tension, ctx)?;
    let inj = inject(sc, s, None, ctx)?;
    let f = analyse(&inj);
    let (hw, hf) = (hubbert_willis(s, t), haimson_fairhurst(s, t));
    let mut out = CaseOutcome {
        steps: inj.state.clock.step,
        sim_time_s: inj.state.clock.time_s,
        particles: inj.state.particles.len(),
        dt_s: inj.state.clock.dt_s,
        dt_bound: inj.state.clock.dt_bound.clone(),
        fingerprint: final_fingerprint(&inj),
        ..Default::default()
    };
    let m = &mut out.metrics;
    m.push(Metric::info(
        "T (direct tension, same rock)",
        "MPa",
        t / 1e6,
    ));
    m.push(Metric::checked(
        "breakdown pressure vs Hubbert-Willis 3 s_min - s_max + T",
        "MPa",
        f.breakdown_pa / 1e6,
        hw / 1e6,
        s.breakdown_tolerance.unwrap_or(f64::NAN),
    ));
    m.push(Metric::compared(
        "breakdown pressure vs Haimson-Fairhurst",
        "MPa",
        f.breakdown_pa / 1e6,
        hf / 1e6,
    ));
    m.push(Metric::info(
        "borehole pressure rose above its start (1: yes)",
        "-",
        f.pressure_rose as u8 as f64,
    ));
    m.push(Metric::info(
        "initiation pressure (first crack of the borehole fracture)",
        "MPa",
        f.initiation_pa / 1e6,
    ));
    let dir = if s.sigma_x_pa > s.sigma_y_pa {
        "x"
    } else {
        "y"
    };
    if s.sigma_x_pa == s.sigma_y_pa {
        m.push(Metric::info(
            "angle between the borehole fracture's axis and y (isotropic confinement: not judged)",
            "deg",
            f.angle_to_sigma_max_deg,
        ));
    } else {
        m.push(Metric::checked(
            format!("angle between the borehole fracture's axis and sigma_max (along {dir})"),
            "deg",
            f.angle_to_sigma_max_deg,
            0.0,
            s.orientation_tolerance_deg.unwrap_or(f64::NAN),
        ));
    }
    m.push(Metric::info(
        "fracture length (tip to tip)",
        "mm",
        f.length_m * 1e3,
    ));
    m.push(Metric::info(
        "wetted length (tip to tip)",
        "mm",
        f.wetted_length_m * 1e3,
    ));
    m.push(Metric::info(
        "dry tip zone (per tip; length minus wetted length over the tips)",
        "mm",
        (f.length_m - f.wetted_length_m).max(0.0) / f.tips.max(1) as f64 * 1e3,
    ));
    m.push(Metric::info(
        "tips of the borehole fracture (2: two wings)",
        "-",
        f.tips as f64,
    ));
    m.push(Metric::compared(
        "tip speed (thesis: ~0.86 m/s, aligned, low viscosity)",
        "m/s",
        f.speed_m_s,
        0.86,
    ));
    m.push(Metric::info(
        "arms of the crack pattern (2: one straight fracture)",
        "-",
        f.arms as f64,
    ));
    m.push(Metric::info(
        "cracks of the borehole fracture",
        "-",
        f.fracture_cracks as f64,
    ));
    m.push(Metric::info(
        "cracks away from the borehole fracture (not part of it)",
        "-",
        f.cracks_elsewhere as f64,
    ));
    m.push(Metric::info(
        "tensile cracks (all, injection)",
        "-",
        f.tensile as f64,
    ));
    m.push(Metric::info(
        "shear cracks (all, injection)",
        "-",
        f.shear as f64,
    ));
    m.push(Metric::info(
        "post-peak pressure drop (fraction of peak)",
        "-",
        f.pressure_drop,
    ));
    let r = &inj.readout;
    m.push(Metric::info(
        "fluid mass balance error over all fluid handled",
        "-",
        r.mass_balance_error(),
    ));
    m.push(Metric::checked(
        "fluid mass balance error over the injected volume",
        "-",
        r.mass_balance_error_over_injected(),
        0.0,
        MASS_BALANCE_TOLERANCE,
    ));
    // the block is sealed: no borehole fluid may leave it (the injected-fluid tracer; a
    // fracture reaching the walls would release it). The rock's own pore fluid leaves where a
    // crack opens a pore at the walls: reported, not judged (the start-state cracks are)
    m.push(Metric::checked(
        "borehole fluid released through the sealed boundary / injected",
        "-",
        r.released_injected_m3 / r.injected_m3.abs().max(f64::MIN_POSITIVE),
        0.0,
        0.0,
    ));
    m.push(Metric::info(
        "pore fluid released through the sealed boundary / injected",
        "-",
        (r.released_m3 - r.released_injected_m3) / r.injected_m3.abs().max(f64::MIN_POSITIVE),
    ));
    let [e, i, x] = inj.readout.steps_by_update;
    let counts = [
        ("fluid steps explicit", e),
        ("fluid steps implicit", i),
        ("fluid steps mixed (stiff domains implicit)", x),
        (
            "implicit solves by the sparse Cholesky (conjugate gradients over budget)",
            inj.readout.direct_solves,
        ),
        (
            "symbolic analyses of those (one per change of the system's pattern)",
            inj.readout.direct_analyses,
        ),
        (
            "fresh orderings of those analyses (the others reuse the last order)",
            inj.readout.direct_orderings,
        ),
        ("fluid domains at the end", inj.readout.domains as u64),
        (
            "particles enclosed in a pore without touching its walls (solid, out of its volume)",
            inj.readout.enclosed_particles as u64,
        ),
    ];
    for (name, n) in counts {
        m.push(Metric::info(name, "-", n as f64));
    }
    start_metrics(m, &inj, &s.start);
    // LAMMPS-style breakdown of the injection's wall time by stage
    let total: f64 = inj.stage_timings.iter().map(|t| t.1).sum();
    m.push(Metric::info(
        "injection steps",
        "-",
        inj.injection_steps as f64,
    ));
    m.push(Metric::info(
        "injection wall time in the stages",
        "s",
        total,
    ));
    m.push(Metric::info(
        "wall time from the start of the confinement to breakdown",
        "s",
        f.breakdown_wall_s,
    ));
    for (name, t) in &inj.stage_timings {
        m.push(Metric::info(
            format!("injection wall time share: {name}"),
            "-",
            t / total,
        ));
    }
    let fluid = inj
        .stage_timings
        .iter()
        .find(|t| t.0 == "pore-network")
        .map_or(0.0, |t| t.1);
    let mech: f64 = inj
        .stage_timings
        .iter()
        .filter(|t| ["linear-contact", "parallel-bonds", "leapfrog"].contains(&t.0.as_str()))
        .map(|t| t.1)
        .sum();
    m.push(Metric::info(
        "fluid stage time / mechanics (contact + bonds + integration) time",
        "-",
        fluid / mech,
    ));
    m.push(Metric::info(
        "domain updates per second of fluid-stage time",
        "1/s",
        inj.readout.domains as f64 * inj.injection_steps as f64 / fluid,
    ));
    m.push(Metric::info(
        format!("stopped: {}", inj.stop_reason),
        "-",
        1.0,
    ));
    out.series.push(
        Series::new(
            "borehole-pressure",
            format!(
                "borehole pressure, mu = {} Pa s, w0 = {} m",
                s.fluid.viscosity_pa_s, s.fluid.initial_aperture_m
            ),
            ("time since injection", "s"),
            ("borehole pressure", "MPa"),
            inj.samples
                .iter()
                .filter(|p| p.pressure_pa.is_finite())
                .map(|p| (p.time_s, p.pressure_pa / 1e6))
                .collect(),
        )
        .subsampled(MAX_SERIES_POINTS),
    );
    out.series.push(
        Series::new(
            "pressure-vs-cracks",
            "borehole pressure against the number of cracks",
            ("cracks", "-"),
            ("borehole pressure", "MPa"),
            inj.samples
                .iter()
                .filter(|p| p.pressure_pa.is_finite())
                .map(|p| (p.cracks() as f64, p.pressure_pa / 1e6))
                .collect(),
        )
        .subsampled(MAX_SERIES_POINTS),
    );
    out.series.push(Series::new(
        "wetted-length",
        format!(
            "borehole fracture length and wetted length (domains at P >= sigma_min = {} MPa)",
            inj.wet_pressure_pa / 1e6
        ),
        ("time since injection", "s"),
        ("wetted length", "mm"),
        inj.growth
            .iter()
            .map(|g| (g.time_s, g.wetted_length_m * 1e3))
            .collect(),
    ));
    out.series.push(Series::new(
        "fracture-length",
        "borehole fracture length (tip to tip)",
        ("time since injection", "s"),
        ("fracture length", "mm"),
        inj.growth
            .iter()
            .map(|g| (g.time_s, g.length_m * 1e3))
            .collect(),
    ));
    let mut table = String::from(
        "time_s,borehole_pressure_pa,tensile_cracks,shear_cracks,fracture_cracks,injected_m3\n",
    );
    for p in &inj.samples {
        table += &format!(
            "{:e},{:e},{},{},{},{:e}\n",
            p.time_s, p.pressure_pa, p.tensile, p.shear, p.fracture, p.injected_m3
        );
    }
    let mut growth = String::from("time_s,fracture_length_m,wetted_length_m,dry_tip_m\n");
    for g in &inj.growth {
        growth += &format!(
            "{:e},{:e},{:e},{:e}\n",
            g.time_s,
            g.length_m,
            g.wetted_length_m,
            g.dry_tip_m()
        );
    }
    out.files.push(OutputFile {
        name: "growth.csv".into(),
        text: growth,
    });
    out.files.push(OutputFile {
        name: "borehole.csv".into(),
        text: table,
    });
    let mut buf = Vec::new();
    write_crack_csv(&mut buf, inj.state.cracks.all()).expect("writing to memory");
    out.files.push(OutputFile {
        name: "cracks.csv".into(),
        text: String::from_utf8(buf).expect("utf-8"),
    });
    out.maps.push(super::fracture_map("crack-map", &inj));
    out.maps.push(stress_map(
        "stress-directions",
        "most compressive principal stress direction of each particle".into(),
        &inj.state,
    ));
    Ok(out)
}

/// The start state's figures: both equilibrium criteria at the end of the confinement and of
/// the hold at the start pressure, and the cracks made before injection (judged against
/// `max_start_cracks`).
pub(crate) fn start_metrics(m: &mut Vec<Metric>, inj: &Injection, st: &StartProtocol) {
    let r = &inj.start;
    m.push(Metric::info(
        "confinement steps",
        "-",
        r.confine_steps as f64,
    ));
    m.push(Metric::in_range(
        "unbalanced force ratio at the end of the confinement",
        "-",
        r.confine_ratio,
        (0.0, st.unbalanced_force_ratio),
    ));
    m.push(Metric::in_range(
        "wall stress error at the end of the confinement",
        "-",
        r.confine_stress_error,
        (0.0, st.wall_stress_tolerance),
    ));
    m.push(Metric::info(
        "start pressure of the borehole (eased from the pore pressure)",
        "MPa",
        r.start_pressure_pa / 1e6,
    ));
    m.push(Metric::info(
        "steps of the easing and the hold",
        "-",
        r.ease_steps as f64,
    ));
    if r.ease_steps > 0 {
        m.push(Metric::in_range(
            "unbalanced force ratio at the end of the hold",
            "-",
            r.hold_ratio,
            (0.0, st.unbalanced_force_ratio),
        ));
    }
    let made = (r.confine_cracks + r.ease_cracks) as f64;
    let mut cracks = Metric::info(
        format!(
            "cracks made before injection (confinement + easing; at most {})",
            st.max_start_cracks
        ),
        "-",
        made,
    );
    cracks.pass = Some(made <= st.max_start_cracks as f64);
    m.push(cracks);
}

/// The checks of a `Hydrofrac` set-up at `path`.
pub(crate) fn hydrofrac_checks(c: &mut Check, path: &str, s: &Hydrofrac) {
    lab_checks(c, path, &s.rock, &s.rock_file, &s.specimen);
    let kind = if path == "setup" {
        "hydrofrac"
    } else {
        "hydrofrac sweep"
    };
    super::super::lab::one_seed(c, &format!("{path}.specimen"), kind, &s.specimen);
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
    c.range(
        &format!("{path}.sigma_x_pa"),
        s.sigma_x_pa,
        s.sigma_x_pa > 0.0 && s.sigma_x_pa <= 1e9,
        "(0, 1e9] Pa (compression positive)",
    );
    c.range(
        &format!("{path}.sigma_y_pa"),
        s.sigma_y_pa,
        s.sigma_y_pa > 0.0 && s.sigma_y_pa <= 1e9,
        "(0, 1e9] Pa (compression positive)",
    );
    let st = &s.start;
    let at = format!("{path}.start");
    c.range(
        &format!("{at}.unbalanced_force_ratio"),
        st.unbalanced_force_ratio,
        st.unbalanced_force_ratio > 0.0 && st.unbalanced_force_ratio <= 1e-2,
        "(0, 1e-2]",
    );
    c.range(
        &format!("{at}.wall_stress_tolerance"),
        st.wall_stress_tolerance,
        st.wall_stress_tolerance > 0.0 && st.wall_stress_tolerance <= 0.1,
        "(0, 0.1]",
    );
    c.range(
        &format!("{at}.max_steps"),
        st.max_steps as f64,
        (1000..=100_000_000).contains(&st.max_steps),
        "1000 ..= 1e8",
    );
    c.range(
        &format!("{at}.wall_speed_radii_per_step"),
        st.wall_speed_radii_per_step,
        st.wall_speed_radii_per_step > 0.0 && st.wall_speed_radii_per_step <= 0.01,
        "(0, 0.01]",
    );
    c.range(
        &format!("{at}.ease_s"),
        st.ease_s,
        st.ease_s > 0.0 && st.ease_s <= 1e3,
        "(0, 1e3] s",
    );
    update_checks(c, &format!("{path}.update"), s.update);
    if let Some(loading) = &s.injection {
        injection_checks(c, &format!("{path}.injection"), loading);
    }
    if let Some(t) = s.max_injection_time_s {
        c.positive(&format!("{path}.max_injection_time_s"), t, " s");
    }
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
            specimen_checks(c, &format!("{path}.tension.specimen"), specimen);
            super::super::lab::one_seed(
                c,
                &format!("{path}.tension.specimen"),
                "hydrofrac",
                specimen,
            );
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
    if let Some(nu) = s.poisson_ratio {
        c.range(
            &format!("{path}.poisson_ratio"),
            nu,
            (0.0..0.5).contains(&nu),
            "[0, 0.5)",
        );
    }
    if let Some(alpha) = s.biot_coefficient {
        c.range(
            &format!("{path}.biot_coefficient"),
            alpha,
            (0.0..=1.0).contains(&alpha),
            "[0, 1]",
        );
    }
    if let Some(tol) = s.breakdown_tolerance {
        c.relative_tolerance(&format!("{path}.breakdown_tolerance"), tol);
    }
    if let Some(tol) = s.orientation_tolerance_deg {
        c.range(
            &format!("{path}.orientation_tolerance_deg"),
            tol,
            tol > 0.0 && tol <= 90.0,
            "(0, 90] deg",
        );
    }
}
