//! Broad phase: an O(N) cell grid producing a Verlet neighbour list with a skin.
//!
//! Pairs closer than `r_i + r_j + skin` are listed once (`i < j`, sorted by `(i, j)`); the list is
//! rebuilt only when some particle has moved more than `skin / 2` since the last build, which
//! guarantees no contact is missed in between (two particles approach by at most `skin`).

use hfdem_core::DVec2;
use rayon::prelude::*;

/// Cell-grid scratch space and the reference positions of the last build.
#[derive(Debug, Clone, Default)]
pub struct NeighborGrid {
    /// Positions at the last rebuild.
    pub reference: Vec<DVec2>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    /// Rebuilds so far.
    pub rebuilds: u64,
}

/// Fixed chunk of particles per parallel task (fixed so results never depend on thread count).
/// Public, hidden, for the tests that must span several chunks.
#[doc(hidden)]
pub const CHUNK: usize = 2048;

impl NeighborGrid {
    /// Largest displacement since the last rebuild, squared (m^2).
    pub fn max_displacement_sq(&self, position: &[DVec2]) -> f64 {
        if self.reference.len() != position.len() {
            return f64::INFINITY;
        }
        position
            .par_chunks(CHUNK)
            .zip(self.reference.par_chunks(CHUNK))
            .map(|(p, r)| {
                p.iter()
                    .zip(r)
                    .map(|(a, b)| a.distance_squared(*b))
                    .fold(0.0, f64::max)
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Rebuilds the pair list: every `i < j` with `|x_i - x_j| < r_i + r_j + skin`, sorted.
    /// Non-finite positions are skipped (the integrator reports them).
    pub fn build(
        &mut self,
        position: &[DVec2],
        radius: &[f64],
        skin: f64,
        out: &mut Vec<(u32, u32)>,
    ) {
        let chunks = self.build_chunks(position, radius, skin);
        out.clear();
        out.reserve(chunks.iter().map(Vec::len).sum());
        for c in chunks {
            out.extend_from_slice(&c);
        }
    }

    /// [`NeighborGrid::build`] returning the sorted list in consecutive pieces (one per fixed
    /// chunk of first particles, each with no spare capacity), so that a caller can consume it
    /// without a second full-size copy. The cell scratch is freed afterwards: between rebuilds
    /// the grid keeps only the reference positions.
    pub fn build_chunks(
        &mut self,
        position: &[DVec2],
        radius: &[f64],
        skin: f64,
    ) -> Vec<Vec<(u32, u32)>> {
        let chunks = self.build_inner(position, radius, skin);
        self.cell_start = Vec::new();
        self.cell_items = Vec::new();
        self.cell_of = Vec::new();
        chunks
    }

    fn build_inner(
        &mut self,
        position: &[DVec2],
        radius: &[f64],
        skin: f64,
    ) -> Vec<Vec<(u32, u32)>> {
        let n = position.len();
        self.rebuilds += 1;
        self.reference.clear();
        self.reference.extend_from_slice(position);
        if n == 0 {
            return vec![];
        }
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        let mut rmax: f64 = 0.0;
        for (p, &r) in position.iter().zip(radius) {
            if p.is_finite() {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
            rmax = rmax.max(r);
        }
        if !lo.is_finite() {
            return vec![];
        }
        // Cell edge at least the largest interaction distance; grow it if the box is so sparse
        // that the grid would have many more cells than particles.
        let mut h = (2.0 * rmax + skin).max(1e-300);
        let ext = (hi - lo).max(DVec2::splat(h));
        while (ext.x / h).ceil() * (ext.y / h).ceil() > (4 * n + 16) as f64 {
            h *= 2.0;
        }
        let nx = ((ext.x / h).floor() as usize + 1).max(1);
        let ny = ((ext.y / h).floor() as usize + 1).max(1);
        let ncell = nx * ny;
        let inv_h = 1.0 / h;
        self.cell_of.clear();
        self.cell_of.extend(position.iter().map(|p| {
            if !p.is_finite() {
                return u32::MAX;
            }
            let cx = (((p.x - lo.x) * inv_h) as usize).min(nx - 1);
            let cy = (((p.y - lo.y) * inv_h) as usize).min(ny - 1);
            (cy * nx + cx) as u32
        }));
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            if c != u32::MAX {
                self.cell_start[c as usize + 1] += 1;
            }
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(self.cell_start[ncell] as usize, 0);
        {
            let mut fill: Vec<u32> = self.cell_start[..ncell].to_vec();
            for (i, &c) in self.cell_of.iter().enumerate() {
                if c != u32::MAX {
                    self.cell_items[fill[c as usize] as usize] = i as u32;
                    fill[c as usize] += 1;
                }
            }
        }
        let cell_start = &self.cell_start;
        let cell_items = &self.cell_items;
        let cell_of = &self.cell_of;
        (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut local = Vec::with_capacity(CHUNK * 3);
                let mut js: Vec<u32> = Vec::with_capacity(32);
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let ci = cell_of[i];
                    if ci == u32::MAX {
                        continue;
                    }
                    let (cx, cy) = ((ci as usize) % nx, (ci as usize) / nx);
                    let xi = position[i];
                    let ri = radius[i] + skin;
                    js.clear();
                    for yy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                        for xx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                            let cell = yy * nx + xx;
                            for &j in &cell_items
                                [cell_start[cell] as usize..cell_start[cell + 1] as usize]
                            {
                                if j as usize <= i {
                                    continue;
                                }
                                let reach = ri + radius[j as usize];
                                if xi.distance_squared(position[j as usize]) < reach * reach {
                                    js.push(j);
                                }
                            }
                        }
                    }
                    js.sort_unstable();
                    local.extend(js.iter().map(|&j| (i as u32, j)));
                }
                local.shrink_to_fit();
                local
            })
            .collect()
    }
}

/// Per-particle adjacency of a pair list sorted by `(i, j)` with `i < j`, for the deterministic
/// gather every pair stage uses: pairs `pair_start[a]..pair_start[a + 1]` have `i == a`, and
/// `entries[entry_start[a]..entry_start[a + 1]]` are all the pairs of particle `a` in increasing
/// pair order (those with `j == a` first: their `i` is smaller, so they come earlier in the
/// sorted list), each as a [`PairEntry`]. Shared by the contact, bond and film stages.
///
/// One list per particle, not one for each role: the gather is then one loop whose length is
/// the particle's pair count, which branches far less than two loops of one or two pairs each.
#[derive(Debug, Clone, Default)]
pub struct PairAdjacency {
    /// Start of each particle's range of pairs as `i` (length `n + 1`).
    pub pair_start: Vec<u32>,
    /// Start of each particle's entries in `entries` (length `n + 1`). Private, like
    /// `entries`: [`sum_pair_slots`] relies on each particle's entries being increasing, which
    /// only [`PairAdjacency::build`] writes.
    entry_start: Vec<u32>,
    /// Every particle's pairs, see [`PairEntry`].
    entries: Vec<PairEntry>,
}

/// One pair of a particle in a [`PairAdjacency`] (see [`PairAdjacency::of`]): the pair index and the particle's
/// role in it, packed as `2 k + role` (role 0: the particle is the pair's `j`, which receives
/// the slot's force; 1: it is `i`, which receives its opposite).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[repr(transparent)]
pub struct PairEntry(u32);

impl PairEntry {
    /// The pair index.
    #[inline(always)]
    pub fn pair(self) -> usize {
        (self.0 >> 1) as usize
    }

    /// 0 when the particle is the pair's `j`, 1 when it is `i`.
    #[inline(always)]
    pub fn role(self) -> usize {
        (self.0 & 1) as usize
    }

    /// The slot's force on `j` as this particle receives it: unchanged as `j`, negated as `i`
    /// (by flipping the sign bits, no branch and no conversion). Adding it is bit-identical to
    /// adding or subtracting the force: `x - y` is `x + (-y)` in IEEE 754.
    #[inline(always)]
    pub fn received(self, force_on_j: DVec2) -> DVec2 {
        let flip = u64::from(self.0 & 1) << 63;
        DVec2::new(
            f64::from_bits(force_on_j.x.to_bits() ^ flip),
            f64::from_bits(force_on_j.y.to_bits() ^ flip),
        )
    }
}

impl PairAdjacency {
    /// Rebuilds the adjacency of `n` particles from the sorted `pairs` (iterated twice).
    /// Panics when there are `2^31` pairs or more (the entries would not fit).
    pub fn build(&mut self, n: usize, pairs: impl Iterator<Item = (u32, u32)> + Clone) {
        self.pair_start.clear();
        self.pair_start.resize(n + 1, 0);
        self.entry_start.clear();
        self.entry_start.resize(n + 1, 0);
        let mut m = 0usize;
        for (i, j) in pairs.clone() {
            self.pair_start[i as usize + 1] += 1;
            self.entry_start[i as usize + 1] += 1;
            self.entry_start[j as usize + 1] += 1;
            m += 1;
        }
        assert!(m < 1 << 31, "{m} pairs: at most 2^31 - 1 fit a pair entry");
        for a in 0..n {
            self.pair_start[a + 1] += self.pair_start[a];
            self.entry_start[a + 1] += self.entry_start[a];
        }
        self.entries.clear();
        self.entries.resize(2 * m, PairEntry::default());
        // Pairs in increasing index order, so each particle's entries increase whatever the
        // pairs are (what `SortedEntries` promises).
        let mut fill: Vec<u32> = self.entry_start[..n].to_vec();
        for (k, (i, j)) in pairs.enumerate() {
            let k = k as u32;
            self.entries[fill[j as usize] as usize] = PairEntry(2 * k);
            fill[j as usize] += 1;
            self.entries[fill[i as usize] as usize] = PairEntry(2 * k + 1);
            fill[i as usize] += 1;
        }
    }

    /// Particle `a`'s pairs, in increasing pair order.
    #[inline(always)]
    pub fn of(&self, a: usize) -> SortedEntries<'_> {
        SortedEntries(&self.entries[self.entry_start[a] as usize..self.entry_start[a + 1] as usize])
    }

    /// Whether particle `a` has a pair whose slot lies before `k0` (only a pair where it is
    /// `j` can: its pairs as `i` start at `pair_start[a]`).
    #[inline(always)]
    pub fn reaches_before(&self, a: usize, k0: usize) -> bool {
        self.of(a).0.first().is_some_and(|e| e.pair() < k0)
    }
}

/// One particle's entries of a [`PairAdjacency`]: increasing pair indices (the type can only
/// be made by [`PairAdjacency::of`]).
#[derive(Debug, Clone, Copy)]
pub struct SortedEntries<'a>(&'a [PairEntry]);

impl<'a> SortedEntries<'a> {
    /// The entries.
    #[inline(always)]
    pub fn as_slice(self) -> &'a [PairEntry] {
        self.0
    }

    /// Whether there are none.
    #[inline(always)]
    pub fn is_empty(self) -> bool {
        self.0.is_empty()
    }
}

/// The force and torque particle `a` receives from the slots of its pairs `entries` (see
/// [`PairAdjacency::of`]), summed in the entries' order: `+force[k]` and `torque[k][1]` where it
/// is `j`, `-force[k]` and `torque[k][0]` where it is `i`. The slots of pair `k` are at `k - k0`.
#[inline(always)]
pub fn sum_pair_slots(
    entries: SortedEntries<'_>,
    k0: usize,
    force: &[DVec2],
    torque: &[[f64; 2]],
) -> (DVec2, f64) {
    let entries = entries.0;
    let mut f = DVec2::ZERO;
    let mut t = 0.0;
    let Some(last) = entries.last() else {
        return (f, t);
    };
    // The entries increase, so one check of the first and the last bounds them all.
    assert!(
        entries[0].pair() >= k0 && last.pair() - k0 < force.len().min(torque.len()),
        "pair slots {}..={} outside the {} slots from {k0}",
        entries[0].pair(),
        last.pair(),
        force.len().min(torque.len())
    );
    for &e in entries {
        let k = e.pair() - k0;
        // SAFETY: k0 <= entries[0].pair() <= e.pair() <= last.pair() < k0 + the lengths
        // (checked above; the entries increase by the construction of `SortedEntries`).
        let (fk, tk) = unsafe { (*force.get_unchecked(k), torque.get_unchecked(k)) };
        f += e.received(fk);
        t += tk[1 - e.role()];
    }
    (f, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_matches_brute_force() {
        let mut pos = vec![];
        let mut rad = vec![];
        let mut rnd = crate::test_uniform(12345);
        for _ in 0..3000 {
            pos.push(DVec2::new(rnd() * 0.2, rnd() * 0.05));
            rad.push(1e-3 + 1e-3 * rnd());
        }
        let skin = 2e-4;
        let mut g = NeighborGrid::default();
        let mut pairs = vec![];
        g.build(&pos, &rad, skin, &mut pairs);
        let mut brute = vec![];
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let reach = rad[i] + rad[j] + skin;
                if pos[i].distance_squared(pos[j]) < reach * reach {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(pairs, brute);
    }

    /// Each particle's entries are its pairs in increasing order with the right roles, and the
    /// one-loop sum gives the bits of the two-loop sum (pairs as `j`, then as `i`).
    #[test]
    fn entries_sum_like_the_two_role_loops() {
        let mut rnd = crate::test_uniform(99);
        let n = 300;
        let mut pairs = vec![];
        for i in 0..n as u32 {
            for j in i + 1..n as u32 {
                if rnd() < 0.02 {
                    pairs.push((i, j));
                }
            }
        }
        let mut adj = PairAdjacency::default();
        adj.build(n, pairs.iter().copied());
        let force: Vec<DVec2> = (0..pairs.len())
            .map(|_| DVec2::new(rnd() - 0.5, rnd() - 0.5) * 10f64.powf(rnd() * 6.0 - 3.0))
            .collect();
        let torque: Vec<[f64; 2]> = (0..pairs.len()).map(|_| [rnd() - 0.5, rnd()]).collect();
        for a in 0..n {
            let mine: Vec<usize> = (0..pairs.len())
                .filter(|&k| pairs[k].0 as usize == a || pairs[k].1 as usize == a)
                .collect();
            let got: Vec<usize> = adj.of(a).as_slice().iter().map(|e| e.pair()).collect();
            assert_eq!(got, mine);
            for e in adj.of(a).as_slice() {
                assert_eq!(e.role() == 1, pairs[e.pair()].0 as usize == a);
            }
            let (mut f, mut t) = (DVec2::ZERO, 0.0);
            for &k in mine.iter().filter(|&&k| pairs[k].1 as usize == a) {
                f += force[k];
                t += torque[k][1];
            }
            for &k in mine.iter().filter(|&&k| pairs[k].0 as usize == a) {
                f -= force[k];
                t += torque[k][0];
            }
            let (g, u) = sum_pair_slots(adj.of(a), 0, &force, &torque);
            assert_eq!(
                (g.x.to_bits(), g.y.to_bits(), u.to_bits()),
                (f.x.to_bits(), f.y.to_bits(), t.to_bits())
            );
        }
    }
}
