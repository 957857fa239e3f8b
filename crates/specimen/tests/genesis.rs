//! Genesis and specimen files: the packing reaches its targets, is reproducible, and survives a
//! round trip through its file; bad and mismatched files get clear errors.

use hfdem_core::{DVec2, Pipeline, Stage, State, TimeStepControl};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use hfdem_specimen::*;
use std::path::PathBuf;

fn small() -> GenesisParams {
    GenesisParams {
        width_m: 0.02,
        height_m: 0.03,
        radii: RadiusDistribution {
            min_radius_m: 0.6e-3,
            radius_ratio: 1.66,
            law: RadiusLaw::Uniform,
        },
        seed: 7,
        ..Default::default()
    }
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hfdem-specimen-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn genesis_installs_the_stress_and_takes_up_floaters() {
    let mut counts = Vec::new();
    for install in [
        StressInstall::Servo,
        StressInstall::Shrink,
        StressInstall::ShrinkDirect,
    ] {
        counts.push(installs_the_stress(install));
    }
    // the same drawn disks either way
    assert_eq!(counts[0], counts[1]);
}

/// One genesis of the small box with `install`; returns the disk count.
fn installs_the_stress(install: StressInstall) -> usize {
    let g = GenesisParams {
        stress_install: install,
        ..small()
    };
    let t = std::time::Instant::now();
    let pk = generate(&g, |_, _| {}).unwrap();
    eprintln!(
        "{install:?}: {} disks, porosity {:.4}, stress {:?}, floaters {} ({} before elimination), \
         steps {}, {:?}",
        pk.disks.len(),
        pk.porosity,
        pk.stress_pa,
        pk.floaters,
        pk.floaters_before_elimination,
        pk.steps,
        t.elapsed()
    );
    // the isotropic servo holds the mean stress; the packing keeps the stress ratio it jammed
    // with (about 15 % here), as a frictionless packing does
    let mean = 0.5 * (pk.stress_pa.x + pk.stress_pa.y);
    assert!(
        (mean / g.isotropic_stress_pa - 1.0).abs() < g.stress_tolerance,
        "{mean}"
    );
    for s in [pk.stress_pa.x, pk.stress_pa.y] {
        assert!((s / g.isotropic_stress_pa - 1.0).abs() < 0.25, "{s}");
    }
    // expansion to n leaves the packing loaded far above sigma_0: the uniform shrink and the
    // servo bring it down, and the porosity ends a little above the target
    assert!(
        pk.porosity > g.porosity - 0.01 && pk.porosity < g.porosity + 0.04,
        "{}",
        pk.porosity
    );
    // floater elimination takes up some of the particles with fewer than 3 contacts, not all:
    // about 12 % of the disks of a frictionless packing at sigma_0 / E_c = 1.4e-5 keep fewer
    // (rattlers in their cages, and disks at a wall) with either install (12.4 % with Servo,
    // 12.7 % with Shrink over 10 lab boxes; 8 % and 11 % in this box)
    assert!(
        pk.floaters < pk.floaters_before_elimination,
        "{} floaters after elimination, {} before",
        pk.floaters,
        pk.floaters_before_elimination
    );
    // the radii are the drawn ones (Shrink undoes its shrinks at the end; floaters may have
    // grown)
    let r_min = pk.min_radius_m();
    assert!(
        r_min >= g.radii.min_radius_m * (1.0 - 1e-12) && r_min < g.radii.max_radius_m(),
        "smallest radius {r_min} m"
    );
    // every disk inside the box
    for d in &pk.disks {
        assert!(
            d.x - d.r > pk.box_low_m.x - 0.05 * d.r
                && d.x + d.r < pk.box_low_m.x + pk.box_size_m.x + 0.05 * d.r
        );
    }
    // reproducible bit for bit
    let again = generate(&g, |_, _| {}).unwrap();
    assert_eq!(pk, again);
    pk.disks.len()
}

#[test]
fn specimen_files_round_trip_and_bad_files_get_clear_errors() {
    let g = GenesisParams {
        width_m: 0.012,
        height_m: 0.012,
        ..small()
    };
    let path = tmp("round-trip.json");
    let _ = std::fs::remove_file(&path);
    let (made, src) = load_or_generate(&path, &g, |_, _| {}).unwrap();
    assert_eq!(src, SpecimenSource::Generated);
    let (read, src) = load_or_generate(&path, &g, |_, _| {}).unwrap();
    assert_eq!(src, SpecimenSource::Loaded);
    assert_eq!(made, read, "the file gives back the same bits");

    // another genesis: a mismatch naming the field and both values
    let other = GenesisParams { seed: 8, ..g };
    let e = load_or_generate(&path, &other, |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("genesis.seed = 7") && e.contains("asks for 8"),
        "{e}"
    );
    let other = GenesisParams {
        radii: RadiusDistribution {
            radius_ratio: 2.5,
            ..g.radii
        },
        ..g
    };
    let e = load_or_generate(&path, &other, |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("genesis.radii.radius_ratio = 1.66"), "{e}");

    // a future version, and older ones (made by another genesis protocol): version 1 is read
    // for a Servo or Shrink genesis (unchanged by version 2), refused for a ShrinkDirect one
    let text = std::fs::read_to_string(&path).unwrap();
    let this = format!("\"version\":{SPECIMEN_VERSION}");
    assert!(text.contains(&this), "the file names its version");
    let servo = "\"stress_install\":\"Servo\"";
    assert!(text.contains(servo), "the file names its install");
    let shrink_text = text.replace(servo, "\"stress_install\":\"ShrinkDirect\"");
    for (other, text) in [(SPECIMEN_VERSION + 1, &text), (0, &text), (1, &shrink_text)] {
        let changed = tmp("other-version.json");
        std::fs::write(
            &changed,
            text.replace(&this, &format!("\"version\":{other}")),
        )
        .unwrap();
        let e = SpecimenFile::read(&changed).unwrap_err().to_string();
        assert!(
            e.contains(&format!("version {other}")) && e.contains("delete the file"),
            "{e}"
        );
    }
    let old_servo = tmp("version-1-servo.json");
    std::fs::write(&old_servo, text.replace(&this, "\"version\":1")).unwrap();
    let (old, src) = load_or_generate(&old_servo, &g, |_, _| {}).unwrap();
    assert_eq!(src, SpecimenSource::Loaded);
    assert_eq!(old, made, "a version-1 Servo file is read as it is");
    // a truncated file: line and column
    let cut = tmp("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let e = SpecimenFile::read(&cut).unwrap_err().to_string();
    assert!(e.contains("cut.json:1:"), "{e}");
    // a NaN radius is refused
    let mut file = SpecimenFile::read(&path).unwrap();
    file.packing.disks[3].r = -1.0;
    let bad = tmp("bad.json");
    file.write(&bad).unwrap();
    let e = SpecimenFile::read(&bad).unwrap_err().to_string();
    assert!(e.contains("disk 3") && e.contains("r = -1"), "{e}");
    // bad parameters are refused before any work
    let e = load_or_generate(
        &tmp("never.json"),
        &GenesisParams { porosity: 0.7, ..g },
        |_, _| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("genesis.porosity = 0.7, valid range [0.08, 0.5]"),
        "{e}"
    );
}

/// A packing is at rest: reloaded between walls that stand still, with the rock's friction
/// (0.5) switched on as the lab cases do, it keeps its locked-in stress and its equilibrium.
/// (Frictionless, it does not: `Servo` and `Shrink` packings lose 78 % and 63 % of the stress
/// here in 2e4 steps. They meet the criterion 1e-2 on the unbalanced force ratio but still
/// creep towards their energy minimum.)
#[test]
fn a_generated_packing_stays_at_rest_between_held_walls() {
    for install in [
        StressInstall::Servo,
        StressInstall::Shrink,
        StressInstall::ShrinkDirect,
    ] {
        stays_at_rest(install);
    }
}

fn stays_at_rest(install: StressInstall) {
    let g = GenesisParams {
        stress_install: install,
        width_m: 0.03,
        height_m: 0.03,
        radii: RadiusDistribution {
            min_radius_m: 0.4e-3,
            radius_ratio: 1.66,
            law: RadiusLaw::Normal,
        },
        seed: 3,
        ..Default::default()
    };
    let pk = generate(&g, |_, _| {}).unwrap();
    // the lab cases' start: the rock's friction on, no bonds yet
    let mut rock = g.material();
    rock.friction = 0.5;
    let mut state = State::new(vec![rock, g.material()]);
    state.gravity_m_s2 = DVec2::ZERO;
    pk.push_into(&mut state, 0, g.density_kg_m3);
    let walls = FrameWalls::add_box(
        &mut state,
        pk.box_low_m,
        pk.box_low_m + pk.box_size_m,
        0.25 * g.width_m,
        1,
    );
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(LinearContact::new(LinearContactParams {
            skin_m: 0.2 * g.radii.min_radius_m,
            ..Default::default()
        })),
        Box::new(Leapfrog {
            local_damping: 0.7,
            ..Leapfrog::default()
        }),
        Box::new(LoadFrame::new(walls, DVec2::ZERO)),
    ];
    let control = TimeStepControl::Auto {
        safety_factor: 0.5,
        every_steps: 50,
    };
    let mut pipe = Pipeline::build(stages, control, &mut state).unwrap();
    let held_steps = 20_000;
    let block = 50;
    let mut worst_ratio: f64 = 0.0;
    let mut last = DVec2::ZERO;
    for k in 0..held_steps / block {
        let mut s = DVec2::ZERO;
        for _ in 0..block {
            pipe.run_steps(&mut state, 1).unwrap();
            s += read_frame(&state, &walls, DVec2::ZERO).stress_pa;
        }
        last = s / block as f64;
        if k > 0 {
            worst_ratio = worst_ratio.max(unbalanced_force_ratio(&state));
        }
    }
    let mean = 0.5 * (last.x + last.y);
    eprintln!(
        "{install:?}: {} disks; held {held_steps} steps: stress {last:?} (genesis {:?}), worst \
         unbalanced ratio {worst_ratio:.2e}",
        pk.disks.len(),
        pk.stress_pa
    );
    assert!(
        (mean / g.isotropic_stress_pa - 1.0).abs() < 0.05,
        "held, the mean stress moved to {mean} Pa"
    );
    assert!(worst_ratio < 2e-2, "{worst_ratio}");
}
