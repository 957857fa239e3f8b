//! # hfdem-hydro: pore-network hydraulics (PFC2D fluid scheme, with an implicit update)
//!
//! Fluid in a bonded-particle rock lives in *domains*: the bounded faces of the planar graph
//! whose nodes are the particle centres and whose edges are the bonded or touching pairs
//! (Cundall; Hazzard, Young & Maxwell 2000; Al-Busaidi, Hazzard & Young 2005; Shimizu, Murata
//! & Ishida 2011; the reference study's T2.21-T2.23). Every edge is a flow channel between the
//! two domains on its sides.
//!
//! ## Equations (SI, out-of-plane thickness `t = 1 m`)
//! - Apparent domain volume: `V_d = t (A_polygon - sum_corners theta_v R_v^2 / 2 - sum pi R_e^2)`,
//!   the polygon of centres minus the disk sectors inside it and minus the disks enclosed in it
//!   without being corners (floaters, small islands), floored at `min_volume_fraction A_polygon t`.
//! - Channel aperture: intact bond or touching pair `a = w0 F0 / (F0 + F_n)` (closing under the
//!   compressive normal force `F_n`, `F0 = sigma0 (R_A + R_B) t`: Hazzard et al. 2002 form);
//!   a broken bond whose disks separated `a = w + gap` while `gap < ratio (R_A + R_B) / 2`,
//!   beyond which the pair is no edge (the domains merge). `w0 = 0`: impermeable rock. A broken
//!   pair's base aperture is `w = max(w0, w_r)`, the residual aperture `w_r` of a fresh crack
//!   (closing under compression as above), so a crack conducts in impermeable rock too (the
//!   study: channels "closed until the parallel bond breaks"); intact pairs use `w = w0`.
//! - Cubic law: `q = c (P_A - P_B)`, `c = a^3 t / (12 mu L)`, `L = R_A + R_B` (T2.21).
//! - Storage: each domain holds a fluid store `S` (the volume its fluid would take at zero
//!   pressure, i.e. mass over the reference density). `dS = sum q dt` exactly, and
//!   `P = K_f (S / V - 1)` when `S > V`, else 0 (a partly dry domain: no suction). For small
//!   changes this is the PFC update `dP = (K_f / V)(sum q dt - dV)` (T2.22); written on `S`
//!   it conserves fluid mass to rounding, through every step, merge and split.
//! - Explicit stable step of a domain: `dt_f = V / (K_f sum c)`; with equal channels of
//!   length `2R` this is `24 mu R V / (N K_f a^3)` (derived in `docs/physics.md#explicit-update`).
//! - Backward Euler: `(V/K_f) P^{n+1} + dt sum c (P^{n+1} - P_j) = S^n - V + Q dt` over the stiff
//!   domains (Jacobi-preconditioned conjugate gradients within 200 iterations, else a sparse
//!   Cholesky; [`solve`], the `hfdem-sparse` crate shared with `hfdem-thermal`), unconditionally
//!   stable; an active set keeps partly dry domains at zero pressure.
//! - Pressure force on a particle at a domain corner: `F = P t R_cw(c_out - c_in)`, the pressure
//!   integrated over the disk's arc between the contact points of the corner's two channels
//!   (it points to the centre, no torque; a closed domain's forces sum to zero) (T2.23).
//! - Merges and splits: after an edge-set change every new domain is linked to the old ones it
//!   overlaps; each linked group shares its fluid by volume (equal pressure), so a merge gives
//!   the volume-weighted pressure and a split keeps the parent's.
//! - Fluid heat (optional, [`HydroParams::heat`]): each domain's fluid holds the heat
//!   `H_d = rho_f c_p S_d T_d`, moved upwind with the fluid (`q H_up / S_up` per channel, at the
//!   start-of-(sub-)step densities), brought in by the borehole and drained edges at their
//!   inflow temperatures, carried out through drained edges, shared by volume in merges and
//!   splits; a step whose largest domain outflow exceeds the domain's store (Courant number
//!   above 1) stops with a diagnostic. Other stages add heat to the domains through
//!   [`FluidHeatInput`] (the convective exchange with the rock, `hfdem-thermal`'s
//!   `FractureHeat`); the ledger [`FluidHeatLedger`] closes to rounding.
//!
//! ## Shared state
//! Reads particle kinematics and radii, the contact list (touching pairs, normal forces), the
//! bond list (intact pairs, bond normal force) and the crack log (broken pairs); accumulates
//! pressure forces into the particle forces. The topology, channels and working arrays are the
//! stage's own; after each step it publishes the [`PoreFluid`] resource of the state (readout,
//! mass ledger, per-domain pressures and volumes, and with fluid heat the [`FluidHeatView`]:
//! per-domain heat and stores, per-channel walls, domains, aperture, length, volume and heat
//! moved), which drivers and other stages read
//! (`state.resources.get::<PoreFluid>()`, declared as `Field::Data(DataId::of::<PoreFluid>())`).
//! A driver that needs more (a [`DomainView`] snapshot) reaches the stage through its
//! `StageKey`. With fluid heat it also reads the [`FluidHeatInput`] another stage wrote in the
//! previous step.
#![warn(missing_docs)]

pub mod network;
pub mod params;
pub mod readout;
/// The backward-Euler system and its solvers: the shared `hfdem-sparse` crate (conjugate
/// gradients, sparse Cholesky), under its former path `hfdem_hydro::solve`.
pub use hfdem_sparse as solve;
pub mod stage;

pub use network::{pair_key, FaceRole, Topology};
pub use params::{
    Borehole, BoreholeLoading, Boundaries, Boundary, FluidHeat, FluidParams, FluidUpdate,
    HydroParams, PressureStage,
};
pub use readout::{
    DomainView, FluidHeatInput, FluidHeatLedger, FluidHeatView, HydroReadout, PoreFluid, UpdateUsed,
};
pub use stage::{pressure_of, PoreNetwork};
