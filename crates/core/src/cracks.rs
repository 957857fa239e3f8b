//! Micro-cracks: one record per broken bond, appended as bonds break.
//!
//! Written by the bond stage of `hfdem-bonds`; later stages (pore-network channels, heat pipes,
//! monitors) read the cracks that formed since they last looked with a [`CrackCursor`].

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How a bond failed (Potyondy & Cundall 2004: the thesis draws tensile cracks blue and shear
/// cracks red).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CrackKind {
    /// `sigma_max >= sigma_c` (checked first).
    Tensile,
    /// `tau_max >= tau_c` while `sigma_max < sigma_c`.
    Shear,
}

impl CrackKind {
    /// `"tensile"` or `"shear"`.
    pub fn as_str(self) -> &'static str {
        match self {
            CrackKind::Tensile => "tensile",
            CrackKind::Shear => "shear",
        }
    }
}

/// One micro-crack: a bond that broke.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crack {
    /// Simulated time of the state in which the bond's stress reached its strength, s (the start
    /// of the step in which it broke).
    pub time_s: f64,
    /// Step count of that state (the step in which the bond broke is step `step + 1`).
    pub step: u64,
    /// Contact point of the broken bond (on the line of centres, mid-way across the gap or
    /// overlap), m.
    pub location_m: DVec2,
    /// Orientation of the crack segment, perpendicular to the line of centres: its angle from
    /// +x, counter-clockwise, in `[0, pi)` rad.
    pub orientation_rad: f64,
    /// Crack length: the bond diameter `2 Rb`, m.
    pub length_m: f64,
    /// Tensile or shear failure.
    pub kind: CrackKind,
    /// The bonded pair `(i, j)`, `i < j`.
    pub particles: [u32; 2],
    /// Index of the bond in [`crate::BondList`].
    pub bond: u32,
    /// Maximum tensile stress at failure, Pa (tension positive).
    pub sigma_max_pa: f64,
    /// Maximum shear stress at failure, Pa.
    pub tau_max_pa: f64,
}

impl Crack {
    /// A tensile crack of the pair `particles` at `location_m` and `time_s`, `length_m` long,
    /// along x (orientation 0), with bond index, step and stresses zero: a hand-made crack
    /// record (tests, cracks read from elsewhere); the bonds stage fills every field.
    pub fn tensile(location_m: DVec2, length_m: f64, time_s: f64, particles: [u32; 2]) -> Self {
        Self {
            time_s,
            step: 0,
            location_m,
            orientation_rad: 0.0,
            length_m,
            kind: CrackKind::Tensile,
            particles,
            bond: 0,
            sigma_max_pa: 0.0,
            tau_max_pa: 0.0,
        }
    }

    /// The two end points of the crack segment (length [`Crack::length_m`] through the contact
    /// point, along [`Crack::orientation_rad`]), m: for drawing.
    pub fn segment(&self) -> (DVec2, DVec2) {
        let d = DVec2::new(self.orientation_rad.cos(), self.orientation_rad.sin())
            * (0.5 * self.length_m);
        (self.location_m - d, self.location_m + d)
    }
}

/// Cumulative crack counts by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CrackCounts {
    /// Tensile cracks.
    pub tensile: u64,
    /// Shear cracks.
    pub shear: u64,
}

impl CrackCounts {
    /// All cracks.
    pub fn total(&self) -> u64 {
        self.tensile + self.shear
    }
}

/// One point of the crack-count time series: the cumulative counts after the cracks of one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CrackCountPoint {
    /// Time of the cracks ([`Crack::time_s`]), s.
    pub time_s: f64,
    /// Step ([`Crack::step`]).
    pub step: u64,
    /// Counts including every crack up to this step.
    pub counts: CrackCounts,
}

/// Every crack of the run in the order the cracks formed (by step, then by bond index).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CrackLog {
    cracks: Vec<Crack>,
    counts: CrackCounts,
}

impl CrackLog {
    /// Appends a crack.
    pub fn push(&mut self, c: Crack) {
        match c.kind {
            CrackKind::Tensile => self.counts.tensile += 1,
            CrackKind::Shear => self.counts.shear += 1,
        }
        self.cracks.push(c);
    }

    /// Number of cracks.
    pub fn len(&self) -> usize {
        self.cracks.len()
    }

    /// True when no bond has broken.
    pub fn is_empty(&self) -> bool {
        self.cracks.is_empty()
    }

    /// Every crack, oldest first.
    pub fn all(&self) -> &[Crack] {
        &self.cracks
    }

    /// The cracks from index `start` on (those formed after a reader saw `start` of them).
    pub fn since(&self, start: usize) -> &[Crack] {
        &self.cracks[start.min(self.cracks.len())..]
    }

    /// Cumulative counts by kind.
    pub fn counts(&self) -> CrackCounts {
        self.counts
    }

    /// The counts by kind as a time series: one point per step in which bonds broke, with the
    /// cumulative counts after that step (the counts are constant between points).
    pub fn count_series(&self) -> Vec<CrackCountPoint> {
        let mut out: Vec<CrackCountPoint> = Vec::new();
        let mut counts = CrackCounts::default();
        for c in &self.cracks {
            match c.kind {
                CrackKind::Tensile => counts.tensile += 1,
                CrackKind::Shear => counts.shear += 1,
            }
            match out.last_mut() {
                Some(p) if p.step == c.step => p.counts = counts,
                _ => out.push(CrackCountPoint {
                    time_s: c.time_s,
                    step: c.step,
                    counts,
                }),
            }
        }
        out
    }
}

/// A reader's position in a [`CrackLog`]: [`CrackCursor::next`] returns the cracks formed since
/// the last call (for stages that react to each crack once, e.g. opening a fluid channel).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CrackCursor {
    seen: usize,
}

impl CrackCursor {
    /// The cracks not returned before, and moves past them.
    pub fn next<'a>(&mut self, log: &'a CrackLog) -> &'a [Crack] {
        let new = log.since(self.seen);
        self.seen = log.len();
        new
    }

    /// How many cracks this reader has seen.
    pub fn seen(&self) -> usize {
        self.seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crack(step: u64, kind: CrackKind) -> Crack {
        Crack {
            step,
            kind,
            ..Crack::tensile(DVec2::ZERO, 1e-3, step as f64 * 1e-6, [0, 1])
        }
    }

    #[test]
    fn cursor_sees_each_crack_once_and_series_counts_by_step() {
        let mut log = CrackLog::default();
        let mut cur = CrackCursor::default();
        assert!(cur.next(&log).is_empty());
        log.push(crack(3, CrackKind::Tensile));
        log.push(crack(3, CrackKind::Shear));
        assert_eq!(cur.next(&log).len(), 2);
        assert!(cur.next(&log).is_empty());
        log.push(crack(7, CrackKind::Tensile));
        assert_eq!(cur.next(&log)[0].step, 7);
        let s = log.count_series();
        assert_eq!(s.len(), 2);
        assert_eq!(
            s[0].counts,
            CrackCounts {
                tensile: 1,
                shear: 1
            }
        );
        assert_eq!(s[1].counts.tensile, 2);
        assert_eq!(log.counts().total(), 3);
    }

    #[test]
    fn segment_is_centred_on_the_contact_point() {
        let mut c = crack(1, CrackKind::Tensile);
        c.location_m = DVec2::new(1.0, 2.0);
        c.orientation_rad = std::f64::consts::FRAC_PI_2;
        let (a, b) = c.segment();
        assert!((a - DVec2::new(1.0, 2.0 - 0.5e-3)).length() < 1e-15);
        assert!((b - DVec2::new(1.0, 2.0 + 0.5e-3)).length() < 1e-15);
    }
}
