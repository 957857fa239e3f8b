//! # hfdem-viz: pictures of runs, as PNG files
//!
//! Renders three kinds of picture, all in pure Rust (plotters' bitmap backend, PNG through the
//! `image` crate, text with DejaVu Sans embedded in the binary through `ab_glyph`; no system fonts
//! and no C libraries):
//!
//! - **A particle frame** of a recorded run ([`render_frame`], [`replay`]): every particle as a
//!   filled, anti-aliased disk at its true radius (equal scale on both axes), coloured by a field
//!   (`speed`, `vx`, `vy`, `spin`, `angle`, `radius`, `temperature` in K when the recording
//!   carries the particles' temperatures ([`STAGE_FIELDS`]), or any other per-particle field a
//!   stage recorded in [`ParticleFrame::fields`]), with a thin darker rim and, when a disk is at
//!   least 5 px across its radius, a line from the centre to the rim at the particle's rotation
//!   angle; walls as dark lines (from the recording's `/scene` messages, [`walls_of_scene`]); a
//!   colour bar with the field's name, unit and labelled minimum, middle and maximum. Extra
//!   coloured segments ([`ColoredSegment`], e.g. bond cracks in later work) are drawn on top. A
//!   field the recording lacks is an error listing the fields it has.
//! - **A time series** ([`plot_series`]): one or more curves of y against x with axis labels and
//!   units, linear or logarithmic axes; each curve a line, a line with markers, a dashed grey
//!   reference, or markers only ([`LineStyle::Points`]: measured points against reference lines,
//!   e.g. the e(St) plot of the immersed cases).
//! - **A convergence plot** ([`plot_loglog`]): one line with markers per metric, both axes
//!   logarithmic, typically relative error against wall time, with dashed reference slopes.
//!
//! - **A specimen map** ([`render_map`]): disks, filled polygons (fluid domains) and coloured
//!   segments (cracks, principal stress directions) at equal scale, with a legend.
//!
//! Reads: [`ParticleFrame`]s and [`Recording`]s (from `hfdem-record`), plain data for the plots.
//! Writes: only the PNG file it is given.
#![warn(missing_docs)]

mod colour;
mod frame;
mod map;
mod plot;

pub use colour::{viridis, Rgb};
pub use frame::{
    default_title, field_names, field_values, nearest_frame, render_frame, replay, select_frame,
    walls_at, walls_of_scene, ColoredSegment, FrameInfo, FrameOptions, FrameSelect, Polyline,
    StageField, BUILTIN_FIELDS, STAGE_FIELDS,
};
pub use hfdem_record::{ParticleFrame, Recording};
pub use map::{render_map, MapScene};
pub use plot::{plot_loglog, plot_series, Axis, Corner, Curve, LineStyle, Plot};

/// Default size of a frame picture, pixels.
pub const DEFAULT_FRAME_SIZE: (u32, u32) = (1000, 800);
/// Default size of a plot, pixels.
pub const DEFAULT_PLOT_SIZE: (u32, u32) = (900, 600);
/// The font family every text is drawn with (DejaVu Sans, registered by [`fonts`]).
pub const FONT: &str = "sans-serif";

/// Errors of rendering.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VizError {
    /// The field to colour by does not exist in the frame.
    #[error("unknown field `{field}`; valid fields: {}", valid.join(", "))]
    UnknownField {
        /// The name asked for.
        field: String,
        /// The names the frame has.
        valid: Vec<String>,
    },
    /// A field the viewer knows ([`STAGE_FIELDS`]) that the recording does not carry.
    #[error("the recording has no `{field}` field: its frames carry no `{key}` ({meaning}); valid fields: {}", valid.join(", "))]
    NotRecorded {
        /// The name asked for.
        field: String,
        /// Its key in the frames' `fields`.
        key: String,
        /// What it is and which recordings have it.
        meaning: String,
        /// The names the frame has.
        valid: Vec<String>,
    },
    /// A frame index past the end of the recording.
    #[error("frame {requested} is out of range: the recording has {count} frames, valid frames 0..={}", count.saturating_sub(1))]
    FrameOutOfRange {
        /// The index asked for.
        requested: usize,
        /// Frames in the recording (>= 1).
        count: usize,
    },
    /// A time that is not a finite number.
    #[error("time {0} s is not a finite number")]
    BadTime(f64),
    /// The recording has no particle frame at all.
    #[error("the recording has no particle frames (/particles is empty)")]
    NoFrames,
    /// Nothing to draw (no particles, no finite point).
    #[error("nothing to plot: {0}")]
    Empty(String),
    /// An image size below the smallest that fits the axes and labels.
    #[error("image size {0}x{1} is too small; at least 200x150 pixels")]
    TooSmall(u32, u32),
    /// Drawing or writing the PNG failed.
    #[error("{path}: cannot draw or write the image: {message}")]
    Draw {
        /// The output file.
        path: String,
        /// The cause.
        message: String,
    },
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` family (once per process).
/// Every drawing function calls it; calling it again is free.
pub fn fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let regular = dejavu::sans::regular();
        let bold = dejavu::sans::bold();
        use plotters::style::FontStyle;
        // The embedded font is known to parse; a failure would show as missing text only.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, regular);
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, bold);
    });
}

fn check_size(size: (u32, u32)) -> Result<(), VizError> {
    if size.0 < 200 || size.1 < 150 {
        return Err(VizError::TooSmall(size.0, size.1));
    }
    Ok(())
}

fn draw_error(out: &std::path::Path, e: impl std::fmt::Display) -> VizError {
    VizError::Draw {
        path: out.display().to_string(),
        message: e.to_string(),
    }
}

fn create_parent(out: &std::path::Path) -> Result<(), VizError> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| draw_error(out, e))?;
    }
    Ok(())
}

/// A number for a label: plain with 4 significant digits in [1e-3, 1e4), else scientific.
pub fn format_number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.3e}");
        // 1.500e-5 -> 1.5e-5
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::format_number;

    #[test]
    fn numbers_are_short() {
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(1.5), "1.5");
        assert_eq!(format_number(1234.6), "1235");
        assert_eq!(format_number(0.0123456), "0.01235");
        assert_eq!(format_number(1.5e-5), "1.5e-5");
        assert_eq!(format_number(-2.0e7), "-2e7");
    }
}
