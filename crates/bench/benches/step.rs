//! Criterion bench of one full dry pipeline step (gravity; linear contact with neighbour upkeep,
//! pair forces, gather and walls; leapfrog) on the settled dense packing of `docs/benchmarks.md#2-dense-dry-packing`,
//! at N = 10^4 and N = 10^5 (ten mirrored copies), on the default rayon pool.
//!
//! The settled 10^4 bed is read from `target/bench/dense_bed_1e4.bin` when `cargo xtask bench`
//! has left one with the same parameters; otherwise it is settled here first (about 6 x 10^4
//! steps, half a minute or so).
//!
//! `cargo bench -p hfdem-bench --bench step`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hfdem_bench::dry::{BedSnapshot, DenseBed, DenseBedConfig, SettleOptions};
use std::hint::black_box;
use std::path::PathBuf;

fn settled_snapshot() -> BedSnapshot {
    let config = DenseBedConfig::default();
    let cached =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/bench/dense_bed_1e4.bin");
    if let Ok(f) = std::fs::File::open(&cached) {
        if let Ok(s) = BedSnapshot::read(&mut std::io::BufReader::new(f)) {
            if s.config == config && s.copies == 1 {
                return s;
            }
        }
    }
    eprintln!("settling the 10^4 bed (no matching {})", cached.display());
    DenseBed::settled(config)
        .expect("the dense bed settles")
        .snapshot()
}

fn bench_step(c: &mut Criterion) {
    let snap = settled_snapshot();
    let mut group = c.benchmark_group("dry_step");
    group.sample_size(20);
    for copies in [1usize, 10] {
        let mut bed = DenseBed::tiled(&snap, copies).expect("pipeline builds");
        bed.settle(SettleOptions::after_tiling())
            .expect("the tiled bed settles");
        let n = bed.len();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(format!("N={n}"), |b| {
            b.iter(|| {
                bed.pipeline
                    .step(black_box(&mut bed.state))
                    .expect("step runs");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
