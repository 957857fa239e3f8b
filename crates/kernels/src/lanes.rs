//! Fixed-size blocks of slices for the lane kernels: a block of `L` values as an array, so that
//! the loops over it are unrolled and its indexing is checked once per block.

/// The `L` values of `v` from `q0` as an array; panics unless `v` holds them all.
#[inline(always)]
pub fn block<T, const L: usize>(v: &[T], q0: usize) -> &[T; L] {
    v[q0..q0 + L].try_into().expect("a full block")
}

/// The `L` values of `v` from `q0` as an array, mutable; panics unless `v` holds them all.
#[inline(always)]
pub fn block_mut<T, const L: usize>(v: &mut [T], q0: usize) -> &mut [T; L] {
    (&mut v[q0..q0 + L]).try_into().expect("a full block")
}

/// The `L` values of `v` from `q0` as an array, when `v` holds them all.
#[inline(always)]
pub fn try_block<T, const L: usize>(v: &[T], q0: usize) -> Option<&[T; L]> {
    v.get(q0..q0 + L).and_then(|x| x.try_into().ok())
}

/// A slice of exactly `L` values as an array; panics on another length.
#[inline(always)]
pub fn as_block_mut<T, const L: usize>(v: &mut [T]) -> &mut [T; L] {
    v.try_into().expect("a full block")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_view_the_right_values() {
        let mut v: Vec<u32> = (0..10).collect();
        assert_eq!(block::<_, 4>(&v, 3), &[3, 4, 5, 6]);
        assert_eq!(try_block::<_, 4>(&v, 6), Some(&[6, 7, 8, 9]));
        assert_eq!(try_block::<_, 4>(&v, 7), None);
        block_mut::<_, 2>(&mut v, 0)[1] = 99;
        assert_eq!(v[1], 99);
        assert_eq!(as_block_mut::<_, 3>(&mut v[7..])[0], 7);
    }
}
