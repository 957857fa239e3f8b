//! Set-ups shared by the pore-network tests.
#![allow(dead_code)] // each test file uses its part

use hfdem_core::{DVec2, Material, State};

/// The thesis's granite disks (Table 2 stiffnesses per side).
pub fn granite() -> Material {
    Material {
        density_kg_m3: 2630.0,
        normal_stiffness_n_m: 1.4e10,
        shear_stiffness_n_m: 5.6e9,
        friction: 0.5,
    }
}

/// A `columns` x `rows` hexagonal block of touching granite disks of radius `r` from the
/// origin.
pub fn hex_block(columns: usize, rows: usize, r: f64) -> State {
    let mut s = State::new(vec![granite()]);
    hfdem_bonds::specimen::HexBlock {
        columns,
        rows,
        radius_m: r,
        origin: DVec2::ZERO,
        material: 0,
    }
    .push(&mut s, 2630.0);
    s
}

/// [`hex_block`] with the radii grown by 0.1 %, so every neighbour pair overlaps slightly
/// (touching pairs).
pub fn touching_hex_block(columns: usize, rows: usize, r: f64) -> State {
    let mut s = hex_block(columns, rows, r);
    for i in 0..s.particles.len() {
        s.particles.set_radius(i, r * 1.001, 2630.0);
    }
    s
}

/// Replaces the contact list by the pairs whose overlap exceeds `min_overlap_radii` times the
/// first particle's radius (0: touching pairs; negative: near-touching ones too), found by
/// brute force in (i, j) order, with zero forces.
pub fn brute_force_contacts(state: &mut State, min_overlap_radii: f64) {
    let p = &state.particles;
    let c = &mut state.contacts;
    *c = Default::default();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let overlap = p.radius[i] + p.radius[j] - (p.position[j] - p.position[i]).length();
            if overlap > min_overlap_radii * p.radius[i] {
                c.i.push(i as u32);
                c.j.push(j as u32);
                c.shear_force_n.push(DVec2::ZERO);
                c.force_on_j_n.push(DVec2::ZERO);
                c.torque_n_m.push([0.0; 2]);
                c.overlap_m.push(overlap);
            }
        }
    }
}
