//! Specimen maps: disks, filled polygons (fluid domains) and coloured segments (cracks,
//! stress directions) at true, equal scale, with a legend.

use crate::colour::Rgb;
use crate::frame::{equal_scale, extent, ColoredSegment};
use crate::{check_size, create_parent, draw_error, fonts, format_number, VizError, FONT};
use plotters::prelude::*;
use std::path::Path;

/// A map picture: drawn in the order polygons, disks, segments.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MapScene {
    /// Title.
    pub title: String,
    /// Disks `(x, y, r)` in m with their fill.
    pub disks: Vec<((f64, f64, f64), Rgb)>,
    /// Filled polygons (vertices in m).
    pub polygons: Vec<(Vec<(f64, f64)>, Rgb)>,
    /// Straight lines.
    pub segments: Vec<ColoredSegment>,
    /// Legend entries.
    pub legend: Vec<(String, Rgb)>,
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// Renders `scene` to the PNG `out` (`size` in pixels).
pub fn render_map(scene: &MapScene, out: &Path, size: (u32, u32)) -> Result<(), VizError> {
    check_size(size)?;
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for &((x, y, r), _) in &scene.disks {
        b = [
            b[0].min(x - r),
            b[1].max(x + r),
            b[2].min(y - r),
            b[3].max(y + r),
        ];
    }
    for (poly, _) in &scene.polygons {
        for &(x, y) in poly {
            b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
        }
    }
    if !(b[0] < b[1] && b[2] < b[3]) {
        return Err(VizError::Empty("the map has no disks or polygons".into()));
    }
    fonts();
    create_parent(out)?;
    let de = |e: &dyn std::fmt::Display| draw_error(out, e);
    let root = BitMapBackend::new(out, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| de(&e))?;
    let body = root
        .titled(&scene.title, (FONT, 18).into_font().color(&BLACK))
        .map_err(|e| de(&e))?;
    let legend_h = 26 * scene.legend.len().div_ceil(3).max(1) as u32;
    let (main, legend) = body.split_vertically(size.1.saturating_sub(legend_h + 30) as i32);
    let build = |v: [f64; 4]| {
        ChartBuilder::on(&main)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(v[0]..v[1], v[2]..v[3])
    };
    let probe = build(b).map_err(|e| de(&e))?;
    let (xr, yr) = probe.plotting_area().get_pixel_range();
    drop(probe);
    let (view, s) = equal_scale(b, (xr.end - xr.start) as f64, (yr.end - yr.start) as f64);
    let mut chart = build(view).map_err(|e| de(&e))?;
    let (unit, scale) = if extent(view) < 0.1 {
        ("mm", 1e3)
    } else {
        ("m", 1.0)
    };
    // Ticks at zero come out as round-off (-1.4e-17): show them as 0.
    let tiny = 1e-9 * extent(view);
    let fmt = |v: &f64| format_number(if v.abs() < tiny { 0.0 } else { v * scale });
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("x [{unit}]"))
        .y_desc(format!("y [{unit}]"))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(|e| de(&e))?;
    for (poly, c) in &scene.polygons {
        chart
            .draw_series(std::iter::once(Polygon::new(
                poly.clone(),
                rgb(*c).filled(),
            )))
            .map_err(|e| de(&e))?;
    }
    chart
        .draw_series(scene.disks.iter().map(|&((x, y, r), c)| {
            Circle::new((x, y), ((r * s).round() as i32).max(1), rgb(c).filled())
        }))
        .map_err(|e| de(&e))?;
    chart
        .draw_series(
            scene
                .disks
                .iter()
                .filter(|d| d.0 .2 * s >= 3.0)
                .map(|&((x, y, r), _)| {
                    Circle::new(
                        (x, y),
                        (r * s).round() as i32,
                        RGBColor(120, 120, 120).stroke_width(1),
                    )
                }),
        )
        .map_err(|e| de(&e))?;
    for s in &scene.segments {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![s.a, s.b],
                rgb(s.colour).stroke_width(s.width_px.max(1)),
            )))
            .map_err(|e| de(&e))?;
    }
    for (k, (label, c)) in scene.legend.iter().enumerate() {
        let (col, row) = ((k % 3) as i32, (k / 3) as i32);
        let x = 90 + col * (size.0 as i32 - 120) / 3;
        let y = 8 + row * 26;
        legend
            .draw(&Rectangle::new(
                [(x, y), (x + 22, y + 14)],
                rgb(*c).filled(),
            ))
            .map_err(|e| de(&e))?;
        legend
            .draw(&Text::new(
                label.clone(),
                (x + 30, y),
                (FONT, 14).into_font(),
            ))
            .map_err(|e| de(&e))?;
    }
    root.present().map_err(|e| de(&e))?;
    Ok(())
}
