//! Stress–strain curves: [`Series`] and [`plot_stress_strain`] (`plots/stress_strain.png`).

use super::style::{draw_lines, font_available, padded_range, plot_err, FONT, PALETTE};
use crate::io::{IoError, TimeseriesRow};
use plotters::prelude::*;
use std::path::Path;

/// A named curve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// (strain, stress) of timeseries rows: a stress–strain curve.
    pub fn stress_strain(label: impl Into<String>, rows: &[TimeseriesRow]) -> Series {
        Series {
            label: label.into(),
            points: rows.iter().map(|r| (r.strain, r.stress)).collect(),
        }
    }
}

/// σ_eng against strain, one curve per series, legend when there is text and several curves.
pub fn plot_stress_strain(path: impl AsRef<Path>, curves: &[Series]) -> Result<(), IoError> {
    let path = path.as_ref();
    draw_stress_strain(path, curves, font_available())
}

pub(super) fn draw_stress_strain(
    path: &Path,
    curves: &[Series],
    text: bool,
) -> Result<(), IoError> {
    let e = plot_err(path);
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let (x0, x1) = padded_range(all().map(|p| p.0), 0.02);
    let (y0, y1) = padded_range(all().map(|p| p.1), 0.05);
    let mut b = ChartBuilder::on(&root);
    b.margin(20);
    if text {
        b.caption("engineering stress against strain", (FONT, 24))
            .x_label_area_size(50)
            .y_label_area_size(70);
    }
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(&e)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("strain ε")
            .y_desc("σ_eng")
            .label_style((FONT, 16));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(&e)?;
    let lines = curves
        .iter()
        .enumerate()
        .map(|(k, c)| (c.label.as_str(), PALETTE[k % PALETTE.len()], &c.points[..]));
    draw_lines(
        &mut chart,
        lines,
        text,
        SeriesLabelPosition::UpperLeft,
        16,
        path,
    )?;
    root.present().map_err(&e)?;
    Ok(())
}
