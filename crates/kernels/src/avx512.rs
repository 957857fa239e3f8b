//! AVX-512F data movement for the lane kernels ([`crate::PairKernel::LanesAvx512`]): gathers of
//! the bodies into lanes and permutes between the lanes and the interleaved slot arrays. They
//! move values without arithmetic, so a kernel that uses them keeps the bits of its portable
//! build. Every function needs AVX-512F (its safety contract).

use glam::DVec2;
use std::arch::x86_64::*;

/// Particle arrays of at most this many bodies can be gathered (doubled indices fit an `i32`).
pub const MAX_BODIES: usize = 1 << 30;

/// Writes `(x[l], y[l])` to `dst[2 l]`, `dst[2 l + 1]` for every lane `l`: the interleaved
/// layout of a `DVec2` or `[f64; 2]` slot array, with two permutes per eight lanes.
///
/// # Safety
/// AVX-512F must be available. Panics unless `x` and `y` have one length, a multiple of 8,
/// and `dst` twice that.
#[target_feature(enable = "avx512f")]
#[inline]
pub unsafe fn interleave(x: &[f64], y: &[f64], dst: &mut [f64]) {
    let n = x.len();
    assert!(y.len() == n && n.is_multiple_of(8) && dst.len() == 2 * n);
    // SAFETY (whole body): AVX-512F is enabled; the loads read x[o..o + 8] and y[o..o + 8],
    // the stores write dst[2 o..2 o + 16], all in bounds by the lengths checked above.
    unsafe {
        let first = _mm512_setr_epi64(0, 8, 1, 9, 2, 10, 3, 11);
        let second = _mm512_setr_epi64(4, 12, 5, 13, 6, 14, 7, 15);
        let d = dst.as_mut_ptr();
        for o in (0..n).step_by(8) {
            let (a, b) = (
                _mm512_loadu_pd(x.as_ptr().add(o)),
                _mm512_loadu_pd(y.as_ptr().add(o)),
            );
            _mm512_storeu_pd(d.add(2 * o), _mm512_permutex2var_pd(a, first, b));
            _mm512_storeu_pd(d.add(2 * o + 8), _mm512_permutex2var_pd(a, second, b));
        }
    }
}

/// The inverse of [`interleave`]: `x[l] = src[2 l]`, `y[l] = src[2 l + 1]` for every lane `l`,
/// with two permutes per eight lanes.
///
/// # Safety
/// AVX-512F must be available. Panics unless `x` and `y` have one length, a multiple of 8,
/// and `src` twice that.
#[target_feature(enable = "avx512f")]
#[inline]
pub unsafe fn deinterleave(src: &[f64], x: &mut [f64], y: &mut [f64]) {
    let n = x.len();
    assert!(y.len() == n && n.is_multiple_of(8) && src.len() == 2 * n);
    // SAFETY (whole body): AVX-512F is enabled; the loads read src[2 o..2 o + 16], the stores
    // write x[o..o + 8] and y[o..o + 8], all in bounds by the lengths checked above.
    unsafe {
        let even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14);
        let odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
        let s = src.as_ptr();
        for o in (0..n).step_by(8) {
            let lo = _mm512_loadu_pd(s.add(2 * o));
            let hi = _mm512_loadu_pd(s.add(2 * o + 8));
            _mm512_storeu_pd(x.as_mut_ptr().add(o), _mm512_permutex2var_pd(lo, even, hi));
            _mm512_storeu_pd(y.as_mut_ptr().add(o), _mm512_permutex2var_pd(lo, odd, hi));
        }
    }
}

/// Gathers the bodies `idx[l]` into lanes: for each `DVec2` array `vecs[k]`, its x into
/// `vec_out[k][0][l]` and its y into `vec_out[k][1][l]`; for each `f64` array `scalars[k]`,
/// `scalar_out[k][l]`. The values `dst[l] = src[idx[l]]` a scalar loop copies, eight lanes per
/// gather.
///
/// # Safety
/// AVX-512F must be available. Panics unless `L` is a multiple of 8, every array has the length
/// of `vecs[0]`, that length is below [`MAX_BODIES`] and every index is below it.
#[target_feature(enable = "avx512f")]
#[inline]
pub unsafe fn gather_bodies<const L: usize, const V: usize, const S: usize>(
    idx: &[u32; L],
    vecs: [&[DVec2]; V],
    scalars: [&[f64]; S],
    mut vec_out: [[&mut [f64; L]; 2]; V],
    scalar_out: [&mut [f64; L]; S],
) {
    const { assert!(L.is_multiple_of(8) && V > 0) };
    let np = vecs[0].len();
    assert!(
        vecs.iter().all(|v| v.len() == np)
            && scalars.iter().all(|s| s.len() == np)
            && np < MAX_BODIES
    );
    let top = idx.iter().fold(0, |m, &k| m.max(k));
    assert!((top as usize) < np, "pair index {top} out of range");
    // SAFETY (whole body): AVX-512F is enabled; every gathered index is below `np`, the length
    // of every array (`2 q + 1 < 2 np` for the DVec2 arrays, seen as f64); the index loads read
    // idx[o..o + 8] and the stores write dst[o..o + 8], in bounds as `o + 8 <= L`.
    unsafe {
        let vp = vecs.map(|v| v.as_ptr() as *const f64);
        let sp = scalars.map(|s| s.as_ptr());
        for o in (0..L).step_by(8) {
            let ii = _mm256_loadu_si256(idx.as_ptr().add(o) as *const __m256i);
            let i2 = _mm256_slli_epi32::<1>(ii);
            for k in 0..V {
                let [x, y] = &mut vec_out[k];
                _mm512_storeu_pd(x.as_mut_ptr().add(o), _mm512_i32gather_pd::<8>(i2, vp[k]));
                _mm512_storeu_pd(
                    y.as_mut_ptr().add(o),
                    _mm512_i32gather_pd::<8>(i2, vp[k].add(1)),
                );
            }
            for k in 0..S {
                _mm512_storeu_pd(
                    scalar_out[k].as_mut_ptr().add(o),
                    _mm512_i32gather_pd::<8>(ii, sp[k]),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether this CPU has AVX-512F; if not, reports `test` as skipped where `cargo test`
    /// shows it (a bare early return would read as a pass).
    fn avx512(test: &str) -> bool {
        crate::test_support::runs_or_report_skip(test, crate::PairKernel::LanesAvx512)
    }

    #[test]
    fn interleave_matches_the_scalar_layout() {
        if !avx512("avx512::tests::interleave_matches_the_scalar_layout") {
            return;
        }
        let x: Vec<f64> = (0..16).map(|k| k as f64).collect();
        let y: Vec<f64> = (0..16).map(|k| -(k as f64) - 0.5).collect();
        let mut slots = vec![DVec2::ZERO; 16];
        // SAFETY: AVX-512F checked above.
        unsafe { interleave(&x, &y, crate::slots::pair_slots_as_f64(&mut slots)) };
        for l in 0..16 {
            assert_eq!(slots[l], DVec2::new(x[l], y[l]));
        }
        let (mut x2, mut y2) = (vec![0.0; 16], vec![0.0; 16]);
        // SAFETY: AVX-512F checked above.
        unsafe {
            deinterleave(
                crate::slots::pair_slots_as_f64_ref(&slots),
                &mut x2,
                &mut y2,
            )
        };
        assert_eq!((x2, y2), (x, y));
    }

    #[test]
    fn gathers_copy_the_indexed_bodies() {
        if !avx512("avx512::tests::gathers_copy_the_indexed_bodies") {
            return;
        }
        let n = 100;
        let pos: Vec<DVec2> = (0..n).map(|k| DVec2::new(k as f64, -(k as f64))).collect();
        let vel: Vec<DVec2> = (0..n).map(|k| DVec2::new(0.5 * k as f64, 7.0)).collect();
        let w: Vec<f64> = (0..n).map(|k| 1e3 + k as f64).collect();
        let idx: [u32; 16] = std::array::from_fn(|l| ((l * 37) % n) as u32);
        let mut o = [[0.0; 16]; 5];
        let [px, py, vx, vy, ow] = &mut o;
        // SAFETY: AVX-512F checked above.
        unsafe { gather_bodies(&idx, [&pos, &vel], [&w], [[px, py], [vx, vy]], [ow]) };
        for l in 0..16 {
            let q = idx[l] as usize;
            let want = [pos[q].x, pos[q].y, vel[q].x, vel[q].y, w[q]];
            assert_eq!(o.map(|a| a[l]), want, "lane {l}");
        }
    }
}
