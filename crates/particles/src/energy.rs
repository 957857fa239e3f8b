//! The energy accounts the dry DEM books in the [`hfdem_core::EnergyLedger`].

use hfdem_core::EnergyAccount;

/// Work of the viscous contact dashpots (normal and shear), J, >= 0 (`LinearContact`).
pub const DAMPING: EnergyAccount = EnergyAccount::dissipated("damping_j");
/// Work of Coulomb slip, J, >= 0 (`LinearContact`).
pub const FRICTION: EnergyAccount = EnergyAccount::dissipated("friction_j");
/// Work of PFC local (non-viscous) damping, J, >= 0 (`Leapfrog`).
pub const LOCAL_DAMPING: EnergyAccount = EnergyAccount::dissipated("local_damping_j");
/// Work done on the particles by moving walls, J, either sign (`LinearContact`, and the
/// lubrication films against moving walls).
pub const WALL_WORK: EnergyAccount = EnergyAccount::work("wall_work_j");
