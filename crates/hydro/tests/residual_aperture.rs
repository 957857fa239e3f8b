//! A broken bond opens a channel even in impermeable rock (`w0 = 0`): the residual aperture
//! `broken_aperture_m` of `FluidParams` (the study's channels are "closed until the parallel
//! bond breaks"). Two triangular domains of a touching hexagonal packing share one edge; with
//! `w0 = 0` no intact channel conducts, so fluid pressurised in one domain reaches the other
//! only through that edge once its pair is broken.

mod common;

use common::{brute_force_contacts, touching_hex_block};
use hfdem_core::{Crack, Stage, State};
use hfdem_hydro::{FaceRole, FluidParams, FluidUpdate, HydroParams, PoreNetwork};

/// A hexagonal block whose neighbours overlap slightly (every neighbour pair is a touching
/// channel; the contact list is filled by brute force with zero forces).
fn block() -> State {
    let r = 1e-3;
    let mut s = touching_hex_block(6, 5, r);
    brute_force_contacts(&mut s, 0.0);
    s
}

/// Pressurises one domain next to an interior edge whose pair is broken (a crack in the
/// state's log), steps the network, and returns the fluid store gained by the domain on the
/// other side of the edge, m^3.
fn gained_across_broken_edge(broken_aperture_m: f64) -> f64 {
    let mut state = block();
    let mut params = HydroParams::new(FluidParams {
        initial_aperture_m: 0.0,
        broken_aperture_m,
        ..FluidParams::default()
    });
    params.update = FluidUpdate::Implicit;
    params.pressure_forces = false;
    let mut net = PoreNetwork::new(params);
    net.setup(&mut state).unwrap();
    net.initialise(&state);
    // an interior edge between two domains
    let t = net.topology();
    let (mut da, mut db, mut pair) = (0, 0, (0, 0));
    let mut found = false;
    for e in 0..t.edge_count() as u32 {
        if let (FaceRole::Domain(a), FaceRole::Domain(b)) = (t.role_of(2 * e), t.role_of(2 * e + 1))
        {
            let (i, j) = hfdem_hydro::network::key_pair(t.edge_key[e as usize]);
            (da, db, pair) = (a as usize, b as usize, (i, j));
            found = true;
            break;
        }
    }
    assert!(found, "the block has an interior edge");
    let mid = 0.5
        * (state.particles.position[pair.0 as usize] + state.particles.position[pair.1 as usize]);
    state
        .cracks
        .push(Crack::tensile(mid, 2e-3, 0.0, [pair.0, pair.1]));
    let v = net.volumes()[da];
    net.set_stored(da, v * (1.0 + 5e6 / 2.2e9));
    let before = net.stored()[db];
    let domains = net.topology().domain_count();
    state.clock.dt_s = 1e-6;
    net.run(&mut state).unwrap();
    // the same edge, the same two domains: no topology change (the pair still touches)
    assert_eq!(net.topology().domain_count(), domains);
    net.stored()[db] - before
}

#[test]
fn a_broken_bond_conducts_in_impermeable_rock() {
    let gained = gained_across_broken_edge(1e-5);
    assert!(
        gained > 0.0,
        "fluid crossed the broken pair's channel: gained {gained:e} m^3"
    );
}

#[test]
fn without_a_residual_aperture_the_broken_bond_stays_sealed() {
    let gained = gained_across_broken_edge(0.0);
    assert_eq!(gained, 0.0, "w0 = 0 and w_r = 0: no channel conducts");
}
