//! Frames and plots render to PNG files of the requested size.

use hfdem_viz::*;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hfdem-viz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn decoded_size(path: &std::path::Path) -> (u32, u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (img.width(), img.height())
}

/// A small frame: a 10 x 6 lattice of disks on a floor, spinning and moving.
fn lattice() -> (ParticleFrame, Vec<Polyline>) {
    let mut f = ParticleFrame {
        run: 0,
        step: 10,
        time_s: 1e-3,
        x_m: vec![],
        y_m: vec![],
        radius_m: vec![],
        vx_m_s: vec![],
        vy_m_s: vec![],
        spin_rad_s: vec![],
        angle_rad: vec![],
        fields: BTreeMap::new(),
    };
    for j in 0..6 {
        for i in 0..10 {
            let r = 1e-3 * (1.0 + 0.05 * ((i * 7 + j * 3) % 5) as f64);
            f.x_m.push(2.4e-3 * i as f64 + 1.2e-3 * (j % 2) as f64);
            f.y_m.push(1.3e-3 + 2.1e-3 * j as f64);
            f.radius_m.push(r);
            f.vx_m_s.push(0.1 * i as f64);
            f.vy_m_s.push(-0.05 * j as f64);
            f.spin_rad_s.push(10.0 * (i as f64 - 5.0));
            f.angle_rad.push(0.3 * i as f64);
        }
    }
    let n = f.x_m.len();
    f.fields
        .insert("pressure".into(), (0..n).map(|k| k as f64).collect());
    let walls = vec![
        vec![(-2e-3, 0.0), (26e-3, 0.0)],
        vec![(-2e-3, 0.0), (-2e-3, 15e-3)],
    ];
    (f, walls)
}

#[test]
fn a_frame_renders_at_the_requested_size() {
    let (f, walls) = lattice();
    let out = tmp("lattice.png");
    let crack = ColoredSegment {
        a: (2.4e-3, 1.3e-3),
        b: (4.8e-3, 1.3e-3),
        colour: Rgb(220, 30, 30),
        width_px: 3,
    };
    let opts = FrameOptions {
        size: (640, 480),
        ..Default::default()
    };
    let info = render_frame(&f, &walls, &[crack], "speed", &out, &opts).unwrap();
    assert_eq!(decoded_size(&out), (640, 480));
    assert_eq!(info.min, 0.0);
    assert!(info.max > 0.9);
    // Equal scale: the view's aspect ratio is the plotting area's.
    assert!(info.px_per_m > 1e3);
    // A stage field renders too.
    render_frame(&f, &walls, &[], "pressure", &tmp("pressure.png"), &opts).unwrap();
}

#[test]
fn an_unknown_field_lists_the_valid_ones_and_writes_nothing() {
    let (f, walls) = lattice();
    let out = tmp("never.png");
    let e = render_frame(&f, &walls, &[], "porosity", &out, &FrameOptions::default()).unwrap_err();
    assert!(matches!(e, VizError::UnknownField { .. }), "{e:?}");
    let msg = e.to_string();
    for name in ["speed", "spin", "radius", "pressure"] {
        assert!(msg.contains(name), "{msg}");
    }
    assert!(!out.exists());
}

#[test]
fn temperatures_render_in_kelvin_and_their_absence_names_the_fields_there_are() {
    let (mut f, walls) = lattice();
    let out = tmp("no-temperature.png");
    let e = render_frame(
        &f,
        &walls,
        &[],
        "temperature",
        &out,
        &FrameOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, VizError::NotRecorded { .. }), "{e:?}");
    let msg = e.to_string();
    for name in [
        "no `temperature`",
        "temperature_k",
        "ThermalState",
        "speed",
        "pressure",
    ] {
        assert!(msg.contains(name), "{msg}");
    }
    assert!(!out.exists());

    let n = f.x_m.len();
    let kelvin: Vec<f64> = (0..n).map(|k| 273.15 + k as f64).collect();
    f.fields
        .insert(hfdem_record::TEMPERATURE_FIELD.into(), kelvin.clone());
    let names = field_names(&f);
    assert!(names.contains(&"temperature".to_string()), "{names:?}");
    assert!(!names.contains(&"temperature_k".to_string()), "{names:?}");
    assert_eq!(f.temperatures_k(), Some(&kelvin[..]));
    let opts = FrameOptions {
        size: (640, 480),
        ..Default::default()
    };
    let out = tmp("temperature.png");
    let info = render_frame(&f, &walls, &[], "temperature", &out, &opts).unwrap();
    assert_eq!(decoded_size(&out), (640, 480));
    assert_eq!(
        (info.unit.as_str(), info.min, info.max),
        ("K", 273.15, 273.15 + (n - 1) as f64)
    );
    // the frame's key works too
    let (v, unit) = field_values(&f, "temperature_k").unwrap();
    assert_eq!((v, unit.as_str()), (kelvin, "K"));
}

#[test]
fn series_and_loglog_plots_render() {
    let ke: Vec<(f64, f64)> = (0..500)
        .map(|k| (k as f64 * 1e-3, (-(k as f64) / 50.0).exp()))
        .collect();
    let p = Plot::new(
        "kinetic energy",
        Axis::new("time", "s"),
        Axis::new("kinetic energy", "J").log(),
        vec![Curve::new("KE", ke)],
    );
    let out = tmp("series.png");
    plot_series(&p, &out).unwrap();
    assert_eq!(decoded_size(&out), DEFAULT_PLOT_SIZE);

    let a: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|&t| (t, 1e-2 / t))
        .collect();
    let b: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|&t| (t, 3e-3 / (t * t)))
        .collect();
    let p = Plot {
        size: (500, 400),
        ..Plot::new(
            "convergence",
            Axis::new("wall time", "s"),
            Axis::new("relative error", "-"),
            vec![
                Curve::new("a", a).styled(LineStyle::Markers),
                Curve::new("b", b).styled(LineStyle::Markers),
                Curve::new("slope -1", vec![(1.0, 1e-2), (8.0, 1.25e-3)]).styled(LineStyle::Dashed),
            ],
        )
    };
    let out = tmp("loglog.png");
    plot_loglog(&p, &out).unwrap();
    assert_eq!(decoded_size(&out), (500, 400));
}

#[test]
fn points_and_lines_on_a_log_x_axis_render() {
    // measured points of two curves (partly at the same places) against reference lines, x
    // logarithmic and y linear: the e(St) plot of the immersed cases
    let st: Vec<f64> = [1.0, 5.0, 10.0, 20.0, 50.0, 100.0, 1000.0].to_vec();
    let pts = |shift: f64| -> Vec<(f64, f64)> {
        st.iter()
            .map(|&s| (s, ((1.0 - 10.0 / s).max(0.0) + shift).min(1.0)))
            .collect()
    };
    let line: Vec<(f64, f64)> = (0..200)
        .map(|k| {
            let s = 10f64.powf(3.0 * k as f64 / 199.0);
            (s, (-35.0 / s).exp())
        })
        .collect();
    let p = Plot::new(
        "e(St)",
        Axis::new("St", "-").log(),
        Axis::new("e/e_dry", "-"),
        vec![
            Curve::new("exp(-35/St)", line),
            Curve::new("1 - 10/St", vec![(10.0, 0.0), (1000.0, 0.99)]).styled(LineStyle::Dashed),
            Curve::new("mu = 0.001", pts(0.0)).styled(LineStyle::Points),
            Curve::new("mu = 0.025", pts(0.01)).styled(LineStyle::Points),
        ],
    );
    let out = tmp("points-log-x.png");
    plot_series(&p, &out).unwrap();
    assert_eq!(decoded_size(&out), DEFAULT_PLOT_SIZE);
    // The markers are drawn: the first point curve's colour (Tableau 10 green, its third
    // non-dashed colour) appears in the image.
    let img = image::open(&out).unwrap().to_rgb8();
    let green = img.pixels().filter(|p| p.0 == [44, 160, 44]).count();
    // (7 markers of radius 5 px, about 550 pixels, besides the 6 px legend swatch, about 110)
    assert!(green > 300, "{green} green pixels");
}

#[test]
fn a_plot_without_finite_points_is_an_error() {
    let p = Plot::new(
        "empty",
        Axis::new("x", "m"),
        Axis::new("y", "m").log(),
        vec![Curve::new("zero", vec![(0.0, 0.0), (1.0, -1.0)])],
    );
    assert!(matches!(
        plot_series(&p, &tmp("empty.png")),
        Err(VizError::Empty(_))
    ));
}
