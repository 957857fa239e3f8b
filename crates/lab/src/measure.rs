//! The measurements: on a load curve (chord modulus and Poisson's ratio), over seeds (mean and
//! scatter, least-squares line, Mohr-Coulomb envelope), on a crack pattern (principal axis,
//! extents, arms around a borehole, tip speed) and on the particles' stresses.

use crate::procedures::LoadPoint;
use hfdem_core::{Crack, DVec2, State};

/// The chord between 25 % and 50 % of the peak of `stress - offset` on the rising curve:
/// `(d stress / d axial, d lateral / d axial)`.
pub fn chord(curve: &[LoadPoint], peak: f64, offset: f64) -> (f64, f64) {
    let top = peak - offset;
    let at = |frac: f64| -> Option<LoadPoint> {
        let level = frac * top;
        for w in curve.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (sa, sb) = (a.axial_stress_pa - offset, b.axial_stress_pa - offset);
            if sa < level && sb >= level {
                let f = (level - sa) / (sb - sa);
                return Some(LoadPoint {
                    axial_strain: a.axial_strain + f * (b.axial_strain - a.axial_strain),
                    axial_stress_pa: level + offset,
                    lateral_strain: a.lateral_strain + f * (b.lateral_strain - a.lateral_strain),
                    cracks: a.cracks,
                });
            }
        }
        None
    };
    match (at(0.25), at(0.5)) {
        (Some(a), Some(b)) if b.axial_strain > a.axial_strain => {
            let de = b.axial_strain - a.axial_strain;
            (
                (b.axial_stress_pa - a.axial_stress_pa) / de,
                (b.lateral_strain - a.lateral_strain) / de,
            )
        }
        _ => (f64::NAN, f64::NAN),
    }
}

/// Mean and sample standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// Least-squares line `y = a + b x`: `(a, b)`.
pub fn fit_line(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let b = sxy / sxx;
    (my - b * mx, b)
}

/// Coefficient of determination `R^2 = 1 - SS_res / SS_tot` of the line `y = a + b x` on the
/// points (1: every point on the line; NaN when all `y` are equal).
pub fn r_squared(x: &[f64], y: &[f64], (a, b): (f64, f64)) -> f64 {
    let my = y.iter().sum::<f64>() / y.len() as f64;
    let ss_res: f64 = x.iter().zip(y).map(|(u, v)| (v - a - b * u).powi(2)).sum();
    let ss_tot: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    1.0 - ss_res / ss_tot
}

/// Mohr-Coulomb friction angle (degrees) and cohesion (Pa) from the fit `sigma_1 = c0 + q s3`.
pub fn mohr_coulomb(c0: f64, q: f64) -> (f64, f64) {
    let sin_phi = (q - 1.0) / (q + 1.0);
    let phi = sin_phi.asin();
    (phi.to_degrees(), c0 * (1.0 - sin_phi) / (2.0 * phi.cos()))
}

/// The crack cloud's principal axis (unit vector), its mean location, and the angle between the
/// axis and the vertical (sigma_max), degrees, from the covariance of the crack locations about
/// their mean.
pub fn crack_axis(cracks: &[Crack]) -> Option<(DVec2, DVec2, f64)> {
    if cracks.len() < 3 {
        return None;
    }
    let mean = cracks.iter().map(|c| c.location_m).sum::<DVec2>() / cracks.len() as f64;
    let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
    for c in cracks {
        let d = c.location_m - mean;
        cxx += d.x * d.x;
        cyy += d.y * d.y;
        cxy += d.x * d.y;
    }
    let phi = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let axis = DVec2::new(phi.cos(), phi.sin());
    let to_vertical = axis.y.abs().min(1.0).acos().to_degrees();
    Some((axis, mean, to_vertical))
}

/// Smallest and largest projection on `axis` (from `centre`) of the `points` within `band` of
/// the axis line; `None` without such points.
fn projected_range(
    points: impl Iterator<Item = DVec2>,
    centre: DVec2,
    axis: DVec2,
    band: f64,
) -> Option<(f64, f64)> {
    let normal = DVec2::new(-axis.y, axis.x);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        let d = p - centre;
        if d.dot(normal).abs() <= band {
            let s = d.dot(axis);
            lo = lo.min(s);
            hi = hi.max(s);
        }
    }
    (hi >= lo).then_some((lo, hi))
}

/// Tip-to-tip extent of points along `axis` through `centre`, taking only the points within
/// `band` of the axis line; the centre counts as a point (a one-sided cloud measures from it).
pub fn extent_along(
    points: impl Iterator<Item = DVec2>,
    centre: DVec2,
    axis: DVec2,
    band: f64,
) -> f64 {
    projected_range(points, centre, axis, band).map_or(0.0, |(lo, hi)| hi.max(0.0) - lo.min(0.0))
}

/// Extent along `axis` of the `points` within `band` of the line through `centre`: largest
/// minus smallest projection (0 without points). Unlike [`extent_along`], the centre itself is
/// not counted: a wet zone on one side of the crack cloud's mean measures its own length.
pub fn span_along(
    points: impl Iterator<Item = DVec2>,
    centre: DVec2,
    axis: DVec2,
    band: f64,
) -> f64 {
    projected_range(points, centre, axis, band).map_or(0.0, |(lo, hi)| hi - lo)
}

/// Arms of the crack pattern around the borehole: contiguous groups of 15-degree sectors
/// (beyond `r_min` from the centre) holding at least `min_cracks` cracks each. A single straight
/// fracture has 2; branching near the borehole gives more.
pub fn arms(cracks: &[Crack], centre: DVec2, r_min: f64, min_cracks: usize) -> usize {
    const BINS: usize = 24;
    let mut count = [0usize; BINS];
    for c in cracks {
        let d = c.location_m - centre;
        if d.length() > r_min {
            let a = d.y.atan2(d.x).rem_euclid(std::f64::consts::TAU);
            count[((a / std::f64::consts::TAU * BINS as f64) as usize).min(BINS - 1)] += 1;
        }
    }
    let full: Vec<bool> = count.iter().map(|&n| n >= min_cracks).collect();
    if full.iter().all(|&f| f) {
        return 1;
    }
    (0..BINS)
        .filter(|&k| full[k] && !full[(k + BINS - 1) % BINS])
        .count()
}

/// Propagation speed of the fracture tip: the farthest crack from the centre as a function of
/// time, between the times it passes 25 % and 75 % of its final distance, m/s (NaN when it does
/// not).
pub fn tip_speed(cracks: &[Crack], centre: DVec2) -> f64 {
    let mut tip = Vec::with_capacity(cracks.len());
    let mut far = 0.0f64;
    for c in cracks {
        far = far.max((c.location_m - centre).length());
        tip.push((c.time_s, far));
    }
    let cross = |level: f64| tip.iter().find(|p| p.1 >= level).map(|p| p.0);
    match (cross(0.25 * far), cross(0.75 * far)) {
        (Some(a), Some(b)) if b > a => 0.5 * far / (b - a),
        _ => f64::NAN,
    }
}

/// The mean stress of each particle from its contact and bond forces,
/// `sigma = (1 / A) sum_c (x_c - x_p) (x) f_c` (tension positive; `A = pi R^2 t`), as
/// `[sxx, syy, sxy]`. Wall contacts are not in the shared contact list and are left out.
pub fn particle_stresses(state: &State) -> Vec<[f64; 3]> {
    let p = &state.particles;
    let mut s = vec![[0.0f64; 3]; p.len()];
    let mut add = |i: usize, j: usize, f_on_j: DVec2| {
        let d = p.position[j] - p.position[i];
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let xc = p.position[i] + d * (ri / (ri + rj));
        for (k, f) in [(i, -f_on_j), (j, f_on_j)] {
            let r = xc - p.position[k];
            let a = std::f64::consts::PI * p.radius[k] * p.radius[k];
            s[k][0] += r.x * f.x / a;
            s[k][1] += r.y * f.y / a;
            s[k][2] += 0.5 * (r.x * f.y + r.y * f.x) / a;
        }
    };
    let c = &state.contacts;
    for k in 0..c.len() {
        if c.overlap_m[k] > 0.0 {
            add(c.i[k] as usize, c.j[k] as usize, c.force_on_j_n[k]);
        }
    }
    let b = &state.bonds;
    for k in 0..b.len() {
        if b.intact[k] {
            add(b.i[k] as usize, b.j[k] as usize, b.force_on_j_n[k]);
        }
    }
    s
}

/// The most compressive principal stress (compression positive) and its direction (unit) of a
/// `[sxx, syy, sxy]` tensor given tension positive.
pub fn most_compressive(t: [f64; 3]) -> (f64, DVec2) {
    let (sxx, syy, sxy) = (t[0], t[1], t[2]);
    let m = 0.5 * (sxx + syy);
    let r = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    let theta_max = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let theta = theta_max + std::f64::consts::FRAC_PI_2;
    (-(m - r), DVec2::new(theta.cos(), theta.sin()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r_squared_is_one_on_a_line_and_falls_with_scatter() {
        let x = [1.0, 5.0, 10.0];
        let y: Vec<f64> = x.iter().map(|v| 40.0 + 4.0 * v).collect();
        let fit = fit_line(&x, &y);
        assert!((r_squared(&x, &y, fit) - 1.0).abs() < 1e-12);
        let y = [44.0, 70.0, 70.0];
        let fit = fit_line(&x, &y);
        let r2 = r_squared(&x, &y, fit);
        assert!(r2 > 0.0 && r2 < 0.9, "{r2}");
    }

    fn crack(x: f64, y: f64, t: f64) -> Crack {
        Crack::tensile(DVec2::new(x, y), 1e-3, t, [0, 1])
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    #[test]
    fn chord_of_a_linear_curve_is_its_slope_and_lateral_ratio() {
        // sigma = E eps, lateral = 0.25 eps, up to a peak at eps = 1e-3
        let e = 10e9;
        let curve: Vec<LoadPoint> = (0..=10)
            .map(|k| {
                let eps = 1e-4 * k as f64;
                LoadPoint {
                    axial_strain: eps,
                    axial_stress_pa: e * eps,
                    lateral_strain: 0.25 * eps,
                    cracks: 0,
                }
            })
            .collect();
        let (young, nu) = chord(&curve, e * 1e-3, 0.0);
        assert!(close(young, e, 1e-9), "{young}");
        assert!(close(nu, 0.25, 1e-9), "{nu}");
        // with a confinement offset the deviator's chord is the same slope
        let shifted: Vec<LoadPoint> = curve
            .iter()
            .map(|p| LoadPoint {
                axial_stress_pa: p.axial_stress_pa + 2e6,
                ..*p
            })
            .collect();
        let (young, _) = chord(&shifted, e * 1e-3 + 2e6, 2e6);
        assert!(close(young, e, 1e-9), "{young}");
        // a curve that never reaches 25 % of the peak has no chord
        assert!(chord(&curve[..2], 1e9, 0.0).0.is_nan());
    }

    #[test]
    fn mean_and_sample_standard_deviation() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!(close(s, (5.0f64 / 3.0).sqrt(), 1e-15), "{s}");
        assert_eq!(mean_std(&[7.0]), (7.0, 0.0));
    }

    #[test]
    fn fit_line_recovers_an_exact_line() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y: Vec<f64> = x.iter().map(|x| 1.0 + 2.0 * x).collect();
        let (a, b) = fit_line(&x, &y);
        assert!(close(a, 1.0, 1e-12) && close(b, 2.0, 1e-12), "{a} {b}");
    }

    #[test]
    fn mohr_coulomb_of_a_30_degree_envelope() {
        // phi = 30 deg: q = (1 + 1/2) / (1 - 1/2) = 3, c = C0 (1 - 1/2) / (2 cos 30)
        let (phi, c) = mohr_coulomb(10e6, 3.0);
        assert!(close(phi, 30.0, 1e-12), "{phi}");
        assert!(
            close(c, 10e6 * 0.5 / (2.0 * 30f64.to_radians().cos()), 1e-12),
            "{c}"
        );
    }

    #[test]
    fn crack_axis_of_a_vertical_and_a_horizontal_line() {
        let vertical: Vec<Crack> = (-3..=3).map(|k| crack(1.0, k as f64, 0.0)).collect();
        let (axis, mean, to_vertical) = crack_axis(&vertical).expect("seven cracks");
        assert!(
            axis.x.abs() < 1e-12 && close(axis.y.abs(), 1.0, 1e-12),
            "{axis}"
        );
        assert!((mean - DVec2::new(1.0, 0.0)).length() < 1e-12);
        assert!(to_vertical.abs() < 1e-6, "{to_vertical}");
        let horizontal: Vec<Crack> = (-3..=3).map(|k| crack(k as f64, 0.0, 0.0)).collect();
        let (_, _, to_vertical) = crack_axis(&horizontal).expect("seven cracks");
        assert!(close(to_vertical, 90.0, 1e-12), "{to_vertical}");
        assert!(crack_axis(&vertical[..2]).is_none());
    }

    #[test]
    fn extent_along_an_axis_within_a_band() {
        let pts = [
            DVec2::new(0.0, -2.0),
            DVec2::new(0.1, 3.0),
            DVec2::new(5.0, 10.0), // outside the band
        ];
        let e = extent_along(pts.into_iter(), DVec2::ZERO, DVec2::Y, 0.5);
        assert!(close(e, 5.0, 1e-12), "{e}");
    }

    #[test]
    fn arms_count_the_groups_of_sectors() {
        // a straight vertical fracture through the centre: two arms
        let mut cracks: Vec<Crack> = (2..6)
            .flat_map(|r| [crack(0.01, r as f64, 0.0), crack(-0.01, -(r as f64), 0.0)])
            .collect();
        assert_eq!(arms(&cracks, DVec2::ZERO, 1.0, 3), 2);
        // a third branch to the right
        cracks.extend((2..6).map(|r| crack(r as f64, 0.01, 0.0)));
        assert_eq!(arms(&cracks, DVec2::ZERO, 1.0, 3), 3);
        // the ones within r_min do not count
        assert_eq!(arms(&cracks, DVec2::ZERO, 10.0, 3), 0);
    }

    #[test]
    fn tip_speed_of_a_steady_tip() {
        // the tip moves 1 m/s: at distance k at time k
        let cracks: Vec<Crack> = (1..=8).map(|k| crack(k as f64, 0.0, k as f64)).collect();
        let v = tip_speed(&cracks, DVec2::ZERO);
        assert!(close(v, 1.0, 1e-12), "{v}");
    }

    #[test]
    fn most_compressive_of_principal_and_rotated_tensors() {
        // tension positive: -3 on x, -1 on y -> 3 along x
        let (s, d) = most_compressive([-3.0, -1.0, 0.0]);
        assert!(close(s, 3.0, 1e-12), "{s}");
        assert!(close(d.x.abs(), 1.0, 1e-12) && d.y.abs() < 1e-12, "{d}");
        let (s, d) = most_compressive([-1.0, -3.0, 0.0]);
        assert!(close(s, 3.0, 1e-12), "{s}");
        assert!(close(d.y.abs(), 1.0, 1e-12) && d.x.abs() < 1e-12, "{d}");
        // pure shear sxy = 1: principal -1 along (1, -1) / sqrt 2
        let (s, d) = most_compressive([0.0, 0.0, 1.0]);
        assert!(close(s, 1.0, 1e-12), "{s}");
        assert!(close(d.x * d.y, -0.5, 1e-12), "{d}");
    }
}
