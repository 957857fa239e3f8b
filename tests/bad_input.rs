//! Bad scenario input gives a clear error naming the file, line, field and valid range.

mod common;
use hfdem::scenario::{load, ScenarioError};
use std::path::{Path, PathBuf};

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hfdem-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn base() -> String {
    std::fs::read_to_string(common::scenarios().join("collision-pair.ron")).unwrap()
}

fn err(path: &Path, sets: &[&str]) -> ScenarioError {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load(path, &sets).expect_err("bad input must be rejected")
}

#[test]
fn unparsable_ron_names_file_line_and_column() {
    let p = write(
        "broken.ron",
        &base().replace("friction: 0.3,", "friction: 0.3 0.4,"),
    );
    let e = err(&p, &[]);
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    let line = base()
        .lines()
        .position(|l| l.contains("friction: 0.3,"))
        .unwrap()
        + 1;
    assert!(msg.contains(&format!("broken.ron:{line}:")), "{msg}");
}

#[test]
fn negative_radius_names_the_field_its_line_and_range() {
    let p = write(
        "negative-radius.ron",
        &base().replace("radii_m: (1e-3, 1.5e-3)", "radii_m: (-1e-3, 1.5e-3)"),
    );
    let e = err(&p, &[]);
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    let line = base().lines().position(|l| l.contains("radii_m:")).unwrap() + 1;
    assert!(msg.contains("setup.radii_m.0"), "{msg}");
    assert!(msg.contains("> 0 m"), "{msg}");
    assert!(
        msg.contains(&format!("negative-radius.ron:{line}:")),
        "{msg}"
    );
}

#[test]
fn zero_density_names_the_field_and_range() {
    let p = write(
        "zero-density.ron",
        &base().replace("density_kg_m3: 2650.0", "density_kg_m3: 0.0"),
    );
    let msg = err(&p, &[]).to_string();
    assert!(
        msg.contains("material.density_kg_m3") && msg.contains("> 0 kg/m^3"),
        "{msg}"
    );
    assert!(msg.contains("zero-density.ron:"), "{msg}");
}

#[test]
fn unknown_field_is_a_syntax_error_with_position() {
    let p = write(
        "unknown-field.ron",
        &base().replace("friction: 0.3,", "friction: 0.3,\n        fricton: 0.2,"),
    );
    let msg = err(&p, &[]).to_string();
    assert!(
        msg.contains("fricton") && msg.contains("unknown-field.ron:"),
        "{msg}"
    );
}

#[test]
fn unknown_set_path_lists_nearest_paths() {
    let p = common::scenarios().join("collision-pair.ron");
    let e = err(&p, &["contact.damping_raito=0.3"]);
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(msg.contains("contact.damping_ratio"), "{msg}");
}

#[test]
fn ill_typed_set_names_the_assignment() {
    let p = common::scenarios().join("collision-pair.ron");
    let msg = err(&p, &["contact.damping_ratio=abc"]).to_string();
    assert!(msg.contains("--set contact.damping_ratio=abc"), "{msg}");
}

#[test]
fn out_of_range_set_is_attributed_to_the_override() {
    let p = common::scenarios().join("collision-pair.ron");
    let msg = err(&p, &["contact.damping_ratio=1.5"]).to_string();
    assert!(
        msg.contains("--set contact.damping_ratio=1.5") && msg.contains("[0, 1)"),
        "{msg}"
    );
}

#[test]
fn set_reaches_case_fields_through_the_variant() {
    let p = common::scenarios().join("collision-pair.ron");
    let l = load(
        &p,
        &[
            "setup.impact_angle_deg=10".to_string(),
            "setup.radii_m.1=2e-3".to_string(),
        ],
    )
    .unwrap();
    match l.scenario.setup {
        hfdem::scenario::Setup::CollisionPair(c) => {
            assert_eq!(c.impact_angle_deg, 10.0);
            assert_eq!(c.radii_m.1, 2e-3);
        }
        _ => panic!("wrong setup"),
    }
}

#[test]
fn missing_file_is_an_io_error() {
    let e = err(&PathBuf::from("/nonexistent/case.ron"), &[]);
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("/nonexistent/case.ron"));
}

#[test]
fn set_errors_are_attributed_in_any_path_spelling() {
    let p = common::scenarios().join("restitution-dry.ron");
    for key in [
        "setup.damping_ratios.2=2",
        "setup.damping_ratios[2]=2",
        "setup.RestitutionDry.damping_ratios[2]=2",
    ] {
        let msg = err(&p, &[key]).to_string();
        assert!(msg.contains(&format!("--set {key}")), "{key}: {msg}");
    }
}

#[test]
fn rolling_friction_requirement_is_checked_with_the_file_position() {
    let src = std::fs::read_to_string(common::scenarios().join("rough-wall-slide.ron")).unwrap();
    let p = write(
        "low-friction.ron",
        &src.replace("friction: 0.3,", "friction: 0.1,"),
    );
    let msg = err(&p, &[]).to_string();
    assert!(
        msg.contains("material.friction")
            && msg.contains("low-friction.ron:")
            && msg.contains("roll without slip"),
        "{msg}"
    );
}

#[test]
fn fixed_step_above_the_critical_step_is_rejected() {
    let l = common::load("collision-pair", &["time.dt_s=1e-3"]);
    let e = hfdem::scenario::run(&l, &mut |_| {})
        .expect_err("a step above the critical one must be rejected");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("exceeds the critical step"), "{e}");
}

#[test]
fn fluid_drag_needs_a_sinking_sphere() {
    let wet = common::scenarios().join("restitution-wet.ron");
    let e = err(
        &wet,
        &["setup.fluid_drag=true", "setup.fluid_density_kg_m3=3000"],
    );
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(msg.contains("setup.fluid_density_kg_m3"), "{msg}");
    assert!(msg.contains("below material.density_kg_m3 = 2650"), "{msg}");
    let e = err(&wet, &["setup.fluid_drag=true", "setup.shape=Disk"]);
    let msg = e.to_string();
    assert!(
        msg.contains("setup.shape") && msg.contains("Sphere"),
        "{msg}"
    );
    let pair = common::scenarios().join("two-sphere-collision.ron");
    let msg = err(&pair, &["setup.fluid_density_kg_m3=-1"]).to_string();
    assert!(
        msg.contains("setup.fluid_density_kg_m3") && msg.contains(">= 0 kg/m^3"),
        "{msg}"
    );
}

#[test]
fn every_shipped_scenario_parses_and_validates() {
    let mut n = 0;
    for entry in std::fs::read_dir(common::scenarios()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "ron") {
            if let Err(e) = load(&p, &[]) {
                panic!("{}: {e}", p.display());
            }
            n += 1;
        }
    }
    assert!(n >= 14, "only {n} scenarios found");
}

/// `load(case, sets)` fails with exit code 2, naming the setting, the case and what to set.
fn refused(case: &str, sets: &[&str], expect: &[&str]) {
    let p = common::scenarios().join(format!("{case}.ron"));
    let e = err(&p, sets);
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(matches!(e, ScenarioError::Unused { .. }), "{e:?}");
    let msg = e.to_string();
    for s in expect {
        assert!(msg.contains(s), "{case} {sets:?}: `{s}` not in: {msg}");
    }
}

#[test]
fn lab_cases_refuse_the_top_level_blocks_they_do_not_use() {
    refused(
        "ucs",
        &["contact.skin_m=1e-4"],
        &[
            "--set contact.skin_m=1e-4",
            "contact: the ucs case does not use the top-level contact block",
            "setup.rock",
        ],
    );
    refused(
        "ucs",
        &["material.friction=0.9"],
        &["material: the ucs case", "material block", "setup.rock"],
    );
    refused(
        "direct-tension",
        &["integrator.local_damping=0.5"],
        &[
            "integrator: the direct-tension case",
            "setup.rock.local_damping",
        ],
    );
    refused(
        "biaxial",
        &["seed=7"],
        &["seed: the biaxial case", "setup.specimen.seeds"],
    );
    refused(
        "brazilian",
        &["gravity_m_s2=(0.0, -9.0)"],
        &["gravity_m_s2: the brazilian case", "without gravity"],
    );
}

#[test]
fn hydraulic_cases_refuse_the_top_level_blocks_they_do_not_use() {
    refused(
        "hydrofrac",
        &["contact.damping_ratio=0.1"],
        &["contact: the hydrofrac case", "setup.rock"],
    );
    refused(
        "hydrofrac-viscosity",
        &["material.density_kg_m3=3000"],
        &["material: the hydrofrac-viscosity case", "setup.base.rock"],
    );
    refused(
        "hydrofrac-loading-rate",
        &["seed=3"],
        &[
            "seed: the hydrofrac-loading-rate case",
            "setup.base.specimen.seeds",
        ],
    );
    refused(
        "hydrofrac-viscosity",
        &[
            "setup.base.tension=Given(tensile_strength_pa: 4e6)",
            "record_every_steps=10",
        ],
        &[
            "record_every_steps: the hydrofrac-viscosity case",
            "not recorded",
        ],
    );
    refused(
        "darcy-permeability",
        &["time.safety_factor=0.1"],
        &["time: the darcy-permeability case", "backward-Euler"],
    );
    refused(
        "darcy-permeability",
        &["record_every_steps=10"],
        &["record_every_steps: the darcy-permeability case"],
    );
}

#[test]
fn particle_cases_refuse_the_settings_they_do_not_use() {
    refused(
        "collision-pair",
        &["gravity_m_s2=(0.0, -9.0)"],
        &["gravity_m_s2: the collision-pair case", "without gravity"],
    );
    refused(
        "two-sphere-collision",
        &["gravity_m_s2=(0.0, -1.0)"],
        &[
            "gravity_m_s2: the two-sphere-collision case",
            "without gravity",
        ],
    );
    for case in [
        "collision-pair",
        "restitution-dry",
        "rough-wall-slide",
        "restitution-wet",
        "two-sphere-collision",
    ] {
        refused(
            case,
            &["seed=2"],
            &[&format!("seed: the {case} case"), "no random numbers"],
        );
    }
    refused(
        "restitution-dry",
        &["contact.damping_ratio=0.2"],
        &[
            "--set contact.damping_ratio=0.2",
            "contact.damping_ratio: the restitution-dry case",
            "setup.damping_ratios",
        ],
    );
}

#[test]
fn an_unused_block_written_in_the_file_is_refused_at_its_line() {
    let src = std::fs::read_to_string(common::scenarios().join("ucs.ron")).unwrap();
    let at = src.find("    time:").unwrap();
    let text = format!("{}    contact: (skin_m: 1e-4),\n{}", &src[..at], &src[at..]);
    let line = text[..at].matches('\n').count() + 1;
    let p = write("ucs-contact.ron", &text);
    let e = err(&p, &[]);
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("ucs-contact.ron:{line}:")) && msg.contains("the ucs case"),
        "{msg}"
    );
}

#[test]
fn settings_a_case_uses_are_accepted_and_defaults_count_as_unset() {
    // a block written with its default values is not "set"
    let p = common::scenarios().join("ucs.ron");
    load(
        &p,
        &[
            "contact.damping_ratio=0.0".to_string(),
            "seed=1".to_string(),
            "time.safety_factor=0.4".to_string(),
            "record_every_steps=10".to_string(),
        ],
    )
    .unwrap();
    // the sweep records its direct tension test
    let p = common::scenarios().join("hydrofrac-viscosity.ron");
    load(&p, &["record_every_steps=10".to_string()]).unwrap();
    let p = common::scenarios().join("gravity-packing.ron");
    load(
        &p,
        &["seed=5".to_string(), "gravity_m_s2=(0.0, -3.7)".to_string()],
    )
    .unwrap();
}

#[test]
fn setup_fields_a_case_replaces_or_does_not_read_are_refused() {
    let lr = "hydrofrac-loading-rate";
    refused(
        lr,
        &["setup.base.injection=Rate(flow_rate_m3_s: 1e-4, initial_pressure_pa: 6e6)"],
        &[
            "setup.base.injection: the hydrofrac-loading-rate case does not read it",
            "setup.strain_rates_1_s",
        ],
    );
    refused(
        lr,
        &["setup.base.max_injection_time_s=0.1"],
        &["setup.base.max_injection_time_s: the hydrofrac-loading-rate case"],
    );
    for f in [
        "breakdown_tolerance=0.2",
        "orientation_tolerance_deg=10",
        "poisson_ratio=0.2",
        "biot_coefficient=0.5",
    ] {
        let name = f.split('=').next().unwrap();
        refused(
            lr,
            &[&format!("setup.base.{f}")],
            &[&format!(
                "setup.base.{name}: the hydrofrac-loading-rate case"
            )],
        );
    }
    let v = "hydrofrac-viscosity";
    refused(
        v,
        &["setup.base.fluid.viscosity_pa_s=0.1"],
        &[
            "setup.base.fluid.viscosity_pa_s: the hydrofrac-viscosity case replaces it",
            "setup.viscosities_pa_s",
        ],
    );
    refused(
        v,
        &["setup.base.fluid.initial_aperture_m=1e-6"],
        &["setup.apertures_m"],
    );
    refused(
        v,
        &["setup.base.breakdown_tolerance=0.2"],
        &["setup.base.breakdown_tolerance: the hydrofrac-viscosity case"],
    );
    refused(
        "darcy-permeability",
        &["setup.fluid.initial_aperture_m=1e-6"],
        &["setup.fluid.initial_aperture_m", "setup.apertures_m"],
    );
    refused(
        "ucs",
        &["setup.with_tension=false", "setup.grip_depth_radii=5"],
        &["setup.grip_depth_radii: the ucs case", "with_tension"],
    );
    refused(
        "ucs",
        &[
            "setup.with_tension=false",
            "setup.ucs_over_tension_range=(3, 9)",
        ],
        &["setup.ucs_over_tension_range"],
    );
    refused(
        "ucs",
        &[
            "setup.rate_check_fraction=0",
            "setup.rate_check_tolerance=0.1",
        ],
        &["setup.rate_check_tolerance", "rate_check_fraction"],
    );
    for case in ["restitution-wet", "two-sphere-collision"] {
        refused(
            case,
            &["setup.fluid_density_kg_m3=1200"],
            &["setup.fluid_density_kg_m3", "setup.fluid_drag=true"],
        );
    }
}

#[test]
fn hydrofrac_requires_what_its_sweeps_refuse() {
    let p = common::scenarios().join("hydrofrac.ron");
    for f in [
        "injection",
        "max_injection_time_s",
        "breakdown_tolerance",
        "orientation_tolerance_deg",
        "poisson_ratio",
        "biot_coefficient",
    ] {
        let e = err(&p, &[&format!("setup.{f}=None")]);
        assert_eq!(e.exit_code(), 2, "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("setup.{f}")) && msg.contains("missing"),
            "{msg}"
        );
    }
    // the sweep over viscosity reports Haimson-Fairhurst and runs the base's injection
    let p = common::scenarios().join("hydrofrac-viscosity.ron");
    let e = err(&p, &["setup.base.injection=None"]);
    assert!(e.to_string().contains("setup.base.injection"), "{e}");
}

#[test]
fn darcy_refuses_the_rock_mechanics_it_does_not_run() {
    for f in [
        "friction=0.9",
        "contact_modulus_pa=9e9",
        "bonds.tensile_strength_pa=2e7",
    ] {
        let name = f.split(['=', '.']).next().unwrap();
        refused(
            "darcy-permeability",
            &[&format!("setup.rock.{f}")],
            &[
                &format!("setup.rock.{name}: the darcy-permeability case"),
                "bond_gap_ratio",
            ],
        );
    }
    let p = common::scenarios().join("darcy-permeability.ron");
    load(&p, &["setup.rock.bond_gap_ratio=0.01".to_string()]).unwrap();
}
