//! The convective heat exchange between the fluid flowing through one channel of the pore
//! network and the channel's two wall particles (the study's novel convective-conductive model,
//! thesis ch. 2.6, Eqs. 2.42-2.46), as pure functions.
//!
//! A channel is the slit between two particles `i` and `j` (aperture `a`, length `L`, 1 m deep)
//! through which the fluid of one pore domain flows into the next. Within one step the walls
//! are isothermal at `T_i` and `T_j` (the particles' temperatures at the start of the step,
//! thesis: "particles temperatures represent constant surface thermal boundary conditions in
//! the channel"), the flow is laminar and fully developed between parallel plates, and
//! conduction in the fluid along the channel is neglected. Then:
//!
//! ```text
//! h = Nu k_f / D_h,   Nu = 7.541 (parallel plates, constant wall temperature),  D_h = 2 a
//! C = rho_f c_p |q|                       capacity rate of the flow q (m^3/s per metre), W/K
//! C dT_m/dx = h (T_i - T_m) + h (T_j - T_m) = 2 h (T_s - T_m),   T_s = (T_i + T_j) / 2
//! T_m(x) = T_s - (T_s - T_in) exp(-2 h x / C)                  (T2.45, P = 2 walls x 1 m)
//! T_out  = T_m(L),   beta = P L h / C = 2 h L / C
//! Q_total = C (T_out - T_in) = C (T_s - T_in) (1 - exp(-beta))         (T2.46)
//! Q_k = h L (T_k - mean_x T_m) for the wall k = i, j,   mean_x T_m = T_s - (T_s - T_in) (1 - exp(-beta)) / beta
//! ```
//!
//! The two walls' powers sum to `Q_total` exactly (integrate `h (T_k - T_m)` over the length),
//! and each wall gives heat in proportion to how much hotter it is than the fluid on average, so
//! a hot wall heats the fluid while a cold one beside it takes heat back. `D_h = 2 a` is the
//! hydraulic diameter `4 A / P` of a slit (`A = a t`, `P = 2 t`); using `a` (a common slip)
//! doubles `h`. `1 - exp(-beta)` is computed as `-expm1(-beta)` so that slow flows (`beta`
//! large) and fast ones (`beta` small) both keep their digits.
//!
//! The fully developed assumption holds when the thermal entrance length (T2.42)
//! `x_fd,t = 0.05 Re Pr D_h` is short against `L` ([`entrance_length_m`]), with
//! `Re = rho_f u D_h / mu`, `u = q / (a t)`, `Pr = mu c_p / k_f`; the laminar model holds while
//! `Re` stays below about 2300 (reported by the stage that uses it).

/// Nusselt number of fully developed laminar flow between parallel plates at a constant wall
/// temperature (both walls), `h D_h / k_f` (Shah & London 1978; the thesis's 7.541).
pub const NUSSELT_PARALLEL_PLATES: f64 = 7.541;

/// The Reynolds number above which the laminar channel model leaves its range (a slit's
/// transition, about 2300 on `D_h`).
pub const LAMINAR_REYNOLDS_LIMIT: f64 = 2300.0;

/// The fluid's thermal properties used by the exchange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidThermal {
    /// Thermal conductivity `k_f`, W/(m K) (> 0; water at 20 C: 0.6).
    pub conductivity_w_m_k: f64,
    /// Volumetric heat capacity `rho_f c_p`, J/(m^3 K) (> 0; water: 4.18e6).
    pub heat_capacity_j_m3_k: f64,
}

/// One channel's geometry and flow for the exchange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelFlow {
    /// Aperture `a`, m (> 0).
    pub aperture_m: f64,
    /// Length `L` along the flow, m (> 0).
    pub length_m: f64,
    /// Volume flow rate through the channel, m^3/s per metre of depth (its sign does not
    /// matter: the inlet is whichever end the fluid comes from).
    pub flow_m3_s: f64,
}

/// What the fluid and the two walls exchange in one channel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Exchange {
    /// Mean fluid temperature at the channel's outlet, K.
    pub outlet_kelvin: f64,
    /// Power into the fluid from wall `i`, W per metre of depth (negative: the fluid heats it).
    pub from_i_w: f64,
    /// Power into the fluid from wall `j`, W per metre of depth.
    pub from_j_w: f64,
}

/// Heat transfer coefficient of a slit of aperture `a`, `h = Nu k_f / (2 a)`, W/(m^2 K).
pub fn heat_transfer_coefficient_w_m2_k(fluid: &FluidThermal, aperture_m: f64) -> f64 {
    NUSSELT_PARALLEL_PLATES * fluid.conductivity_w_m_k / (2.0 * aperture_m)
}

/// The exchange of one channel whose fluid enters at `inlet_kelvin` between walls at
/// `wall_i_kelvin` and `wall_j_kelvin` (module doc). A channel without flow exchanges nothing
/// (its outlet temperature is then the inlet's).
pub fn exchange(
    fluid: &FluidThermal,
    ch: &ChannelFlow,
    inlet_kelvin: f64,
    wall_i_kelvin: f64,
    wall_j_kelvin: f64,
) -> Exchange {
    let capacity_w_k = fluid.heat_capacity_j_m3_k * ch.flow_m3_s.abs();
    if capacity_w_k == 0.0 {
        return Exchange {
            outlet_kelvin: inlet_kelvin,
            from_i_w: 0.0,
            from_j_w: 0.0,
        };
    }
    let h = heat_transfer_coefficient_w_m2_k(fluid, ch.aperture_m);
    let hl = h * ch.length_m;
    let beta = 2.0 * hl / capacity_w_k;
    let ts = 0.5 * (wall_i_kelvin + wall_j_kelvin);
    // 1 - exp(-beta), and its mean over the length (1 - exp(-beta)) / beta
    let approach = -(-beta).exp_m1();
    let mean_approach = if beta > 1e-300 { approach / beta } else { 1.0 };
    let outlet_kelvin = inlet_kelvin + (ts - inlet_kelvin) * approach;
    // T_k - mean_x T_m = (T_k - T_s) + (T_s - T_in) (1 - exp(-beta)) / beta, written so that
    // no difference of two nearly equal temperatures is taken
    let above_mean = (ts - inlet_kelvin) * mean_approach;
    Exchange {
        outlet_kelvin,
        from_i_w: hl * ((wall_i_kelvin - ts) + above_mean),
        from_j_w: hl * ((wall_j_kelvin - ts) + above_mean),
    }
}

/// The channel's Reynolds number `Re = rho u D_h / mu` and Prandtl number `Pr = mu c_p / k_f`
/// for a fluid of density `density_kg_m3` and viscosity `viscosity_pa_s`, `u = |q| / a`.
pub fn reynolds_prandtl(
    fluid: &FluidThermal,
    ch: &ChannelFlow,
    density_kg_m3: f64,
    viscosity_pa_s: f64,
) -> (f64, f64) {
    let u = ch.flow_m3_s.abs() / ch.aperture_m;
    let re = density_kg_m3 * u * 2.0 * ch.aperture_m / viscosity_pa_s;
    let cp = fluid.heat_capacity_j_m3_k / density_kg_m3;
    (re, viscosity_pa_s * cp / fluid.conductivity_w_m_k)
}

/// The thermal entrance length of laminar flow (thesis T2.42), `x_fd,t = 0.05 Re Pr D_h`, m.
pub fn entrance_length_m(reynolds: f64, prandtl: f64, aperture_m: f64) -> f64 {
    0.05 * reynolds * prandtl * 2.0 * aperture_m
}

#[cfg(test)]
mod tests {
    use super::*;

    const WATER: FluidThermal = FluidThermal {
        conductivity_w_m_k: 0.6,
        heat_capacity_j_m3_k: 4.18e6,
    };

    fn channel(q: f64) -> ChannelFlow {
        ChannelFlow {
            aperture_m: 1e-4,
            length_m: 2e-3,
            flow_m3_s: q,
        }
    }

    #[test]
    fn the_outlet_follows_the_exponential_and_the_walls_give_what_the_fluid_takes() {
        for q in [1e-9, 1e-7, 1e-5, 1e-3, -1e-5] {
            let ch = channel(q);
            let e = exchange(&WATER, &ch, 280.0, 360.0, 340.0);
            let h = 7.541 * 0.6 / 2e-4;
            let beta = 2.0 * h * 2e-3 / (4.18e6 * q.abs());
            let exact = 350.0 - (350.0 - 280.0) * (-beta).exp();
            assert!(
                (e.outlet_kelvin - exact).abs() <= 1e-12 * exact,
                "q {q}: {e:?} vs {exact}"
            );
            let taken = 4.18e6 * q.abs() * (e.outlet_kelvin - 280.0);
            let given = e.from_i_w + e.from_j_w;
            assert!(
                (given - taken).abs() <= 1e-12 * taken.abs(),
                "q {q}: {given} vs {taken}"
            );
            // the hotter wall gives more
            assert!(e.from_i_w > e.from_j_w);
        }
    }

    #[test]
    fn slow_flow_leaves_at_the_wall_temperature_and_fast_flow_barely_warms() {
        let slow = exchange(&WATER, &channel(1e-12), 280.0, 350.0, 350.0);
        assert!((slow.outlet_kelvin - 350.0).abs() < 1e-9);
        let fast = exchange(&WATER, &channel(1e3), 280.0, 350.0, 350.0);
        // beta ~ 7e-9: the outlet is 70 K x beta above the inlet, kept to its digits by expm1
        let h = 7.541 * 0.6 / 2e-4;
        let beta = 2.0 * h * 2e-3 / (4.18e6 * 1e3);
        let rise = fast.outlet_kelvin - 280.0;
        assert!((rise / (70.0 * beta) - 1.0).abs() < 1e-6, "{rise}");
        // no flow, no exchange
        let none = exchange(&WATER, &channel(0.0), 280.0, 350.0, 350.0);
        assert_eq!(
            (none.from_i_w, none.from_j_w, none.outlet_kelvin),
            (0.0, 0.0, 280.0)
        );
    }

    #[test]
    fn walls_at_the_fluid_temperature_exchange_nothing() {
        let e = exchange(&WATER, &channel(1e-6), 300.0, 300.0, 300.0);
        assert_eq!((e.from_i_w, e.from_j_w), (0.0, 0.0));
        assert_eq!(e.outlet_kelvin, 300.0);
    }

    #[test]
    fn the_entrance_length_is_short_for_slow_water_in_a_thin_slit() {
        // 0.1 mm slit, 1e-6 m^2/s: u = 1e-2 m/s, Re = 2, Pr = 7: x_fd = 0.05 Re Pr D_h = 0.14 mm
        let ch = channel(1e-6);
        let (re, pr) = reynolds_prandtl(&WATER, &ch, 1000.0, 1e-3);
        assert!((re - 2.0).abs() < 1e-12, "{re}");
        assert!((pr - 6.966_666_666_666_667).abs() < 1e-12, "{pr}");
        let x = entrance_length_m(re, pr, 1e-4);
        assert!((x - 0.05 * 2.0 * pr * 2e-4).abs() < 1e-18);
    }
}
