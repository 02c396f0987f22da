//! What every plot shares: the font of its text, its colours (a line palette and the viridis
//! map), padded axis ranges, line series with their legend, and the error of a failed drawing.

use crate::io::IoError;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

pub(super) const FONT: &str = "sans-serif";

/// Where a font is looked for when `$ABM_FENICSX_FONT` is not set.
const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Register a font for the plots' text once per process; whether one is available.
pub(super) fn font_available() -> bool {
    static FOUND: OnceLock<bool> = OnceLock::new();
    *FOUND.get_or_init(|| {
        let from_env = std::env::var_os("ABM_FENICSX_FONT").map(std::path::PathBuf::from);
        let candidates = from_env
            .into_iter()
            .chain(FONT_CANDIDATES.iter().map(std::path::PathBuf::from));
        for p in candidates {
            if let Ok(bytes) = std::fs::read(&p) {
                // registered once for the life of the process
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

/// The error of drawing `path`.
pub(super) fn plot_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> IoError + '_ {
    move |e| IoError::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Finite range of values with a little padding (never empty).
pub(super) fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (lo.abs() + hi.abs()).max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - d, hi + d);
    }
    let d = pad * (hi - lo);
    (lo - d, hi + d)
}

/// Line colours, in the order of the curves.
pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Viridis colour map, s in [0, 1].
pub(super) fn viridis(s: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 9] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.125, [71.0, 44.0, 122.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.375, [44.0, 114.0, 142.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.625, [40.0, 174.0, 128.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (0.875, [173.0, 220.0, 48.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS
        .iter()
        .position(|st| st.0 >= s)
        .unwrap_or(STOPS.len() - 1)
        .max(1);
    let (s0, c0) = STOPS[k - 1];
    let (s1, c1) = STOPS[k];
    let w = ((s - s0) / (s1 - s0)).clamp(0.0, 1.0);
    let ch = |i: usize| (c0[i] + w * (c1[i] - c0[i])).round() as u8;
    RGBColor(ch(0), ch(1), ch(2))
}

/// Line series (label, colour, points; non-finite points skipped) and, with `text`, a legend of
/// the labelled ones at `position` in a font of `size`.
pub(super) fn draw_lines<'a, 'c, 'b: 'c>(
    chart: &mut ChartContext<'c, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    lines: impl Iterator<Item = (&'a str, RGBColor, &'a [(f64, f64)])>,
    text: bool,
    position: SeriesLabelPosition,
    size: u32,
    path: &Path,
) -> Result<(), IoError> {
    let e = plot_err(path);
    let mut labelled = false;
    for (label, color, pts) in lines {
        let pts = pts
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let s = chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(&e)?;
        if text && !label.is_empty() {
            labelled = true;
            s.label(label.to_string()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(position)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, size))
            .draw()
            .map_err(&e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }
}
