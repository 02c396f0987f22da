//! The ensemble plot (`DIR/plots/ensemble.png`): one column per combination of swept values;
//! top, the vertical / horizontal / diagonal counts, bottom, N_dipole, against t, each as the
//! mean over seeds with a band of ± one standard deviation (Figs 10, 13, 16 of the paper, over
//! an ensemble).

use super::style::{font_available, padded_range, plot_err, FONT, PALETTE};
use crate::io::{EnsembleRow, IoError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Width and height of one panel in pixels.
const PANEL: (u32, u32) = (600, 380);

/// (label, colour, points (t, mean, sd)) of one banded curve.
type Band = (&'static str, RGBColor, Vec<(f64, f64, f64)>);

/// Draw the ensemble plot of `rows` (`columns` are the aggregated columns of `ensemble.csv`).
pub fn plot_ensemble(path: &Path, columns: &[&str], rows: &[EnsembleRow]) -> Result<(), IoError> {
    let col = |name: &str| {
        columns
            .iter()
            .position(|c| *c == name)
            .ok_or_else(|| IoError::Data(format!("the ensemble has no column {name}")))
    };
    let (t, v, h, d, nd) = (
        col("t")?,
        col("vertical")?,
        col("horizontal")?,
        col("diagonal")?,
        col("n_dipole")?,
    );
    let mut labels: Vec<&str> = Vec::new();
    for r in rows {
        if !labels.contains(&r.combination.as_str()) {
            labels.push(&r.combination);
        }
    }
    if labels.is_empty() {
        return Err(IoError::Data("an ensemble without rows has no plot".into()));
    }
    let text = font_available();
    let e = plot_err(path);
    let width = PANEL.0 * labels.len() as u32;
    let root = BitMapBackend::new(path, (width, 2 * PANEL.1)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let columns_area = root.split_evenly((2, labels.len()));
    for (k, label) in labels.iter().enumerate() {
        let mine: Vec<&EnsembleRow> = rows.iter().filter(|r| r.combination == *label).collect();
        let band = |c: usize| -> Vec<(f64, f64, f64)> {
            mine.iter()
                .map(|r| {
                    (
                        r.stats[t].mean,
                        r.stats[c].mean,
                        r.stats[c].sd.unwrap_or(0.0),
                    )
                })
                .collect()
        };
        let n = mine.iter().map(|r| r.n).max().unwrap_or(0);
        let title = if label.is_empty() {
            format!("cell orientations ({n} seeds)")
        } else {
            format!("{label} ({n} seeds)")
        };
        let counts: Vec<Band> = vec![
            ("vertical", PALETTE[0], band(v)),
            ("horizontal", PALETTE[1], band(h)),
            ("diagonal", PALETTE[2], band(d)),
        ];
        panel(
            &columns_area[k],
            path,
            &title,
            "number of cells",
            &counts,
            text,
        )?;
        let dip: Vec<Band> = vec![("N_dipole", PALETTE[3], band(nd))];
        let area = &columns_area[labels.len() + k];
        panel(area, path, "effective dipole count", "N_dipole", &dip, text)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

fn panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    path: &Path,
    title: &str,
    ylabel: &str,
    bands: &[Band],
    text: bool,
) -> Result<(), IoError> {
    let e = plot_err(path);
    let all = || bands.iter().flat_map(|b| b.2.iter());
    let (x0, x1) = padded_range(all().map(|p| p.0), 0.0);
    let (y0, y1) = padded_range(all().flat_map(|p| [p.1 - p.2, p.1 + p.2]), 0.05);
    let mut b = ChartBuilder::on(area);
    b.margin(15).margin_right(30);
    if text {
        b.caption(title, (FONT, 18))
            .x_label_area_size(40)
            .y_label_area_size(60);
    }
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(&e)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("t").y_desc(ylabel).label_style((FONT, 14));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(&e)?;
    for (label, colour, points) in bands {
        let mut outline: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1 + p.2)).collect();
        outline.extend(points.iter().rev().map(|p| (p.0, p.1 - p.2)));
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                colour.mix(0.2).filled(),
            )))
            .map_err(&e)?;
        let line = chart
            .draw_series(LineSeries::new(
                points.iter().map(|p| (p.0, p.1)),
                colour.stroke_width(2),
            ))
            .map_err(&e)?;
        if text {
            let c = *colour;
            line.label(*label)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        }
    }
    if text {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(&e)?;
    }
    Ok(())
}
