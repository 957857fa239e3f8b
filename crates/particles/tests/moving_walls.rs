//! Walls that move with a prescribed velocity push particles and book their work.

use hfdem_core::{
    DVec2, Material, ParticleShape, ParticleSpec, Pipeline, Stage, State, TimeStepControl, Wall,
};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};

#[test]
fn a_moving_piston_pushes_a_particle_and_the_wall_work_equals_its_kinetic_energy() {
    let mut state = State::new(vec![Material {
        normal_stiffness_n_m: 2e6,
        shear_stiffness_n_m: 2e6,
        friction: 0.0,
        ..Material::default()
    }]);
    let r = 1e-3;
    let spec = ParticleSpec {
        position: DVec2::new(5e-3, 0.0),
        velocity: DVec2::ZERO,
        spin: 0.0,
        radius_m: r,
        material: 0,
        shape: ParticleShape::Disk,
        fixed: false,
    };
    state.particles.push(spec, 2650.0);
    let mut piston = Wall::segment(DVec2::new(0.0, -1e-2), DVec2::new(0.0, 1e-2), 0);
    piston.velocity_m_s = DVec2::new(0.5, 0.0);
    state.walls.push(piston);
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(LinearContact::new(LinearContactParams {
            skin_m: 2e-4,
            ..Default::default()
        })),
        Box::new(Leapfrog::default()),
    ];
    let mut p = Pipeline::build(
        stages,
        TimeStepControl::Auto {
            safety_factor: 0.05,
            every_steps: 100,
        },
        &mut state,
    )
    .unwrap();
    let mut touched = false;
    for _ in 0..2_000_000 {
        p.step(&mut state).unwrap();
        let gap = state.particles.position[0].x - r - state.walls.list[0].displacement_m.x;
        if gap < 0.0 {
            touched = true;
        } else if touched && gap > 1e-4 {
            break;
        }
    }
    assert!(touched, "the piston never reached the particle");
    let v = state.particles.velocity[0];
    // An elastic collision with an infinitely massive wall moving at u sends the particle off at 2u.
    assert!(
        (v.x - 1.0).abs() < 2e-3,
        "particle speed {} after the piston hit, expected 1.0",
        v.x
    );
    assert!(v.y.abs() < 1e-12);
    let ke = state.kinetic_energy_j();
    let w = state.ledger.value(hfdem_particles::WALL_WORK);
    assert!(
        (w - ke).abs() < 5e-3 * ke,
        "wall work {w} vs kinetic energy {ke}"
    );
    assert!(state.walls.list[0].displacement_m.x > 5e-3 - r);
}
