//! Structure-of-arrays particle storage.

use crate::material::MaterialId;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How a particle's mass and inertia follow from its radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ParticleShape {
    /// A disk of unit thickness (PFC2D rock): `m = rho pi r^2 * 1 m`, `I = m r^2 / 2`.
    #[default]
    Disk,
    /// A sphere whose centre moves in the plane (proppant): `m = 4/3 rho pi r^3`, `I = 2/5 m r^2`.
    Sphere,
}

impl ParticleShape {
    /// Mass in kg of a particle of radius `r` m and density `rho` kg/m^3.
    pub fn mass_kg(self, radius_m: f64, density_kg_m3: f64) -> f64 {
        match self {
            ParticleShape::Disk => density_kg_m3 * std::f64::consts::PI * radius_m * radius_m,
            ParticleShape::Sphere => {
                4.0 / 3.0 * density_kg_m3 * std::f64::consts::PI * radius_m.powi(3)
            }
        }
    }

    /// Moment of inertia in kg m^2 about the centre, for a particle of mass `m`.
    pub fn inertia_kg_m2(self, radius_m: f64, mass_kg: f64) -> f64 {
        match self {
            ParticleShape::Disk => 0.5 * mass_kg * radius_m * radius_m,
            ParticleShape::Sphere => 0.4 * mass_kg * radius_m * radius_m,
        }
    }
}

/// Everything needed to add one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleSpec {
    /// Centre in m.
    pub position: DVec2,
    /// Velocity in m/s.
    pub velocity: DVec2,
    /// Spin in rad/s (counter-clockwise positive).
    pub spin: f64,
    /// Radius in m (> 0).
    pub radius_m: f64,
    /// Material index into [`crate::State::materials`].
    pub material: MaterialId,
    /// Mass model.
    pub shape: ParticleShape,
    /// A fixed particle has infinite mass and inertia: forces do not move it; it keeps its
    /// prescribed velocity (zero: it stays where it is).
    pub fixed: bool,
}

/// Particle arrays (structure of arrays); index `i` is the same particle in every array.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Centres in m.
    pub position: Vec<DVec2>,
    /// Velocities in m/s (leapfrog: at the half step before the current positions).
    pub velocity: Vec<DVec2>,
    /// Spins in rad/s.
    pub spin: Vec<f64>,
    /// Rotation angles in rad (accumulated spin, for recording and rolling checks).
    pub angle: Vec<f64>,
    /// Force accumulator in N, cleared every step by the pipeline.
    pub force: Vec<DVec2>,
    /// Torque accumulator in N m, cleared every step by the pipeline.
    pub torque: Vec<f64>,
    /// Radii in m.
    pub radius: Vec<f64>,
    /// Masses in kg (finite even for fixed particles; use `inv_mass` in dynamics).
    pub mass: Vec<f64>,
    /// 1 / mass, zero for fixed particles.
    pub inv_mass: Vec<f64>,
    /// Moments of inertia in kg m^2.
    pub inertia: Vec<f64>,
    /// 1 / inertia, zero for fixed particles.
    pub inv_inertia: Vec<f64>,
    /// Material index per particle.
    pub material: Vec<MaterialId>,
    /// Mass model per particle.
    pub shape: Vec<ParticleShape>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a particle with density `density_kg_m3`; returns its index.
    pub fn push(&mut self, spec: ParticleSpec, density_kg_m3: f64) -> usize {
        let mass = spec.shape.mass_kg(spec.radius_m, density_kg_m3);
        let inertia = spec.shape.inertia_kg_m2(spec.radius_m, mass);
        self.position.push(spec.position);
        self.velocity.push(spec.velocity);
        self.spin.push(spec.spin);
        self.angle.push(0.0);
        self.force.push(DVec2::ZERO);
        self.torque.push(0.0);
        self.radius.push(spec.radius_m);
        self.mass.push(mass);
        self.inertia.push(inertia);
        self.inv_mass
            .push(if spec.fixed { 0.0 } else { 1.0 / mass });
        self.inv_inertia
            .push(if spec.fixed { 0.0 } else { 1.0 / inertia });
        self.material.push(spec.material);
        self.shape.push(spec.shape);
        self.len() - 1
    }

    /// Changes the radius of particle `i` to `radius_m` and recomputes its mass and inertia from
    /// `density_kg_m3` (genesis grows radii; a fixed particle stays fixed).
    pub fn set_radius(&mut self, i: usize, radius_m: f64, density_kg_m3: f64) {
        let shape = self.shape[i];
        let mass = shape.mass_kg(radius_m, density_kg_m3);
        let inertia = shape.inertia_kg_m2(radius_m, mass);
        self.radius[i] = radius_m;
        self.mass[i] = mass;
        self.inertia[i] = inertia;
        if self.inv_mass[i] > 0.0 {
            self.inv_mass[i] = 1.0 / mass;
        }
        if self.inv_inertia[i] > 0.0 {
            self.inv_inertia[i] = 1.0 / inertia;
        }
    }

    /// Makes particle `i` fixed (infinite mass and inertia) moving at `velocity_m_s` with no
    /// spin: a grip or a prescribed boundary particle. Leapfrog still moves it with its velocity.
    pub fn fix(&mut self, i: usize, velocity_m_s: DVec2) {
        self.inv_mass[i] = 0.0;
        self.inv_inertia[i] = 0.0;
        self.velocity[i] = velocity_m_s;
        self.spin[i] = 0.0;
    }

    /// Removes the particles for which `keep` is false, keeping the order of the others (set-up
    /// only: contacts and bonds refer to indices, so the state's lists must be empty).
    pub fn retain(&mut self, keep: &[bool]) {
        fn filter<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                keep[k - 1]
            });
        }
        filter(&mut self.position, keep);
        filter(&mut self.velocity, keep);
        filter(&mut self.spin, keep);
        filter(&mut self.angle, keep);
        filter(&mut self.force, keep);
        filter(&mut self.torque, keep);
        filter(&mut self.radius, keep);
        filter(&mut self.mass, keep);
        filter(&mut self.inv_mass, keep);
        filter(&mut self.inertia, keep);
        filter(&mut self.inv_inertia, keep);
        filter(&mut self.material, keep);
        filter(&mut self.shape, keep);
    }

    /// Reserves room for `n` more particles.
    pub fn reserve(&mut self, n: usize) {
        self.position.reserve(n);
        self.velocity.reserve(n);
        self.spin.reserve(n);
        self.angle.reserve(n);
        self.force.reserve(n);
        self.torque.reserve(n);
        self.radius.reserve(n);
        self.mass.reserve(n);
        self.inertia.reserve(n);
        self.inv_mass.reserve(n);
        self.inv_inertia.reserve(n);
        self.material.reserve(n);
        self.shape.reserve(n);
    }

    /// Zeroes the force and torque accumulators.
    pub fn clear_forces(&mut self) {
        self.force.fill(DVec2::ZERO);
        self.torque.fill(0.0);
    }

    /// Smallest radius (infinite when empty).
    pub fn min_radius(&self) -> f64 {
        self.radius.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }

    /// Kinetic energy, translational plus rotational, in J (fixed particles excluded).
    pub fn kinetic_energy_j(&self) -> f64 {
        let mut e = 0.0;
        for i in 0..self.len() {
            if self.inv_mass[i] > 0.0 {
                e += 0.5 * self.mass[i] * self.velocity[i].length_squared();
            }
            if self.inv_inertia[i] > 0.0 {
                e += 0.5 * self.inertia[i] * self.spin[i] * self.spin[i];
            }
        }
        e
    }

    /// Total linear momentum of free particles in kg m/s.
    pub fn linear_momentum(&self) -> DVec2 {
        let mut p = DVec2::ZERO;
        for i in 0..self.len() {
            if self.inv_mass[i] > 0.0 {
                p += self.mass[i] * self.velocity[i];
            }
        }
        p
    }

    /// Total angular momentum of free particles about the origin in kg m^2/s.
    pub fn angular_momentum(&self) -> f64 {
        let mut l = 0.0;
        for i in 0..self.len() {
            if self.inv_mass[i] > 0.0 {
                l += self.mass[i] * crate::cross(self.position[i], self.velocity[i]);
            }
            if self.inv_inertia[i] > 0.0 {
                l += self.inertia[i] * self.spin[i];
            }
        }
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_and_sphere_mass_properties() {
        let r = 2e-3;
        let rho = 2650.0;
        let md = ParticleShape::Disk.mass_kg(r, rho);
        assert!((md - rho * std::f64::consts::PI * r * r).abs() < 1e-18);
        let ms = ParticleShape::Sphere.mass_kg(r, rho);
        assert!((ms - 4.0 / 3.0 * rho * std::f64::consts::PI * r.powi(3)).abs() < 1e-20);
        assert!((ParticleShape::Sphere.inertia_kg_m2(r, ms) - 0.4 * ms * r * r).abs() < 1e-24);
        assert!((ParticleShape::Disk.inertia_kg_m2(r, md) - 0.5 * md * r * r).abs() < 1e-22);
    }

    #[test]
    fn fixed_particles_have_zero_inverse_mass() {
        let mut p = Particles::default();
        let spec = ParticleSpec {
            position: DVec2::ZERO,
            velocity: DVec2::X,
            spin: 0.0,
            radius_m: 1e-3,
            material: 0,
            shape: ParticleShape::Disk,
            fixed: true,
        };
        p.push(spec, 1000.0);
        assert_eq!(p.inv_mass[0], 0.0);
        assert_eq!(p.kinetic_energy_j(), 0.0);
    }
}
