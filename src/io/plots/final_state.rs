//! The final-state picture (`plots/final.png`): the deformed sheet coloured by tr(C̄ − I₃) with
//! a colour bar, and the cells as red segments.

use super::style::{font_available, padded_range, plot_err, viridis, FONT};
use crate::io::{IoError, Snapshot};
use plotters::prelude::*;
use std::path::Path;

/// The deformed sheet coloured by tr(C̄ − I₃) (flat grey when `snap.trc` is `None`), with the
/// cells as red segments between their deformed end points.
pub fn plot_final(path: impl AsRef<Path>, snap: &Snapshot, title: &str) -> Result<(), IoError> {
    let path = path.as_ref();
    draw_final(path, snap, title, font_available())
}

pub(super) fn draw_final(
    path: &Path,
    snap: &Snapshot,
    title: &str,
    text: bool,
) -> Result<(), IoError> {
    snap.check()?;
    let e = plot_err(path);
    let nv = snap.num_vertices();
    let pos: Vec<(f64, f64)> = (0..nv)
        .map(|k| {
            let x = snap.vertex(k);
            (x[0] + snap.u[k][0], x[1] + snap.u[k][1])
        })
        .collect();
    let (x0, x1) = padded_range(pos.iter().map(|p| p.0), 0.03);
    let (y0, y1) = padded_range(pos.iter().map(|p| p.1), 0.03);
    // equal aspect: plot area about 800 px on its longer side
    let (bar_w, label_w, top_h, bottom_h) = if text {
        (130u32, 60u32, 50u32, 45u32)
    } else {
        (60, 10, 10, 10)
    };
    let scale = 800.0 / (x1 - x0).max(y1 - y0);
    let plot_w = ((x1 - x0) * scale).round().clamp(100.0, 1600.0) as u32;
    let plot_h = ((y1 - y0) * scale).round().clamp(100.0, 1600.0) as u32;
    let size = (
        plot_w + label_w + bar_w + 40,
        plot_h + top_h + bottom_h + 20,
    );
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (main, bar) = root.split_horizontally(size.0 - bar_w);

    let trc = snap.trc;
    let (lo, hi) = match trc {
        Some(v) => padded_range(v.iter().copied(), 0.0),
        None => (0.0, 1.0),
    };
    let color_of = |tri: &[usize; 3]| -> RGBColor {
        match trc {
            Some(v) => viridis(((v[tri[0]] + v[tri[1]] + v[tri[2]]) / 3.0 - lo) / (hi - lo)),
            None => RGBColor(190, 190, 190),
        }
    };

    let mut b = ChartBuilder::on(&main);
    b.margin(10);
    if text {
        b.caption(title, (FONT, 22))
            .x_label_area_size(35)
            .y_label_area_size(50);
    }
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(&e)?;
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh();
    if text {
        mesh.x_desc("x").y_desc("y").label_style((FONT, 14));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(&e)?;
    chart
        .draw_series(snap.triangles.iter().map(|t| {
            let c = color_of(t);
            Polygon::new(vec![pos[t[0]], pos[t[1]], pos[t[2]]], c.filled())
        }))
        .map_err(&e)?;
    let red = RGBColor(220, 20, 20);
    chart
        .draw_series(snap.segments.iter().map(|(a, b)| {
            let (ka, kb) = (snap.nearest_vertex(*a), snap.nearest_vertex(*b));
            let da = [a[0] - snap.vertex(ka)[0], a[1] - snap.vertex(ka)[1]];
            let db = [b[0] - snap.vertex(kb)[0], b[1] - snap.vertex(kb)[1]];
            PathElement::new(
                vec![
                    (pos[ka].0 + da[0], pos[ka].1 + da[1]),
                    (pos[kb].0 + db[0], pos[kb].1 + db[1]),
                ],
                red.stroke_width(2),
            )
        }))
        .map_err(&e)?;

    // colour bar
    if trc.is_some() {
        let mut b = ChartBuilder::on(&bar);
        b.margin_top(top_h + 10)
            .margin_bottom(bottom_h + 10)
            .margin_right(10);
        if text {
            b.y_label_area_size(0)
                .right_y_label_area_size(75)
                .caption("tr(C−I)", (FONT, 16));
        }
        let mut cb = b.build_cartesian_2d(0.0..1.0, lo..hi).map_err(&e)?;
        let k = 256;
        cb.draw_series((0..k).map(|i| {
            let s0 = i as f64 / k as f64;
            let s1 = (i + 1) as f64 / k as f64;
            Rectangle::new(
                [(0.0, lo + s0 * (hi - lo)), (1.0, lo + s1 * (hi - lo))],
                viridis(s0).filled(),
            )
        }))
        .map_err(&e)?;
        if text {
            let mut m = cb.configure_mesh();
            m.disable_mesh()
                .x_labels(0)
                .y_labels(6)
                .label_style((FONT, 14));
            let span = hi - lo;
            let fmt = move |v: &f64| {
                if span >= 1e-2 && v.abs() < 1e4 {
                    format!("{v:.3}")
                } else {
                    format!("{v:.2e}")
                }
            };
            m.y_label_formatter(&fmt);
            m.draw().map_err(&e)?;
        }
    }
    root.present().map_err(&e)?;
    Ok(())
}
