//! The thermal cases (`conduction-1d`, `thermal-expansion`): their verdicts, their orders of
//! convergence, their bits across thread counts, and their input checks.

mod common;
use common::*;
use hfdem::scenario::{RunSummary, Verdict};

fn metric(s: &RunSummary, name: &str) -> f64 {
    s.metrics
        .iter()
        .find(|m| m.name.starts_with(name))
        .unwrap_or_else(|| panic!("no metric {name}: {:?}", s.metrics))
        .value
}

#[test]
fn conduction_1d_passes_and_its_row_means_converge_at_second_order() {
    let fine = run_with_threads(&load("conduction-1d", &[]), 2);
    assert_eq!(fine.verdict(), Verdict::Pass, "{}", fine.table());
    let coarse = run_with_threads(&load("conduction-1d", &["setup.radius_m=2e-3"]), 2);
    for fo in ["0.02", "0.1", "0.3"] {
        let name = format!("row means: largest |T_row - T_series| / dT_max at Fo = {fo}");
        let (e2, e1) = (metric(&coarse, &name), metric(&fine, &name));
        // R halves: a second-order error falls by 4 (measured 3.8 to 4.1)
        let order = (e2 / e1).log2();
        assert!(
            order > 1.8 && order < 2.3,
            "Fo = {fo}: {e2:e} -> {e1:e}, order {order}"
        );
    }
}

#[test]
fn conduction_1d_gives_the_same_bits_on_one_and_two_threads() {
    let l = load("conduction-1d", &["setup.radius_m=2e-3"]);
    let (a, b) = (run_with_threads(&l, 1), run_with_threads(&l, 2));
    assert_eq!(a.fingerprint, b.fingerprint);
    assert_eq!(a.steps, b.steps);
}

#[test]
fn conduction_1d_backward_euler_is_first_order_in_its_step() {
    // steps of 48 and 24 s, 14 and 7 times the explicit bound m c / sum G (3.3 s at R = 2 mm):
    // stable, and the error (dominated by the step's) halves with the step
    let run = |dt: &str| {
        let s = run_with_threads(
            &load(
                "conduction-1d",
                &[
                    "setup.radius_m=2e-3",
                    "setup.scheme=BackwardEuler",
                    &format!("time.dt_s={dt}"),
                    "setup.semi_infinite=None",
                    "setup.tolerance=1",
                ],
            ),
            2,
        );
        metric(
            &s,
            "row means: largest |T_row - T_series| / dT_max at Fo = 0.1",
        )
    };
    let (e48, e24) = (run("48"), run("24"));
    let order = (e48 / e24).log2();
    assert!(
        order > 0.8 && order < 1.2,
        "{e48:e} -> {e24:e}, order {order}"
    );
}

#[test]
fn thermal_inputs_out_of_range_exit_2_naming_field_and_range() {
    let path = scenarios().join("conduction-1d.ron");
    for (set, field, range) in [
        (
            "setup.material.conductivity_w_m_k=-3",
            "setup.material.conductivity_w_m_k",
            "in [1e-3, 1e3] W/(m K)",
        ),
        (
            "setup.material.specific_heat_j_kg_k=0",
            "setup.material.specific_heat_j_kg_k",
            "in (0, 1e5] J/(kg K)",
        ),
        (
            "setup.initial_kelvin=-1",
            "setup.initial_kelvin",
            "in (0, 1e4] K (absolute)",
        ),
        (
            "setup.scheme=BackwardEuler",
            "setup.scheme",
            "BackwardEuler with time.dt_s set",
        ),
    ] {
        let e = hfdem::scenario::load(&path, &[set.to_string()]).expect_err(set);
        assert_eq!(e.exit_code(), 2, "{set}");
        let msg = e.to_string();
        assert!(msg.contains(field) && msg.contains(range), "{set}: {msg}");
    }
}

/// A lab specimen of 12 x 24 mm with R_min 0.6 mm (about 10 disks across), one seed, in a
/// temporary folder.
fn small_specimen(tag: &str) -> Vec<String> {
    let d = std::env::temp_dir().join(format!("hfdem-thermal-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    vec![
        "setup.specimen.seeds=[3]".into(),
        "setup.specimen.genesis.width_m=0.012".into(),
        "setup.specimen.genesis.height_m=0.024".into(),
        "setup.specimen.genesis.radii.min_radius_m=0.6e-3".into(),
        format!("setup.specimen.file=\"{}/lab-{{seed}}.json\"", d.display()),
    ]
}

#[test]
fn thermal_expansion_reduced_passes_and_breaks_on_any_thread_count() {
    // the small specimen with shorter ramps (5000 steps: about 12 wave crossings of its 24 mm)
    // and a faster heating to the first break (0.01 K per step); the tolerances are the full
    // case's
    let mut sets = small_specimen("expansion");
    sets.extend(
        [
            "setup.ramp_steps=5000",
            "setup.settle_steps=5000",
            "setup.first_break.kelvin_per_step=0.01",
        ]
        .map(String::from),
    );
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let l = load("thermal-expansion", &sets);
    let one = run_with_threads(&l, 1);
    let two = run_with_threads(&l, 2);
    assert_eq!(
        one.fingerprint, two.fingerprint,
        "bits differ between 1 and 2 threads"
    );
    assert_eq!(two.verdict(), Verdict::Pass, "{}", two.table());
    let rise = metric(&two, "first break: temperature rise");
    assert!(rise > 100.0 && rise < 1000.0, "first break at {rise} K");
}

#[test]
fn channel_heat_matches_the_exponential_on_any_thread_count() {
    let l = load("channel-heat", &[]);
    let (one, two) = (run_with_threads(&l, 1), run_with_threads(&l, 2));
    assert_eq!(
        one.fingerprint, two.fingerprint,
        "bits differ between 1 and 2 threads"
    );
    assert_eq!(two.verdict(), Verdict::Pass, "{}", two.table());
    // the fully developed regime's limit: the entrance length about the channel length
    let ratio = metric(&two, "thermal entrance length");
    assert!(ratio > 0.5 && ratio < 2.0, "{ratio}");
}

#[test]
fn channel_heat_without_a_fixed_step_or_with_too_long_a_step_is_refused() {
    let path = scenarios().join("channel-heat.ron");
    let e = hfdem::scenario::load(&path, &["time.dt_s=None".to_string()]).expect_err("no dt");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("time.dt_s"), "{e}");
    // 2 s steps: the pores would send out 7 times their store per step
    let l = load("channel-heat", &["time.dt_s=2.0"]);
    let err = hfdem::scenario::run(&l, &mut |_| {}).expect_err("unbounded advection");
    let msg = err.to_string();
    assert!(
        msg.contains("heat advection") || msg.contains("fracture-heat"),
        "{msg}"
    );
}

#[test]
fn lauwerier_departure_falls_with_the_grain_size_on_any_thread_count() {
    // the case's 200 x 139 mm block of 4 and 2 mm grains (its convergence ladder's first two
    // levels; the full case's 1 mm grains, 2.98 % and 2.52 %, run in `cargo xtask run`)
    let level = |r: &str, columns: &str, rows: &str, dt: &str| {
        vec![
            format!("setup.radius_m={r}"),
            format!("setup.columns={columns}"),
            format!("setup.rows_each_side={rows}"),
            format!("time.dt_s={dt}"),
            "setup.half_flow_comparison=false".to_string(),
        ]
    };
    let coarse = level("4e-3", "25", "10", "0.32");
    let fine = level("2e-3", "50", "20", "0.08");
    let c = run_with_threads(&load("lauwerier", &str_refs(&coarse)), 2);
    let l = load("lauwerier", &str_refs(&fine));
    let (one, two) = (run_with_threads(&l, 1), run_with_threads(&l, 2));
    assert_eq!(
        one.fingerprint, two.fingerprint,
        "bits differ between 1 and 2 threads"
    );
    for t in ["120", "240"] {
        let name = format!("largest |theta - theta_Lauwerier| along the fracture at t = {t} s");
        let (e4, e2) = (metric(&c, &name), metric(&two, &name));
        // measured 15.8 -> 5.88 % and 11.5 -> 4.54 %: about first order in R or better
        assert!(e4 / e2 > 1.8 && e2 < 0.07, "t = {t} s: {e4} -> {e2}");
    }
}

fn str_refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn channel_heat_quasi_steady_takes_long_steps_and_gives_the_same_exponential() {
    // 2 s steps: 7 times a pore's transit, which the two-way coupling refuses (above)
    let s = run_with_threads(
        &load(
            "channel-heat",
            &["setup.quasi_steady=true", "time.dt_s=2.0", "setup.steps=20"],
        ),
        2,
    );
    assert_eq!(s.verdict(), Verdict::Pass, "{}", s.table());
}
