//! The work-precision diagram of `abm-fenicsx precision` (`precision.png`): the error of each
//! solver variant against its seconds per ABM step, log-log, one curve per mode (the
//! tolerances of `converged` along one curve), as DifferentialEquations.jl draws them.

use super::style::{font_available, plot_err, FONT, PALETTE};
use crate::io::IoError;
use plotters::prelude::*;
use std::path::Path;

/// Errors below this are drawn on it (a log axis has no 0); the legend of the plot says so.
pub const ERROR_FLOOR: f64 = 1e-16;

/// One mode's points: (seconds per step, error), in order along the curve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WorkPrecision {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    (lo / 2.0, hi * 2.0)
}

/// The curves on log-log axes; `error_name` says what the error is (the y label).
pub fn plot_work_precision(
    path: impl AsRef<Path>,
    curves: &[WorkPrecision],
    error_name: &str,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let text = font_available();
    let e = plot_err(path);
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let pts = |c: &WorkPrecision| -> Vec<(f64, f64)> {
        c.points
            .iter()
            .filter(|p| p.0.is_finite() && p.0 > 0.0 && p.1.is_finite())
            .map(|&(s, err)| (s, err.max(ERROR_FLOOR)))
            .collect()
    };
    let all: Vec<(f64, f64)> = curves.iter().flat_map(pts).collect();
    let (x0, x1) = log_range(all.iter().map(|p| p.0));
    let (y0, y1) = log_range(all.iter().map(|p| p.1));
    let mut b = ChartBuilder::on(&root);
    b.margin(20);
    if text {
        b.caption("work-precision", (FONT, 24))
            .x_label_area_size(50)
            .y_label_area_size(80);
    }
    let mut chart = b
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(&e)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("seconds per ABM step")
            .y_desc(error_name)
            .x_labels(8)
            .y_labels(10)
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style((FONT, 16));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(&e)?;
    for (k, c) in curves.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let p = pts(c);
        let s = chart
            .draw_series(LineSeries::new(p.clone(), color.stroke_width(2)))
            .map_err(&e)?;
        if text {
            s.label(c.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
        chart
            .draw_series(p.iter().map(|&q| Circle::new(q, 5, color.filled())))
            .map_err(&e)?;
    }
    if text {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 16))
            .draw()
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}
