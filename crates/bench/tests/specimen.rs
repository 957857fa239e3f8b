//! The bonded benchmark specimen on a small tile: the mirrored seams are bonded like the
//! inside, the specimen stays elastic under its servo walls, and the result bits do not
//! depend on the thread count.

use hfdem_bench::specimen::{BondedSpecimen, BondedSpecimenConfig};
use hfdem_core::fingerprint;
use hfdem_specimen::GenesisParams;

fn small_config() -> BondedSpecimenConfig {
    let d = BondedSpecimenConfig::default();
    BondedSpecimenConfig {
        tile: GenesisParams {
            width_m: 0.025,
            height_m: 0.025,
            ..d.tile
        },
        tiles: [3, 2],
        ..d
    }
}

fn build(dir: &std::path::Path) -> BondedSpecimen {
    BondedSpecimen::build(&small_config(), &dir.join("tile.json"), |_, _| {}).unwrap()
}

#[test]
fn mirrored_tiles_bond_across_the_seams_and_stay_elastic() {
    let dir = std::env::temp_dir().join(format!("hfdem-workload-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut b = build(&dir);
    let tile = b.tile_disks;
    let n = b.state.particles.len();
    // floaters without a bond are removed, nothing else
    assert!(
        n <= 6 * tile && n >= 6 * tile * 9 / 10,
        "{n} of {}",
        6 * tile
    );
    // bonds across the first vertical seam, x = W: about as many as across a line through the
    // middle of a tile (plain copies, not mirrored, would leave the seam nearly unbonded)
    let w = small_config().tile.width_m;
    // the left wall stands at the box's low x
    let x0 = b.state.walls.list[0].feature(0).0.x;
    let crossing = |x: f64| {
        let p = &b.state.particles.position;
        (0..b.state.bonds.len())
            .filter(|&k| {
                let (a, c) = (
                    p[b.state.bonds.i[k] as usize],
                    p[b.state.bonds.j[k] as usize],
                );
                (a.x - x) * (c.x - x) < 0.0
            })
            .count()
    };
    let seam = crossing(x0 + w);
    let middle = crossing(x0 + 0.5 * w);
    assert!(
        seam as f64 >= 0.8 * middle as f64,
        "bonds across the seam {seam}, across a tile's middle {middle}"
    );
    b.pipeline.run_steps(&mut b.state, 200).unwrap();
    assert_eq!(b.state.cracks.len(), 0, "the specimen must stay elastic");
    assert!(b.bonds_per_particle() > 1.5, "{}", b.bonds_per_particle());

    // the same bits on one and two threads
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut b = build(&dir);
        pool.install(|| b.pipeline.run_steps(&mut b.state, 100).unwrap());
        fingerprint(&b.state.particles)
    };
    assert_eq!(run(1), run(2));
    std::fs::remove_dir_all(&dir).ok();
}
