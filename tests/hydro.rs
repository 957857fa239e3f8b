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
