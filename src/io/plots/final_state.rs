//! The final-state picture (`plots/final.png`): the deformed sheet coloured by tr(C̄ − I₃) with
//! a colour bar, and the cells as red segments.

use super::style::{
    colour_bar, font_available, map_chart, map_layout, padded_range, plot_err, viridis, ColourBar,
    MapLayout,
};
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
    let MapLayout {
        size,
        bar_w,
        top_h,
        bottom_h,
    } = map_layout((x1 - x0, y1 - y0), text, 130, 100.0);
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

    let mut chart = map_chart(&main, (x0..x1, y0..y1), title, text, path)?;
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
        let span = hi - lo;
        let fmt = move |v: &f64| {
            if span >= 1e-2 && v.abs() < 1e4 {
                format!("{v:.3}")
            } else {
                format!("{v:.2e}")
            }
        };
        let bar_style = ColourBar {
            caption: "tr(C−I)",
            margins: (top_h + 10, bottom_h + 10),
            label_width: 75,
            text,
            map: viridis,
        };
        colour_bar(&bar, &bar_style, (lo, hi), &fmt, path)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}
