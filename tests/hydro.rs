//! The hydraulic cases end to end on a small block: a hydrofrac run breaks the rock from the
//! borehole with the fluid mass balanced to 1e-9 of the injected volume and the same bits on 1
//! and 2 threads (the reduced cases' verdicts are in `tests/reduced.rs`).

mod common;
use common::*;

fn metric(s: &hfdem::scenario::RunSummary, name: &str) -> hfdem::scenario::Metric {
    s.metrics
        .iter()
        .find(|m| m.name.starts_with(name))
        .unwrap_or_else(|| panic!("no metric {name}"))
        .clone()
}

fn dir(tag: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("hfdem-hydro-{}-{tag}", std::process::id()))
}

#[test]
fn hydrofrac_breaks_a_small_block_from_its_borehole() {
    let d = dir("hf");
    let sets = [
        "setup.specimen.genesis.width_m=0.03".to_string(),
        "setup.specimen.genesis.height_m=0.03".into(),
        format!(
            "setup.specimen.file=\"{}/block-{{seed}}.json\"",
            d.display()
        ),
        "setup.borehole_radius_m=4e-3".into(),
        "setup.tension=Given(tensile_strength_pa: 3.6e6)".into(),
        "setup.injection=Rate(flow_rate_m3_s: 1e-4, initial_pressure_pa: 6e6)".into(),
    ];
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let two = run_with_threads(&load("hydrofrac", &refs), 2);
    let one = run_with_threads(&load("hydrofrac", &refs), 1);
    assert_eq!(
        two.fingerprint, one.fingerprint,
        "same bits on 1 and 2 threads"
    );
    let cracks = metric(&two, "tensile cracks").value + metric(&two, "shear cracks").value;
    assert!(cracks >= 3.0, "only {cracks} cracks");
    // the case's own verdict on this block is tests/reduced.rs's (ignored: the fracture reaches
    // the walls of so small a block); the fluid balance must hold whatever the fracture does
    let mass = metric(&two, "fluid mass balance error over the injected volume");
    assert_eq!(mass.pass, Some(true), "mass balance {}", mass.value);
    for name in ["crack-map", "stress-directions"] {
        assert!(two.maps.iter().any(|m| m.name == name), "no {name} map");
    }
    let table = &two
        .files
        .iter()
        .find(|f| f.name == "borehole.csv")
        .unwrap()
        .text;
    assert!(table.lines().count() > 10);
}

/// The small block of `hydrofrac_breaks_a_small_block_from_its_borehole`, its packing in `tag`.
fn small(tag: &str) -> Vec<String> {
    let d = dir(tag);
    vec![
        "setup.specimen.genesis.width_m=0.03".to_string(),
        "setup.specimen.genesis.height_m=0.03".into(),
        "setup.specimen.genesis.stress_install=Servo".into(),
        format!(
            "setup.specimen.file=\"{}/block-{{seed}}.json\"",
            d.display()
        ),
        "setup.borehole_radius_m=4e-3".into(),
        "setup.tension=Given(tensile_strength_pa: 3.6e6)".into(),
        "setup.injection=Rate(flow_rate_m3_s: 1e-4, initial_pressure_pa: 6e6)".into(),
        "setup.start.ease_s=2e-4".into(),
    ]
}

#[test]
fn the_block_is_in_equilibrium_before_injection() {
    let sets = small("eq");
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let s = run_with_threads(&load("hydrofrac", &refs), 2);
    for name in [
        "unbalanced force ratio at the end of the confinement",
        "wall stress error at the end of the confinement",
        "unbalanced force ratio at the end of the hold",
    ] {
        let m = metric(&s, name);
        assert_eq!(m.pass, Some(true), "{name}: {}", m.value);
    }
    let ratio = metric(&s, "unbalanced force ratio at the end of the confinement").value;
    assert!(ratio > 0.0 && ratio < 1e-4, "ratio {ratio}");
    let start = metric(&s, "start pressure of the borehole").value;
    assert_eq!(start, 6.0, "eased to the rate's initial pressure (MPa)");
    // the first sample follows the easing: no jump from the start pressure
    let first = s
        .series
        .iter()
        .find(|x| x.name == "borehole-pressure")
        .unwrap()
        .points[0]
        .1;
    assert!((first - 6.0).abs() < 0.05, "first sample {first} MPa");
}

#[test]
fn sigma_max_along_x_gives_a_fracture_along_x() {
    let mut sets = small("x");
    sets.push("setup.sigma_x_pa=10e6".into());
    sets.push("setup.sigma_y_pa=6e6".into());
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let s = run_with_threads(&load("hydrofrac", &refs), 2);
    let m = metric(
        &s,
        "angle between the borehole fracture's axis and sigma_max (along x)",
    );
    // along x: nearer x than y (a fracture across sigma_max would be 90 degrees off)
    assert!(
        m.value < 30.0,
        "the fracture lies {} degrees off x, sigma_max's axis",
        m.value
    );
}
