//! Hashes of the exact bits of a run's final state, to check determinism (thread counts,
//! reruns, restarts).
//!
//! [`state_fingerprint`] covers the whole [`State`]: the particles (position, velocity, spin,
//! angle, force, torque, radius, mass, inverse mass and inertia, material), the walls (geometry
//! origin, velocity, displacement, reaction), the contacts (pairs, shear force, overlap, forces
//! and torques), the bonds (pairs, every stiffness, strength and force, intact flag), the crack
//! log, the clock (time, step, dt), the energy ledger (every account's value) and every resource
//! in `state.resources` ([`crate::Resource::hash_bits`]). [`fingerprint`] hashes the particles'
//! position, velocity and spin only: the benchmarks compare the kernels' particle bits with it.

use crate::{Particles, State};
use std::hash::Hasher;

/// FNV-1a (64 bit) over the bits of every particle's position, velocity and spin, as a hex
/// string (the benchmarks' kernel check; a case fingerprints its whole state with
/// [`state_fingerprint`]).
pub fn fingerprint(p: &Particles) -> String {
    fingerprint_all([p])
}

/// The fingerprint of several particle sets hashed one after the other.
pub fn fingerprint_all<'a>(sets: impl IntoIterator<Item = &'a Particles>) -> String {
    let mut h = fnv::FnvHasher::default();
    for p in sets {
        hash_into(&mut h, p);
    }
    format!("{:016x}", h.finish())
}

fn hash_into(h: &mut fnv::FnvHasher, p: &Particles) {
    for i in 0..p.len() {
        h.write_u64(p.position[i].x.to_bits());
        h.write_u64(p.position[i].y.to_bits());
        h.write_u64(p.velocity[i].x.to_bits());
        h.write_u64(p.velocity[i].y.to_bits());
        h.write_u64(p.spin[i].to_bits());
    }
}

/// FNV-1a (64 bit) over the bits of the whole state (see the module docs), as a hex string.
/// Two runs give the same fingerprint only if all of it is equal to the last bit.
pub fn state_fingerprint(state: &State) -> String {
    state_fingerprint_all([state])
}

/// The whole-state fingerprint of several states hashed one after the other (multi-run cases).
pub fn state_fingerprint_all<'a>(states: impl IntoIterator<Item = &'a State>) -> String {
    let mut h = fnv::FnvHasher::default();
    for s in states {
        hash_state(&mut h, s);
    }
    format!("{:016x}", h.finish())
}

/// Writes the bits of `values` to `h`, with their count first.
pub fn hash_f64s(h: &mut dyn Hasher, values: &[f64]) {
    h.write_u64(values.len() as u64);
    for v in values {
        h.write_u64(v.to_bits());
    }
}

fn vec2s(h: &mut dyn Hasher, values: &[glam::DVec2]) {
    h.write_u64(values.len() as u64);
    for v in values {
        h.write_u64(v.x.to_bits());
        h.write_u64(v.y.to_bits());
    }
}

fn u32s(h: &mut dyn Hasher, values: &[u32]) {
    h.write_u64(values.len() as u64);
    for &v in values {
        h.write_u32(v);
    }
}

fn pairs(h: &mut dyn Hasher, values: &[[f64; 2]]) {
    h.write_u64(values.len() as u64);
    for v in values {
        h.write_u64(v[0].to_bits());
        h.write_u64(v[1].to_bits());
    }
}

fn hash_state(h: &mut fnv::FnvHasher, s: &State) {
    let p = &s.particles;
    vec2s(h, &p.position);
    vec2s(h, &p.velocity);
    hash_f64s(h, &p.spin);
    hash_f64s(h, &p.angle);
    vec2s(h, &p.force);
    hash_f64s(h, &p.torque);
    hash_f64s(h, &p.radius);
    hash_f64s(h, &p.mass);
    hash_f64s(h, &p.inv_mass);
    hash_f64s(h, &p.inertia);
    hash_f64s(h, &p.inv_inertia);
    h.write_u64(p.material.len() as u64);
    for &m in &p.material {
        h.write_u16(m);
    }
    h.write_u64(s.walls.list.len() as u64);
    for w in &s.walls.list {
        match &w.geometry {
            crate::WallGeometry::Segment { a, b } => vec2s(h, &[*a, *b]),
            crate::WallGeometry::Polyline { origin, .. } => vec2s(h, &[*origin]),
        }
        vec2s(h, &[w.velocity_m_s, w.displacement_m, w.reaction_n]);
        h.write_u16(w.material);
    }
    let c = &s.contacts;
    u32s(h, &c.i);
    u32s(h, &c.j);
    vec2s(h, &c.shear_force_n);
    vec2s(h, &c.force_on_j_n);
    pairs(h, &c.torque_n_m);
    hash_f64s(h, &c.overlap_m);
    let b = &s.bonds;
    u32s(h, &b.i);
    u32s(h, &b.j);
    for col in [
        &b.radius_m,
        &b.normal_stiffness_pa_m,
        &b.shear_stiffness_pa_m,
        &b.tensile_strength_pa,
        &b.shear_strength_pa,
        &b.moment_contribution,
        &b.normal_force_n,
        &b.shear_force_n,
        &b.moment_n_m,
    ] {
        hash_f64s(h, col);
    }
    h.write_u64(b.intact.len() as u64);
    for &k in &b.intact {
        h.write_u8(k as u8);
    }
    vec2s(h, &b.force_on_j_n);
    pairs(h, &b.torque_n_m);
    let cracks = s.cracks.all();
    h.write_u64(cracks.len() as u64);
    for k in cracks {
        h.write_u64(k.step);
        hash_f64s(
            h,
            &[
                k.time_s,
                k.location_m.x,
                k.location_m.y,
                k.orientation_rad,
                k.length_m,
                k.sigma_max_pa,
                k.tau_max_pa,
            ],
        );
        h.write_u8(k.kind as u8);
        u32s(h, &[k.particles[0], k.particles[1], k.bond]);
    }
    h.write_u64(s.clock.step);
    hash_f64s(h, &[s.clock.time_s, s.clock.dt_s, s.clock.previous_dt_s]);
    for e in s.ledger.entries() {
        h.write(e.account.name.as_bytes());
        h.write_u64(e.value_j.to_bits());
    }
    s.resources.hash_bits(h);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Material, ParticleShape, ParticleSpec};
    use glam::DVec2;

    fn state() -> State {
        let mut s = State::new(vec![Material::default()]);
        for k in 0..3 {
            s.particles.push(
                ParticleSpec {
                    position: DVec2::new(k as f64, 0.0),
                    velocity: DVec2::ZERO,
                    spin: 0.0,
                    radius_m: 0.4,
                    material: 0,
                    shape: ParticleShape::Disk,
                    fixed: false,
                },
                1000.0,
            );
        }
        s
    }

    #[test]
    fn every_part_of_the_state_changes_the_fingerprint() {
        let base = state_fingerprint(&state());
        assert_eq!(base, state_fingerprint(&state()), "deterministic");
        type Change = Box<dyn Fn(&mut State)>;
        let mut changes: Vec<(&str, Change)> = vec![
            ("force", Box::new(|s| s.particles.force[1].x = 1e-300)),
            ("angle", Box::new(|s| s.particles.angle[0] = 1.0)),
            ("clock", Box::new(|s| s.clock.step += 1)),
            (
                "wall",
                Box::new(|s| {
                    s.walls.push(crate::Wall::segment(DVec2::ZERO, DVec2::X, 0));
                }),
            ),
            (
                "ledger",
                Box::new(|s| s.ledger.add(crate::EnergyAccount::heat("t"), 1.0)),
            ),
        ];
        for (what, change) in changes.drain(..) {
            let mut s = state();
            change(&mut s);
            assert_ne!(state_fingerprint(&s), base, "{what} not hashed");
        }
        // the particle-only fingerprint sees none of these
        let mut s = state();
        s.particles.force[1].x = 1.0;
        assert_eq!(fingerprint(&s.particles), fingerprint(&state().particles));
    }
}
