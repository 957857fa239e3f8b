//! Criterion bench of one step of a bonded specimen: a hexagonal lattice of equal disks with
//! every contact bonded (thesis granite bonds), linear contact, parallel bonds and leapfrog with
//! local damping, at N = 10^4 and 10^5, on the default rayon pool; and the bond stage alone
//! (bonds and leapfrog) at the same sizes.
//!
//! A kernel bench: the lattice needs no genesis, so it starts at once. A lattice has 3 bonds
//! per particle (coordination 6) where a genesis specimen has about 2 (coordination ~4). The
//! specimen vibrates elastically (small deterministic velocities, no breakage) while timed.
//!
//! `cargo bench -p hfdem-bench --bench bonded_step`
//!
//! The "Bonded specimen" workload of `docs/benchmarks.md#3-bonded-specimen` itself (mirrored genesis tiles under servo
//! walls, `hfdem_bench::specimen`) is what the bonded rows of `cargo xtask bench` time
//! (`--workloads bonded`, N = 10^5 on 1 and 2 threads, against the 1e7
//! particle-steps/s on 1 thread and 1.7x that on 2), in fresh processes.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hfdem_bench::block::{BondedBlock, BondedBlockConfig};
use hfdem_core::{Pipeline, State};
use std::hint::black_box;

fn specimen(side: usize, with_contact: bool) -> (State, Pipeline) {
    let config = BondedBlockConfig {
        columns: side,
        rows: side,
        ..BondedBlockConfig::for_count(side * side).expect("a block")
    };
    let b = if with_contact {
        BondedBlock::build(config)
    } else {
        BondedBlock::build_without_contact(config)
    }
    .expect("bonded block");
    (b.state, b.pipeline)
}

fn bench_step(c: &mut Criterion) {
    for (group, with_contact) in [("bonded_step", true), ("bond_stage_only", false)] {
        let mut g = c.benchmark_group(group);
        g.sample_size(20);
        for side in [100usize, 316] {
            let (mut s, mut p) = specimen(side, with_contact);
            p.run_steps(&mut s, 20).expect("warm-up");
            assert_eq!(s.cracks.len(), 0, "the specimen must stay elastic");
            let n = s.particles.len();
            g.throughput(Throughput::Elements(n as u64));
            g.bench_function(format!("N={n}"), |b| {
                b.iter(|| p.step(black_box(&mut s)).expect("step"))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
