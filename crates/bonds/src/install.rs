//! Bond installation: every touching pair (and near-contact within a gap tolerance) of a state
//! gets a parallel bond, the last step of PFC material genesis.

use crate::params::{check, BondError, ParallelBondParams};
use hfdem_core::{BondSpec, State};
use hfdem_particles::neighbors::NeighborGrid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How bonds are installed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstallOptions {
    /// Pairs whose surface gap `|xj - xi| - Ri - Rj` is at most this are bonded, m (>= 0;
    /// overlapping and exactly touching pairs always are).
    pub gap_tolerance_m: f64,
    /// Seed of the strength draws.
    pub seed: u64,
}

impl Default for InstallOptions {
    fn default() -> Self {
        Self {
            gap_tolerance_m: 0.0,
            seed: 1,
        }
    }
}

/// What [`install_bonds`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstallReport {
    /// Bonds installed.
    pub bonds: usize,
    /// Bonds per particle (`2 bonds / N`, the bond coordination number).
    pub bonds_per_particle: f64,
    /// Particles with no bond (floaters, for genesis to remove before bonding).
    pub unbonded_particles: usize,
}

/// Bonds every pair whose surface gap is at most `opts.gap_tolerance_m` (PFC: "bond contacts
/// with the gap interval"), in `(i, j)` order, with the properties of `params`; the strengths
/// get their seeded spread. The bond list must be empty (bonds are installed once).
///
/// Strength spread: for each bond in `(i, j)` order two standard normal numbers are drawn
/// (Box-Muller on a `ChaCha8Rng` seeded with `opts.seed`), one for the tensile and one for the
/// shear strength, `s = mean + std z`; a draw that gives `s <= 0` is drawn again (a normal
/// distribution truncated to positive strengths). Both numbers are drawn even when a spread is
/// zero, so the tensile strengths do not depend on the shear spread and the other way round.
pub fn install_bonds(
    state: &mut State,
    params: &ParallelBondParams,
    opts: &InstallOptions,
) -> Result<InstallReport, BondError> {
    let tol = opts.gap_tolerance_m;
    check(
        "gap_tolerance_m",
        tol,
        tol >= 0.0 && tol.is_finite(),
        ">= 0 m, finite",
    )?;
    let p = &state.particles;
    // The grid lists pairs with |xi - xj| < Ri + Rj + skin; pad the skin so that the exact test
    // below (gap <= tolerance) decides every pair at the boundary.
    let pad = 1e-6 * p.max_radius() + tol * 1e-6;
    let mut candidates = Vec::new();
    NeighborGrid::default().build(&p.position, &p.radius, tol + pad, &mut candidates);
    let pairs: Vec<(u32, u32)> = candidates
        .into_iter()
        .filter(|&(i, j)| {
            let (i, j) = (i as usize, j as usize);
            p.position[i].distance(p.position[j]) - p.radius[i] - p.radius[j] <= tol
        })
        .collect();
    install_bonds_between(state, &pairs, params, opts.seed)
}

/// [`install_bonds`], then removes the particles left without a bond (floaters of genesis,
/// grains cut loose at a specimen's rim: loose debris, not rock) and bonds the rest again, so
/// that the bond list indexes the remaining particles. Returns the report of the final
/// installation and the number of particles removed.
pub fn install_bonds_removing_loose(
    state: &mut State,
    params: &ParallelBondParams,
    opts: &InstallOptions,
) -> Result<(InstallReport, usize), BondError> {
    let report = install_bonds(state, params, opts)?;
    if report.unbonded_particles == 0 {
        return Ok((report, 0));
    }
    let mut bonded = vec![false; state.particles.len()];
    for k in 0..state.bonds.len() {
        bonded[state.bonds.i[k] as usize] = true;
        bonded[state.bonds.j[k] as usize] = true;
    }
    state.retain_particles(&bonded);
    state.bonds = Default::default();
    Ok((
        install_bonds(state, params, opts)?,
        report.unbonded_particles,
    ))
}

/// Bonds exactly the given pairs (each `i != j`, any order, no duplicates), whatever their gap:
/// for tests and hand-built specimens. The list is stored sorted by `(i, j)`, `i < j`; strengths
/// are drawn as in [`install_bonds`], in that order.
pub fn install_bonds_between(
    state: &mut State,
    pairs: &[(u32, u32)],
    params: &ParallelBondParams,
    seed: u64,
) -> Result<InstallReport, BondError> {
    params.validate()?;
    if !state.bonds.is_empty() {
        return Err(BondError::AlreadyBonded(state.bonds.len()));
    }
    let n = state.particles.len();
    let mut sorted: Vec<(u32, u32)> = Vec::with_capacity(pairs.len());
    for &(a, b) in pairs {
        let why = if a == b {
            Some("a particle cannot be bonded to itself".to_string())
        } else if a as usize >= n || b as usize >= n {
            Some(format!("the state has {n} particles"))
        } else {
            None
        };
        if let Some(why) = why {
            return Err(BondError::Pair { i: a, j: b, why });
        }
        sorted.push((a.min(b), a.max(b)));
    }
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(BondError::Pair {
            i: w[0].0,
            j: w[0].1,
            why: "listed twice".into(),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let p = &state.particles;
    let mut bonded = vec![false; n];
    for &(i, j) in &sorted {
        let (ri, rj) = (p.radius[i as usize], p.radius[j as usize]);
        let tensile = draw(
            &mut rng,
            params.tensile_strength_pa,
            params.tensile_strength_std_pa,
        );
        let shear = draw(
            &mut rng,
            params.shear_strength_pa,
            params.shear_strength_std_pa,
        );
        state.bonds.push(BondSpec {
            i,
            j,
            radius_m: params.bond_radius_m(ri, rj),
            normal_stiffness_pa_m: params.normal_stiffness_pa_m(ri, rj),
            shear_stiffness_pa_m: params.shear_stiffness_pa_m(ri, rj),
            tensile_strength_pa: tensile,
            shear_strength_pa: shear,
            moment_contribution: params.moment_contribution,
        });
        bonded[i as usize] = true;
        bonded[j as usize] = true;
    }
    let m = sorted.len();
    Ok(InstallReport {
        bonds: m,
        bonds_per_particle: if n > 0 {
            2.0 * m as f64 / n as f64
        } else {
            0.0
        },
        unbonded_particles: bonded.iter().filter(|&&b| !b).count(),
    })
}

/// One strength: `mean + std z`, `z` standard normal, drawn again while not positive.
fn draw(rng: &mut ChaCha8Rng, mean: f64, std: f64) -> f64 {
    loop {
        let z = standard_normal(rng);
        let s = if std > 0.0 { mean + std * z } else { mean };
        if s > 0.0 {
            return s;
        }
    }
}

/// Box-Muller (the cosine branch): `sqrt(-2 ln u1) cos(2 pi u2)`, `u1` in (0, 1].
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use hfdem_core::{DVec2, Material, ParticleShape, ParticleSpec};

    fn row(n: usize, spacing: f64) -> State {
        let mut s = State::new(vec![Material::default()]);
        for k in 0..n {
            s.particles.push(
                ParticleSpec {
                    position: DVec2::new(k as f64 * spacing, 0.0),
                    velocity: DVec2::ZERO,
                    spin: 0.0,
                    radius_m: 1e-3,
                    material: 0,
                    shape: ParticleShape::Disk,
                    fixed: false,
                },
                2650.0,
            );
        }
        s
    }

    #[test]
    fn touching_pairs_are_bonded_and_gaps_within_the_tolerance() {
        let mut s = row(4, 2e-3);
        let r = install_bonds(&mut s, &Default::default(), &Default::default()).unwrap();
        assert_eq!(r.bonds, 3);
        assert_eq!(
            (s.bonds.i.clone(), s.bonds.j.clone()),
            (vec![0, 1, 2], vec![1, 2, 3])
        );
        assert_eq!(r.unbonded_particles, 0);
        let mut s = row(4, 2.1e-3);
        let none = install_bonds(&mut s, &Default::default(), &Default::default()).unwrap();
        assert_eq!(none.bonds, 0);
        // Gaps of 0.1 mm (up to rounding of the positions): bonded within 0.11 mm, not 0.09 mm.
        let mut s = row(4, 2.1e-3);
        let opts = InstallOptions {
            gap_tolerance_m: 0.09e-3,
            seed: 1,
        };
        assert_eq!(
            install_bonds(&mut s, &Default::default(), &opts)
                .unwrap()
                .bonds,
            0
        );
        let opts = InstallOptions {
            gap_tolerance_m: 0.11e-3,
            seed: 1,
        };
        assert_eq!(
            install_bonds(&mut s, &Default::default(), &opts)
                .unwrap()
                .bonds,
            3
        );
        // Bonds are installed once.
        let again = install_bonds(&mut s, &Default::default(), &opts).unwrap_err();
        assert_eq!(again, BondError::AlreadyBonded(3));
    }

    #[test]
    fn thesis_defaults_give_the_documented_section_and_stiffness() {
        let mut s = row(2, 2e-3);
        install_bonds(&mut s, &Default::default(), &Default::default()).unwrap();
        let b = &s.bonds;
        assert_eq!(b.radius_m[0], 1e-3);
        assert_eq!(b.area_m2(0), 2e-3);
        assert!((b.inertia_m4(0) - 2.0 / 3.0 * 1e-9).abs() < 1e-24);
        assert_eq!(b.normal_stiffness_pa_m[0], 7e9 / 2e-3);
        assert_eq!(b.shear_stiffness_pa_m[0], 7e9 / 2e-3 / 2.5);
        assert_eq!(b.tensile_strength_pa[0], 10e6);
        assert_eq!(b.shear_strength_pa[0], 30e6);
    }

    #[test]
    fn strength_spread_is_seeded_positive_and_has_the_requested_moments() {
        let params = ParallelBondParams {
            tensile_strength_std_pa: 2e6,
            shear_strength_std_pa: 6e6,
            ..Default::default()
        };
        let mut s = row(20001, 2e-3);
        install_bonds(&mut s, &params, &Default::default()).unwrap();
        let t = &s.bonds.tensile_strength_pa;
        let n = t.len() as f64;
        let mean = t.iter().sum::<f64>() / n;
        let sd = (t.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        // 2e4 draws: the standard error of the mean is 2e6 / sqrt(2e4) = 1.4e4 Pa.
        assert!((mean - 10e6).abs() < 5e4, "mean {mean}");
        assert!((sd - 2e6).abs() < 4e4, "sd {sd}");
        assert!(t.iter().all(|&x| x > 0.0));
        let mut again = row(20001, 2e-3);
        install_bonds(&mut again, &params, &Default::default()).unwrap();
        assert_eq!(&again.bonds.tensile_strength_pa, t);
        assert_eq!(again.bonds.shear_strength_pa, s.bonds.shear_strength_pa);
        let mut other = row(20001, 2e-3);
        let opts = InstallOptions {
            seed: 2,
            ..Default::default()
        };
        install_bonds(&mut other, &params, &opts).unwrap();
        assert_ne!(&other.bonds.tensile_strength_pa, t);
    }

    #[test]
    fn bad_pairs_are_rejected() {
        let mut s = row(3, 2e-3);
        let p = ParallelBondParams::default();
        assert!(install_bonds_between(&mut s, &[(1, 1)], &p, 1).is_err());
        assert!(install_bonds_between(&mut s, &[(0, 5)], &p, 1).is_err());
        assert!(install_bonds_between(&mut s, &[(0, 1), (1, 0)], &p, 1).is_err());
        install_bonds_between(&mut s, &[(2, 0), (1, 0)], &p, 1).unwrap();
        assert_eq!(s.bonds.i, vec![0, 0]);
        assert_eq!(s.bonds.j, vec![1, 2]);
    }
}
