//! The hydraulic cases end to end on small blocks: a hydrofrac run breaks the rock from the
//! borehole with the fluid mass balanced to 1e-9 and the same bits on 1 and 2 threads; the
//! Darcy case's hexagonal packing meets its closed form.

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
    let bd = metric(&two, "breakdown pressure vs Hubbert-Willis");
    let hw = bd.reference.unwrap();
    assert!(
        bd.value > 0.5 * hw && bd.value < 2.0 * hw,
        "breakdown {} MPa against Hubbert-Willis {hw} MPa",
        bd.value
    );
    let mass = metric(&two, "fluid mass balance error");
    assert!(mass.value.abs() < 1e-9, "mass balance {}", mass.value);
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

#[test]
fn darcy_case_meets_the_hexagonal_closed_form_and_balances_mass() {
    let d = dir("darcy");
    let sets = [
        "setup.specimen.genesis.width_m=0.02".to_string(),
        "setup.specimen.genesis.height_m=0.02".into(),
        format!(
            "setup.specimen.file=\"{}/block-{{seed}}.json\"",
            d.display()
        ),
        "setup.hex.columns=16".into(),
        "setup.hex.rows=9".into(),
    ];
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let s = run_with_threads(&load("darcy-permeability", &refs), 2);
    assert!(s.passed(), "{}", s.table());
    let k = metric(&s, "k (w0 = 1e-5 m)").value;
    // the random packing's network permeability is of the order of the hexagonal packing's
    let hex = metric(&s, "hexagonal packing k").reference.unwrap();
    assert!(k > 0.2 * hex && k < 5.0 * hex, "k = {k:e} against {hex:e}");
}
