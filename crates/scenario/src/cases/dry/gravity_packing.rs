//! `gravity-packing`: polydisperse disks poured into a box under gravity and settled.
//!
//! Series: `kinetic-energy`, the total kinetic energy against time at every check of the
//! stopping rule (each `check_every` = 200 steps), logarithmic axis.
//!
//! Metrics: packing fraction in a window clear of the walls and the free surface, the mean
//! coordination number of non-rattlers (particles with at least 2 contacts, walls counted), the
//! force balance of the settled bed (the walls' reaction along gravity, averaged over
//! `balance_window_s` after the settling, over the bed's weight: 1 for a bed at rest; the stop
//! rule does not force it) and, shown, the residual kinetic energy
//! per particle relative to `m g R` (the stop rule's quantity).
//!
//! References (ranges, for 2D polydisperse frictional disk packings):
//! - packing fraction: random close packing of 2D bi/polydisperse disks about 0.84 (O'Hern, Silbert,
//!   Liu & Nagel 2003, Phys. Rev. E 68:011306); deposited frictional beds are looser, about
//!   0.80-0.84 (Bratberg, Radjai & Hansen 2002, Phys. Rev. E 66:031303). Range used: 0.80-0.85.
//! - coordination: between the isostatic limits 3 (infinite friction) and 4 (frictionless) in 2D;
//!   about 3.0-3.6 at friction 0.5 in Cundall-Strack simulations (Shundyak, van Hecke & van
//!   Saarloos 2007, Phys. Rev. E 75:010301; Shen, Papanikolaou, O'Hern & Shattuck 2014, Phys. Rev.
//!   Lett. 113:128302). Both ranges are set in the scenario file.

use crate::cases::{dry, new_state, perp, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel, MAX_PARTICLES};
use crate::report::{CaseOutcome, Metric, Series, MAX_SERIES_POINTS};
use hfdem_core::ParticleShape;
use hfdem_core::{state_fingerprint, DVec2, ParticleSpec, State, Wall};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// `gravity-packing` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityPacking {
    /// Number of particles, 1 to `format::MAX_PARTICLES` (1e7).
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
    /// `m_mean g R_mean`, in (0, 1]; also the tolerance of the residual-energy metric.
    pub rest_energy_ratio: f64,
    /// Literature range of the packing fraction, (low, high), `0 < low < high <= 1`.
    pub packing_fraction_range: (f64, f64),
    /// Literature range of the mean coordination number of non-rattlers, (low, high),
    /// `0 < low < high <= 6`.
    pub coordination_range: (f64, f64),
    /// After the settling, the walls' reactions are averaged over this further time, s (> 0): a
    /// bed at rest carries its weight on them on average (the instantaneous reaction swings with
    /// the residual vibration of the stiff contacts).
    pub balance_window_s: f64,
    /// Largest relative error of that average against the bed's weight, in (0, 1).
    pub force_balance_tolerance: f64,
}

impl Case for GravityPacking {
    const KIND: &'static str = "gravity-packing";
    const USES: &'static [TopLevel] = &[
        TopLevel::Seed,
        TopLevel::Gravity,
        TopLevel::Material,
        TopLevel::Contact,
        TopLevel::Integrator,
        TopLevel::Time,
        TopLevel::RecordEverySteps,
    ];
    fn instead(block: TopLevel) -> String {
        super::unused_note(block)
    }
    fn validate(&self, sc: &Scenario, c: &mut Check) {
        c.count(
            "setup.count",
            self.count as u64,
            1,
            MAX_PARTICLES as u64,
            &format!("1 to {MAX_PARTICLES} particles (more would not fit a workstation's memory)"),
        );
        c.positive("setup.min_radius_m", self.min_radius_m, " m");
        c.range(
            "setup.max_radius_m",
            self.max_radius_m,
            self.max_radius_m >= self.min_radius_m,
            ">= setup.min_radius_m",
        );
        c.range(
            "setup.box_width_diameters",
            self.box_width_diameters,
            self.box_width_diameters > 2.0,
            "> 2",
        );
        c.positive("setup.settle_time_s", self.settle_time_s, " s");
        c.range(
            "setup.rest_energy_ratio",
            self.rest_energy_ratio,
            self.rest_energy_ratio > 0.0 && self.rest_energy_ratio <= 1.0,
            "(0, 1]: a settling bed never reaches 0, and at 1 the particles still move at about sqrt(2 g R)",
        );
        c.interval(
            "setup.packing_fraction_range",
            self.packing_fraction_range,
            1.0,
            "0 < low < high <= 1",
        );
        c.interval(
            "setup.coordination_range",
            self.coordination_range,
            6.0,
            "0 < low < high <= 6 (the mean coordination of a 2D disk packing is below 6)",
        );
        c.positive("setup.balance_window_s", self.balance_window_s, " s");
        c.range(
            "setup.force_balance_tolerance",
            self.force_balance_tolerance,
            self.force_balance_tolerance > 0.0 && self.force_balance_tolerance < 1.0,
            "(0, 1)",
        );
        c.range(
            "gravity_m_s2",
            sc.gravity_m_s2.length(),
            sc.gravity_m_s2.length() > 0.0,
            "non-zero (particles are poured under gravity)",
        );
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Builds the poured (unsettled) state: particles on a jittered lattice above the box floor.
/// Returns the state, the box width and the box height, in the gravity-aligned frame.
pub fn pour(sc: &Scenario, s: &GravityPacking) -> (State, f64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(sc.seed);
    let g = sc.gravity_m_s2.length();
    let up = -sc.gravity_m_s2 / g;
    let right = -perp(up);
    let rmax = s.max_radius_m;
    let rmean = 0.5 * (s.min_radius_m + s.max_radius_m);
    let width = s.box_width_diameters * 2.0 * rmean;
    let pitch = 2.0 * rmax * 1.1;
    let cols = ((width / pitch).floor() as usize).max(1);
    let rows = s.count.div_ceil(cols);
    let height = (rows as f64 + 2.0) * pitch;
    let mut state = new_state(sc);
    let at = |x: f64, y: f64| right * x + up * y;
    let tall = height * 1.05 + pitch;
    state
        .walls
        .push(Wall::segment(at(0.0, 0.0), at(width, 0.0), 0));
    state
        .walls
        .push(Wall::segment(at(0.0, 0.0), at(0.0, tall), 0));
    state
        .walls
        .push(Wall::segment(at(width, 0.0), at(width, tall), 0));
    state.particles.reserve(s.count);
    let x0 = 0.5 * (width - (cols as f64 - 1.0) * pitch);
    for k in 0..s.count {
        let (c, r) = (k % cols, k / cols);
        let radius = if s.max_radius_m > s.min_radius_m {
            rng.random_range(s.min_radius_m..s.max_radius_m)
        } else {
            s.min_radius_m
        };
        let slack = 0.5 * pitch - radius;
        let jx = rng.random_range(-1.0..1.0) * 0.9 * slack;
        let jy = rng.random_range(-1.0..1.0) * 0.9 * slack;
        let spec = ParticleSpec {
            position: at(x0 + c as f64 * pitch + jx, pitch * (r as f64 + 1.0) + jy),
            velocity: DVec2::ZERO,
            spin: 0.0,
            radius_m: radius,
            material: 0,
            shape: s.shape,
            fixed: false,
        };
        state.particles.push(spec, sc.material.density_kg_m3);
    }
    (state, width)
}

/// Runs the pour and the settling, then measures the packing.
pub fn run(
    sc: &Scenario,
    s: &GravityPacking,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let (mut state, width) = pour(sc, s);
    let mut pipe = dry(sc, &mut state, s.min_radius_m, ctx)?;
    let g = sc.gravity_m_s2.length();
    let up = -sc.gravity_m_s2 / g;
    let n = state.particles.len() as f64;
    let m_mean = state.particles.mass.iter().sum::<f64>() / n;
    let r_mean = state.particles.radius.iter().sum::<f64>() / n;
    let ke_scale = n * m_mean * g * r_mean;
    let top = state
        .particles
        .position
        .iter()
        .map(|p| p.dot(up))
        .fold(0.0, f64::max);
    let fall_time = (2.0 * top / g).sqrt();
    let check_every = 200;
    let mut ke = vec![(state.clock.time_s, state.kinetic_energy_j())];
    loop {
        pipe.run_steps(&mut state, check_every)
            .map_err(crate::cases::pipeline_error)?;
        let t = state.clock.time_s;
        ke.push((t, state.kinetic_energy_j()));
        ctx.progress((t / s.settle_time_s).min(1.0));
        if t >= s.settle_time_s {
            break;
        }
        if t > fall_time && state.kinetic_energy_j() / ke_scale < s.rest_energy_ratio {
            break;
        }
    }
    let ke_ratio = state.kinetic_energy_j() / ke_scale;
    // a bed at rest carries its weight on the walls: the walls' reactions along gravity,
    // averaged over a further window, over the weight (the stop rule bounds the kinetic energy,
    // not the forces; Newton's second law for the whole bed makes the average the weight minus
    // the bed's momentum change over the window)
    let weight = state.particles.mass.iter().sum::<f64>() * g;
    let settled_s = state.clock.time_s;
    let (mut impulse, t0) = (0.0, settled_s);
    while state.clock.time_s - t0 < s.balance_window_s {
        pipe.run_steps(&mut state, 1)
            .map_err(crate::cases::pipeline_error)?;
        let carried: f64 = state.walls.list.iter().map(|w| w.reaction_n.dot(-up)).sum();
        impulse += carried * state.clock.dt_s;
    }
    let carried = impulse / (state.clock.time_s - t0);
    let walls: Vec<(DVec2, DVec2)> = state.walls.list.iter().map(|w| w.feature(0)).collect();
    let (phi, z_all, z_nr, rattlers) = measure(&state, &walls, width, up, s.max_radius_m);
    Ok(CaseOutcome {
        steps: state.clock.step,
        sim_time_s: state.clock.time_s,
        particles: state.particles.len(),
        dt_s: state.clock.dt_s,
        dt_bound: state.clock.dt_bound.clone(),
        fingerprint: state_fingerprint(&state),
        metrics: vec![
            Metric::in_range(
                "packing fraction (bulk window)",
                "-",
                phi,
                s.packing_fraction_range,
            ),
            Metric::in_range(
                "mean coordination (non-rattlers)",
                "-",
                z_nr,
                s.coordination_range,
            ),
            Metric::info("mean coordination (all particles)", "-", z_all),
            Metric::info("rattler fraction (< 2 contacts)", "-", rattlers),
            Metric::checked(
                "mean wall reaction along gravity / weight of the bed",
                "-",
                carried / weight,
                1.0,
                s.force_balance_tolerance,
            ),
            // the stop rule ends the settling once this falls below rest_energy_ratio: shown
            Metric::info("residual kinetic energy / (N m g R)", "-", ke_ratio),
            Metric::info("settling time", "s", settled_s),
        ],
        series: vec![Series::new(
            "kinetic-energy",
            format!(
                "gravity-packing: kinetic energy of {} particles (every {check_every} steps)",
                state.particles.len()
            ),
            ("time", "s"),
            ("kinetic energy", "J"),
            ke,
        )
        .log_y()
        .subsampled(MAX_SERIES_POINTS)],
        figures: vec![],
        files: vec![],
        maps: vec![],
    })
}

/// Packing fraction in the bulk window, coordination (all, non-rattlers) and rattler fraction.
fn measure(
    state: &State,
    walls: &[(DVec2, DVec2)],
    width: f64,
    up: DVec2,
    rmax: f64,
) -> (f64, f64, f64, f64) {
    let p = &state.particles;
    let n = p.len();
    let right = DVec2::new(up.y, -up.x);
    // Contacts per particle: particle pairs plus walls (overlap with any wall segment).
    let mut z = vec![0u32; n];
    let c = &state.contacts;
    for k in 0..c.len() {
        if c.overlap_m[k] > 0.0 {
            z[c.i[k] as usize] += 1;
            z[c.j[k] as usize] += 1;
        }
    }
    for (i, zi) in z.iter_mut().enumerate() {
        for &(a, b) in walls {
            let q = hfdem_core::closest_on_segment(a, b, p.position[i]);
            if q.distance(p.position[i]) < p.radius[i] {
                *zi += 1;
            }
        }
    }
    let z_all = z.iter().map(|&k| k as f64).sum::<f64>() / n as f64;
    let non: Vec<u32> = z.iter().copied().filter(|&k| k >= 2).collect();
    let z_nr = if non.is_empty() {
        0.0
    } else {
        non.iter().map(|&k| k as f64).sum::<f64>() / non.len() as f64
    };
    let rattlers = 1.0 - non.len() as f64 / n as f64;
    // Bulk window: 4 r_max from the side walls and the floor, 4 r_max below the 98th-percentile top.
    let mut tops: Vec<f64> = (0..n)
        .map(|i| p.position[i].dot(up) + p.radius[i])
        .collect();
    tops.sort_by(f64::total_cmp);
    let surface = tops[((n as f64 * 0.98) as usize).min(n - 1)];
    let (x0, x1) = (4.0 * rmax, width - 4.0 * rmax);
    let (y0, y1) = (4.0 * rmax, surface - 4.0 * rmax);
    if x1 <= x0 || y1 <= y0 {
        return (f64::NAN, z_all, z_nr, rattlers);
    }
    let mut area = 0.0;
    for i in 0..n {
        let cx = p.position[i].dot(right);
        let cy = p.position[i].dot(up);
        area += disk_in_rect(cx, cy, p.radius[i], x0, x1, y0, y1);
    }
    (area / ((x1 - x0) * (y1 - y0)), z_all, z_nr, rattlers)
}

/// Area of the disk (cx, cy, r) inside the rectangle [x0, x1] x [y0, y1]: exact when the disk is
/// wholly inside or outside, else midpoint quadrature over 200 strips (relative error ~1e-4 per clipped disk).
fn disk_in_rect(cx: f64, cy: f64, r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    if cx - r >= x0 && cx + r <= x1 && cy - r >= y0 && cy + r <= y1 {
        return std::f64::consts::PI * r * r;
    }
    if cx + r <= x0 || cx - r >= x1 || cy + r <= y0 || cy - r >= y1 {
        return 0.0;
    }
    let (a, b) = ((cx - r).max(x0), (cx + r).min(x1));
    let strips = 200;
    let h = (b - a) / strips as f64;
    let mut s = 0.0;
    for k in 0..strips {
        let x = a + (k as f64 + 0.5) * h;
        let half = (r * r - (x - cx).powi(2)).max(0.0).sqrt();
        let lo = (cy - half).max(y0);
        let hi = (cy + half).min(y1);
        if hi > lo {
            s += (hi - lo) * h;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::disk_in_rect;

    #[test]
    fn disk_area_clipping() {
        let full = std::f64::consts::PI;
        assert_eq!(disk_in_rect(0.0, 0.0, 1.0, -2.0, 2.0, -2.0, 2.0), full);
        let half = disk_in_rect(0.0, 0.0, 1.0, 0.0, 2.0, -2.0, 2.0);
        assert!((half - full / 2.0).abs() < 1e-3, "{half}");
    }
}
