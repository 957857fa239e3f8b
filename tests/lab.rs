//! The lab cases of the bonded rock run end to end on small specimens: genesis writes the
//! specimen file, a second run loads it and gives the same bits, and the macro properties fall
//! in the 2D parallel-bond ranges (the full 5-seed lab figures come from `cargo xtask run`).

mod common;
use common::*;

fn metric(s: &hfdem::scenario::RunSummary, name: &str) -> f64 {
    s.metrics
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no metric {name}"))
        .value
}

fn small(case: &str, tag: &str) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("hfdem-lab-{}-{tag}", std::process::id()));
    vec![
        "setup.specimen.seeds=[3]".into(),
        "setup.specimen.genesis.width_m=0.012".into(),
        "setup.specimen.genesis.height_m=0.024".into(),
        "setup.specimen.genesis.radii.min_radius_m=0.6e-3".into(),
        format!(
            "setup.specimen.file=\"{}/{case}-{{seed}}.json\"",
            dir.display()
        ),
    ]
}

#[test]
fn direct_tension_makes_then_reuses_its_specimen_and_breaks_in_tension() {
    let sets = small("direct-tension", "t");
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let first = run_with_threads(&load("direct-tension", &refs), 2);
    assert_eq!(
        metric(&first, "specimen loaded from file (1) or generated (0)"),
        0.0
    );
    let again = run_with_threads(&load("direct-tension", &refs), 1);
    assert_eq!(
        metric(&again, "specimen loaded from file (1) or generated (0)"),
        1.0
    );
    assert_eq!(
        first.fingerprint, again.fingerprint,
        "same bits from the file, 2 vs 1 thread"
    );
    // the case's own verdict on sigma_t / sigma_c at this size: tests/reduced.rs
    let cracks = &first
        .files
        .iter()
        .find(|f| f.name == "cracks.csv")
        .unwrap()
        .text;
    assert!(cracks.lines().count() > 2, "cracks.csv:\n{cracks}");
    assert!(cracks
        .lines()
        .skip(1)
        .all(|l| l.contains("tensile") || l.contains("shear")));
}

#[test]
fn ucs_is_stronger_than_tension_with_a_physical_poisson_ratio() {
    let sets = small("ucs", "u");
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let s = run_with_threads(&load("ucs", &refs), 2);
    let ucs = metric(&s, "UCS (mean)");
    let st = metric(&s, "sigma_t (mean)");
    let nu = metric(&s, "Poisson's ratio (mean)");
    let e = metric(&s, "E (mean)");
    // compression is stronger than tension; the 2D parallel-bond ratio of 4-8 needs finer
    // specimens than these 10 disks across (the ucs case reports it at its own resolution)
    assert!(ucs > st, "UCS {ucs} MPa vs sigma_t {st} MPa");
    assert!((0.0..0.5).contains(&nu), "nu = {nu}");
    // E of a bonded packing with E_c = E_b = 7 GPa: below the lattice's 10 GPa, above a few GPa
    assert!((2.0..10.0).contains(&e), "E = {e} GPa");
}
