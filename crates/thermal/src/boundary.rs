//! Thermal boundary conditions: insulated (the default: a particle exchanges heat through its
//! pipes only), a held temperature, and a given heat flux into a set of particles.

use hfdem_core::{closest_on_segment, DVec2, State, WallGeometry};

/// A set of particles a boundary condition acts on, resolved to indices when the pipeline is
/// built (`Conduction::setup`).
#[derive(Debug, Clone, PartialEq)]
pub enum ParticleSet {
    /// These particles (indices into `state.particles`).
    List(Vec<u32>),
    /// The particles whose centre lies in the axis-aligned box `[min_m, max_m]`.
    Region {
        /// Lower-left corner, m.
        min_m: DVec2,
        /// Upper-right corner, m.
        max_m: DVec2,
    },
    /// The particles whose surface comes within `within_m` of a segment wall (a band along
    /// the wall, for example the platen of a lab test).
    NearWall {
        /// Index of the wall in `state.walls.list` (a segment wall).
        wall: usize,
        /// Largest gap between the particle's surface and the wall, m (>= 0).
        within_m: f64,
    },
}

impl ParticleSet {
    /// The indices of the set, increasing and without repeats, or a message naming what is
    /// wrong.
    pub fn resolve(&self, state: &State) -> Result<Vec<u32>, String> {
        let p = &state.particles;
        let n = p.len();
        let mut out: Vec<u32> = match self {
            Self::List(list) => {
                if let Some(&bad) = list.iter().find(|&&i| i as usize >= n) {
                    return Err(format!(
                        "particle {bad} in a boundary's list, but there are {n} particles"
                    ));
                }
                list.clone()
            }
            Self::Region { min_m, max_m } => (0..n as u32)
                .filter(|&i| {
                    let x = p.position[i as usize];
                    x.cmpge(*min_m).all() && x.cmple(*max_m).all()
                })
                .collect(),
            Self::NearWall { wall, within_m } => {
                let Some(w) = state.walls.list.get(*wall) else {
                    return Err(format!(
                        "wall {wall} in a boundary's band, but there are {} walls",
                        state.walls.list.len()
                    ));
                };
                if !(*within_m >= 0.0 && within_m.is_finite()) {
                    return Err(format!("within_m = {within_m}, valid range >= 0 m"));
                }
                let WallGeometry::Segment { a, b } = w.geometry else {
                    return Err(format!(
                        "wall {wall} is a polyline; a band is taken along a segment wall"
                    ));
                };
                (0..n as u32)
                    .filter(|&i| {
                        let x = p.position[i as usize];
                        let gap = (x - closest_on_segment(a, b, x)).length() - p.radius[i as usize];
                        gap <= *within_m
                    })
                    .collect()
            }
        };
        out.sort_unstable();
        out.dedup();
        Ok(out)
    }
}

/// What a boundary condition does to its particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoundaryKind {
    /// The particles are held at this temperature, K (> 0): after each conduction update their
    /// temperature is reset to it, and the heat that takes is booked in [`crate::HELD`].
    HeldKelvin(f64),
    /// This total power flows into the set, W per metre of depth (of either sign; negative
    /// draws heat out), shared equally among its particles: the source `Q_v` of thesis
    /// Eq. 2.28. Booked in [`crate::SUPPLIED`].
    PowerWPerM(f64),
}

/// One boundary condition: a kind on a set of particles. Particles in no boundary are
/// insulated apart from their pipes.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalBoundary {
    /// The particles.
    pub particles: ParticleSet,
    /// What is done to them.
    pub kind: BoundaryKind,
}

impl ThermalBoundary {
    /// The particles of `set` held at `kelvin`.
    pub fn held(particles: ParticleSet, kelvin: f64) -> Self {
        Self {
            particles,
            kind: BoundaryKind::HeldKelvin(kelvin),
        }
    }

    /// `power_w_per_m` flowing into the particles of `set`.
    pub fn flux(particles: ParticleSet, power_w_per_m: f64) -> Self {
        Self {
            particles,
            kind: BoundaryKind::PowerWPerM(power_w_per_m),
        }
    }
}
