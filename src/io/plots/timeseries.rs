//! The orientation plot (`plots/orientation.png`): vertical / horizontal / diagonal counts
//! (top panel) and N_dipole (bottom panel) of the timeseries rows against t.

use super::style::{draw_lines, font_available, padded_range, plot_err, FONT, PALETTE};
use crate::io::{IoError, TimeseriesRow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Orientation counts (top) and N_dipole (bottom) against t.
pub fn plot_orientation(path: impl AsRef<Path>, rows: &[TimeseriesRow]) -> Result<(), IoError> {
    let path = path.as_ref();
    draw_orientation(path, rows, font_available())
}

/// (legend label, colour, points) of one curve in a panel.
type PanelCurve<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

fn panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    path: &Path,
    title: &str,
    ylabel: &str,
    curves: &[PanelCurve],
    integer_counts: bool,
    text: bool,
) -> Result<(), IoError> {
    let e = plot_err(path);
    let all = || curves.iter().flat_map(|c| c.2.iter());
    let (x0, x1) = padded_range(all().map(|p| p.0), 0.0);
    let (y0, y1) = padded_range(all().map(|p| p.1), 0.05);
    let mut b = ChartBuilder::on(area);
    // room on the right for the half of the last t label that sticks out
    b.margin(15).margin_right(30);
    if text {
        b.caption(title, (FONT, 20))
            .x_label_area_size(45)
            .y_label_area_size(70);
    }
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(&e)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("t").y_desc(ylabel).label_style((FONT, 15));
        if integer_counts {
            mesh.y_label_formatter(&|v| format!("{v:.0}"));
        }
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(&e)?;
    let lines = curves.iter().map(|(l, c, p)| (*l, *c, &p[..]));
    draw_lines(
        &mut chart,
        lines,
        text,
        SeriesLabelPosition::UpperRight,
        15,
        path,
    )?;
    Ok(())
}

pub(super) fn draw_orientation(
    path: &Path,
    rows: &[TimeseriesRow],
    text: bool,
) -> Result<(), IoError> {
    let e = plot_err(path);
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (top, bottom) = root.split_vertically(450);
    let series = |f: fn(&TimeseriesRow) -> f64| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (r.t, f(r))).collect()
    };
    panel(
        &top,
        path,
        "cell orientations",
        "number of cells",
        &[
            ("vertical", PALETTE[0], series(|r| r.vertical as f64)),
            ("horizontal", PALETTE[1], series(|r| r.horizontal as f64)),
            ("diagonal", PALETTE[2], series(|r| r.diagonal as f64)),
        ],
        true,
        text,
    )?;
    panel(
        &bottom,
        path,
        "effective dipole count",
        "N_dipole",
        &[("N_dipole", PALETTE[3], series(|r| r.n_dipole))],
        false,
        text,
    )?;
    root.present().map_err(&e)?;
    Ok(())
}
