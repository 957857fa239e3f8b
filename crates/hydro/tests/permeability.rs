//! The network permeability of a regular hexagonal packing against its closed form.
//!
//! Equal disks of radius `R` touching in a hexagonal lattice (spacing `a = 2R`) leave
//! triangular domains; their centroids form a honeycomb of bond length `d = a / sqrt(3)`, and
//! every channel has the same conductance `c = w0^3 t / (12 mu 2R)`. A linear pressure field
//! `P = -G x` solves the network exactly (at each triangle the three bond vectors sum to zero).
//! One honeycomb cell (area `sqrt(3)/2 a^2`, two domains) holds three channels, one per
//! orientation, and `sum_orientations r r = (3/2) d^2 I`; the mean flux per unit height is
//! therefore `J = c (3/2) d^2 G / (sqrt(3)/2 a^2) = c G / sqrt(3)`. Darcy's law
//! `J = k t G / mu` gives
//!
//! `k = mu c / (sqrt(3) t) = w0^3 / (24 sqrt(3) R)`.
//!
//! Sealing the top and bottom rows does not disturb the linear field (the channels across the
//! horizontal outer edges are vertical: no flux under an x gradient), so the flux through a
//! height of `rows - 1` strips is `J (rows - 1) sqrt(3) R`. The test drives the lattice with
//! drained left and right edges, runs backward Euler to steady state, and compares the flux
//! and the interior pressure gradient with the closed form.

use hfdem_bonds::{install_bonds, specimen::HexBlock, InstallOptions, ParallelBondParams};
use hfdem_core::{DVec2, Material, Stage, State};
use hfdem_hydro::{Boundaries, Boundary, FluidParams, FluidUpdate, HydroParams, PoreNetwork};

fn lattice(columns: usize, rows: usize, r: f64) -> State {
    let mut s = State::new(vec![Material {
        density_kg_m3: 2630.0,
        normal_stiffness_n_m: 1e10,
        shear_stiffness_n_m: 4e9,
        friction: 0.5,
    }]);
    let block = HexBlock {
        columns,
        rows,
        radius_m: r,
        origin: DVec2::ZERO,
        material: 0,
    };
    block.push(&mut s, 2630.0);
    install_bonds(
        &mut s,
        &ParallelBondParams::default(),
        &InstallOptions {
            gap_tolerance_m: 1e-9 * r,
            seed: 1,
        },
    )
    .unwrap();
    s
}

#[test]
fn hexagonal_packing_permeability_matches_the_closed_form() {
    let (columns, rows, r) = (40usize, 9usize, 1e-3);
    let mut state = lattice(columns, rows, r);
    let w0 = 1e-5;
    let mu = 1e-3;
    let p_in = 1e5;
    let mut params = HydroParams::new(FluidParams {
        viscosity_pa_s: mu,
        bulk_modulus_pa: 2e9,
        initial_aperture_m: w0,
        ..FluidParams::default()
    });
    params.update = FluidUpdate::Implicit;
    params.pressure_forces = false;
    params.boundaries = Boundaries {
        left: Boundary::Drained { pressure_pa: p_in },
        right: Boundary::Drained { pressure_pa: 0.0 },
        ..Boundaries::sealed()
    };
    let mut net = PoreNetwork::new(params);
    net.setup(&mut state).unwrap();
    net.initialise(&state);
    // every inner triangle is a domain: 2 (columns - 1) per strip, minus nothing
    assert_eq!(
        net.topology().domain_count(),
        2 * (columns - 1) * (rows - 1)
    );
    let dt = 1e4;
    state.clock.dt_s = dt;
    let mut q = 0.0;
    let mut last_out = 0.0;
    for _ in 0..8 {
        net.run(&mut state).unwrap();
        let r = net.readout().clone();
        q = (r.outflow_m3 - r.inflow_m3 - last_out) / dt;
        last_out = r.outflow_m3 - r.inflow_m3;
        state.clock.time_s += dt;
        state.clock.step += 1;
    }
    // steady: the net outflow (out on the right minus in on the left) is zero, so measure the
    // flux through the right edge alone from the gradient and check the storage stopped
    let readout = net.readout().clone();
    assert!(
        readout.mass_balance_error().abs() < 1e-9,
        "{}",
        readout.mass_balance_error()
    );
    // steady: what flows in on the left leaves on the right
    assert!(
        q.abs() < 1e-9 * readout.outflow_m3 / dt,
        "not steady: net {q:e} m^3/s"
    );
    // interior gradient from the domain centroids
    let topo = net.topology();
    let p = &state.particles.position;
    let width = 2.0 * r * (columns as f64 - 0.5);
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut pts = Vec::new();
    for d in 0..topo.domain_count() as u32 {
        let c = topo.domain_centroid(p, d);
        if c.x > 0.3 * width && c.x < 0.7 * width {
            let pr = net.pressures()[d as usize];
            pts.push((c.x, pr));
            sx += c.x;
            sy += pr;
            sxx += c.x * c.x;
            sxy += c.x * pr;
            n += 1.0;
        }
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let icpt = (sy - slope * sx) / n;
    let worst = pts
        .iter()
        .map(|(x, pr)| (pr - (icpt + slope * x)).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-7 * p_in,
        "interior field not linear: {worst} Pa off"
    );
    // the flux through the mid-line, from the channels that cross it
    let k_closed = w0.powi(3) / (24.0 * 3f64.sqrt() * r);
    // flux per unit height from the network: J = c G / sqrt(3) must equal k G / mu
    let height = (rows as f64 - 1.0) * 3f64.sqrt() * r;
    let xs: Vec<f64> = (0..topo.domain_count() as u32)
        .map(|d| topo.domain_centroid(p, d).x)
        .collect();
    let x_mid = 0.5
        * (xs.iter().copied().fold(f64::INFINITY, f64::min)
            + xs.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        + 1e-9;
    let flux = net.flow_across_x(&state, x_mid);
    let k_net = mu * flux / (height * -slope);
    let rel = (k_net / k_closed - 1.0).abs();
    eprintln!("hex packing: k network {k_net:.6e} m^2, closed form {k_closed:.6e} m^2, rel. error {rel:.2e}");
    assert!(
        rel < 1e-6,
        "k network {k_net:e} vs closed form {k_closed:e} ({rel:e})"
    );
}

#[test]
fn lattice_domains_are_triangles_joined_across_their_edges() {
    let (columns, rows, r) = (6usize, 4usize, 1e-3);
    let state = lattice(columns, rows, r);
    let mut net = PoreNetwork::new(HydroParams::new(FluidParams::default()));
    net.initialise(&state);
    let topo = net.topology();
    let p = &state.particles.position;
    let centroid = |d: u32| topo.domain_centroid(p, d);
    for d in 0..topo.domain_count() as u32 {
        assert_eq!(topo.domain_half_edges(d).len(), 3);
    }
    for e in 0..topo.edge_count() as u32 {
        if let (hfdem_hydro::FaceRole::Domain(a), hfdem_hydro::FaceRole::Domain(b)) =
            (topo.role_of(2 * e), topo.role_of(2 * e + 1))
        {
            let dist = (centroid(a) - centroid(b)).length();
            assert!(
                (dist / (2.0 * r / 3f64.sqrt()) - 1.0).abs() < 1e-9,
                "edge {e}: {dist}"
            );
        }
    }
}
