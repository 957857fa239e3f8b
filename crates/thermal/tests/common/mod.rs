//! Set-up shared by the thermal integration tests (`mod common;`): disks, bonds and the bonded
//! hexagonal lattice.
// Each test binary uses only some of these.
#![allow(dead_code)]

use hfdem_core::{BondSpec, DVec2, Material, ParticleShape, ParticleSpec, State};

/// Density of every test disk, kg/m^3 (granite).
pub const DENSITY_KG_M3: f64 = 2650.0;

/// Normal and shear stiffness of every test bond, Pa/m.
pub const BOND_STIFFNESS_PA_M: f64 = 1e12;

/// Adds a disk of radius `radius_m` at rest at `position` (material 0, [`DENSITY_KG_M3`]).
pub fn push_disk(state: &mut State, position: DVec2, radius_m: f64, fixed: bool) {
    state.particles.push(
        ParticleSpec {
            position,
            velocity: DVec2::ZERO,
            spin: 0.0,
            radius_m,
            material: 0,
            shape: ParticleShape::Disk,
            fixed,
        },
        DENSITY_KG_M3,
    );
}

/// A parallel bond between `i` and `j` of radius `radius_m`, stiffness
/// [`BOND_STIFFNESS_PA_M`] in both directions, tensile and shear strength `strength_pa`.
pub fn bond(i: u32, j: u32, radius_m: f64, strength_pa: f64) -> BondSpec {
    BondSpec {
        i,
        j,
        radius_m,
        normal_stiffness_pa_m: BOND_STIFFNESS_PA_M,
        shear_stiffness_pa_m: BOND_STIFFNESS_PA_M,
        tensile_strength_pa: strength_pa,
        shear_strength_pa: strength_pa,
        moment_contribution: 1.0,
    }
}

/// A hexagonal (triangular) lattice of `nx` by `ny` disks of radius `r` (`ny = 1`: a chain):
/// rows along x at spacing `L = 2 r`, every other one shifted by `r`; `fixed(column, row)`
/// disks do not move; every touching pair bonded ([`bond`] of radius `r`, strength
/// `strength_pa`).
pub fn hex_lattice(
    nx: usize,
    ny: usize,
    r: f64,
    strength_pa: f64,
    fixed: impl Fn(usize, usize) -> bool,
) -> State {
    let mut state = State::new(vec![Material::default()]);
    let l = 2.0 * r;
    let h = 3f64.sqrt() / 2.0 * l;
    for row in 0..ny {
        for c in 0..nx {
            let x = (c as f64 + 0.5 * (row % 2) as f64) * l;
            push_disk(&mut state, DVec2::new(x, row as f64 * h), r, fixed(c, row));
        }
    }
    let n = state.particles.len();
    for i in 0..n {
        for j in i + 1..n {
            let d = state.particles.position[i].distance(state.particles.position[j]);
            if (d - l).abs() < 1e-9 * l {
                state.bonds.push(bond(i as u32, j as u32, r, strength_pa));
            }
        }
    }
    state
}

/// `n` disks at random places in a 20 mm square (radii 0.5 to 1.5 mm), bonds between random
/// pairs, random temperatures in `[lo_k, hi_k)` and specific heats in 500 to 1500 J/(kg K): the
/// random networks of the property tests. Returns the state and the temperatures and specific
/// heats (for a `ThermalState`: this file is also compiled into the crate's unit tests, where
/// the crate is not `hfdem_thermal`).
pub fn random_network(n: usize, seed: u64, lo_k: f64, hi_k: f64) -> (State, Vec<f64>, Vec<f64>) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut state = State::new(vec![Material::default()]);
    for _ in 0..n {
        let position = DVec2::new(rng.random_range(0.0..0.02), rng.random_range(0.0..0.02));
        let radius_m = rng.random_range(0.5e-3..1.5e-3);
        push_disk(&mut state, position, radius_m, false);
    }
    let mut pairs = std::collections::BTreeSet::new();
    for _ in 0..3 * n {
        let (a, b) = (rng.random_range(0..n as u32), rng.random_range(0..n as u32));
        if a != b {
            pairs.insert((a.min(b), a.max(b)));
        }
    }
    for (i, j) in pairs {
        state.bonds.push(bond(i, j, 1e-3, 1e7));
    }
    let kelvin = (0..n).map(|_| rng.random_range(lo_k..hi_k)).collect();
    let specific_heat_j_kg_k = (0..n).map(|_| rng.random_range(500.0..1500.0)).collect();
    (state, kelvin, specific_heat_j_kg_k)
}
