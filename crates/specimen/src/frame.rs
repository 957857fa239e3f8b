//! The load frame: two pairs of straight walls around a specimen, each axis held still, closed at
//! a prescribed speed (loading platens) or servo-controlled to a target stress (confinement).
//!
//! Stresses are compressive-positive, per unit thickness `t = 1 m` (PFC2D):
//! `sigma_x = (F_left + F_right) / (2 H)`, `sigma_y = (F_bottom + F_top) / (2 W)`, with `F` the
//! inward force of the particles on each wall and `W`, `H` the current distances between the
//! walls (the reference length of an axis without walls).
//!
//! Servo (PFC2D "wall servo-mechanism", Itasca PFC2D manual; Potyondy & Cundall 2004, sec. 3.1):
//! each wall of a servo axis moves inward at `v = G (sigma_target - sigma)`, with the gain
//! `G = alpha L / (N_c k_n dt)` chosen so that the stress cannot change by more than
//! `alpha (sigma_target - sigma)` in one step: `L` the wall's loaded length, `N_c k_n` the summed
//! normal stiffness of its particle contacts, `alpha = 0.5`. The speed is capped at
//! `max_speed_m_s`.
//!
//! [`LoadFrame`] is a Monitor-phase stage: it reads the wall reactions of the step just taken and
//! sets the wall velocities that the next step's integrator applies. Reads wall reactions,
//! positions and particle positions; writes wall velocities.

use hfdem_core::{
    closest_on_segment, series, Access, DVec2, Field, Phase, Stage, StageError, State, Wall, WallId,
};

/// Two facing walls of one axis: `low` (left or bottom, facing +axis) and `high`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WallPair {
    /// The wall at the low coordinate (left for x, bottom for y).
    pub low: WallId,
    /// The wall at the high coordinate.
    pub high: WallId,
}

/// The frame's walls (either axis may have none: a UCS test has no side walls).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameWalls {
    /// Left and right walls.
    pub x: Option<WallPair>,
    /// Bottom and top walls.
    pub y: Option<WallPair>,
}

impl FrameWalls {
    /// Adds four straight walls around the box `[x0, x1] x [y0, y1]` (each wall extends past the
    /// corners by `overhang_m` so that no particle escapes between two walls) and returns them.
    pub fn add_box(
        state: &mut State,
        lo: DVec2,
        hi: DVec2,
        overhang_m: f64,
        material: u16,
    ) -> Self {
        let o = overhang_m;
        let mut push = |a: DVec2, b: DVec2| state.walls.push(Wall::segment(a, b, material));
        let left = push(DVec2::new(lo.x, lo.y - o), DVec2::new(lo.x, hi.y + o));
        let right = push(DVec2::new(hi.x, lo.y - o), DVec2::new(hi.x, hi.y + o));
        let bottom = push(DVec2::new(lo.x - o, lo.y), DVec2::new(hi.x + o, lo.y));
        let top = push(DVec2::new(lo.x - o, hi.y), DVec2::new(hi.x + o, hi.y));
        Self {
            x: Some(WallPair {
                low: left,
                high: right,
            }),
            y: Some(WallPair {
                low: bottom,
                high: top,
            }),
        }
    }

    /// Adds only a bottom and a top wall at `y0` and `y1`, spanning `[x0, x1]` (loading platens).
    pub fn add_platens(
        state: &mut State,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        material: u16,
    ) -> Self {
        let bottom = state.walls.push(Wall::segment(
            DVec2::new(x0, y0),
            DVec2::new(x1, y0),
            material,
        ));
        let top = state.walls.push(Wall::segment(
            DVec2::new(x0, y1),
            DVec2::new(x1, y1),
            material,
        ));
        Self {
            x: None,
            y: Some(WallPair {
                low: bottom,
                high: top,
            }),
        }
    }

    fn pair(&self, axis: usize) -> Option<WallPair> {
        if axis == 0 {
            self.x
        } else {
            self.y
        }
    }
}

/// Coordinate of a straight wall along `axis` (its first end point).
fn wall_coordinate(state: &State, id: WallId, axis: usize) -> f64 {
    state.walls.list[id as usize].feature(0).0[axis]
}

/// What one axis of the frame does.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AxisControl {
    /// The walls stand still.
    #[default]
    Hold,
    /// The walls approach each other at `closing_speed_m_s` in total, each at half of it
    /// (negative: they move apart). A platen test at strain rate `e` closes at `e L0`.
    Close {
        /// Rate of change of the distance between the walls (positive: closing), m/s.
        closing_speed_m_s: f64,
    },
    /// Each wall moves to hold the compressive stress `stress_pa` (see the module docs).
    Servo {
        /// Target stress, Pa (compression positive).
        stress_pa: f64,
        /// Largest wall speed, m/s (> 0).
        max_speed_m_s: f64,
    },
    /// Isotropic servo (both axes must have it): all four walls move at one common strain rate
    /// `e` (each wall at `e L / 2`, `L` the size of its axis), chosen as for [`Self::Servo`] so
    /// that one step removes `alpha` of the error of the *mean* stress `(sigma_x + sigma_y) / 2`.
    /// The shape of the box is kept; the stress ratio is whatever the packing carries. (Servoing
    /// each axis on its own makes a frictionless packing flow without end near its critical
    /// stress ratio: each axis's correction shears the packing, which upsets the other axis.)
    ServoMean {
        /// Target mean stress, Pa (compression positive).
        stress_pa: f64,
        /// Largest strain rate, 1/s (> 0).
        max_strain_rate_1_s: f64,
    },
}

/// A reading of the frame after a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameReading {
    /// Distance between the walls of each axis (the reference length without walls), m.
    pub size_m: DVec2,
    /// Compressive stress on each axis, Pa (0 without walls).
    pub stress_pa: DVec2,
    /// Mean inward force of the particles on the two walls of each axis, N (per unit thickness).
    pub force_n: DVec2,
}

/// Reads the frame's stresses from the wall reactions of the last step. `reference_m` is the
/// size used for an axis that has no walls (the specimen's initial width, say).
pub fn read_frame(state: &State, walls: &FrameWalls, reference_m: DVec2) -> FrameReading {
    let mut size = reference_m;
    let mut force = DVec2::ZERO;
    for axis in 0..2 {
        if let Some(pair) = walls.pair(axis) {
            size[axis] =
                wall_coordinate(state, pair.high, axis) - wall_coordinate(state, pair.low, axis);
            // particles push the low wall towards -axis and the high wall towards +axis
            let f_low = -state.walls.list[pair.low as usize].reaction_n[axis];
            let f_high = state.walls.list[pair.high as usize].reaction_n[axis];
            force[axis] = 0.5 * (f_low + f_high);
        }
    }
    // sigma_x acts on the walls of length H, sigma_y on those of length W
    let stress = DVec2::new(
        if walls.x.is_some() {
            force.x / size.y
        } else {
            0.0
        },
        if walls.y.is_some() {
            force.y / size.x
        } else {
            0.0
        },
    );
    FrameReading {
        size_m: size,
        stress_pa: stress,
        force_n: force,
    }
}

/// The load-frame stage (see the module docs).
#[derive(Debug, Clone)]
pub struct LoadFrame {
    walls: FrameWalls,
    reference_m: DVec2,
    controls: [AxisControl; 2],
    /// Servo gain factor alpha (PFC: 0.5), in (0, 1].
    pub servo_alpha: f64,
    near: NearWalls,
}

/// The particles within one largest radius of each frame wall (`[axis][low, high]`), so that
/// the servo's stiffness sum does not scan every particle every step. Rebuilt every
/// [`NEAR_REFRESH_STEPS`] steps, when the particle count changes, or when a wall has moved by
/// half the margin since the last build. A particle would have to cross half a radius in that
/// many steps to be missed, and a miss would change only the servo gain, not a force.
#[derive(Debug, Clone, Default)]
struct NearWalls {
    lists: [[Vec<u32>; 2]; 2],
    built_step: Option<u64>,
    particles: usize,
    wall_at: [[f64; 2]; 2],
    margin_m: f64,
}

/// Steps between two rebuilds of the near-wall lists.
const NEAR_REFRESH_STEPS: u64 = 10;

impl LoadFrame {
    /// A frame over `walls`, with `reference_m` the size of an axis without walls.
    pub fn new(walls: FrameWalls, reference_m: DVec2) -> Self {
        Self {
            walls,
            reference_m,
            controls: [AxisControl::default(); 2],
            servo_alpha: 0.5,
            near: NearWalls::default(),
        }
    }

    /// The same frame with both axes under `controls` (x, y).
    pub fn with_controls(mut self, controls: [AxisControl; 2]) -> Self {
        self.controls = controls;
        self
    }

    /// Sets the control of the x axis (0) or the y axis (1); a driver steering a test between
    /// steps reaches the stage in its pipeline through the key it got when listing it
    /// ([`hfdem_core::Pipeline::get_mut`]).
    pub fn set(&mut self, axis: usize, control: AxisControl) {
        self.controls[axis] = control;
    }

    /// The controls of both axes (x, y).
    pub fn controls(&self) -> [AxisControl; 2] {
        self.controls
    }

    /// Refreshes the near-wall lists when they are due (see [`NearWalls`]).
    fn refresh_near(&mut self, state: &State) {
        let p = &state.particles;
        let step = state.clock.step;
        let near = &mut self.near;
        let mut due = match near.built_step {
            None => true,
            Some(b) => step < b || step - b >= NEAR_REFRESH_STEPS || near.particles != p.len(),
        };
        let mut now = [[0.0; 2]; 2];
        for axis in 0..2 {
            if let Some(pair) = self.walls.pair(axis) {
                for (s, id) in [pair.low, pair.high].into_iter().enumerate() {
                    now[axis][s] = wall_coordinate(state, id, axis);
                    due |= (now[axis][s] - near.wall_at[axis][s]).abs() > 0.5 * near.margin_m;
                }
            }
        }
        if !due {
            return;
        }
        near.margin_m = p.max_radius().max(0.0);
        near.built_step = Some(step);
        near.particles = p.len();
        near.wall_at = now;
        for axis in 0..2 {
            for list in &mut near.lists[axis] {
                list.clear();
            }
            let Some(pair) = self.walls.pair(axis) else {
                continue;
            };
            for (s, id) in [pair.low, pair.high].into_iter().enumerate() {
                let (a, b) = state.walls.list[id as usize].feature(0);
                for i in 0..p.len() {
                    let reach = p.radius[i] + near.margin_m;
                    let c = closest_on_segment(a, b, p.position[i]);
                    if c.distance_squared(p.position[i]) < reach * reach {
                        near.lists[axis][s].push(i as u32);
                    }
                }
            }
        }
    }

    /// Summed normal stiffness `N_c k_n` of the particle contacts on the two walls of `axis`
    /// (low, high), over the near-wall lists (it runs every step of a servo).
    fn wall_stiffness(&self, state: &State, axis: usize, pair: WallPair) -> [f64; 2] {
        let p = &state.particles;
        let mats = &state.materials;
        let mut k = [0.0; 2];
        for (s, id) in [pair.low, pair.high].into_iter().enumerate() {
            let w = &state.walls.list[id as usize];
            let (a, b) = w.feature(0);
            let wall_kn = mats[w.material as usize].normal_stiffness_n_m;
            for &i in &self.near.lists[axis][s] {
                let i = i as usize;
                let c = closest_on_segment(a, b, p.position[i]);
                if c.distance_squared(p.position[i]) < p.radius[i] * p.radius[i] {
                    let kp = mats[p.material[i] as usize].normal_stiffness_n_m;
                    k[s] += series(kp, wall_kn);
                }
            }
        }
        k
    }
}

impl Stage for LoadFrame {
    fn name(&self) -> &str {
        "load-frame"
    }

    fn phase(&self) -> Phase {
        Phase::Monitor
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::WallReactions),
            Access::Read(Field::Kinematics),
            Access::Write(Field::Walls),
        ]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        let bad = |message: String| StageError::Setup {
            stage: "load-frame".into(),
            message,
        };
        if !(self.servo_alpha > 0.0 && self.servo_alpha <= 1.0) {
            return Err(bad(format!(
                "servo_alpha = {}, valid range (0, 1]",
                self.servo_alpha
            )));
        }
        for axis in 0..2 {
            if let Some(pair) = self.walls.pair(axis) {
                for id in [pair.low, pair.high] {
                    if id as usize >= state.walls.len() {
                        return Err(bad(format!(
                            "wall {id} of the frame does not exist ({} walls)",
                            state.walls.len()
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let controls = self.controls;
        let dt = state.clock.dt_s;
        if controls
            .iter()
            .any(|c| matches!(c, AxisControl::Servo { .. } | AxisControl::ServoMean { .. }))
        {
            self.refresh_near(state);
        }
        let reading = read_frame(state, &self.walls, self.reference_m);
        // the common strain rate of an isotropic servo
        let mean_rate = match (controls[0], controls[1], self.walls.x, self.walls.y) {
            (
                AxisControl::ServoMean {
                    stress_pa,
                    max_strain_rate_1_s,
                },
                AxisControl::ServoMean { .. },
                Some(px),
                Some(py),
            ) if dt > 0.0 => {
                let kx = self.wall_stiffness(state, 0, px);
                let ky = self.wall_stiffness(state, 1, py);
                let (kx, ky) = (0.5 * (kx[0] + kx[1]), 0.5 * (ky[0] + ky[1]));
                let (w, h) = (reading.size_m.x, reading.size_m.y);
                let err = stress_pa - 0.5 * (reading.stress_pa.x + reading.stress_pa.y);
                // d sigma_m per unit strain rate and step: (dt / 4) (kx W / H + ky H / W)
                let response = 0.25 * dt * (kx * w / h + ky * h / w);
                let rate = if response > 0.0 {
                    self.servo_alpha * err / response
                } else {
                    max_strain_rate_1_s * err.signum()
                };
                Some(rate.clamp(-max_strain_rate_1_s, max_strain_rate_1_s))
            }
            (AxisControl::ServoMean { .. }, _, _, _) | (_, AxisControl::ServoMean { .. }, _, _) => {
                return Err(StageError::Setup {
                    stage: self.name().into(),
                    message: "ServoMean needs both axes set to ServoMean and both wall pairs"
                        .into(),
                })
            }
            _ => None,
        };
        for axis in 0..2 {
            let Some(pair) = self.walls.pair(axis) else {
                continue;
            };
            let mut dir = DVec2::ZERO;
            dir[axis] = 1.0;
            // inward speed of each wall
            let speeds: [f64; 2] = match controls[axis] {
                AxisControl::Hold => [0.0, 0.0],
                AxisControl::Close { closing_speed_m_s } => {
                    [0.5 * closing_speed_m_s, 0.5 * closing_speed_m_s]
                }
                AxisControl::ServoMean { .. } => {
                    let v = 0.5 * mean_rate.unwrap_or(0.0) * reading.size_m[axis];
                    [v, v]
                }
                AxisControl::Servo {
                    stress_pa,
                    max_speed_m_s,
                } => {
                    let stiff = self.wall_stiffness(state, axis, pair);
                    let other = reading.size_m[1 - axis];
                    let mut v = [0.0; 2];
                    for (s, k) in stiff.iter().enumerate() {
                        // this wall's own stress, for its own correction
                        let f = if s == 0 {
                            -state.walls.list[pair.low as usize].reaction_n[axis]
                        } else {
                            state.walls.list[pair.high as usize].reaction_n[axis]
                        };
                        let sigma = f / other;
                        let err = stress_pa - sigma;
                        // sigma = F / other, dF = N_c k_n v dt: this v removes alpha of the error
                        v[s] = if *k > 0.0 && dt > 0.0 {
                            self.servo_alpha * other * err / (k * dt)
                        } else {
                            max_speed_m_s * err.signum()
                        };
                        v[s] = v[s].clamp(-max_speed_m_s, max_speed_m_s);
                    }
                    v
                }
            };
            for (s, id) in [pair.low, pair.high].into_iter().enumerate() {
                let inward = if s == 0 { dir } else { -dir };
                state.walls.list[id as usize].velocity_m_s = inward * speeds[s];
            }
            if !(speeds[0].is_finite() && speeds[1].is_finite()) {
                return Err(StageError::Unstable {
                    stage: self.name().into(),
                    step: state.clock.step,
                    time_s: state.clock.time_s,
                    location: format!("walls {} and {}", pair.low, pair.high),
                    what: format!(
                        "the wall speed is {:?} (stress reading {:?})",
                        speeds, reading.stress_pa
                    ),
                    advice: "check the target stress and the wall material's stiffness".into(),
                });
            }
        }
        Ok(())
    }
}
