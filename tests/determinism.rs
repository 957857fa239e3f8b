//! The same scenario and seed give the same result bits with 1 and with 2 threads.

mod common;
use common::*;

fn same_bits(case: &str, sets: &[&str]) {
    let l = load(case, sets);
    let one = run_with_threads(&l, 1);
    let two = run_with_threads(&l, 2);
    assert_eq!(one.threads, 1);
    assert_eq!(two.threads, 2);
    assert_eq!(one.steps, two.steps, "{case}: step counts differ");
    assert_eq!(
        one.fingerprint, two.fingerprint,
        "{case}: final state bits differ between 1 and 2 threads"
    );
    for (a, b) in one.metrics.iter().zip(&two.metrics) {
        assert_eq!(
            a.value.to_bits(),
            b.value.to_bits(),
            "{case}: metric {} differs",
            a.name
        );
    }
}

#[test]
fn collision_pair_is_bit_identical_across_thread_counts() {
    same_bits("collision-pair", &[]);
}

#[test]
fn different_seeds_give_different_packings() {
    let sets = [
        "setup.count=500",
        "setup.box_width_diameters=30",
        "setup.settle_time_s=0.02",
    ];
    let a = run_with_threads(&load("gravity-packing", &sets), 2);
    let mut sets_b = sets.to_vec();
    sets_b.push("seed=2");
    let b = run_with_threads(&load("gravity-packing", &sets_b), 2);
    assert_ne!(a.fingerprint, b.fingerprint);
}

#[test]
fn rough_wall_slide_is_bit_identical_across_thread_counts() {
    same_bits("rough-wall-slide", &[]);
}

#[test]
fn restitution_wet_is_bit_identical_across_thread_counts() {
    // one viscosity and three Stokes numbers of the case (film, rebound and collapse paths)
    same_bits(
        "restitution-wet",
        &[
            "setup.viscosities_pa_s=[0.025]",
            "setup.stokes_numbers=[5,15,50]",
            "setup.compare_at_stokes=[50]",
            "setup.critical_stokes_iterations=0",
        ],
    );
}

#[test]
fn two_sphere_collision_is_bit_identical_across_thread_counts() {
    same_bits(
        "two-sphere-collision",
        &[
            "setup.viscosities_pa_s=[0.025]",
            "setup.stokes_numbers=[10,50]",
            "setup.compare_at_stokes=[50]",
            "setup.critical_stokes_iterations=0",
        ],
    );
}
