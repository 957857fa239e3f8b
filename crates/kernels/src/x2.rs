//! Two-lane vectors for the two-lane kernel forms ([`crate::PairKernel::TwoLane`]):
//! [`wide::f64x2`] (SSE2 on x86_64, NEON on aarch64, plain `f64` pairs elsewhere), and the
//! loads and stores that take two pairs' bodies straight from `DVec2` arrays into registers.
//!
//! Why a two-lane form next to the lane forms: a lane kernel moves every input and
//! intermediate through arrays in memory, which the compiler then loads into registers; on a
//! CPU with one store per cycle (AMD Zen 1, where the benchmarks run) those stores, about 45
//! per pair, cost more than the arithmetic. In a two-lane form the two bodies of a pair are
//! loaded straight into registers (a `DVec2` is one 128-bit load; two of them transpose into an
//! x and a y vector) and only the results are stored. (Four lanes, as two such halves, were
//! tried and were no faster.) The helpers here only move values, so the kernels keep the bits
//! of their scalar laws.

use glam::DVec2;

/// The vector type of the two-lane kernels.
pub type Fx = wide::f64x2;

/// Lanes per vector.
pub const W: usize = 2;

/// Two lanes from two scalars.
#[inline(always)]
pub fn pair(a: f64, b: f64) -> Fx {
    Fx::new([a, b])
}

/// A `DVec2` as one vector `[x, y]` (one 128-bit load).
#[inline(always)]
pub fn v2(d: DVec2) -> Fx {
    Fx::new([d.x, d.y])
}

/// The x and the y components of one `DVec2` per lane (two loads and a transpose).
#[inline(always)]
pub fn xy(p: DVec2, q: DVec2) -> [Fx; 2] {
    Fx::transpose([v2(p), v2(q)])
}

/// The inverse of [`xy`]: lane `l` as an `[x, y]` array.
#[inline(always)]
pub fn unxy(x: Fx, y: Fx) -> [[f64; 2]; W] {
    let [p, q] = Fx::transpose([x, y]);
    [p.to_array(), q.to_array()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xy_and_unxy_transpose() {
        let (p, q) = (DVec2::new(1.0, -2.0), DVec2::new(3.5, 4.25));
        let [x, y] = xy(p, q);
        assert_eq!(x.to_array(), [1.0, 3.5]);
        assert_eq!(y.to_array(), [-2.0, 4.25]);
        assert_eq!(unxy(x, y), [p.to_array(), q.to_array()]);
        assert_eq!(pair(1.0, 2.0).to_array(), [1.0, 2.0]);
    }
}
