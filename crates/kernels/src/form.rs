//! The pair-kernel forms and the choice of one per process.

/// The form the pair kernels (the contact kernel of `hfdem-particles`, the bond kernel of
/// `hfdem-bonds`) run in. Both kernels dispatch on one decision ([`pair_kernel`]), so a
/// benchmark that names it names what ran. The results are the same bits in every form; only
/// the speed differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairKernel {
    /// Blocks of lanes compiled for AVX-512F, the bodies gathered in and the results
    /// interleaved out by AVX-512 gathers and permutes (`avx512f`). The default where the CPU
    /// has AVX-512F.
    LanesAvx512,
    /// Blocks of lanes compiled for AVX2, filled lane by lane (`avx2`).
    LanesAvx2,
    /// Two pairs at a time in two-lane vectors (`wide::f64x2`: SSE2 on x86_64, NEON on
    /// aarch64), the bodies loaded straight into registers (`x2`). The default without
    /// AVX-512: on the benchmark machine (AMD Zen 1) it is 1.17 (bonded) to 1.35 (dry) times
    /// faster than [`PairKernel::LanesAvx2`].
    TwoLane,
    /// Blocks of lanes, portable build (`portable`).
    LanesPortable,
}

impl PairKernel {
    /// The form's name, as [`PAIR_KERNEL_ENV`] and the benchmarks spell it: `"avx512f"`,
    /// `"avx2"`, `"x2"` or `"portable"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::LanesAvx512 => "avx512f",
            Self::LanesAvx2 => "avx2",
            Self::TwoLane => "x2",
            Self::LanesPortable => "portable",
        }
    }

    /// The form named `name` ([`PairKernel::name`]), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Every form.
    pub const ALL: [Self; 4] = [
        Self::LanesAvx512,
        Self::LanesAvx2,
        Self::TwoLane,
        Self::LanesPortable,
    ];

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
            Self::LanesAvx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Self::LanesAvx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            Self::LanesAvx512 | Self::LanesAvx2 => false,
            Self::TwoLane | Self::LanesPortable => true,
        }
    }
}

/// A pair-kernel form this CPU cannot run was asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnsupportedKernel(pub PairKernel);

impl std::fmt::Display for UnsupportedKernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "this CPU cannot run the {} pair kernels (it can run: {})",
            self.0.name(),
            PairKernel::ALL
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
/// runs, else [`PairKernel::LanesAvx512`] when the CPU has AVX-512F, else
/// [`PairKernel::TwoLane`]. Decided once.
#[inline]
pub fn pair_kernel() -> PairKernel {
    static FORM: std::sync::OnceLock<PairKernel> = std::sync::OnceLock::new();
    *FORM.get_or_init(|| {
        let detected = if PairKernel::LanesAvx512.supported() {
            PairKernel::LanesAvx512
        } else {
            PairKernel::TwoLane
        };
        let Some(asked) = std::env::var_os(PAIR_KERNEL_ENV) else {
            return detected;
        };
        let asked = asked.to_string_lossy();
        match PairKernel::from_name(&asked) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_the_portable_forms_run_everywhere() {
        for k in PairKernel::ALL {
            assert_eq!(PairKernel::from_name(k.name()), Some(k));
        }
        assert_eq!(PairKernel::from_name("sse"), None);
        assert!(PairKernel::TwoLane.supported() && PairKernel::LanesPortable.supported());
        assert!(pair_kernel().supported());
    }
}
