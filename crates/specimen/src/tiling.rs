//! Tiling a packing: copies of one genesis tile mirrored into a larger specimen (a box too large
//! for genesis to settle, `docs/physics.md#genesis`), and a memory order for the disks.

use crate::genesis::{PackedDisk, Packing};
use hfdem_core::DVec2;

/// `nx x ny` copies of `tile`, each mirrored about the sides it shares with its neighbours
/// (copy `(cx, cy)` is flipped in `x` when `cx` is odd and in `y` when `cy` is odd), so that
/// each seam faces its own mirror image. The box of the result starts at the tile's lower-left
/// corner.
pub fn tile_mirrored(tile: &Packing, nx: usize, ny: usize) -> Packing {
    let lo = tile.box_low_m;
    let size = tile.box_size_m;
    let mut disks = Vec::with_capacity(tile.disks.len() * nx * ny);
    for cy in 0..ny {
        for cx in 0..nx {
            for d in &tile.disks {
                let (u, v) = (d.x - lo.x, d.y - lo.y);
                let u = if cx % 2 == 1 { size.x - u } else { u };
                let v = if cy % 2 == 1 { size.y - v } else { v };
                disks.push(PackedDisk {
                    x: lo.x + cx as f64 * size.x + u,
                    y: lo.y + cy as f64 * size.y + v,
                    r: d.r,
                });
            }
        }
    }
    Packing {
        box_low_m: lo,
        box_size_m: DVec2::new(nx as f64 * size.x, ny as f64 * size.y),
        porosity: tile.porosity,
        stress_pa: tile.stress_pa,
        floaters: tile.floaters * nx * ny,
        floaters_before_elimination: tile.floaters_before_elimination * nx * ny,
        steps: tile.steps,
        disks,
    }
}

/// Sorts the disks into horizontal strips one largest diameter high, by `x` within a strip (a
/// disk's neighbours are then near it in memory). Deterministic: ties keep their order.
// `!(h > 0.0)` also catches a NaN radius.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn sort_into_strips(packing: &mut Packing) {
    let h = 2.0 * packing.disks.iter().map(|d| d.r).fold(0.0, f64::max);
    if !(h > 0.0) {
        return;
    }
    let y0 = packing.box_low_m.y;
    packing.disks.sort_by(|a, b| {
        let (sa, sb) = (((a.y - y0) / h).floor(), ((b.y - y0) / h).floor());
        sa.total_cmp(&sb).then(a.x.total_cmp(&b.x))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_tile() -> Packing {
        Packing {
            box_low_m: DVec2::new(1.0, 2.0),
            box_size_m: DVec2::new(4.0, 3.0),
            porosity: 0.5,
            stress_pa: DVec2::ONE,
            floaters: 0,
            floaters_before_elimination: 0,
            steps: 1,
            disks: vec![
                PackedDisk {
                    x: 1.5,
                    y: 2.5,
                    r: 0.5,
                },
                PackedDisk {
                    x: 4.0,
                    y: 4.0,
                    r: 0.2,
                },
            ],
        }
    }

    #[test]
    fn mirrored_tiles_meet_their_images_at_the_seams() {
        let t = small_tile();
        let p = tile_mirrored(&t, 2, 2);
        assert_eq!(p.disks.len(), 8);
        assert_eq!(p.box_size_m, DVec2::new(8.0, 6.0));
        // copy (1, 0): flipped in x about the seam at x = 5
        assert_eq!((p.disks[2].x, p.disks[2].y), (8.5, 2.5));
        assert_eq!((p.disks[3].x, p.disks[3].y), (6.0, 4.0));
        // copy (0, 1): flipped in y about the seam at y = 5
        assert_eq!((p.disks[4].x, p.disks[4].y), (1.5, 7.5));
        // copy (1, 1): flipped in both
        assert_eq!((p.disks[6].x, p.disks[6].y), (8.5, 7.5));
    }

    #[test]
    fn strips_order_rows_then_x() {
        let mut p = small_tile();
        p.disks.push(PackedDisk {
            x: 1.2,
            y: 2.1,
            r: 0.5,
        });
        sort_into_strips(&mut p);
        let xs: Vec<f64> = p.disks.iter().map(|d| d.x).collect();
        // strips of 1 m from y = 2: the two disks below y = 3 first, by x
        assert_eq!(xs, vec![1.2, 1.5, 4.0]);
    }
}
