//! `thermal-expansion`: a bonded specimen heated uniformly, free and held in a rigid box
//! (thesis ch. 2.5, Eqs. 2.40-2.41, the `ThermalExpansion` stage of `hfdem-thermal`).
//!
//! The temperature of every particle is ramped from `T_0` by the case (no conduction: a uniform
//! field, the expansion stage and the mechanics are under test), over `ramp_steps`, then held for
//! `settle_steps`, with the rock's contacts, parallel bonds and local damping.
//!
//! - **Free heating** (no walls): the least-squares affine fit of the particles' displacements
//!   from the settled start gives the strains `e_xx`, `e_yy`; the reference is `alpha dT` in each
//!   direction (the radii and the bonds' rest lengths grow by `alpha` per kelvin when
//!   `alpha_b = alpha_t`, so the specimen grows without stress; the incremental laws integrate to
//!   `exp(alpha dT) - 1`, `alpha dT / 2` relative above `alpha dT`).
//! - **Held heating** (four walls at the genesis box, held still): the wall stresses rise by the
//!   thermal stress. Its elastic reference is measured on the same specimen from the same settled
//!   start, without heating: the walls close by the strain `alpha dT` on both axes and the stress
//!   rise is read the same way (by superposition, heating a held body by `dT` equals its free
//!   expansion `alpha dT` pressed back by the walls; the two differ by the contacts' overlaps,
//!   about 1e-3 of the radii). The reference is scaled by `alpha dT` over the walls' measured
//!   closing strain. For an isotropic 2D elastic solid it is `E alpha dT / (1 - nu)`; the case
//!   reports `(stress rise) / (alpha dT)`, the specimen's biaxial modulus `E / (1 - nu)`.
//! - **First break** (optional): the held specimen is heated further at `kelvin_per_step` until
//!   its first bond breaks (or `max_heating_k`): the temperature rise, the wall stresses and the
//!   kind of the first crack. Uniform heating of a uniform material puts no bond in tension by
//!   itself; what breaks it is the compression the walls build, carried unevenly by the force
//!   chains, so the first break reads against the compressive strength scale `E alpha dT`.

use super::kelvin_check;
use crate::cases::lab::{lab_checks, one_seed};
use crate::cases::lab::{LabSpecimens, Rock};
use crate::cases::{build, pipeline_error, Case, CaseContext};
use crate::error::ScenarioError;
use crate::format::{Check, Scenario, TopLevel};
use crate::report::{CaseOutcome, CurveStyle, Figure, Metric};
use hfdem_core::{
    state_fingerprint_all, Access, DVec2, DataId, Field, Phase, Stage, StageError, State,
};
use hfdem_lab::bonded_stages;
use hfdem_specimen::{read_frame, AxisControl, FrameWalls, LoadFrame};
use hfdem_thermal::{ExpansionParams, ThermalState};
use serde::{Deserialize, Serialize};

/// The optional first-break run of `thermal-expansion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirstBreak {
    /// Heating rate, K per step, in (0, 1]: slow enough that the specimen stays in equilibrium
    /// (the case reports the wall stress against its elastic value at the break).
    pub kelvin_per_step: f64,
    /// Largest temperature rise, K, in (0, 2000]: the run stops there if no bond has broken.
    pub max_heating_k: f64,
}

/// `thermal-expansion` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalExpansion {
    /// The rock (contacts, bonds, local damping).
    #[serde(default)]
    pub rock: Rock,
    /// A RON file holding the rock, relative to the scenario file's directory.
    #[serde(default)]
    pub rock_file: Option<String>,
    /// The specimen (first seed only).
    pub specimen: LabSpecimens,
    /// Expansion coefficient of the particles `alpha_t`, 1/K, in [0, 1e-3] (thesis Table 3:
    /// 1e-5 at 200 C).
    pub particle_alpha_per_k: f64,
    /// Expansion coefficient of the bonds `alpha_b`, 1/K, in [0, 1e-3].
    pub bond_alpha_per_k: f64,
    /// Starting temperature, K.
    pub initial_kelvin: f64,
    /// Temperature rise of the free and held runs, K, in (0, 500].
    pub heating_k: f64,
    /// Steps of the heating ramp (and of the walls' closing in the elastic reference), 1 to 1e7.
    pub ramp_steps: u64,
    /// Steps held after the ramp (and before it, to settle the specimen), 1 to 1e7.
    pub settle_steps: u64,
    /// Relative tolerance of each strain of the free run against `alpha dT`, in (0, 1].
    pub strain_tolerance: f64,
    /// Relative tolerance of the held run's mean stress rise against the elastic reference, in
    /// (0, 1].
    pub stress_tolerance: f64,
    /// The first-break run (none: not run).
    #[serde(default)]
    pub first_break: Option<FirstBreak>,
}

impl Case for ThermalExpansion {
    const KIND: &'static str = "thermal-expansion";
    const USES: &'static [TopLevel] = &[TopLevel::Time, TopLevel::RecordEverySteps];
    fn instead(block: TopLevel) -> String {
        match block {
            TopLevel::Material | TopLevel::Contact | TopLevel::Integrator => {
                "(its particles, contacts and damping follow setup.rock); remove it or set setup.rock.*".into()
            }
            other => super::unused_note(other),
        }
    }
    fn validate(&self, _sc: &Scenario, c: &mut Check) {
        lab_checks(c, "setup", &self.rock, &self.rock_file, &self.specimen);
        one_seed(c, "setup.specimen", Self::KIND, &self.specimen);
        for (path, a) in [
            ("setup.particle_alpha_per_k", self.particle_alpha_per_k),
            ("setup.bond_alpha_per_k", self.bond_alpha_per_k),
        ] {
            c.range(path, a, (0.0..=1e-3).contains(&a), "in [0, 1e-3] 1/K");
        }
        if self.particle_alpha_per_k == 0.0 && self.bond_alpha_per_k == 0.0 {
            c.error(
                "setup.particle_alpha_per_k".into(),
                "0".into(),
                "> 0 for the particles or the bonds (nothing expands)".into(),
            );
        }
        kelvin_check(c, "setup.initial_kelvin", self.initial_kelvin);
        c.range(
            "setup.heating_k",
            self.heating_k,
            self.heating_k > 0.0 && self.heating_k <= 500.0,
            "in (0, 500] K",
        );
        for (path, n) in [
            ("setup.ramp_steps", self.ramp_steps),
            ("setup.settle_steps", self.settle_steps),
        ] {
            c.count(path, n, 1, 10_000_000, "1 to 10000000");
        }
        c.relative_tolerance("setup.strain_tolerance", self.strain_tolerance);
        c.relative_tolerance("setup.stress_tolerance", self.stress_tolerance);
        if let Some(b) = &self.first_break {
            c.range(
                "setup.first_break.kelvin_per_step",
                b.kelvin_per_step,
                b.kelvin_per_step > 0.0 && b.kelvin_per_step <= 1.0,
                "in (0, 1] K",
            );
            c.range(
                "setup.first_break.max_heating_k",
                b.max_heating_k,
                b.max_heating_k > 0.0 && b.max_heating_k <= 2000.0,
                "in (0, 2000] K",
            );
        }
    }
    fn run(&self, sc: &Scenario, ctx: &mut CaseContext) -> Result<CaseOutcome, ScenarioError> {
        run(sc, self, ctx)
    }
}

/// Sets every particle's temperature to `T_0 + dT(step)`: `dT` rises linearly from `from_k`
/// at step `start` to `to_k` at `start + steps`, then stays (the case's driver; phase Prepare,
/// listed before the expansion stage).
#[derive(Debug, Clone)]
struct UniformHeating {
    initial_kelvin: f64,
    start: u64,
    steps: u64,
    from_k: f64,
    to_k: f64,
}

impl UniformHeating {
    fn rise_k(&self, step: u64) -> f64 {
        let f = (step.saturating_sub(self.start) as f64 / self.steps as f64).min(1.0);
        self.from_k + f * (self.to_k - self.from_k)
    }
}

impl Stage for UniformHeating {
    fn name(&self) -> &str {
        "uniform-heating"
    }
    fn phase(&self) -> Phase {
        Phase::Prepare
    }
    fn access(&self) -> Vec<Access> {
        vec![Access::Write(Field::Data(DataId::of::<ThermalState>()))]
    }
    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let t = self.initial_kelvin + self.rise_k(state.clock.step);
        if let Some(th) = state.resources.get_mut::<ThermalState>() {
            th.kelvin.iter_mut().for_each(|k| *k = t);
        }
        Ok(())
    }
}

/// The homogeneous strain `(e_xx, e_yy, e_xy)` of the least-squares affine map of the
/// displacements `now - start` (translation and rotation do not enter).
fn affine_strain(start: &[DVec2], now: &[DVec2]) -> (f64, f64, f64) {
    let n = start.len() as f64;
    let xm = start.iter().copied().sum::<DVec2>() / n;
    let um = now.iter().zip(start).map(|(a, b)| *a - *b).sum::<DVec2>() / n;
    // S = sum dX dX^T, M = sum du dX^T, A = M S^-1
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    let (mut mxx, mut mxy, mut myx, mut myy) = (0.0, 0.0, 0.0, 0.0);
    for (a, b) in now.iter().zip(start) {
        let dx = *b - xm;
        let du = (*a - *b) - um;
        sxx += dx.x * dx.x;
        sxy += dx.x * dx.y;
        syy += dx.y * dx.y;
        mxx += du.x * dx.x;
        mxy += du.x * dx.y;
        myx += du.y * dx.x;
        myy += du.y * dx.y;
    }
    let det = sxx * syy - sxy * sxy;
    let (ixx, ixy, iyy) = (syy / det, -sxy / det, sxx / det);
    let a_xx = mxx * ixx + mxy * ixy;
    let a_xy = mxx * ixy + mxy * iyy;
    let a_yx = myx * ixx + myy * ixy;
    let a_yy = myx * ixy + myy * iyy;
    (a_xx, a_yy, 0.5 * (a_xy + a_yx))
}

/// What one run of the specimen left.
struct Stage2 {
    state: State,
    /// Wall stress `(x, y)` at the end, Pa (compression positive), when walled.
    stress_pa: DVec2,
    /// Wall distance `(x, y)` at the end, m, when walled.
    size_m: DVec2,
    /// `(temperature rise, mean wall stress)` every 1000 steps and at the end, K and Pa, when
    /// walled.
    samples: Vec<(f64, f64)>,
}

/// Runs `steps` steps of `state` with the rock's mechanics, the heating driver and the
/// expansion stage, and (when `walls`) the load frame with `controls` for the first
/// `close_steps` steps and Hold after.
#[allow(clippy::too_many_arguments)]
fn run_mechanics(
    sc: &Scenario,
    rock: &Rock,
    s: &ThermalExpansion,
    mut state: State,
    heating: UniformHeating,
    walls: Option<(FrameWalls, DVec2, [AxisControl; 2], u64)>,
    steps: u64,
    stop_at_first_crack: bool,
    ctx: &mut CaseContext,
) -> Result<Stage2, ScenarioError> {
    let mut stages = bonded_stages(rock, &state);
    let rise = heating.clone();
    stages.add(heating);
    stages.add(hfdem_thermal::ThermalExpansion::new(ExpansionParams {
        particle_alpha_per_k: s.particle_alpha_per_k,
        bond_alpha_per_k: s.bond_alpha_per_k,
    }));
    let frame = walls.map(|(w, size, controls, close)| {
        let mut f = LoadFrame::new(w, size);
        for (axis, c) in controls.into_iter().enumerate() {
            f.set(axis, c);
        }
        (stages.add(f), w, size, close)
    });
    let mut pipe = build(sc, &mut state, stages, ctx)?;
    let block = 100;
    let mut done = 0;
    let mut samples = Vec::new();
    let sample = |state: &State, samples: &mut Vec<(f64, f64)>| {
        if let Some((_, w, size, _)) = frame {
            let r = read_frame(state, &w, size).stress_pa;
            samples.push((rise.rise_k(state.clock.step), 0.5 * (r.x + r.y)));
        }
    };
    while done < steps {
        if done % 1000 == 0 {
            sample(&state, &mut samples);
        }
        let n = block.min(steps - done);
        if let Some((key, _, _, close)) = frame {
            if done < close && done + n >= close {
                // hold from the end of the closing
                pipe.run_steps(&mut state, close - done)
                    .map_err(pipeline_error)?;
                done = close;
                for axis in 0..2 {
                    pipe.get_mut(key).set(axis, AxisControl::Hold);
                }
                continue;
            }
        }
        pipe.run_steps(&mut state, n).map_err(pipeline_error)?;
        done += n;
        if stop_at_first_crack && !state.cracks.is_empty() {
            break;
        }
    }
    sample(&state, &mut samples);
    let (stress_pa, size_m) = match frame {
        Some((_, w, size, _)) => {
            let r = read_frame(&state, &w, size);
            (r.stress_pa, r.size_m)
        }
        None => (DVec2::ZERO, DVec2::ZERO),
    };
    drop(pipe);
    Ok(Stage2 {
        state,
        stress_pa,
        size_m,
        samples,
    })
}

/// Runs the case.
pub fn run(
    sc: &Scenario,
    s: &ThermalExpansion,
    ctx: &mut CaseContext,
) -> Result<CaseOutcome, ScenarioError> {
    let (rock, sp) = crate::cases::lab::first_specimen(&s.rock, &s.rock_file, &s.specimen, ctx)?;
    let mut base = sp.state.clone();
    let n = base.particles.len();
    base.resources
        .insert_particle_data(ThermalState::uniform(n, s.initial_kelvin, 1050.0));
    let mut out = CaseOutcome {
        particles: n,
        ..Default::default()
    };
    let still = |from_k: f64| UniformHeating {
        initial_kelvin: s.initial_kelvin,
        start: 0,
        steps: 1,
        from_k,
        to_k: from_k,
    };
    let dt_k = s.heating_k;
    let alpha = s.particle_alpha_per_k;
    let strain = alpha * dt_k;
    let phases = 5.0 + if s.first_break.is_some() { 3.0 } else { 0.0 };
    let mut done = 0.0;
    let mut progress = |ctx: &mut CaseContext| {
        done += 1.0;
        ctx.progress(done / phases);
    };

    // free: settle, then heat
    let free0 = run_mechanics(
        sc,
        &rock,
        s,
        base.clone(),
        still(0.0),
        None,
        s.settle_steps,
        false,
        ctx,
    )?;
    progress(ctx);
    let x0 = free0.state.particles.position.clone();
    let heat = UniformHeating {
        initial_kelvin: s.initial_kelvin,
        start: free0.state.clock.step,
        steps: s.ramp_steps,
        from_k: 0.0,
        to_k: dt_k,
    };
    let free = run_mechanics(
        sc,
        &rock,
        s,
        free0.state,
        heat,
        None,
        s.ramp_steps + s.settle_steps,
        false,
        ctx,
    )?;
    progress(ctx);
    let (exx, eyy, exy) = affine_strain(&x0, &free.state.particles.position);
    out.metrics.push(Metric::checked(
        "free heating: strain e_xx vs alpha dT",
        "-",
        exx,
        strain,
        s.strain_tolerance,
    ));
    out.metrics.push(Metric::checked(
        "free heating: strain e_yy vs alpha dT",
        "-",
        eyy,
        strain,
        s.strain_tolerance,
    ));
    out.metrics
        .push(Metric::info("free heating: shear strain e_xy", "-", exy));
    out.metrics.push(Metric::info(
        "free heating: cracks",
        "-",
        free.state.cracks.len() as f64,
    ));

    // held: settle in the box, then heat (thermal) or close the walls (elastic reference)
    let lo = sp.packing.box_low_m;
    let size = sp.packing.box_size_m;
    let mut walled = base.clone();
    let walls = FrameWalls::add_box(&mut walled, lo, lo + size, 0.25 * size.max_element(), 1);
    let hold = [AxisControl::Hold, AxisControl::Hold];
    let held0 = run_mechanics(
        sc,
        &rock,
        s,
        walled,
        still(0.0),
        Some((walls, size, hold, 0)),
        s.settle_steps,
        false,
        ctx,
    )?;
    progress(ctx);
    let sigma0 = held0.stress_pa;
    let size0 = held0.size_m;
    let heat = UniformHeating {
        initial_kelvin: s.initial_kelvin,
        start: held0.state.clock.step,
        steps: s.ramp_steps,
        from_k: 0.0,
        to_k: dt_k,
    };
    let held = run_mechanics(
        sc,
        &rock,
        s,
        held0.state.clone(),
        heat,
        Some((walls, size, hold, 0)),
        s.ramp_steps + s.settle_steps,
        false,
        ctx,
    )?;
    progress(ctx);
    let ramp_time = s.ramp_steps as f64 * held0.state.clock.dt_s;
    let close = [0, 1].map(|axis| AxisControl::Close {
        closing_speed_m_s: strain * size0[axis] / ramp_time,
    });
    let pressed = run_mechanics(
        sc,
        &rock,
        s,
        held0.state.clone(),
        still(0.0),
        Some((walls, size, close, s.ramp_steps)),
        s.ramp_steps + s.settle_steps,
        false,
        ctx,
    )?;
    progress(ctx);
    let rise = held.stress_pa - sigma0;
    let closing = (size0 - pressed.size_m) / size0;
    let elastic = (pressed.stress_pa - sigma0) * (strain / closing);
    let mean = |v: DVec2| 0.5 * (v.x + v.y);
    out.metrics.push(Metric::info(
        "held: wall stress before heating, mean",
        "Pa",
        mean(sigma0),
    ));
    out.metrics.push(Metric::checked(
        "held heating: mean stress rise vs the walls closing by alpha dT",
        "Pa",
        mean(rise),
        mean(elastic),
        s.stress_tolerance,
    ));
    out.metrics.push(Metric::compared(
        "held heating: stress rise x",
        "Pa",
        rise.x,
        elastic.x,
    ));
    out.metrics.push(Metric::compared(
        "held heating: stress rise y",
        "Pa",
        rise.y,
        elastic.y,
    ));
    out.metrics.push(Metric::info(
        "biaxial modulus E / (1 - nu) = stress rise / (alpha dT)",
        "Pa",
        mean(elastic) / strain,
    ));
    out.metrics.push(Metric::info(
        "held heating: cracks",
        "-",
        held.state.cracks.len() as f64,
    ));
    let mut fig = Figure::new(
        "held-stress",
        "thermal-expansion: mean wall stress of the held specimen against its temperature rise",
        ("temperature rise", "K"),
        ("mean wall stress", "Pa"),
    )
    .curve(
        "heated in the box",
        CurveStyle::Points,
        held.samples.clone(),
    );
    let modulus = mean(elastic) / strain;
    // steps and time of the chains: free0 -> free; held0 -> held (-> first break); held0 -> pressed
    let mut steps_total = free.state.clock.step + pressed.state.clock.step - held0.state.clock.step;
    let mut time_total =
        free.state.clock.time_s + pressed.state.clock.time_s - held0.state.clock.time_s;
    let mut top_k = dt_k;
    let mut finals = vec![free.state, held.state.clone(), pressed.state];

    if let Some(b) = &s.first_break {
        let steps = ((b.max_heating_k - dt_k).max(0.0) / b.kelvin_per_step).ceil() as u64;
        let heat = UniformHeating {
            initial_kelvin: s.initial_kelvin,
            start: held.state.clock.step,
            steps: steps.max(1),
            from_k: dt_k,
            to_k: dt_k + steps as f64 * b.kelvin_per_step,
        };
        let start_step = held.state.clock.step;
        let heating = heat.clone();
        let broke = run_mechanics(
            sc,
            &rock,
            s,
            held.state.clone(),
            heat,
            Some((walls, size, hold, 0)),
            steps,
            true,
            ctx,
        )?;
        progress(ctx);
        fig = fig.curve(
            "heated on to the first break",
            CurveStyle::Points,
            broke.samples.clone(),
        );
        let cracks = broke.state.cracks.len();
        let rise_k = heating.rise_k(broke.state.clock.step);
        if cracks > 0 {
            let first = &broke.state.cracks.all()[0];
            out.metrics
                .push(Metric::info("first break: temperature rise", "K", rise_k));
            out.metrics.push(Metric::compared(
                "first break: mean wall stress vs the elastic sigma_0 + (E / (1 - nu)) alpha dT",
                "Pa",
                mean(broke.stress_pa),
                mean(sigma0) + modulus * alpha * rise_k,
            ));
            out.metrics.push(Metric::info(
                "first break: tensile (1) or shear (0)",
                "-",
                if first.kind == hfdem_core::CrackKind::Tensile {
                    1.0
                } else {
                    0.0
                },
            ));
        } else {
            out.metrics.push(Metric::info(
                format!("first break: none up to a rise of {rise_k:.1} K"),
                "K",
                f64::NAN,
            ));
        }
        top_k = rise_k;
        steps_total += broke.state.clock.step - start_step;
        time_total += broke.state.clock.time_s - held.state.clock.time_s;
        finals.push(broke.state);
    }
    steps_total += held.state.clock.step;
    time_total += held.state.clock.time_s;
    fig = fig.curve(
        "elastic: wall stress before + (E / (1 - nu)) alpha dT, the modulus from the walls closing",
        CurveStyle::Line,
        vec![
            (0.0, mean(sigma0)),
            (top_k, mean(sigma0) + modulus * alpha * top_k),
        ],
    );
    out.figures.push(fig);
    let last = finals.last().expect("runs");
    out.steps = steps_total;
    out.sim_time_s = time_total;
    out.dt_s = last.clock.dt_s;
    out.dt_bound = last.clock.dt_bound.clone();
    out.fingerprint = state_fingerprint_all(finals.iter());
    ctx.progress(1.0);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_affine_fit_recovers_a_strain_under_translation_and_rotation() {
        let start: Vec<DVec2> = (0..50)
            .map(|k| DVec2::new((k % 7) as f64 * 1e-3, (k / 7) as f64 * 1.3e-3))
            .collect();
        let (e1, e2, g) = (1e-3, -2e-4, 3e-4);
        let th: f64 = 1e-3;
        let (c, sn) = (th.cos(), th.sin());
        let now: Vec<DVec2> = start
            .iter()
            .map(|x| {
                let y = DVec2::new(x.x * (1.0 + e1) + g * x.y, g * x.x + x.y * (1.0 + e2));
                DVec2::new(c * y.x - sn * y.y, sn * y.x + c * y.y) + DVec2::new(5e-3, -2e-3)
            })
            .collect();
        let (xx, yy, xy) = affine_strain(&start, &now);
        // the rotation adds about th^2 / 2 and th g (< 1e-6) to the symmetric part
        assert!((xx - e1).abs() < 2e-6, "{xx}");
        assert!((yy - e2).abs() < 2e-6, "{yy}");
        assert!((xy - g).abs() < 2e-6, "{xy}");
    }
}
