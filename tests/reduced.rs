//! Reduced forms of the study cases that are too long for CI at full size: each runs a smaller
//! specimen, block or sweep and asserts the case's own verdict (every judged metric passes, and
//! at least one is judged), and most also run on 1 and 2 threads and must give the same bits
//! (the whole-state fingerprint and every metric). Where a tolerance is changed for the reduced
//! size, the test says so and why; a reduced form that cannot pass yet is `#[ignore]`d with the
//! measured reason. The full cases run with `cargo xtask run <case>`; the exact-reference cases
//! that are fast at full size run in `tests/cases.rs`.

mod common;
use common::*;
use hfdem::scenario::{RunSummary, Verdict};

/// Runs `case` with `sets` on 1 and 2 threads and asserts the same step count, fingerprint and
/// metric bits (but for whether the specimen came from its file: the first run writes it);
/// returns the 2-thread summary.
fn same_bits(case: &str, sets: &[&str]) -> RunSummary {
    let l = load(case, sets);
    let one = run_with_threads(&l, 1);
    let two = run_with_threads(&l, 2);
    assert_eq!((one.threads, two.threads), (1, 2));
    assert_eq!(one.steps, two.steps, "{case}: step counts differ");
    assert_eq!(
        one.fingerprint, two.fingerprint,
        "{case}: final state bits differ between 1 and 2 threads"
    );
    assert_eq!(one.metrics.len(), two.metrics.len());
    for (a, b) in one.metrics.iter().zip(&two.metrics) {
        // the first run makes the specimen file, the second loads it
        if a.name.starts_with("specimen loaded from file") {
            continue;
        }
        assert_eq!(
            a.value.to_bits(),
            b.value.to_bits(),
            "{case}: metric {} differs between 1 and 2 threads",
            a.name
        );
    }
    two
}

/// The case's own verdict is PASS.
fn passes(case: &str, s: &RunSummary) {
    assert_eq!(s.verdict(), Verdict::Pass, "{case}:\n{}", s.table());
}

fn tmp(tag: &str) -> String {
    let d = std::env::temp_dir().join(format!("hfdem-reduced-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.display().to_string()
}

/// A lab specimen of 12 x 24 mm with R_min 0.6 mm (about 10 disks across, the full cases'
/// 55 x 110 mm at R_min 0.8 mm have 26), one seed.
fn lab(tag: &str) -> Vec<String> {
    vec![
        "setup.specimen.seeds=[3]".into(),
        "setup.specimen.genesis.width_m=0.012".into(),
        "setup.specimen.genesis.height_m=0.024".into(),
        "setup.specimen.genesis.radii.min_radius_m=0.6e-3".into(),
        format!("setup.specimen.file=\"{}/lab-{{seed}}.json\"", tmp(tag)),
    ]
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn gravity_packing_reduced_passes_on_any_thread_count() {
    // 3,000 disks in a box 60 diameters wide instead of 10,000 in 100: large enough that the
    // parallel chunks (4096 pairs) split the work between threads; the scenario's ranges and its
    // 1 % force balance hold unchanged (measured 0.817, 3.42, 1.0009)
    let s = same_bits(
        "gravity-packing",
        &[
            "setup.count=3000",
            "setup.box_width_diameters=60",
            "setup.settle_time_s=0.4",
        ],
    );
    passes("gravity-packing", &s);
}

#[test]
fn direct_tension_reduced_passes_on_any_thread_count() {
    // sigma_t / sigma_c is 0.378 at 10 disks across (0.437 is the thesis's): the scenario's 15 %
    // becomes 25 % for the coarser specimen, which the 2D bonded-disk strengths depend on
    let mut sets = lab("dt");
    sets.push("setup.tolerance=0.25".into());
    let s = same_bits("direct-tension", &refs(&sets));
    passes("direct-tension", &s);
}

#[test]
fn ucs_reduced_is_bit_identical_across_thread_counts() {
    same_bits("ucs", &refs(&lab("ucs")));
}

#[test]
#[ignore = "UCS / sigma_t is 3.53 at 10 disks across (3.84 for the full case at 26, 2.49 at 12), \
            below the 2D parallel-bond range 4-8 (docs/physics.md, lab resolution)"]
fn ucs_reduced_passes() {
    let s = run_with_threads(&load("ucs", &refs(&lab("ucs-v"))), 2);
    passes("ucs", &s);
}

#[test]
fn biaxial_reduced_passes() {
    // one seed instead of five, 10 disks across; the scenario's R^2 >= 0.9 and 5 % quasi-static
    // check hold unchanged (measured R^2 0.979, rate ratio 1.0003). Two threads only: it is the
    // longest reduced form (three confinements and the slow rerun)
    let s = run_with_threads(&load("biaxial", &refs(&lab("bx"))), 2);
    passes("biaxial", &s);
}

/// Two disks of one seed (20 and 40 mm, D/R about 19 and 38) instead of the full case's three
/// diameters of 55-110 mm and five seeds: enough to fit the size-law exponent.
fn small_brazilian(tag: &str) -> Vec<String> {
    vec![
        "setup.specimen.seeds=[3]".into(),
        "setup.diameters_m=[0.02, 0.04]".into(),
        "setup.specimen.genesis.width_m=0.04".into(),
        "setup.specimen.genesis.height_m=0.04".into(),
        format!(
            "setup.specimen.file=\"{}/bz-{{d}}-{{seed}}.json\"",
            tmp(tag)
        ),
    ]
}

#[test]
fn brazilian_reduced_is_bit_identical_across_thread_counts() {
    same_bits("brazilian", &refs(&small_brazilian("bz")));
}

#[test]
#[ignore = "the size-law exponent over D/R 19-38 of one seed is -1.26 against the thesis's -0.54 \
            (tolerance 20 %): sigma_B / sigma_N falls from 1.21 to 0.51, one seed's sigma_B \
            scatters by up to 47 % at 20 mm"]
fn brazilian_reduced_passes() {
    let s = run_with_threads(&load("brazilian", &refs(&small_brazilian("bz-v"))), 2);
    passes("brazilian", &s);
}

/// The notched test on the reduced lab specimen (12 x 24 mm, 10 disks across): a = 2.4 mm
/// (a / W = 0.2, as the full case), G_c from one 12 mm disk.
fn small_notched(tag: &str) -> Vec<String> {
    let mut sets = lab(tag);
    sets.push("setup.notch_depth_m=2.4e-3".into());
    sets.push("setup.brazilian_diameter_m=0.012".into());
    sets.push(format!(
        "setup.brazilian_file=\"{}/nbz-{{d}}-{{seed}}.json\"",
        tmp(tag)
    ));
    sets
}

#[test]
fn notched_tension_reduced_passes_on_any_thread_count() {
    // the scenario's 25 % holds unchanged: K_Ic 0.323 MPa m^0.5 against the Brazilian 0.411
    // (-21 %) at this size; the full case fails it (0.531 against 0.816 at 26 disks across)
    let s = same_bits("notched-tension", &refs(&small_notched("nt")));
    passes("notched-tension", &s);
}

#[test]
fn darcy_reduced_passes_on_any_thread_count() {
    let file = format!(
        "setup.specimen.file=\"{}/block-{{seed}}.json\"",
        tmp("darcy")
    );
    let s = same_bits(
        "darcy-permeability",
        &[
            "setup.specimen.genesis.width_m=0.02",
            "setup.specimen.genesis.height_m=0.02",
            &file,
            "setup.hex.columns=16",
            "setup.hex.rows=9",
        ],
    );
    passes("darcy-permeability", &s);
}

/// The hydrofrac block of 30 x 30 mm with an 8 mm borehole and T given (the full case measures
/// T with a direct tension test), at `prefix` (`setup` or `setup.base`).
fn small_block(prefix: &str, tag: &str) -> Vec<String> {
    vec![
        format!("{prefix}.specimen.genesis.width_m=0.03"),
        format!("{prefix}.specimen.genesis.height_m=0.03"),
        format!(
            "{prefix}.specimen.file=\"{}/block-{{seed}}.json\"",
            tmp(tag)
        ),
        format!("{prefix}.borehole_radius_m=4e-3"),
        format!("{prefix}.tension=Given(tensile_strength_pa: 3.6e6)"),
    ]
}

/// The small block for the two sweeps, whose scenarios run on the study's coarse block: the lab
/// specimens' disks and servo genesis, and the 1 ms easing, as their figures were measured with.
fn small_sweep_block(tag: &str) -> Vec<String> {
    let mut sets = small_block("setup.base", tag);
    sets.push("setup.base.specimen.genesis.radii.min_radius_m=0.8e-3".into());
    sets.push("setup.base.specimen.genesis.stress_install=Servo".into());
    sets.push("setup.base.start.ease_s=1e-3".into());
    sets
}

#[test]
#[ignore = "on the 30 mm block (3.75 borehole diameters wide, the hole 4 disks across) the \
            fracture lies 17.6 degrees off sigma_max (tolerance 15); breakdown 12.59 MPa against \
            Hubbert-Willis 11.60 (+8.6 %, within 15 %), no fluid released, no crack before \
            injection (December 2026, after the enclosed-particle fix): the block is too small \
            for the orientation check (the default block is 12 hole diameters wide); \
            tests/hydro.rs runs it end to end"]
fn hydrofrac_reduced_passes() {
    // the loading the figures above were measured with (the default now starts at 11 MPa and
    // stops at a 15 % pressure drop)
    let mut sets = small_block("setup", "hf");
    sets.push("setup.injection=Rate(flow_rate_m3_s: 8e-4, initial_pressure_pa: 8e6)".into());
    sets.push("setup.stop_pressure_drop=0.5".into());
    let s = run_with_threads(&load("hydrofrac", &refs(&sets)), 2);
    passes("hydrofrac", &s);
}

#[test]
fn hydrofrac_viscosity_reduced_passes_on_any_thread_count() {
    // one point (water, w0 = 1e-7 m) on the small block: the sweep judges each point's mass
    // balance over the injected volume (measured 5.8e-12 against 1e-9)
    let mut sets = small_sweep_block("hv");
    sets.push("setup.base.injection=Rate(flow_rate_m3_s: 1e-4, initial_pressure_pa: 6e6)".into());
    sets.push("setup.base.max_injection_time_s=0.02".into());
    sets.push("setup.viscosities_pa_s=[1e-3]".into());
    sets.push("setup.apertures_m=[1e-7]".into());
    let s = same_bits("hydrofrac-viscosity", &refs(&sets));
    passes("hydrofrac-viscosity", &s);
}

#[test]
fn hydrofrac_viscosity_failed_points_are_reported_not_lost() {
    // two points whose confinement cannot reach an unbalanced force ratio of 1e-12 in 1,000 steps: the sweep still
    // completes, with a failed metric per point (FAIL), instead of stopping at the first error
    let mut sets = small_sweep_block("hvf");
    sets.push("setup.base.start.max_steps=1000".into());
    sets.push("setup.base.start.unbalanced_force_ratio=1e-12".into());
    sets.push("setup.viscosities_pa_s=[1e-9, 1e-3]".into());
    sets.push("setup.apertures_m=[0.0]".into());
    let s = run_with_threads(&load("hydrofrac-viscosity", &refs(&sets)), 2);
    assert_eq!(s.verdict(), Verdict::Fail, "{}", s.table());
    let failed: Vec<_> = s
        .metrics
        .iter()
        .filter(|m| m.name.starts_with("point failed") && m.pass == Some(false))
        .collect();
    assert_eq!(failed.len(), 2, "{}", s.table());
    assert!(
        failed[0].name.contains("mu = 1e-9 Pa s"),
        "{}",
        failed[0].name
    );
}

/// One ramp at 1 1/s on the small block, judged against Kirsch as quasi-static (a wave crosses
/// the 30 mm block in about 8 microseconds; the ramp to Kirsch takes about 1 ms).
fn small_ramp(tag: &str) -> Vec<String> {
    let mut sets = small_sweep_block(tag);
    sets.push("setup.quasi_static_ramp_start_pa=6e6".into());
    sets.push("setup.strain_rates_1_s=[1.0]".into());
    sets.push("setup.quasi_static_max_rate_1_s=1.0".into());
    sets.push("setup.study_judged_max_rate_1_s=0.5".into());
    sets
}

#[test]
fn hydrofrac_loading_rate_reduced_is_bit_identical_across_thread_counts() {
    same_bits("hydrofrac-loading-rate", &refs(&small_ramp("hl")));
}

#[test]
#[ignore = "the initiation at 1 1/s on the 30 mm block is 13.41 MPa against Kirsch 11.60 MPa \
            (+15.6 %, tolerance 15 %), unchanged by the equilibrated start (issue 18). The hole is \
            4 disks across, the likely cause: in the 220 mm hydrofrac block (constant rate, \
            w0 = 0) a 4-disk hole also initiates late (17.0 MPa, +47 %) and an 8-disk hole on \
            time (11.64, +1.4 %), docs/physics.md#hydraulic-cases"]
fn hydrofrac_loading_rate_reduced_passes() {
    let s = run_with_threads(
        &load("hydrofrac-loading-rate", &refs(&small_ramp("hl-v"))),
        2,
    );
    passes("hydrofrac-loading-rate", &s);
}
