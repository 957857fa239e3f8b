//! A sphere dropped on a straight wall with the standard dry pipeline (gravity, linear contact,
//! leapfrog); prints the height of the first bounce.
//!
//! With a normal dashpot of damping ratio `beta` the restitution coefficient of the linear
//! spring-dashpot is `e = exp(-pi beta / sqrt(1 - beta^2))`, so the bounce reaches about `e^2 h`.
//! Not exactly: the dashpot sees the half-step velocity of leapfrog, so the simulated `e`
//! converges to the exact one only at first order in `dt` (and gravity acts during the contact).
//! At the ordinary safety factor 0.2 used here the bounce is a few per cent off `e^2 h`; the
//! `restitution-dry` study case runs at 0.001 of the critical step to measure `e` to 1e-3.
//!
//! Run with `cargo run -p hfdem-particles --example drop`.

use hfdem_core::{DVec2, Material, ParticleShape, ParticleSpec, State, TimeStepControl, Wall};
use hfdem_particles::{dry_pipeline, Leapfrog, LinearContactParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let material = Material {
        density_kg_m3: 2650.0,
        normal_stiffness_n_m: 2e7, // 1e7 N/m for the contact (two springs in series)
        shear_stiffness_n_m: 2e7,
        friction: 0.5,
    };
    let radius = 1e-3;
    let drop_height = 10e-3; // from the bottom of the sphere to the wall, m
    let beta = 0.3;

    let mut state = State::new(vec![material]);
    state.gravity_m_s2 = DVec2::new(0.0, -9.81);
    state.walls.push(Wall::segment(
        DVec2::new(-0.05, 0.0),
        DVec2::new(0.05, 0.0),
        0,
    ));
    state.particles.push(
        ParticleSpec {
            position: DVec2::new(0.0, radius + drop_height),
            velocity: DVec2::ZERO,
            spin: 0.0,
            radius_m: radius,
            material: 0,
            shape: ParticleShape::Sphere,
            fixed: false,
        },
        material.density_kg_m3,
    );

    let contact = LinearContactParams {
        normal_damping_ratio: beta,
        shear_damping_ratio: 0.0,
        skin_m: 0.2 * radius,
    };
    let control = TimeStepControl::Auto {
        safety_factor: 0.2,
        every_steps: 100,
    };
    let mut pipeline = dry_pipeline(contact, Leapfrog::default(), control, &mut state)?;
    println!(
        "stages {:?}; dt = {:.4e} s, set by: {}",
        pipeline.stage_names(),
        state.clock.dt_s,
        state.clock.dt_bound
    );

    // Fall, touch, rebound, and stop at the top of the first bounce.
    let bottom = |s: &State| s.particles.position[0].y - radius;
    let mut touched = false;
    let mut apex = f64::NEG_INFINITY;
    while state.clock.time_s < 1.0 {
        pipeline.step(&mut state)?;
        let (y, vy) = (bottom(&state), state.particles.velocity[0].y);
        if y < 0.0 {
            touched = true;
        } else if touched {
            if vy <= 0.0 {
                break;
            }
            apex = apex.max(y);
        }
    }
    let bounce = apex.max(bottom(&state));
    let e = (-std::f64::consts::PI * beta / (1.0 - beta * beta).sqrt()).exp();
    println!(
        "after {} steps (t = {:.4} s): first bounce height {bounce:.4e} m, so e ~ sqrt(bounce / h) = {:.4}",
        state.clock.step,
        state.clock.time_s,
        (bounce / drop_height).sqrt()
    );
    println!(
        "linear spring-dashpot: e = exp(-pi beta / sqrt(1 - beta^2)) = {e:.4}, e^2 h = {:.4e} m",
        e * e * drop_height
    );
    println!(
        "energy booked by the dashpot: {:.4e} J",
        state.ledger.value(hfdem_particles::DAMPING)
    );
    Ok(())
}
