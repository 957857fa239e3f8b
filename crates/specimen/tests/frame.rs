//! The load frame: a servo holds its stress; platens measure the closed-form modulus of a
//! bonded hexagonal lattice.

use hfdem_bonds::{
    install_bonds, specimen::HexBlock, InstallOptions, ParallelBondParams, ParallelBonds,
};
use hfdem_core::{DVec2, Material, Pipeline, Stage, State, TimeStepControl};
use hfdem_particles::{Leapfrog, LinearContact, LinearContactParams};
use hfdem_specimen::{read_frame, AxisControl, FrameWalls, LoadFrame};

const R: f64 = 1e-3;

/// A bonded hexagonal block of `cols x rows` disks; contacts almost without stiffness so that
/// every pair is the bond alone (tension and compression alike).
fn lattice(cols: usize, rows: usize) -> (State, HexBlock) {
    let weak = Material {
        density_kg_m3: 2630.0,
        normal_stiffness_n_m: 1.0,
        shear_stiffness_n_m: 0.4,
        friction: 0.0,
    };
    // material 1 (walls) and 2 (the outer rows and columns, which touch the walls) are stiff:
    // a wall contact mixes the two sides in series
    let stiff = Material {
        normal_stiffness_n_m: 1.4e10,
        shear_stiffness_n_m: 5.6e9,
        ..weak
    };
    let mut state = State::new(vec![weak, stiff, stiff]);
    state.gravity_m_s2 = DVec2::ZERO;
    let block = HexBlock {
        columns: cols,
        rows,
        radius_m: R,
        origin: DVec2::new(R, R),
        material: 0,
    };
    block.push(&mut state, 2630.0);
    for r in 0..rows {
        for c in 0..cols {
            if r == 0 || r == rows - 1 || c == 0 || c == cols - 1 {
                state.particles.material[r * cols + c] = 2;
            }
        }
    }
    let bonds = ParallelBondParams {
        tensile_strength_pa: f64::INFINITY,
        shear_strength_pa: f64::INFINITY,
        ..Default::default()
    };
    install_bonds(
        &mut state,
        &bonds,
        &InstallOptions {
            gap_tolerance_m: 1e-9 * R,
            seed: 1,
        },
    )
    .unwrap();
    (state, block)
}

fn pipeline(state: &mut State, frame: LoadFrame, damping: f64) -> Pipeline {
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(LinearContact::new(LinearContactParams {
            skin_m: 0.2 * R,
            ..Default::default()
        })),
        Box::new(ParallelBonds::new()),
        Box::new(Leapfrog {
            local_damping: damping,
            ..Leapfrog::default()
        }),
        Box::new(frame),
    ];
    Pipeline::build(
        stages,
        TimeStepControl::Auto {
            safety_factor: 0.5,
            every_steps: 100,
        },
        state,
    )
    .unwrap()
}

/// Uniaxial compression of the lattice between smooth platens: E and nu against the affine
/// closed form of a triangular lattice with normal and shear springs `kn`, `ks` per bond
/// (derived in the test's comment): `E = 2 sqrt(3) kn (kn + ks) / (3 kn + ks)` (per unit
/// thickness), `nu = (kn - ks) / (3 kn + ks)`.
#[test]
fn platens_measure_the_lattice_modulus() {
    // Affine strain e of a triangular lattice (spacing d, area per disk sqrt(3)/2 d^2), three
    // bond directions n per disk: energy density
    // W = d^2/(2A) sum_n [kn (n.e.n)^2 + ks (t.e.n)^2] = lambda/2 tr(e)^2 + mu e:e with
    // lambda = sqrt(3)/4 (kn - ks), mu = sqrt(3)/4 (kn + ks) (lattice sums of n n n n), and in
    // 2D E = 4 mu (lambda + mu) / (lambda + 2 mu), nu = lambda / (lambda + 2 mu).
    let (cols, rows) = (40, 46);
    let (mut state, block) = lattice(cols, rows);
    let p = ParallelBondParams::default();
    let kn = p.bond_modulus_pa; // kn_b A = E_b / (2R) * 2R * t
    let ks = kn / p.stiffness_ratio;
    let e_exact = 2.0 * 3f64.sqrt() * kn * (kn + ks) / (3.0 * kn + ks);
    let nu_exact = (kn - ks) / (3.0 * kn + ks);
    let lo = block.origin - DVec2::splat(R);
    let hi = block.origin + DVec2::new(block.width_m(), block.height_m()) + DVec2::splat(R);
    let walls = FrameWalls::add_platens(&mut state, lo.x - 0.01, hi.x + 0.01, lo.y, hi.y, 1);
    let size = hi - lo;
    let frame = LoadFrame::new(walls, size);
    // the lateral strain from the outer columns' centres
    let n = state.particles.len();
    let left: Vec<usize> = (0..rows).map(|r| r * cols).collect();
    let right: Vec<usize> = (0..rows).map(|r| r * cols + cols - 1).collect();
    let width = |s: &State| {
        let m = |v: &[usize]| {
            v.iter().map(|&i| s.particles.position[i].x).sum::<f64>() / v.len() as f64
        };
        m(&right) - m(&left)
    };
    assert_eq!(n, cols * rows);
    // the axial strain from the outer rows' centres too: the platen displacement also holds
    // the compliance of the platen contacts (about 7 % here)
    let bottom: Vec<usize> = (0..cols).collect();
    let top: Vec<usize> = (0..cols).map(|c| (rows - 1) * cols + c).collect();
    let height = |s: &State| {
        let m = |v: &[usize]| {
            v.iter().map(|&i| s.particles.position[i].y).sum::<f64>() / v.len() as f64
        };
        m(&top) - m(&bottom)
    };
    let mut pipe = pipeline(&mut state, frame, 0.7);
    let w0 = width(&state);
    let g0 = height(&state);
    let h0 = size.y;
    pipe.find_mut::<LoadFrame>().unwrap().set(
        1,
        AxisControl::Close {
            closing_speed_m_s: 0.05 * h0,
        },
    );
    let mut pts = vec![];
    for _ in 0..150 {
        pipe.run_steps(&mut state, 40).unwrap();
        let r = read_frame(&state, &walls, size);
        let _ = r.size_m;
        pts.push((
            (g0 - height(&state)) / g0,
            r.stress_pa.y,
            (width(&state) - w0) / w0,
        ));
    }
    // chord over the second half (the first is the platens seating into the rows)
    let (a, b) = (pts[pts.len() / 2], pts[pts.len() - 1]);
    let e = (b.1 - a.1) / (b.0 - a.0);
    let nu = (b.2 - a.2) / (b.0 - a.0);
    eprintln!(
        "E = {e:.5e} Pa (closed form {e_exact:.5e}), nu = {nu:.4} ({nu_exact:.4}), strain {:.3e}",
        b.0
    );
    assert!((e / e_exact - 1.0).abs() < 0.02, "E {e} vs {e_exact}");
    assert!((nu - nu_exact).abs() < 0.01, "nu {nu} vs {nu_exact}");
}

/// Side walls servo-controlled to 1 MPa on a bonded block hold it within 1 %.
#[test]
fn servo_walls_hold_the_target_stress() {
    let (mut state, block) = lattice(16, 18);
    let lo = block.origin - DVec2::splat(R);
    let hi = block.origin + DVec2::new(block.width_m(), block.height_m()) + DVec2::splat(R);
    let walls = FrameWalls::add_box(&mut state, lo, hi, 0.005, 1);
    let size = hi - lo;
    let frame = LoadFrame::new(walls, size);
    let mut pipe = pipeline(&mut state, frame, 0.7);
    let dt = state.clock.dt_s;
    for axis in 0..2 {
        pipe.find_mut::<LoadFrame>().unwrap().set(
            axis,
            AxisControl::Servo {
                stress_pa: 1e6,
                max_speed_m_s: 0.01 * R / dt,
            },
        );
    }
    pipe.run_steps(&mut state, 6000).unwrap();
    let mut mean = DVec2::ZERO;
    for _ in 0..200 {
        pipe.run_steps(&mut state, 1).unwrap();
        mean += read_frame(&state, &walls, size).stress_pa / 200.0;
    }
    eprintln!("servo stress {mean:?}");
    assert!(
        (mean.x / 1e6 - 1.0).abs() < 0.01 && (mean.y / 1e6 - 1.0).abs() < 0.01,
        "{mean:?}"
    );
}
