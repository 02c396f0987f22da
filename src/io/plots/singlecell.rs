//! The single-cell picture (`plots/singlecell.png`, like the paper's Fig. 21): in a window
//! around the cell, the deformed mesh's triangles at x + u filled by the concentration c on a
//! red–white–blue scale (red c = 0, white c̄, blue 2c̄), the mesh edges in thin grey, the cell as
//! a red segment between the displaced Gaussian centres; and the line profiles of u_x and c along
//! the cell's axis (`plots/singlecell_profiles.png`).

use super::style::{
    colour_bar, draw_lines, font_available, map_chart, map_layout, padded_range, plot_err,
    ColourBar, MapLayout,
};
use crate::io::{IoError, Snapshot};
use plotters::prelude::*;
use std::path::Path;

/// Red (s = 0) – white (½) – blue (1), the paper's `bwr_r`.
fn red_white_blue(s: f64) -> RGBColor {
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if s < 0.5 {
        let t = s / 0.5;
        RGBColor(
            lerp(180.0, 255.0, t),
            lerp(4.0, 255.0, t),
            lerp(38.0, 255.0, t),
        )
    } else {
        let t = (s - 0.5) / 0.5;
        RGBColor(
            lerp(255.0, 59.0, t),
            lerp(255.0, 76.0, t),
            lerp(255.0, 192.0, t),
        )
    }
}

/// The picture of the module docs: `window` = (x range, y range) in deformed coordinates,
/// `c_range` the concentrations at the ends of the colour scale, `cell` the displaced centres.
pub fn plot_singlecell(
    path: impl AsRef<Path>,
    snap: &Snapshot,
    window: ([f64; 2], [f64; 2]),
    c_range: (f64, f64),
    cell: ([f64; 2], [f64; 2]),
    title: &str,
) -> Result<(), IoError> {
    let path = path.as_ref();
    snap.check()?;
    let text = font_available();
    let e = plot_err(path);
    let pos: Vec<(f64, f64)> = (0..snap.num_vertices())
        .map(|k| {
            let x = snap.vertex(k);
            (x[0] + snap.u[k][0], x[1] + snap.u[k][1])
        })
        .collect();
    let ([x0, x1], [y0, y1]) = window;
    let MapLayout {
        size,
        bar_w,
        top_h,
        bottom_h,
    } = map_layout((x1 - x0, y1 - y0), text, 130, 700.0);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (main, bar) = root.split_horizontally(size.0 - bar_w);
    let (lo, hi) = c_range;
    let inside = |t: &[usize; 3]| {
        t.iter()
            .any(|&k| (x0..=x1).contains(&pos[k].0) && (y0..=y1).contains(&pos[k].1))
    };
    let mut chart = map_chart(&main, (x0..x1, y0..y1), title, text, path)?;
    let c = snap.c;
    chart
        .draw_series(snap.triangles.iter().filter(|t| inside(t)).map(|t| {
            let colour = match c {
                Some(c) => red_white_blue(((c[t[0]] + c[t[1]] + c[t[2]]) / 3.0 - lo) / (hi - lo)),
                None => RGBColor(220, 220, 220),
            };
            Polygon::new(vec![pos[t[0]], pos[t[1]], pos[t[2]]], colour.filled())
        }))
        .map_err(&e)?;
    let grey = RGBColor(90, 90, 90).mix(0.35);
    chart
        .draw_series(snap.triangles.iter().filter(|t| inside(t)).map(|t| {
            PathElement::new(
                vec![pos[t[0]], pos[t[1]], pos[t[2]], pos[t[0]]],
                grey.stroke_width(1),
            )
        }))
        .map_err(&e)?;
    let red = RGBColor(220, 20, 20);
    let (a, b) = cell;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(a[0], a[1]), (b[0], b[1])],
            red.stroke_width(4),
        )))
        .map_err(&e)?;
    chart
        .draw_series(
            [a, b]
                .into_iter()
                .map(|p| Circle::new((p[0], p[1]), 6, red.filled())),
        )
        .map_err(&e)?;
    if c.is_some() {
        let bar_style = ColourBar {
            caption: "c",
            margins: (top_h + 10, bottom_h + 10),
            label_width: 75,
            text,
            map: red_white_blue,
        };
        colour_bar(
            &bar,
            &bar_style,
            (lo, hi),
            &|v: &f64| format!("{v:.2}"),
            path,
        )?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// One line profile: its label and (coordinate, value) points.
pub type Profile<'a> = (&'a str, &'a [(f64, f64)]);

/// The line profiles of u_x (top panel) and c (bottom panel) against the coordinate along the
/// cell's axis, one curve per run (e.g. refined and coarse).
pub fn plot_profiles(
    path: impl AsRef<Path>,
    ux: &[Profile],
    c: &[Profile],
    axis: &str,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let text = font_available();
    let e = plot_err(path);
    let root = BitMapBackend::new(path, (900, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (top, bottom) = root.split_vertically(400);
    let colours = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
    ];
    for (area, lines, name) in [(&top, ux, "u_x"), (&bottom, c, "c")] {
        let xs = padded_range(lines.iter().flat_map(|l| l.1.iter().map(|p| p.0)), 0.0);
        let ys = padded_range(lines.iter().flat_map(|l| l.1.iter().map(|p| p.1)), 0.05);
        let mut b = ChartBuilder::on(area);
        b.margin(15);
        if text {
            b.x_label_area_size(40).y_label_area_size(80);
        }
        let mut chart = b.build_cartesian_2d(xs.0..xs.1, ys.0..ys.1).map_err(&e)?;
        if text {
            chart
                .configure_mesh()
                .x_desc(axis)
                .y_desc(name)
                .x_label_formatter(&|v| format!("{v:.3}"))
                .y_label_formatter(&|v| format!("{v:.3}"))
                .draw()
                .map_err(&e)?;
        }
        draw_lines(
            &mut chart,
            lines
                .iter()
                .zip(colours.iter().cycle())
                .map(|(l, &col)| (l.0, col, l.1)),
            text,
            SeriesLabelPosition::UpperRight,
            16,
            path,
        )?;
    }
    root.present().map_err(&e)?;
    Ok(())
}
