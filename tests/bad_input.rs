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

/// `load(case, sets)` fails with a range error (exit code 2) whose message holds every string
/// of `expect` (the field, its valid range, where it came from).
fn out_of_range(case: &str, sets: &[&str], expect: &[&str]) {
    let p = common::scenarios().join(format!("{case}.ron"));
    let e = err(&p, sets);
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(
        matches!(e, ScenarioError::Range { .. }),
        "{case} {sets:?}: {e:?}"
    );
    let msg = e.to_string();
    for s in expect {
        assert!(msg.contains(s), "{case} {sets:?}: `{s}` not in: {msg}");
    }
}

#[test]
fn non_finite_numbers_in_a_file_are_refused_at_their_line_with_the_range() {
    for (from, to, field, valid) in [
        (
            "energy_tolerance: 1e-3",
            "energy_tolerance: NaN",
            "setup.energy_tolerance",
            "(0, 1]",
        ),
        (
            "approach_speed_m_s: 1.0",
            "approach_speed_m_s: inf",
            "setup.approach_speed_m_s",
            "> 0 m/s",
        ),
        (
            "spins_rad_s: (30.0, -80.0)",
            "spins_rad_s: (30.0, -inf)",
            "setup.spins_rad_s.1",
            "finite rad/s",
        ),
        (
            "density_kg_m3: 2650.0",
            "density_kg_m3: NaN",
            "material.density_kg_m3",
            "> 0 kg/m^3",
        ),
    ] {
        let p = write("non-finite.ron", &base().replace(from, to));
        let e = err(&p, &[]);
        assert_eq!(e.exit_code(), 2, "{e}");
        let msg = e.to_string();
        let line = base().lines().position(|l| l.contains(from)).unwrap() + 1;
        assert!(
            msg.contains(field)
                && msg.contains(valid)
                && msg.contains(&format!("non-finite.ron:{line}:")),
            "{to}: {msg}"
        );
        // another `--set` does not take the blame for the file's value
        let msg = err(&p, &["setup.impact_angle_deg=40"]).to_string();
        assert!(
            msg.contains(field) && msg.contains("non-finite.ron:") && !msg.contains("--set"),
            "{to} with --set: {msg}"
        );
    }
}

#[test]
fn non_finite_set_values_are_refused_with_the_field_and_range() {
    out_of_range(
        "collision-pair",
        &["setup.radii_m=[NaN, 1e-3]"],
        &[
            "--set setup.radii_m=[NaN, 1e-3]",
            "setup.radii_m.0",
            "NaN",
            "> 0 m",
        ],
    );
    out_of_range(
        "collision-pair",
        &["material.density_kg_m3=inf"],
        &["material.density_kg_m3", "= inf", "> 0 kg/m^3"],
    );
    out_of_range(
        "collision-pair",
        &["setup.spins_rad_s=(1, -Infinity)"],
        &["setup.spins_rad_s.1", "-inf", "finite rad/s"],
    );
    out_of_range(
        "hydrofrac",
        &["setup.injection=Rate(flow_rate_m3_s: NaN, initial_pressure_pa: 6e6)"],
        &["setup.injection.flow_rate_m3_s", "NaN", "(0, 1000]"],
    );
    out_of_range(
        "restitution-wet",
        &["setup.stokes_numbers[3]=nan"],
        &["setup.stokes_numbers[3]", "> 0"],
    );
    // an integer field cannot hold one: the type error names the field, not a stand-in number
    let p = common::scenarios().join("gravity-packing.ron");
    let msg = err(&p, &["setup.count=inf"]).to_string();
    assert!(
        msg.contains("setup.count") && msg.contains("inf") && !msg.contains("9007199"),
        "{msg}"
    );
    // a text field takes the word as text
    let p = common::scenarios().join("collision-pair.ron");
    let l = load(&p, &["description=NaN".to_string()]).unwrap();
    assert_eq!(l.scenario.description, "NaN");
}

#[test]
fn nested_non_finite_numbers_are_refused_with_the_field_and_range() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "ucs",
            "setup.specimen.genesis.porosity=NaN",
            &["setup.specimen.genesis.porosity", "[0.08, 0.5]"],
        ),
        (
            "ucs",
            "setup.specimen.genesis.radii.min_radius_m=inf",
            &["setup.specimen.genesis.radii.min_radius_m", "> 0 m"],
        ),
        (
            "ucs",
            "setup.rock.bonds.tensile_strength_pa=inf",
            &["setup.rock.bonds.tensile_strength_pa", "finite"],
        ),
        (
            "ucs",
            "setup.ucs_over_tension_range=(4, NaN)",
            &["setup.ucs_over_tension_range", "0 < low < high <= 100"],
        ),
        (
            "gravity-packing",
            "setup.coordination_range=(3, inf)",
            &["setup.coordination_range", "0 < low < high <= 6"],
        ),
        (
            "brazilian",
            "setup.reference_size_exponent=NaN",
            &["setup.reference_size_exponent", "finite"],
        ),
        (
            "darcy-permeability",
            "setup.fluid.bulk_modulus_pa=inf",
            &["setup.fluid.bulk_modulus_pa", "100000 ..= 100000000000"],
        ),
        (
            "hydrofrac",
            "setup.tension.specimen.genesis.width_m=NaN",
            &["setup.tension.specimen.genesis.width_m", "> 4 R_max"],
        ),
        (
            "hydrofrac",
            "setup.tension.strain_rate_1_s=inf",
            &["setup.tension.strain_rate_1_s", "> 0 1/s"],
        ),
        (
            "hydrofrac-loading-rate",
            "setup.reference_pressures[1].1=NaN",
            &["setup.reference_pressures[1].1", "> 0 Pa"],
        ),
        (
            "hydrofrac-viscosity",
            "setup.base.max_injection_time_s=inf",
            &["setup.base.max_injection_time_s", "> 0 s"],
        ),
    ];
    for (case, set, expect) in cases {
        out_of_range(case, &[set], expect);
    }
}

#[test]
fn every_number_of_every_shipped_scenario_refuses_nan_and_infinity() {
    use hfdem::scenario::overrides::leaf_paths;
    for entry in std::fs::read_dir(common::scenarios()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_none_or(|e| e != "ron") {
            continue;
        }
        let sc = load(&p, &[]).unwrap().scenario;
        let tree = serde_json::to_value(&sc).unwrap();
        let mut n = 0;
        for path in leaf_paths(&tree) {
            let at = format!("/{}", path.replace('.', "/"));
            // the leaf as JSON: walk the variant wrappers, which the paths leave out
            let mut v = &tree;
            for seg in at.trim_start_matches('/').split('/') {
                while let Some(m) = v.as_object() {
                    if let Some(x) = m.get(seg) {
                        v = x;
                        break;
                    }
                    v = m.values().next().unwrap();
                }
                if let Some(a) = v.as_array() {
                    if let Ok(k) = seg.parse::<usize>() {
                        v = &a[k];
                    }
                }
            }
            if !v.is_f64() {
                continue;
            }
            for bad in ["NaN", "inf", "-inf"] {
                let set = format!("{path}={bad}");
                let e = err(&p, &[&set]);
                assert_eq!(e.exit_code(), 2, "{}: {set}: {e}", p.display());
                let ScenarioError::Range { origin, value, .. } = &e else {
                    panic!("{}: {set}: not a range error: {e}", p.display());
                };
                assert_eq!(value, bad, "{}: {set}: {e}", p.display());
                assert!(origin.to_string().contains(&set), "{}: {e}", p.display());
            }
            n += 1;
        }
        assert!(n > 0, "{}: no numbers found", p.display());
    }
}

#[test]
fn empty_lists_are_refused() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "restitution-dry",
            "setup.damping_ratios",
            "at least one value",
        ),
        (
            "restitution-wet",
            "setup.viscosities_pa_s",
            "at least one value",
        ),
        (
            "restitution-wet",
            "setup.stokes_numbers",
            "at least one value",
        ),
        (
            "restitution-wet",
            "setup.compare_at_stokes",
            "at least one value",
        ),
        (
            "two-sphere-collision",
            "setup.viscosities_pa_s",
            "at least one",
        ),
        (
            "two-sphere-collision",
            "setup.stokes_numbers",
            "at least one",
        ),
        (
            "two-sphere-collision",
            "setup.compare_at_stokes",
            "at least one",
        ),
        ("biaxial", "setup.confinements_pa", "at least two values"),
        ("biaxial", "setup.specimen.seeds", "at least one seed"),
        ("brazilian", "setup.diameters_m", "at least one value"),
        ("ucs", "setup.specimen.seeds", "at least one seed"),
        (
            "darcy-permeability",
            "setup.apertures_m",
            "at least one value",
        ),
        ("hydrofrac", "setup.specimen.seeds", "at least one seed"),
        (
            "hydrofrac",
            "setup.tension.specimen.seeds",
            "at least one seed",
        ),
        (
            "hydrofrac-viscosity",
            "setup.viscosities_pa_s",
            "at least one value",
        ),
        (
            "hydrofrac-viscosity",
            "setup.apertures_m",
            "at least one value",
        ),
        (
            "hydrofrac-loading-rate",
            "setup.strain_rates_1_s",
            "at least one value",
        ),
        (
            "hydrofrac-loading-rate",
            "setup.reference_pressures",
            "at least one",
        ),
    ];
    for (case, path, expect) in cases {
        out_of_range(
            case,
            &[&format!("{path}=[]")],
            &[&format!("field `{path}` = []"), expect],
        );
    }
    out_of_range(
        "hydrofrac",
        &["setup.injection=Staged(stages: [])"],
        &["setup.injection.stages", "at least one stage"],
    );
}

#[test]
fn compared_stokes_numbers_must_be_swept() {
    for case in ["restitution-wet", "two-sphere-collision"] {
        out_of_range(
            case,
            &["setup.compare_at_stokes=[50, 7]"],
            &["setup.compare_at_stokes[1]", "one of setup.stokes_numbers"],
        );
    }
}

#[test]
fn zero_sizes_and_counts_are_refused_with_their_ranges() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "ucs",
            "setup.specimen.genesis.width_m=0",
            &["setup.specimen.genesis.width_m", "> 4 R_max"],
        ),
        (
            "biaxial",
            "setup.specimen.genesis.height_m=0",
            &["setup.specimen.genesis.height_m", "> 4 R_max"],
        ),
        (
            "hydrofrac",
            "setup.tension.specimen.genesis.height_m=0",
            &["setup.tension.specimen.genesis.height_m", "> 4 R_max"],
        ),
        (
            "darcy-permeability",
            "setup.hex.columns=0",
            &["setup.hex.columns", "8 to 2500000"],
        ),
        (
            "darcy-permeability",
            "setup.hex.rows=0",
            &[
                "setup.hex.rows",
                "4 to 250000 (columns x rows <= 10000000 disks)",
            ],
        ),
        (
            "darcy-permeability",
            "setup.hex.radius_m=0",
            &["setup.hex.radius_m", "> 0 m"],
        ),
        (
            "hydrofrac",
            "setup.borehole_radius_m=0",
            &["setup.borehole_radius_m", "more than 2 R_max"],
        ),
        (
            "gravity-packing",
            "setup.count=0",
            &["setup.count", "1 to 10000000 particles"],
        ),
        (
            "hydrofrac",
            "setup.sample_every_steps=0",
            &["setup.sample_every_steps", ">= 1"],
        ),
        (
            "hydrofrac",
            "setup.update=Explicit(max_substeps: 0)",
            &["setup.update.max_substeps", "1 ..= 100000"],
        ),
    ];
    for (case, set, expect) in cases {
        out_of_range(case, &[set], expect);
    }
}

#[test]
fn sizes_that_would_allocate_without_bound_are_refused() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "gravity-packing",
            "setup.count=100000000000",
            &["setup.count", "= 100000000000", "1 to 10000000 particles"],
        ),
        (
            "ucs",
            "setup.specimen.genesis.width_m=1e4",
            &["setup.specimen.genesis.width_m", "W x H <=", "10000000"],
        ),
        (
            "hydrofrac",
            "setup.tension.specimen.genesis.height_m=1e6",
            &["setup.tension.specimen.genesis.width_m", "W x H <="],
        ),
        (
            "brazilian",
            "setup.diameters_m=[0.02, 100]",
            &["setup.diameters_m[1]", "D_max"],
        ),
        (
            "darcy-permeability",
            "setup.hex.columns=100000000",
            &["setup.hex.columns", "8 to 2500000"],
        ),
        (
            "darcy-permeability",
            "setup.hex.rows=1000000",
            &["setup.hex.rows", "4 to 250000"],
        ),
        (
            "rough-wall-slide",
            "setup.segment_length_m=1e-12",
            &["setup.segment_length_m", "at most 1e6 segments"],
        ),
        (
            "rough-wall-slide",
            "setup.duration_s=1e9",
            &["setup.segment_length_m", "setup.duration_s"],
        ),
    ];
    for (case, set, expect) in cases {
        out_of_range(case, &[set], expect);
    }
}

#[test]
fn tolerances_refuse_zero_and_values_that_judge_nothing() {
    let cases: &[(&str, &str, &str)] = &[
        ("collision-pair", "setup.momentum_tolerance", "(0, 1]"),
        ("collision-pair", "setup.energy_tolerance", "(0, 1]"),
        ("restitution-dry", "setup.tolerance", "(0, 1]"),
        ("rough-wall-slide", "setup.tolerance", "(0, 1]"),
        ("gravity-packing", "setup.rest_energy_ratio", "(0, 1]"),
        ("restitution-wet", "setup.theory_tolerance", "(0, 1]"),
        ("restitution-wet", "setup.collapse_tolerance", "(0, 1]"),
        ("restitution-wet", "setup.dry_tolerance", "(0, 1]"),
        (
            "restitution-wet",
            "setup.height_velocity_tolerance",
            "(0, 1]",
        ),
        ("two-sphere-collision", "setup.theory_tolerance", "(0, 1]"),
        ("two-sphere-collision", "setup.collapse_tolerance", "(0, 1]"),
        ("direct-tension", "setup.tolerance", "(0, 1]"),
        ("ucs", "setup.rate_check_tolerance", "(0, 1)"),
        ("ucs", "setup.specimen.genesis.stress_tolerance", "(0, 0.2]"),
        ("darcy-permeability", "setup.hex_tolerance", "(0, 1]"),
        ("darcy-permeability", "setup.mass_tolerance", "(0, 1]"),
        ("hydrofrac", "setup.breakdown_tolerance", "(0, 1]"),
        ("hydrofrac", "setup.orientation_tolerance_deg", "(0, 90]"),
    ];
    for (case, path, valid) in cases {
        for (v, shown) in [("0", "0"), ("-1e-3", "-0.001"), ("1e9", "1000000000")] {
            out_of_range(
                case,
                &[&format!("{path}={v}")],
                &[&format!("field `{path}` = {shown}"), valid],
            );
        }
    }
    // ranges: a zero width, and an upper end beyond what the quantity can be
    let ranges: &[(&str, &str, &[&str])] = &[
        (
            "gravity-packing",
            "setup.packing_fraction_range",
            &["(0.8, 0.8)", "(0.8, 1e9)"],
        ),
        (
            "gravity-packing",
            "setup.coordination_range",
            &["(3, 3)", "(3, 1e9)", "(0, 4)"],
        ),
        (
            "ucs",
            "setup.ucs_over_tension_range",
            &["(5, 5)", "(4, 1e9)", "(6, 4)"],
        ),
    ];
    for (case, path, values) in ranges {
        for v in *values {
            out_of_range(case, &[&format!("{path}={v}")], &[path, "0 < low < high"]);
        }
    }
}

#[test]
fn staged_injection_needs_later_stages() {
    out_of_range(
        "hydrofrac",
        &["setup.injection=Staged(stages: [(until_s: 1e-3, pressure_pa: 1e6), (until_s: 5e-4, pressure_pa: 2e6)])"],
        &["setup.injection.stages[1].until_s", "later than the stage before"],
    );
    out_of_range(
        "hydrofrac",
        &["setup.injection=Staged(stages: [(until_s: 1e-3, pressure_pa: -1)])"],
        &["setup.injection.stages[0].pressure_pa", "0 ..= 10000000000"],
    );
}

#[test]
fn a_rock_file_is_checked_as_an_inline_rock() {
    let dir = std::env::temp_dir().join(format!("hfdem-bad-rock-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("rock.ron"),
        "(\n    contact_modulus_pa: 7e9,\n    friction: NaN,\n)\n",
    )
    .unwrap();
    let src = std::fs::read_to_string(common::scenarios().join("direct-tension.ron")).unwrap();
    let at = src.find("        rock: (").unwrap();
    let text = format!(
        "{}        rock_file: \"rock.ron\",\n{}",
        &src[..at],
        &src[at..]
    );
    let p = dir.join("direct-tension.ron");
    std::fs::write(&p, text).unwrap();
    let l = load(&p, &[]).unwrap();
    let e = hfdem::scenario::run(&l, &mut |_| {}).expect_err("a NaN rock file must be refused");
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("rock.ron:3:5") && msg.contains("`friction` = NaN") && msg.contains(">= 0"),
        "{msg}"
    );
}

#[test]
fn settings_only_the_first_seed_or_the_rock_file_would_read_are_refused() {
    refused(
        "hydrofrac",
        &["setup.specimen.seeds=[1, 2]"],
        &["setup.specimen.seeds: the hydrofrac case runs the first seed only"],
    );
    refused(
        "hydrofrac",
        &["setup.tension.specimen.seeds=[1, 2]"],
        &["setup.tension.specimen.seeds"],
    );
    refused(
        "darcy-permeability",
        &["setup.specimen.seeds=[1, 2]"],
        &["setup.specimen.seeds: the darcy-permeability case runs the first seed only"],
    );
    refused(
        "ucs",
        &["setup.rock_file=\"rock.ron\"", "setup.rock.friction=0.6"],
        &["setup.rock: setup.rock_file gives the rock"],
    );
    refused(
        "brazilian",
        &["setup.specimen.genesis.width_m=0.05"],
        &[
            "setup.specimen.genesis.width_m: the brazilian case",
            "largest diameter",
        ],
    );
}

#[test]
fn hydrofrac_refuses_bad_stresses_borehole_and_rates_naming_the_range() {
    let p = common::scenarios().join("hydrofrac.ron");
    for (set, field, range) in [
        ("setup.sigma_x_pa=-6e6", "setup.sigma_x_pa", "(0, 1e9] Pa"),
        ("setup.sigma_y_pa=0", "setup.sigma_y_pa", "(0, 1e9] Pa"),
        (
            "setup.borehole_radius_m=0.2",
            "setup.borehole_radius_m",
            "less than a quarter of the block",
        ),
        (
            "setup.injection=Rate(flow_rate_m3_s: 0, initial_pressure_pa: 8e6)",
            "setup.injection.flow_rate_m3_s",
            "(0, 1000]",
        ),
        (
            "setup.start.unbalanced_force_ratio=0",
            "setup.start.unbalanced_force_ratio",
            "(0, 1e-2]",
        ),
        ("setup.start.ease_s=-1", "setup.start.ease_s", "(0, 1e3] s"),
    ] {
        let e = err(&p, &[set]);
        assert_eq!(e.exit_code(), 2, "{set}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains(field) && msg.contains(range) && msg.contains(set),
            "{set}: `{field}` / `{range}` not in: {msg}"
        );
    }
    let lr = common::scenarios().join("hydrofrac-loading-rate.ron");
    let e = err(&lr, &["setup.strain_rates_1_s=[0.0, 1.0]"]);
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("setup.strain_rates_1_s"), "{e}");
}

#[test]
fn notched_tension_refuses_a_notch_outside_half_the_width() {
    // W = 55 mm: the notch depth must lie in (0, 27.5 mm]
    for depth in ["0.03", "-0.001", "0"] {
        out_of_range(
            "notched-tension",
            &[&format!("setup.notch_depth_m={depth}")],
            &["setup.notch_depth_m", "(0, W/2] = (0, 0.0275] m"],
        );
    }
    out_of_range(
        "notched-tension",
        &["setup.brazilian_diameter_m=0.005"],
        &["setup.brazilian_diameter_m", "8 R_max"],
    );
    out_of_range(
        "brazilian",
        &["setup.nominal_tensile_strength_pa=-1"],
        &["setup.nominal_tensile_strength_pa", "> 0 Pa"],
    );
    out_of_range(
        "brazilian",
        &["setup.size_exponent_tolerance=0"],
        &["setup.size_exponent_tolerance", "(0, 1]"],
    );
}
