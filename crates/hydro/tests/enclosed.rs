//! A particle inside a pore without touching its walls (a floater) is solid, not pore space:
//! the domain around it loses its disk area. Without that, the floater's first touch with a
//! wall particle makes it a corner of the domain, its disk drops out of the volume in one step,
//! and a sealed pore's pressure jumps by the fluid's bulk modulus times that fraction (GPa:
//! measured in the `hydrofrac` block before the fix, where it cracked the rock 90 mm from the
//! borehole).
//!
//! The pore: the hexagon of the six neighbours of a particle of a touching hexagonal packing,
//! with that particle shrunk to 0.9 R so that it floats.

mod common;

use common::{brute_force_contacts, touching_hex_block};
use hfdem_core::{DVec2, Stage, State};
use hfdem_hydro::{FluidParams, FluidUpdate, HydroParams, PoreNetwork};

const R: f64 = 1e-3;
const KF: f64 = 2.2e9;

/// The block, the index of the floater (the particle nearest the block's centre) and one of
/// its six neighbours.
fn block_with_floater() -> (State, usize, usize) {
    let mut s = touching_hex_block(7, 7, R);
    let p = &s.particles;
    let centre = p.position.iter().copied().sum::<DVec2>() / p.len() as f64;
    let f = (0..p.len())
        .min_by(|&a, &b| {
            (p.position[a] - centre)
                .length()
                .total_cmp(&(p.position[b] - centre).length())
        })
        .unwrap();
    let neighbour = (0..p.len())
        .find(|&j| j != f && (p.position[j] - p.position[f]).length() < 2.1 * R)
        .unwrap();
    s.particles.set_radius(f, 0.9 * R, 2630.0);
    brute_force_contacts(&mut s, 0.0);
    (s, f, neighbour)
}

fn network(state: &mut State) -> PoreNetwork {
    let mut params = HydroParams::new(FluidParams {
        initial_aperture_m: 0.0,
        bulk_modulus_pa: KF,
        ..FluidParams::default()
    });
    params.update = FluidUpdate::Implicit;
    params.pressure_forces = false;
    let mut net = PoreNetwork::new(params);
    net.setup(state).unwrap();
    net.initialise(state);
    net
}

/// The domain whose polygon holds `x`, the smallest if several do.
fn domain_at(net: &PoreNetwork, state: &State, x: DVec2) -> usize {
    let t = net.topology();
    (0..t.domain_count() as u32)
        .filter_map(|d| {
            let (inside, area) = t.domain_polygon_contains(&state.particles.position, d, x);
            inside.then_some((d, area.abs()))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
        .0 as usize
}

#[test]
fn a_floater_is_taken_out_of_its_pore() {
    let (mut state, f, _) = block_with_floater();
    let mut net = network(&mut state);
    let d = domain_at(&net, &state, state.particles.position[f]);
    let t = net.topology();
    let hs = t.domain_half_edges(d as u32);
    assert_eq!(hs.len(), 6, "the pore is the hexagon of the six neighbours");
    // hexagon of side 2 R (1.001: the neighbours overlap slightly) minus six 120-degree sectors
    // (two disks) minus the floater
    let p = &state.particles;
    let mut area2 = 0.0;
    for &h in hs {
        let a = p.position[t.origin(h) as usize];
        let b = p.position[t.target(h) as usize];
        area2 += a.perp_dot(b);
    }
    let rr = R * 1.001;
    let expected = 0.5 * area2
        - 2.0 * std::f64::consts::PI * rr * rr
        - std::f64::consts::PI * (0.9 * R) * (0.9 * R);
    let v = net.volumes()[d];
    assert!(
        (v - expected).abs() < 1e-9 * expected,
        "pore volume {v:e} m^3, expected {expected:e} (hexagon - sectors - floater)"
    );
    state.clock.dt_s = 1e-12;
    net.run(&mut state).unwrap();
    assert_eq!(net.readout().enclosed_particles, 1, "one floater found");
}

#[test]
fn a_floater_touching_the_wall_keeps_the_pore_pressure() {
    let (mut state, f, n) = block_with_floater();
    let mut net = network(&mut state);
    let d = domain_at(&net, &state, state.particles.position[f]);
    let v0 = net.volumes()[d];
    // fill the pore at zero pressure, then move the floater until it just touches neighbour n
    net.set_stored(d, v0);
    let (xf, xn) = (state.particles.position[f], state.particles.position[n]);
    let gap = (xn - xf).length() - 0.9 * R - 1.001 * R;
    state.particles.position[f] = xf + (xn - xf).normalize() * (gap + 1e-4 * R);
    brute_force_contacts(&mut state, 0.0);
    state.clock.dt_s = 1e-9;
    net.run(&mut state).unwrap();
    assert!(
        net.readout().rebuilds >= 1,
        "the touch changed the edge set"
    );
    let d1 = domain_at(&net, &state, 0.5 * (xf + state.particles.position[f]));
    let (v1, p1) = (net.volumes()[d1], net.pressures()[d1]);
    // the floater is now a corner: its disk is still out of the volume, to the sliver of the
    // new contact; the pressure stays far below K_f (it was about 0.6 K_f before the fix)
    assert!(
        (v1 - v0).abs() < 1e-2 * v0,
        "pore volume {v0:e} -> {v1:e} m^3 when the floater touched the wall"
    );
    assert!(
        p1 < 1e-2 * KF,
        "pore pressure {p1:e} Pa after the touch (K_f {KF:e} Pa)"
    );
}
