//! The `ThermalExpansion` stage: thermal strain of the particles and the parallel bonds (thesis
//! ch. 2.5, Eqs. 2.40-2.41, after the PFC2D thermal option).

use hfdem_core::{Access, DataId, Field, Phase, Stage, StageError, State, BOND_THICKNESS_M};

use crate::data::ThermalState;

/// Parameters of [`ThermalExpansion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpansionParams {
    /// Coefficient of linear thermal expansion of the particles `alpha_t`, 1/K (>= 0; granite
    /// at 200 C: 1e-5, thesis Table 3).
    pub particle_alpha_per_k: f64,
    /// Expansion coefficient of the bond material `alpha_b`, 1/K (>= 0). The thesis calls it
    /// a micro-property related to the continuum's `alpha_t`; with `alpha_b = alpha_t` a free
    /// bonded specimen strains by `alpha_t dT` in every direction with no bond stress
    /// (`tests/expansion.rs`).
    pub bond_alpha_per_k: f64,
}

impl Default for ExpansionParams {
    fn default() -> Self {
        Self {
            particle_alpha_per_k: 1e-5,
            bond_alpha_per_k: 1e-5,
        }
    }
}

/// Thermal expansion of the particles and of the parallel bonds, applied for the temperature
/// change of each particle since this stage last ran (non-zero after each conduction update,
/// so once per update when the conduction stage is sub-cycled).
///
/// - Particle radius (thesis Eq. 2.40): `dR = alpha_t R dT`, the mass (and the moment of
///   inertia) unchanged: the heat reservoir and the dynamics keep their mass as the grain
///   swells (a pitfall of peers is to rescale the mass with the volume).
/// - Bond normal force (thesis Eq. 2.41): the seed prints
///   `dF_n = -kn_b A dU_n = -kn_b A (alpha_b L dT)`, with `A` the bond section
///   (`2 Rb t`, `t` = 1 m: [`BOND_THICKNESS_M`]), `L` the bond length (here the distance
///   between the two centres, `R_i + R_j` for a pair that just touches) and `dT` the mean
///   temperature change of its two particles. The seed does not state the sign convention of
///   `F_n`; physically, a heated bond whose ends do not move is compressed (it pushes its
///   particles apart), so the minus sign belongs to a tension-positive force. `hfdem`'s
///   `BondList::normal_force_n` is compression positive, and this stage adds
///   `+kn_b A alpha_b L dT` to it. The tests pin the sign: heating a specimen between held
///   particles builds compression (`tests/expansion.rs`).
///
/// With `kn_b = E_b / (R_i + R_j)` (the bond stiffness of `hfdem-bonds`) and `L = R_i + R_j`,
/// `kn_b A alpha L dT = E_b A alpha dT`, the force of a fully restrained bar.
///
/// Phase Prepare: it changes the radii and bond forces before the contact and bond stages
/// compute this step's forces. It reads [`ThermalState`] (written by the conduction stage in
/// the previous step, or by the driver) and writes the radii (`Field::Kinematics`) and the bond
/// list. The radii grow without the neighbour list knowing: `2 alpha R dT` per rebuild must stay
/// well below the contact stage's Verlet skin (1e-6 m for `R` = 1 mm, `alpha` = 1e-5,
/// `dT` = 50 K, against the default skin 1e-4 m).
#[derive(Debug, Clone)]
pub struct ThermalExpansion {
    params: ExpansionParams,
    /// The temperatures the radii and bonds correspond to, K (empty until the first run).
    last_kelvin: Vec<f64>,
    /// Scratch: the temperature change of each particle this step, K.
    delta_k: Vec<f64>,
}

impl ThermalExpansion {
    /// The stage with these parameters.
    pub fn new(params: ExpansionParams) -> Self {
        Self {
            params,
            last_kelvin: Vec::new(),
            delta_k: Vec::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ExpansionParams {
        &self.params
    }
}

impl Stage for ThermalExpansion {
    fn name(&self) -> &str {
        "thermal-expansion"
    }

    fn phase(&self) -> Phase {
        Phase::Prepare
    }

    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Data(DataId::of::<ThermalState>())),
            Access::Write(Field::Kinematics),
            Access::Write(Field::Bonds),
        ]
    }

    fn setup(&mut self, _state: &mut State) -> Result<(), StageError> {
        for (name, v) in [
            ("particle_alpha_per_k", self.params.particle_alpha_per_k),
            ("bond_alpha_per_k", self.params.bond_alpha_per_k),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(StageError::Setup {
                    stage: "thermal-expansion".into(),
                    message: format!("{name} = {v}, valid range >= 0 1/K"),
                });
            }
        }
        // the reference temperatures are taken at the first run: the conduction stage (phase
        // Force, set up after this one) may insert the ThermalState only in its own setup
        self.last_kelvin.clear();
        Ok(())
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let Some(t) = state.resources.get::<ThermalState>() else {
            return Err(StageError::Setup {
                stage: "thermal-expansion".into(),
                message: "no ThermalState in the state: add the Conduction stage or insert \
                          the temperatures"
                    .into(),
            });
        };
        let n = t.kelvin.len();
        if self.last_kelvin.len() != n {
            // first run (or particles removed): the present temperatures are the reference
            self.last_kelvin.clear();
            self.last_kelvin.extend_from_slice(&t.kelvin);
            self.delta_k.clear();
            self.delta_k.resize(n, 0.0);
            return Ok(());
        }
        let mut changed = false;
        for i in 0..n {
            let d = t.kelvin[i] - self.last_kelvin[i];
            self.delta_k[i] = d;
            changed |= d != 0.0;
        }
        if !changed {
            return Ok(());
        }
        self.last_kelvin.copy_from_slice(&t.kelvin);
        // Eq. 2.40: dR = alpha_t R dT (the mass is not touched)
        let p = &mut state.particles;
        let alpha_t = self.params.particle_alpha_per_k;
        for i in 0..n {
            p.radius[i] += alpha_t * p.radius[i] * self.delta_k[i];
        }
        // Eq. 2.41, compression positive: dF_n = +kn_b A alpha_b L dT_avg
        let alpha_b = self.params.bond_alpha_per_k;
        let b = &mut state.bonds;
        for k in 0..b.len() {
            if !b.intact[k] {
                continue;
            }
            let (i, j) = (b.i[k] as usize, b.j[k] as usize);
            let d_avg = 0.5 * (self.delta_k[i] + self.delta_k[j]);
            let length = p.position[j].distance(p.position[i]);
            let area = 2.0 * b.radius_m[k] * BOND_THICKNESS_M;
            b.normal_force_n[k] += b.normal_stiffness_pa_m[k] * area * alpha_b * length * d_avg;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hfdem_core::{Material, Pipeline, StageList, TimeStepControl};

    #[test]
    fn a_negative_coefficient_is_refused_with_its_range() {
        let mut state = State::new(vec![Material::default()]);
        let mut stages = StageList::new();
        stages.add(ThermalExpansion::new(ExpansionParams {
            particle_alpha_per_k: -1e-5,
            ..Default::default()
        }));
        let e = Pipeline::build(stages, TimeStepControl::Fixed(1e-6), &mut state)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("particle_alpha_per_k = -0.00001, valid range >= 0 1/K"),
            "{e}"
        );
    }
}
