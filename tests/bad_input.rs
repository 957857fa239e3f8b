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
