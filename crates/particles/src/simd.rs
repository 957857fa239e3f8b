//! The choice of pair-kernel form ([`pair_kernel_isa`]) and the AVX-512 helpers of the lane
//! kernels (the contact kernel here, the bond kernel in `hfdem-bonds`). The helpers move values
//! without arithmetic, so the kernels keep the bits of their portable builds.

/// The form the pair kernels (contact here, bonds in `hfdem-bonds`) run in on this CPU. Both
/// kernels dispatch on this one decision, so a benchmark that names it names what ran. The
/// results are the same bits on every path; only the speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairKernelIsa {
    /// The lane kernels compiled for AVX-512F: gathers in, permutes out. The CPU has been
    /// checked to support it.
    Avx512f,
    /// The lane kernels compiled for AVX2, filled lane by lane. The CPU has been checked to
    /// support it.
    Avx2,
    /// The two-lane kernels (`law_x2`, [`wide::f64x2`]: SSE2 on x86_64, NEON on aarch64),
    /// which load the bodies straight into registers. The default without AVX-512: on the
    /// benchmark machine (AMD Zen 1) it is 1.17 (bonded) to 1.35 (dry) times faster than `Avx2`.
    X2,
    /// The lane kernels, portable build.
    Portable,
}

impl PairKernelIsa {
    /// `"avx512f"`, `"avx2"`, `"x2"` or `"portable"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Avx512f => "avx512f",
            Self::Avx2 => "avx2",
            Self::X2 => "x2",
            Self::Portable => "portable",
        }
    }

    /// Every form.
    pub const ALL: [Self; 4] = [Self::Avx512f, Self::Avx2, Self::X2, Self::Portable];

    /// `Ok(self)` when this CPU can run the form.
    pub fn check(self) -> Result<Self, UnsupportedKernel> {
        if self.supported() {
            Ok(self)
        } else {
            Err(UnsupportedKernel(self))
        }
    }

    /// Whether this CPU can run the form.
    pub fn supported(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Self::Avx512f => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            Self::Avx512f | Self::Avx2 => false,
            Self::X2 | Self::Portable => true,
        }
    }
}

/// A pair-kernel form this CPU cannot run was asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnsupportedKernel(pub PairKernelIsa);

impl std::fmt::Display for UnsupportedKernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "this CPU cannot run the {} pair kernels (it can run: {})",
            self.0.name(),
            PairKernelIsa::ALL
                .iter()
                .filter(|k| k.supported())
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

impl std::error::Error for UnsupportedKernel {}

/// Environment variable that picks the pair-kernel form (`avx512f`, `avx2`, `x2` or
/// `portable`) in place of the detected one, for benchmarks; a form this CPU cannot run, or an
/// unknown name, is reported on stderr and ignored.
pub const PAIR_KERNEL_ENV: &str = "HFDEM_PAIR_KERNEL";

/// The pair-kernel form of this process: [`PAIR_KERNEL_ENV`] when it names a form this CPU
/// runs, else AVX-512F when the CPU has it, else [`PairKernelIsa::X2`]. Decided once.
#[inline]
pub fn pair_kernel_isa() -> PairKernelIsa {
    static ISA: std::sync::OnceLock<PairKernelIsa> = std::sync::OnceLock::new();
    *ISA.get_or_init(|| {
        let detected = if PairKernelIsa::Avx512f.supported() {
            PairKernelIsa::Avx512f
        } else {
            PairKernelIsa::X2
        };
        let Some(asked) = std::env::var_os(PAIR_KERNEL_ENV) else {
            return detected;
        };
        let asked = asked.to_string_lossy();
        match PairKernelIsa::ALL.into_iter().find(|k| k.name() == asked) {
            Some(k) if k.supported() => k,
            Some(k) => {
                eprintln!(
                    "{PAIR_KERNEL_ENV}={asked}: this CPU cannot run the {} pair kernels; using {}",
                    k.name(),
                    detected.name()
                );
                detected
            }
            None => {
                eprintln!(
                    "{PAIR_KERNEL_ENV}={asked}: not a pair-kernel form (valid: avx512f, avx2, \
                     x2, portable); using {}",
                    detected.name()
                );
                detected
            }
        }
    })
}

/// Writes `(x[l], y[l])` to `dst[2 l]`, `dst[2 l + 1]` for every lane `l`: the interleaved
/// layout of a `DVec2` or `[f64; 2]` slot array, with two permutes per eight lanes.
///
/// # Safety
/// AVX-512F must be available. Panics unless `x` and `y` have one length, a multiple of 8,
/// and `dst` twice that.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
pub unsafe fn interleave_avx512(x: &[f64], y: &[f64], dst: &mut [f64]) {
    use std::arch::x86_64::*;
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

/// The `f64` view of a slot array of pairs (`DVec2`, `[f64; 2]`): `2 len` values.
pub fn pair_slots_as_f64<T: PairSlot>(v: &mut [T]) -> &mut [f64] {
    // SAFETY: `PairSlot` types are two f64 with no padding (checked by its implementors).
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr() as *mut f64, 2 * v.len()) }
}

/// A slot of two `f64` and nothing else (size 16, alignment of f64 or more).
///
/// # Safety
/// Implement only for types laid out as exactly two consecutive `f64`.
pub unsafe trait PairSlot {}
// SAFETY: glam's DVec2 is `#[repr(C)] { x: f64, y: f64 }`.
unsafe impl PairSlot for hfdem_core::DVec2 {}
// SAFETY: an array of two f64.
unsafe impl PairSlot for [f64; 2] {}

const _: () = assert!(std::mem::size_of::<hfdem_core::DVec2>() == 16);

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    #[test]
    fn interleave_matches_the_scalar_layout() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            return;
        }
        let x: Vec<f64> = (0..16).map(|k| k as f64).collect();
        let y: Vec<f64> = (0..16).map(|k| -(k as f64) - 0.5).collect();
        let mut slots = vec![hfdem_core::DVec2::ZERO; 16];
        // SAFETY: AVX-512F checked above.
        unsafe { interleave_avx512(&x, &y, pair_slots_as_f64(&mut slots)) };
        for l in 0..16 {
            assert_eq!(slots[l], hfdem_core::DVec2::new(x[l], y[l]));
        }
    }
}
