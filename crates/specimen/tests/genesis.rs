//! Genesis and specimen files: the packing reaches its targets, is reproducible, and survives a
//! round trip through its file; bad and mismatched files get clear errors.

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
fn genesis_installs_the_stress_and_leaves_few_floaters() {
    let g = small();
    let t = std::time::Instant::now();
    let pk = generate(&g, |_, _| {}).unwrap();
    eprintln!(
        "{} disks, porosity {:.4}, stress {:?}, floaters {}, steps {}, {:?}",
        pk.disks.len(),
        pk.porosity,
        pk.stress_pa,
        pk.floaters,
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
    // expansion to n leaves the packing loaded far above sigma_0: the servo backs the walls off
    // and the porosity ends a little above the target
    assert!(
        pk.porosity > g.porosity - 0.01 && pk.porosity < g.porosity + 0.04,
        "{}",
        pk.porosity
    );
    assert!(
        pk.floaters * 10 <= pk.disks.len(),
        "{} floaters",
        pk.floaters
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

    // a future version
    let text = std::fs::read_to_string(&path).unwrap();
    let future = tmp("future.json");
    std::fs::write(&future, text.replace("\"version\":1", "\"version\":2")).unwrap();
    let e = SpecimenFile::read(&future).unwrap_err().to_string();
    assert!(
        e.contains("version 2") && e.contains("delete the file"),
        "{e}"
    );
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
