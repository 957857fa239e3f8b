//! As the viscosity tends to zero the scene reduces to the dry contact: bit for bit at `mu = 0`
//! (the film stage is listed but neither acts nor bounds the step), and with an error that
//! shrinks in proportion to `mu` below that.

use hfdem_core::{
    fingerprint, DVec2, Material, ParticleShape, ParticleSpec, Pipeline, Stage, State,
    TimeStepControl, Wall,
};
use hfdem_lubrication::{Lubrication, LubricationParams};
use hfdem_particles::{Gravity, Leapfrog, LinearContact, LinearContactParams};

const A: f64 = 4e-4;

fn drop_scene() -> State {
    let mut state = State::new(vec![Material::default()]);
    state.gravity_m_s2 = DVec2::new(0.0, -9.81);
    state.walls.push(Wall::segment(
        DVec2::new(-1e-2, 0.0),
        DVec2::new(1e-2, 0.0),
        0,
    ));
    state.particles.push(
        ParticleSpec {
            position: DVec2::new(0.0, A + 1e-4),
            velocity: DVec2::new(0.05, -0.2),
            spin: 0.0,
            radius_m: A,
            material: 0,
            shape: ParticleShape::Sphere,
            fixed: false,
        },
        2650.0,
    );
    state
}

fn pipeline(state: &mut State, mu: Option<f64>, control: TimeStepControl) -> Pipeline {
    let contact = LinearContactParams {
        normal_damping_ratio: 0.1,
        shear_damping_ratio: 0.1,
        skin_m: 0.2 * A,
    };
    let mut stages: Vec<Box<dyn Stage>> =
        vec![Box::new(Gravity), Box::new(LinearContact::new(contact))];
    if let Some(mu) = mu {
        stages.push(Box::new(Lubrication::new(LubricationParams {
            viscosity_pa_s: mu,
            ..Default::default()
        })));
    }
    stages.push(Box::new(Leapfrog::default()));
    Pipeline::build(stages, control, state).unwrap()
}

/// Runs through the impact and the rebound (1.5 ms); returns the final state.
fn run(mu: Option<f64>, control: TimeStepControl) -> State {
    let mut state = drop_scene();
    let mut pipe = pipeline(&mut state, mu, control);
    while state.clock.time_s < 1.5e-3 {
        pipe.step(&mut state).unwrap();
    }
    state
}

#[test]
fn zero_viscosity_is_the_dry_scene_bit_for_bit() {
    let auto = TimeStepControl::Auto {
        safety_factor: 0.2,
        every_steps: 10,
    };
    let dry = run(None, auto);
    let wet = run(Some(0.0), auto);
    assert!(
        dry.particles.velocity[0].y > 0.0,
        "the particle has rebounded"
    );
    assert_eq!(dry.clock.step, wet.clock.step);
    assert_eq!(fingerprint(&dry.particles), fingerprint(&wet.particles));
    assert_eq!(wet.ledger.value(hfdem_lubrication::LUBRICATION), 0.0);
    // the same bits in every account; the wet scene's own account (lubrication) holds 0
    for e in wet.ledger.entries() {
        assert_eq!(
            dry.ledger.value(e.account).to_bits(),
            e.value_j.to_bits(),
            "{e:?}"
        );
    }
    assert_eq!(dry.ledger.entries().len() + 1, wet.ledger.entries().len());
}

#[test]
fn the_deviation_from_dry_shrinks_in_proportion_to_viscosity() {
    // one fixed step below every bound, so that the runs differ only through the film force
    let fixed = TimeStepControl::Fixed(2e-8);
    let dry = run(None, fixed);
    let v_dry = dry.particles.velocity[0];
    let dev = |mu: f64| {
        let wet = run(Some(mu), fixed);
        assert!(wet.ledger.value(hfdem_lubrication::LUBRICATION) > 0.0);
        (wet.particles.velocity[0] - v_dry).length() / v_dry.length()
    };
    let (d6, d8, d10) = (dev(1e-6), dev(1e-8), dev(1e-10));
    eprintln!(
        "relative rebound-velocity deviation: mu 1e-6: {d6:.3e}, 1e-8: {d8:.3e}, 1e-10: {d10:.3e}"
    );
    // film theory: the rebound loses about 2 L v / St, St = 2 a rho v / (9 mu), L = 1 + ln 100
    let l = 1.0 + 100f64.ln();
    let st = |mu: f64| 2.0 * A * 2650.0 * 0.2 / (9.0 * mu);
    assert!(
        d6 > 0.3 * 2.0 * l / st(1e-6) && d6 < 3.0 * 2.0 * l / st(1e-6),
        "{d6:e}"
    );
    for (a, b) in [(d6, d8), (d8, d10)] {
        let ratio = b / a;
        assert!(
            (0.008..0.012).contains(&ratio),
            "deviation ratio {ratio:.4} for a 100x smaller viscosity"
        );
    }
}
