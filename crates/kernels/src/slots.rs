//! Slot arrays of pairs of `f64` (`DVec2`, `[f64; 2]`) seen as flat `f64` arrays, for the
//! interleaving stores of the lane kernels.

/// A slot of two `f64` and nothing else (size 16, alignment of f64 or more).
///
/// # Safety
/// Implement only for types laid out as exactly two consecutive `f64`.
pub unsafe trait PairSlot {}
// SAFETY: glam's DVec2 is `#[repr(C)] { x: f64, y: f64 }`.
unsafe impl PairSlot for glam::DVec2 {}
// SAFETY: an array of two f64.
unsafe impl PairSlot for [f64; 2] {}

const _: () = assert!(std::mem::size_of::<glam::DVec2>() == 16);

/// The `f64` view of a slot array of pairs: `2 len` values.
#[inline(always)]
pub fn pair_slots_as_f64<T: PairSlot>(v: &mut [T]) -> &mut [f64] {
    // SAFETY: `PairSlot` types are two f64 with no padding (checked by its implementors).
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr() as *mut f64, 2 * v.len()) }
}

/// The `f64` view of a slot array of pairs, read-only: `2 len` values.
#[inline(always)]
pub fn pair_slots_as_f64_ref<T: PairSlot>(v: &[T]) -> &[f64] {
    // SAFETY: `PairSlot` types are two f64 with no padding (checked by its implementors).
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f64, 2 * v.len()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_are_x_then_y() {
        let mut v = [glam::DVec2::new(1.0, 2.0), glam::DVec2::new(3.0, 4.0)];
        assert_eq!(pair_slots_as_f64_ref(&v), &[1.0, 2.0, 3.0, 4.0]);
        pair_slots_as_f64(&mut v)[3] = 5.0;
        assert_eq!(v[1].y, 5.0);
    }
}
