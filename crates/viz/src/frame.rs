//! Particle frames: disks at true scale coloured by a field, walls, extra segments, colour bar.

use crate::colour::{viridis, Rgb};
use crate::{check_size, create_parent, draw_error, fonts, format_number, VizError, FONT};
use hfdem_record::{ParticleFrame, Recording, TEMPERATURE_FIELD};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A wall as drawn: its vertices in order, m.
pub type Polyline = Vec<(f64, f64)>;

/// A straight segment drawn over the particles in its own colour: the hook for bond cracks and
/// other line features of later stages (e.g. a crack as a short segment across the broken bond,
/// red for tensile and blue for shear failure).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColoredSegment {
    /// One end, m.
    pub a: (f64, f64),
    /// The other end, m.
    pub b: (f64, f64),
    /// Colour.
    pub colour: Rgb,
    /// Line width, pixels (>= 1).
    pub width_px: u32,
}

/// The fields every frame has: `(name, unit, meaning)`. Stage fields in
/// [`ParticleFrame::fields`] come after these: those of [`STAGE_FIELDS`] by their short names
/// with their units, any other by its own key (unit unknown, shown as `-`).
pub const BUILTIN_FIELDS: [(&str, &str, &str); 6] = [
    ("speed", "m/s", "|v|"),
    ("vx", "m/s", "velocity x"),
    ("vy", "m/s", "velocity y"),
    (
        "spin",
        "rad/s",
        "angular velocity (counter-clockwise positive)",
    ),
    ("angle", "rad", "rotation angle"),
    ("radius", "m", "radius"),
];

/// A per-particle field of a physics crate that frames carry when the recorded state had it
/// (in [`ParticleFrame::fields`], under `key`), known here by a short name and a unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageField {
    /// The name to colour by (`--field`), e.g. `temperature`.
    pub name: &'static str,
    /// Its key in [`ParticleFrame::fields`], e.g. `temperature_k`.
    pub key: &'static str,
    /// Its unit, e.g. `K`.
    pub unit: &'static str,
    /// What it is and which recordings have it (for the error when a recording has not).
    pub meaning: &'static str,
}

/// The stage fields with a name and unit of their own: the particles' temperatures (K,
/// `hfdem-thermal`).
pub const STAGE_FIELDS: [StageField; 1] = [StageField {
    name: "temperature",
    key: TEMPERATURE_FIELD,
    unit: "K",
    meaning: "particle temperatures, recorded when the state holds hfdem-thermal's ThermalState \
              (e.g. `cargo xtask run conduction-1d --record FILE.mcap`)",
}];

/// Every field name `frame` can be coloured by: the built-in ones, then its stage fields (by
/// their [`STAGE_FIELDS`] names where they have one).
pub fn field_names(frame: &ParticleFrame) -> Vec<String> {
    let stage = frame.fields.keys().map(|k| {
        STAGE_FIELDS
            .iter()
            .find(|f| f.key == k)
            .map_or_else(|| k.clone(), |f| f.name.to_string())
    });
    BUILTIN_FIELDS
        .iter()
        .map(|f| f.0.to_string())
        .chain(stage)
        .collect()
}

/// The values of `field` per particle and its unit (`-` when unknown). A [`STAGE_FIELDS`] name
/// (or key) the frame does not carry is [`VizError::NotRecorded`], any other unknown name
/// [`VizError::UnknownField`]; both list the valid names.
pub fn field_values(frame: &ParticleFrame, field: &str) -> Result<(Vec<f64>, String), VizError> {
    let known = STAGE_FIELDS
        .iter()
        .find(|f| f.name == field || f.key == field);
    let unit = BUILTIN_FIELDS
        .iter()
        .find(|f| f.0 == field)
        .map(|f| f.1)
        .or(known.map(|f| f.unit))
        .unwrap_or("-")
        .to_string();
    let v = match field {
        "speed" => frame
            .vx_m_s
            .iter()
            .zip(&frame.vy_m_s)
            .map(|(x, y)| x.hypot(*y))
            .collect(),
        "vx" => frame.vx_m_s.clone(),
        "vy" => frame.vy_m_s.clone(),
        "spin" => frame.spin_rad_s.clone(),
        "angle" => frame.angle_rad.clone(),
        "radius" => frame.radius_m.clone(),
        other => match frame.fields.get(known.map_or(other, |f| f.key)) {
            Some(v) => v.clone(),
            None => {
                return Err(match known {
                    Some(f) => VizError::NotRecorded {
                        field: other.into(),
                        key: f.key.into(),
                        meaning: f.meaning.into(),
                        valid: field_names(frame),
                    },
                    None => VizError::UnknownField {
                        field: other.into(),
                        valid: field_names(frame),
                    },
                })
            }
        },
    };
    Ok((v, unit))
}

/// Options of [`render_frame`].
#[derive(Debug, Clone, PartialEq)]
pub struct FrameOptions {
    /// Image size, pixels (at least 200 x 150).
    pub size: (u32, u32),
    /// Title above the picture; [`default_title`] when `None`.
    pub title: Option<String>,
    /// The region shown, `[x_min, x_max, y_min, y_max]` in m (widened to equal scale on both
    /// axes). `None`: the particles and walls together, or the particles with a margin of a few
    /// radii when the walls reach far beyond them (a long incline, a wide floor).
    pub view: Option<[f64; 4]>,
}

impl Default for FrameOptions {
    fn default() -> Self {
        Self {
            size: crate::DEFAULT_FRAME_SIZE,
            title: None,
            view: None,
        }
    }
}

/// What [`render_frame`] drew.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameInfo {
    /// The field the particles are coloured by.
    pub field: String,
    /// Its unit (`-` when unknown).
    pub unit: String,
    /// Smallest finite value (the bottom of the colour bar).
    pub min: f64,
    /// Largest finite value (the top of the colour bar).
    pub max: f64,
    /// The region shown, `[x_min, x_max, y_min, y_max]`, m.
    pub view: [f64; 4],
    /// Scale, pixels per metre (the same on both axes).
    pub px_per_m: f64,
}

/// `speed: run 0, step 1000, t = 1.2e-4 s, 2 particles`.
pub fn default_title(frame: &ParticleFrame, field: &str) -> String {
    let n = frame.x_m.len();
    format!(
        "{field}: run {}, step {}, t = {} s, {n} particle{}",
        frame.run,
        frame.step,
        format_number(frame.time_s),
        if n == 1 { "" } else { "s" }
    )
}

fn bbox(points: impl Iterator<Item = (f64, f64, f64)>) -> Option<[f64; 4]> {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut any = false;
    for (x, y, r) in points {
        if !(x.is_finite() && y.is_finite() && r.is_finite()) {
            continue;
        }
        any = true;
        b[0] = b[0].min(x - r);
        b[1] = b[1].max(x + r);
        b[2] = b[2].min(y - r);
        b[3] = b[3].max(y + r);
    }
    any.then_some(b)
}

fn union(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0].min(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].max(b[3]),
    ]
}

pub(crate) fn extent(b: [f64; 4]) -> f64 {
    (b[1] - b[0]).max(b[3] - b[2])
}

fn pad(b: [f64; 4], by: f64) -> [f64; 4] {
    [b[0] - by, b[1] + by, b[2] - by, b[3] + by]
}

/// The automatic view (see [`FrameOptions::view`]).
fn auto_view(frame: &ParticleFrame, walls: &[Polyline]) -> Option<[f64; 4]> {
    let n = frame
        .x_m
        .len()
        .min(frame.y_m.len())
        .min(frame.radius_m.len());
    let parts = bbox((0..n).map(|i| (frame.x_m[i], frame.y_m[i], frame.radius_m[i])));
    let rmax = frame
        .radius_m
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    let wall = bbox(walls.iter().flatten().map(|&(x, y)| (x, y, 0.0)));
    match (parts, wall) {
        (Some(p), Some(w)) => {
            let u = union(p, w);
            let near = pad(p, (4.0 * rmax).max(0.1 * extent(p)));
            if extent(u) > 8.0 * extent(near) {
                Some(near)
            } else {
                Some(pad(u, 0.02 * extent(u)))
            }
        }
        (Some(p), None) => Some(pad(p, (2.0 * rmax).max(0.05 * extent(p)))),
        (None, Some(w)) => Some(pad(w, 0.02 * extent(w))),
        (None, None) => None,
    }
}

/// Widens `v` about its centre so that `pw x ph` pixels show it at one scale; returns the view
/// and the scale in pixels per metre.
pub(crate) fn equal_scale(v: [f64; 4], pw: f64, ph: f64) -> ([f64; 4], f64) {
    let (cx, cy) = (0.5 * (v[0] + v[1]), 0.5 * (v[2] + v[3]));
    let min_extent = 1e-12_f64.max(1e-9 * cx.abs().max(cy.abs()));
    let w = (v[1] - v[0]).max(min_extent);
    let h = (v[3] - v[2]).max(min_extent);
    let s = (pw / w).min(ph / h);
    let (hw, hh) = (0.5 * pw / s, 0.5 * ph / s);
    ([cx - hw, cx + hw, cy - hh, cy + hh], s)
}

/// Clips the segment `a`-`b` to the rectangle `v` (Liang-Barsky); `None` when outside.
fn clip(a: (f64, f64), b: (f64, f64), v: [f64; 4]) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - v[0]),
        (dx, v[1] - a.0),
        (-dy, a.1 - v[2]),
        (dy, v[3] - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Renders `frame` to the PNG file `out`: particles at true scale coloured by `field`, `walls`
/// as dark lines, `lines` on top (see [`ColoredSegment`]), a colour bar with the field's range.
/// Fails before writing anything when `field` is unknown (the error lists the valid names).
pub fn render_frame(
    frame: &ParticleFrame,
    walls: &[Polyline],
    lines: &[ColoredSegment],
    field: &str,
    out: &Path,
    opts: &FrameOptions,
) -> Result<FrameInfo, VizError> {
    check_size(opts.size)?;
    let (values, unit) = field_values(frame, field)?;
    let n = values
        .len()
        .min(frame.x_m.len())
        .min(frame.y_m.len())
        .min(frame.radius_m.len());
    let view = opts
        .view
        .or_else(|| auto_view(frame, walls))
        .ok_or_else(|| {
            VizError::Empty("the frame has no particles and there are no walls".into())
        })?;
    let (min, max) = values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (min, max) = if min <= max { (min, max) } else { (0.0, 0.0) };
    let span = max - min;
    let flat = span <= 1e-12 * max.abs().max(min.abs());
    let t_of = |v: f64| {
        if flat {
            0.5
        } else {
            (v - min) / span
        }
    };

    fonts();
    create_parent(out)?;
    let de = |e: &dyn std::fmt::Display| draw_error(out, e);
    let (w, h) = opts.size;
    let root = BitMapBackend::new(out, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| de(&e))?;
    let title = opts
        .title
        .clone()
        .unwrap_or_else(|| default_title(frame, field));
    let body = root
        .titled(&title, (FONT, 18).into_font().color(&BLACK))
        .map_err(|e| de(&e))?;
    let bar_w = 170;
    let (main, _bar) = body.split_horizontally(w.saturating_sub(bar_w) as i32);

    // Length unit of the axes: mm below 10 cm of view, else m.
    let build = |v: [f64; 4]| {
        ChartBuilder::on(&main)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(78)
            .build_cartesian_2d(v[0]..v[1], v[2]..v[3])
    };
    let probe = build(view).map_err(|e| de(&e))?;
    let (xr, yr) = probe.plotting_area().get_pixel_range();
    drop(probe);
    let (pw, ph) = ((xr.end - xr.start) as f64, (yr.end - yr.start) as f64);
    let (view, s) = equal_scale(view, pw, ph);
    let mut chart = build(view).map_err(|e| de(&e))?;
    let (len_unit, len_scale) = if extent(view) < 0.1 {
        ("mm", 1e3)
    } else {
        ("m", 1.0)
    };
    // Ticks at zero come out as round-off (-1.4e-17): show them as 0.
    let tiny = 1e-9 * extent(view);
    let fmt_len = |v: &f64| format_number(if v.abs() < tiny { 0.0 } else { v * len_scale });
    chart
        .configure_mesh()
        .x_desc(format!("x [{len_unit}]"))
        .y_desc(format!("y [{len_unit}]"))
        .x_label_formatter(&fmt_len)
        .y_label_formatter(&fmt_len)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .max_light_lines(4)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| de(&e))?;

    // Particles: anti-aliased disks rasterised here (plotters' circles have integer radii).
    let (x0, y1) = (xr.start as f64, yr.start as f64);
    let to_px = |x: f64, y: f64| (x0 + (x - view[0]) * s, y1 + (view[3] - y) * s);
    // Rim and angle line: dark on light fills, light on dark ones.
    let contrast = |c: Rgb| {
        let luma = 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
        if luma < 80.0 {
            Rgb(235, 235, 235)
        } else {
            Rgb(25, 25, 25)
        }
    };
    #[allow(clippy::needless_range_loop)] // several arrays of one frame, indexed together
    for i in 0..n {
        let (x, y, r) = (frame.x_m[i], frame.y_m[i], frame.radius_m[i]);
        if !(x.is_finite() && y.is_finite() && r.is_finite() && r > 0.0) {
            continue;
        }
        let (cx, cy) = to_px(x, y);
        let rp = r * s;
        if cx + rp < xr.start as f64
            || cx - rp > xr.end as f64
            || cy + rp < yr.start as f64
            || cy - rp > yr.end as f64
        {
            continue;
        }
        let fill = viridis(t_of(values[i]));
        let rim = contrast(fill);
        let angle = frame.angle_rad.get(i).copied().unwrap_or(0.0);
        let (ux, uy) = (angle.cos(), -angle.sin());
        let ix0 = ((cx - rp - 1.0).floor() as i32).max(xr.start);
        let ix1 = ((cx + rp + 1.0).ceil() as i32).min(xr.end - 1);
        let iy0 = ((cy - rp - 1.0).floor() as i32).max(yr.start);
        let iy1 = ((cy + rp + 1.0).ceil() as i32).min(yr.end - 1);
        for iy in iy0..=iy1 {
            for ix in ix0..=ix1 {
                let (px, py) = (ix as f64 + 0.5 - cx, iy as f64 + 0.5 - cy);
                let d = px.hypot(py);
                let cover = if rp < 0.5 {
                    // Sub-pixel disk: its area as the pixel's alpha, at the nearest pixel only.
                    if px.abs() <= 0.5 && py.abs() <= 0.5 {
                        (std::f64::consts::PI * rp * rp).clamp(0.15, 1.0)
                    } else {
                        0.0
                    }
                } else {
                    (rp - d + 0.5).clamp(0.0, 1.0)
                };
                if cover <= 0.0 {
                    continue;
                }
                let mut c = fill;
                if rp >= 2.5 {
                    // A darker rim about 1 px wide separates touching particles.
                    let edge = (d - (rp - 1.2) + 0.5).clamp(0.0, 1.0);
                    c = c.mix(rim, 0.55 * edge);
                }
                if rp >= 5.0 {
                    // The rotation angle: a line from the centre to the rim.
                    let along = px * ux + py * uy;
                    if along > 0.0 && along < rp {
                        let off = (px * uy - py * ux).abs();
                        let on = (1.0 - off / 0.8).clamp(0.0, 1.0);
                        c = c.mix(rim, 0.6 * on);
                    }
                }
                root.draw_pixel((ix, iy), &RGBAColor(c.0, c.1, c.2, cover))
                    .map_err(|e| de(&e))?;
            }
        }
    }

    // Walls and extra segments, clipped to the view.
    let wall_style = RGBColor(30, 30, 30).stroke_width(2);
    for poly in walls {
        // Clipped pieces that continue one another are drawn as one path (clean joints).
        let mut paths: Vec<Vec<(f64, f64)>> = vec![];
        for pair in poly.windows(2) {
            if let Some((a, b)) = clip(pair[0], pair[1], view) {
                match paths.last_mut() {
                    Some(p) if p.last() == Some(&a) => p.push(b),
                    _ => paths.push(vec![a, b]),
                }
            }
        }
        chart
            .draw_series(paths.into_iter().map(|p| PathElement::new(p, wall_style)))
            .map_err(|e| de(&e))?;
    }
    for seg in lines {
        if let Some((a, b)) = clip(seg.a, seg.b, view) {
            let style = seg.colour.plotters().stroke_width(seg.width_px.max(1));
            chart
                .draw_series(std::iter::once(PathElement::new(vec![a, b], style)))
                .map_err(|e| de(&e))?;
        }
    }

    // Colour bar beside the plot, as tall as the plotting area.
    let bx0 = w as i32 - bar_w as i32 + 30;
    let bx1 = bx0 + 28;
    let (by0, by1) = (yr.start + 10, yr.end);
    let rows = (by1 - by0).max(2);
    for k in 0..rows {
        let t = 1.0 - k as f64 / (rows - 1) as f64;
        let c = viridis(if flat { 0.5 } else { t });
        root.draw(&Rectangle::new(
            [(bx0, by0 + k), (bx1, by0 + k + 1)],
            c.plotters().filled(),
        ))
        .map_err(|e| de(&e))?;
    }
    root.draw(&Rectangle::new(
        [(bx0, by0), (bx1, by1)],
        BLACK.stroke_width(1),
    ))
    .map_err(|e| de(&e))?;
    let label = (FONT, 14)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let ticks: Vec<(f64, i32)> = if flat {
        vec![(min, (by0 + by1) / 2)]
    } else {
        vec![(max, by0), (0.5 * (min + max), (by0 + by1) / 2), (min, by1)]
    };
    for (v, y) in ticks {
        root.draw(&PathElement::new(vec![(bx1, y), (bx1 + 5, y)], BLACK))
            .map_err(|e| de(&e))?;
        root.draw_text(&format_number(v), &label, (bx1 + 8, y))
            .map_err(|e| de(&e))?;
    }
    let head = (FONT, 15)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    let name = if unit == "-" {
        field.to_string()
    } else {
        format!("{field} [{unit}]")
    };
    root.draw_text(&name, &head, (bx0 - 12, by0 - 8))
        .map_err(|e| de(&e))?;
    root.present().map_err(|e| de(&e))?;
    Ok(FrameInfo {
        field: field.to_string(),
        unit,
        min,
        max,
        view,
        px_per_m: s,
    })
}

/// Which frame of a recording to show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameSelect {
    /// By index in the recording (0-based, over all sub-runs).
    Index(usize),
    /// The frame nearest to this time on the recording's time axis, s (sub-runs follow one
    /// another on it, see `hfdem-record`).
    Time(f64),
    /// The last frame.
    Last,
}

/// The index of the frame whose log time is nearest `t_s` (the earlier one on a tie).
pub fn nearest_frame(times_ns: &[u64], t_s: f64) -> usize {
    let mut best = (0, f64::INFINITY);
    for (k, &ns) in times_ns.iter().enumerate() {
        let d = (ns as f64 * 1e-9 - t_s).abs();
        if d < best.1 {
            best = (k, d);
        }
    }
    best.0
}

/// Resolves `sel` to a frame index of `rec`.
pub fn select_frame(rec: &Recording, sel: FrameSelect) -> Result<usize, VizError> {
    let count = rec.frames.len();
    if count == 0 {
        return Err(VizError::NoFrames);
    }
    match sel {
        FrameSelect::Index(k) if k < count => Ok(k),
        FrameSelect::Index(k) => Err(VizError::FrameOutOfRange {
            requested: k,
            count,
        }),
        FrameSelect::Time(t) if !t.is_finite() => Err(VizError::BadTime(t)),
        FrameSelect::Time(t) => Ok(nearest_frame(&rec.frame_times_ns, t)),
        FrameSelect::Last => Ok(count - 1),
    }
}

/// The walls of a `/scene` message (a Foxglove `SceneUpdate`): the line points of its entity
/// `walls`, one polyline per line primitive. Empty when the message has none.
pub fn walls_of_scene(scene: &serde_json::Value) -> Vec<Polyline> {
    let mut out = vec![];
    let Some(entities) = scene["entities"].as_array() else {
        return out;
    };
    for e in entities.iter().filter(|e| e["id"] == "walls") {
        for line in e["lines"].as_array().into_iter().flatten() {
            let pts: Polyline = line["points"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| Some((p["x"].as_f64()?, p["y"].as_f64()?)))
                .collect();
            if !pts.is_empty() {
                out.push(pts);
            }
        }
    }
    out
}

fn scene_time_ns(scene: &serde_json::Value) -> Option<u64> {
    let e = scene["entities"]
        .as_array()?
        .iter()
        .find(|e| e["id"] == "walls")?;
    Some(e["timestamp"]["sec"].as_u64()? * 1_000_000_000 + e["timestamp"]["nsec"].as_u64()?)
}

/// The walls at frame `k`: from the scene update written with it (one per frame), or, in a
/// recording where the counts differ, from the scene nearest in time.
pub fn walls_at(rec: &Recording, k: usize) -> Vec<Polyline> {
    if rec.scenes.len() == rec.frames.len() {
        return rec.scenes.get(k).map(walls_of_scene).unwrap_or_default();
    }
    let Some(&t) = rec.frame_times_ns.get(k) else {
        return vec![];
    };
    rec.scenes
        .iter()
        .filter_map(|s| Some((scene_time_ns(s)?.abs_diff(t), s)))
        .min_by_key(|x| x.0)
        .map(|(_, s)| walls_of_scene(s))
        .unwrap_or_default()
}

/// Renders frame `sel` of a recording with its walls; returns the frame index and what was drawn.
pub fn replay(
    rec: &Recording,
    sel: FrameSelect,
    field: &str,
    out: &Path,
    opts: &FrameOptions,
) -> Result<(usize, FrameInfo), VizError> {
    let k = select_frame(rec, sel)?;
    let walls = walls_at(rec, k);
    let info = render_frame(&rec.frames[k], &walls, &[], field, out, opts)?;
    Ok((k, info))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside_part() {
        let v = [0.0, 1.0, 0.0, 1.0];
        let (a, b) = clip((-1.0, 0.5), (2.0, 0.5), v).unwrap();
        assert_eq!((a, b), ((0.0, 0.5), (1.0, 0.5)));
        assert!(clip((-1.0, 2.0), (2.0, 2.0), v).is_none());
    }

    #[test]
    fn equal_scale_widens_the_short_side() {
        let (v, s) = equal_scale([0.0, 2.0, 0.0, 1.0], 400.0, 400.0);
        assert_eq!(s, 200.0);
        assert_eq!(v, [0.0, 2.0, -0.5, 1.5]);
    }

    #[test]
    fn nearest_frame_by_time() {
        assert_eq!(nearest_frame(&[0, 1_000, 2_000], 1.4e-6), 1);
        assert_eq!(nearest_frame(&[0, 1_000, 2_000], 9.0), 2);
        assert_eq!(nearest_frame(&[0, 1_000, 2_000], -1.0), 0);
    }
}
