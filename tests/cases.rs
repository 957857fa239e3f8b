//! The exact-reference study cases pass their tolerances (the long `gravity-packing` validation
//! runs in `cargo xtask run`, not here).

mod common;
use common::*;

fn passes(case: &str) {
    let s = run_with_threads(&load(case, &[]), 2);
    for m in &s.metrics {
        assert_ne!(
            m.pass,
            Some(false),
            "{case}: metric {} = {} vs reference {:?} (rel_error {:?} > tolerance {:?})",
            m.name,
            m.value,
            m.reference,
            m.rel_error,
            m.tolerance
        );
    }
    assert!(
        s.metrics.iter().any(|m| m.pass == Some(true)),
        "{case}: no checked metric"
    );
}

#[test]
fn restitution_dry_matches_exact_restitution() {
    passes("restitution-dry");
}

#[test]
fn collision_pair_conserves_momentum_and_balances_energy() {
    passes("collision-pair");
}

#[test]
fn rough_wall_slide_matches_sliding_and_rolling_accelerations() {
    passes("rough-wall-slide");
}

/// What leapfrog guarantees for the restitution-dry drop (a disk on a wall, linear spring of
/// stiffness `kn` and full dashpot of damping ratio `b`), in `eps = omega dt` with
/// `omega^2 = kn / m`, the impact speed `u` and gravity `g`. The case measures `e` from the
/// free flight before and after the contact, which leapfrog integrates exactly, so all of the
/// error comes from the contact:
///
/// - `b = 0`: while the spring is engaged leapfrog conserves `I = v_(n-1/2)^2 + omega^2 X_n
///   X_(n+1)` exactly (`X` the overlap coordinate from the spring's equilibrium under gravity),
///   and the free samples either side of first and last touch give `I = u^2 (1 - eps^2 s (1 -
///   s))` with `s` where touch falls within the step (plus `g dt / u` terms from gravity). So
///   `|e - 1| <= eps^2 / 8 + 2 g dt / u`: second order, but with a coefficient that depends on
///   where first and last touch fall within a step; the error at one step is *not* 16 times the
///   error at a quarter of it (over the ladder 0.032 .. 0.0005 the ratio for a 4x smaller step
///   scatters from about 10 to 120, for the same bound).
/// - `b > 0`: first order. The dashpot sees the half-step velocity `v_(n-1/2)`; the damped
///   recurrence then has `|z|^2 = 1 - 2 b eps` per step and gives `e_h / e - 1 =
///   -pi b^2 eps / (2 (1 - b^2)^(3/2))`. The dashpot force jumps at first and last touch, which
///   the step resolves only to within a step: up to `b eps` each, of either sign, depending on
///   where touch falls. Gravity during the contact shifts the exit by `delta = g / omega^2`
///   and costs `-2 b (1 + e) / e * g / (omega u)` against the reference (which has no gravity):
///   not a time-step error, it is what is left at the finest steps.
#[derive(Debug, Clone, Copy)]
struct DryDropModel {
    /// `sqrt(kn / m)` of the particle-wall contact, rad/s.
    omega_rad_s: f64,
    /// Impact speed `sqrt(2 g h)`, m/s.
    impact_speed_m_s: f64,
    /// Gravity, m/s^2.
    gravity_m_s2: f64,
}

impl DryDropModel {
    /// The model of a loaded restitution-dry scenario (the wall has the particle's material).
    fn of(l: &hfdem::scenario::LoadedScenario) -> Self {
        let sc = &l.scenario;
        let hfdem::scenario::Setup::RestitutionDry(setup) = &sc.setup else {
            panic!("not a restitution-dry scenario")
        };
        let kn = sc.material.mix(&sc.material).0;
        let m = setup
            .shape
            .mass_kg(setup.radius_m, sc.material.density_kg_m3);
        let g = sc.gravity_m_s2.length();
        Self {
            omega_rad_s: (kn / m).sqrt(),
            impact_speed_m_s: (2.0 * g * setup.drop_height_m).sqrt(),
            gravity_m_s2: g,
        }
    }

    /// Bound on `|e - 1|` without damping at step `dt`: `eps^2 / 8 + 2 g dt / u`.
    fn undamped_bound(&self, dt: f64) -> f64 {
        let eps = self.omega_rad_s * dt;
        eps * eps / 8.0 + 2.0 * self.gravity_m_s2 * dt / self.impact_speed_m_s
    }

    /// The relative error `e_h / e - 1` expected with damping ratio `b > 0` at step `dt`: the
    /// half-step dashpot's first-order term plus the gravity bias, and the half width of the
    /// band the two dashpot jumps (`2 b eps`, plus `eps^2` for the second-order rest) put
    /// around it.
    fn damped_error(&self, b: f64, dt: f64) -> (f64, f64) {
        let eps = self.omega_rad_s * dt;
        let e = (-std::f64::consts::PI * b / (1.0 - b * b).sqrt()).exp();
        let half_step = -std::f64::consts::PI * b * b * eps / (2.0 * (1.0 - b * b).powf(1.5));
        let gravity = -2.0 * b * (1.0 + e) / e * self.gravity_m_s2
            / (self.omega_rad_s * self.impact_speed_m_s);
        (half_step + gravity, 2.0 * b * eps + eps * eps)
    }
}

#[test]
fn restitution_error_follows_the_leapfrog_bounds_as_the_step_falls() {
    // The convergence claim of the scenario file, at two steps a factor 4 apart (each error well
    // above round-off: the smallest, e(0) at 0.001, is ~1e-9). Without damping the error must
    // stay within its second-order bound (16x tighter at the finer step), with damping within
    // the first-order band of DryDropModel (4x narrower). Where first touch falls within a step
    // decides where in its band an error lies, so the drop height is swept to put first touch
    // at PHASES evenly spread fractions of the coarse step (an odd count, so that they are
    // evenly spread within the fine step as well): the particle starts 0.05 r above the wall,
    // and raising the drop by dh brings first touch forward by 0.05 r g dh / u^3.
    const PHASES: usize = 5;
    const STEPS: [&str; 2] = ["0.004", "0.001"];
    let base = load("restitution-dry", &[]);
    let model = DryDropModel::of(&base);
    let hfdem::scenario::Setup::RestitutionDry(setup) = &base.scenario.setup else {
        unreachable!()
    };
    let run = |f: &str, h: f64| {
        let sets = [
            format!("time.safety_factor={f}"),
            format!("setup.drop_height_m={h}"),
        ];
        run_with_threads(&load("restitution-dry", &[&sets[0], &sets[1]]), 2)
    };
    let (h0, r, u, g) = (
        setup.drop_height_m,
        setup.radius_m,
        model.impact_speed_m_s,
        model.gravity_m_s2,
    );
    let first = run(STEPS[0], h0);
    let dh = first.dt_s * u.powi(3) / (g * 0.05 * r);
    let mut first = Some(first);
    for f in STEPS {
        // the worst |error - expected| / allowed over the phases, per damping ratio
        let mut worst = vec![0.0f64; setup.damping_ratios.len()];
        for k in 0..PHASES {
            let h = h0 + dh * k as f64 / PHASES as f64;
            let s = first.take().unwrap_or_else(|| run(f, h));
            for (q, &b) in setup.damping_ratios.iter().enumerate() {
                let m = metric(&s, &format!("e(beta={b})"));
                let err = m.value / m.reference.unwrap() - 1.0;
                let (expected, allowed) = if b == 0.0 {
                    (0.0, model.undamped_bound(s.dt_s))
                } else {
                    model.damped_error(b, s.dt_s)
                };
                assert!(
                    (err - expected).abs() <= allowed,
                    "safety factor {f}, drop height {h} m, b = {b}: e_h / e - 1 = {err:e}, \
                     expected {expected:e} +- {allowed:e}"
                );
                worst[q] = worst[q].max((err - expected).abs() / allowed);
            }
        }
        println!(
            "safety {f}: worst |e_h / e - 1 - expected| / allowed over {PHASES} phases, for b = \
             {:?}: {worst:.2?}",
            setup.damping_ratios
        );
    }
}

#[test]
fn restitution_wet_matches_the_film_theory_and_collapses() {
    passes("restitution-wet");
}

#[test]
fn restitution_wet_critical_stokes_number_follows_the_film_gap_ratio() {
    // St_c = L (1 + e_dry) / e_dry with L = 1 + ln(delta / h_min): a ten times larger h_min
    // (L = 3.30 instead of 5.61) must move the measured St_c with it
    let s = run_with_threads(
        &load(
            "restitution-wet",
            &[
                "setup.viscosities_pa_s=[0.025]",
                "setup.stokes_numbers=[2,5,8,10,15,20,50]",
                "setup.compare_at_stokes=[50]",
                "setup.min_gap_m=4e-6",
            ],
        ),
        2,
    );
    let m = s
        .metrics
        .iter()
        .find(|m| m.name.starts_with("St_c(mu=0.025) vs model theory"))
        .expect("the St_c metric");
    assert_eq!(m.pass, Some(true), "{m:?}");
    assert!((6.0..7.5).contains(&m.value), "{m:?}");
}

#[test]
fn two_sphere_collision_follows_the_particle_wall_curve() {
    // a reduced sweep (one viscosity, St from below St_c to 100) of the case's checks
    let s = run_with_threads(
        &load(
            "two-sphere-collision",
            &[
                "setup.viscosities_pa_s=[0.01, 0.025]",
                "setup.stokes_numbers=[8,10,12,15,50,100]",
                "setup.compare_at_stokes=[50,100]",
            ],
        ),
        2,
    );
    for m in &s.metrics {
        assert_ne!(m.pass, Some(false), "{m:?}");
    }
    assert!(
        s.metrics
            .iter()
            .filter(|m| m.name.contains("particle-wall theory") && m.pass == Some(true))
            .count()
            >= 4,
        "{:?}",
        s.metrics
    );
}

/// The value of the metric whose name starts with `name`.
fn metric<'a>(s: &'a hfdem::scenario::RunSummary, name: &str) -> &'a hfdem::scenario::Metric {
    s.metrics
        .iter()
        .find(|m| m.name.starts_with(name))
        .unwrap_or_else(|| panic!("no metric {name}: {:?}", s.metrics))
}

#[test]
fn restitution_wet_with_fluid_drag_loses_what_the_drag_takes_in_the_shell() {
    // Water (mu = 0.001 Pa s) at St = 100 and 1000 (impact at 0.42 and 4.2 m/s, Re = 340 and
    // 3400), without and with the fluid's drag (Schiller-Naumann and buoyancy).
    let sets = [
        "setup.viscosities_pa_s=[0.001]",
        "setup.stokes_numbers=[100, 1000]",
        "setup.compare_at_stokes=[100, 1000]",
        "setup.critical_stokes_iterations=0",
    ];
    let without = run_with_threads(&load("restitution-wet", &sets), 2);
    let mut with: Vec<&str> = sets.to_vec();
    with.push("setup.fluid_drag=true");
    let with = run_with_threads(&load("restitution-wet", &with), 2);
    // First-order estimate: crossing the shell (thickness delta) at speed v, the drag
    // k0 f(Re) v (k0 = 3 pi mu d / m) acts for delta / v, so it takes k0 f delta of the speed,
    // on the way in at v and out at e v: the rebound loses the fraction
    // k0 delta (f(Re_in) / v + f(Re_out) / (e v)) of itself. Left out: the drag during the
    // contact (2.6 us; at most k0 f t_c = 14 % of the estimate at St = 1000), the film's slowing
    // inside the shell, and second-order terms (L/St = 6 % at St = 100): 20 %.
    let (a, rho_p, mu, rho_f, delta) = (4e-4f64, 2650.0, 1e-3, 1000.0, 4e-5);
    let d = 2.0 * a;
    let m = 4.0 / 3.0 * std::f64::consts::PI * a.powi(3) * rho_p;
    let k0 = 3.0 * std::f64::consts::PI * mu * d / m;
    let f = |v: f64| {
        let re = rho_f * v * d / mu;
        (1.0 + 0.15 * re.powf(0.687)).max(0.44 * re / 24.0)
    };
    let e_dry = metric(&without, "e_dry (mean").value;
    for st in [100.0, 1000.0] {
        let name = format!("e/e_dry(St={st}) vs model theory");
        let (r0, r1) = (metric(&without, &name).value, metric(&with, &name).value);
        let v = st * 6.0 * std::f64::consts::PI * mu * a * a / m;
        let e = e_dry * r0;
        let estimate = k0 * delta * (f(v) / v + f(e * v) / (e * v));
        let loss = 1.0 - r1 / r0;
        assert!(
            (loss / estimate - 1.0).abs() < 0.2,
            "St = {st}: the drag lowers e/e_dry by {loss}, estimate {estimate}"
        );
        // judged without drag, shown with it
        assert!(metric(&without, &name).tolerance.is_some());
        assert!(metric(&with, &name).tolerance.is_none());
    }
    // The drag's share of the impact energy: with a = dv_in / v and b = dv_out / v the speeds it
    // takes on the way in and out, it removes about 2 a + 2 e b of the impact energy while the
    // rebound loses the fraction a + b / e of itself; so share / loss lies in [2 e^2, 2] to first
    // order (5 % either side for the second-order terms).
    for st in [100.0, 1000.0] {
        let share = metric(
            &with,
            &format!("drag work over a drop / impact kinetic energy (St={st}"),
        )
        .value;
        let name = format!("e/e_dry(St={st}) vs model theory");
        let r0 = metric(&without, &name).value;
        let loss = 1.0 - metric(&with, &name).value / r0;
        let e = e_dry * r0;
        let ratio = share / loss;
        assert!(
            ratio > 0.95 * 2.0 * e * e && ratio < 1.05 * 2.0,
            "St = {st}: share {share}, loss {loss}, e {e}"
        );
    }
    // the Schiller-Naumann terminal speed of the 0.8 mm sand grain in water (0.1259867 m/s,
    // solved on its own), and the impact Stokes number at it
    let v_t = metric(
        &with,
        "terminal settling speed (Schiller-Naumann, mu=0.001)",
    )
    .value;
    assert!((v_t - 0.1259867).abs() < 1e-6, "{v_t}");
    let st_t = metric(&with, "St of an impact at the terminal speed (mu=0.001)").value;
    assert!((st_t - 29.68).abs() < 0.01, "{st_t}");
    assert!(metric(&with, "largest |e from rebound height")
        .value
        .is_nan());
    for m in &with.metrics {
        assert_ne!(m.pass, Some(false), "{m:?}");
    }
}
