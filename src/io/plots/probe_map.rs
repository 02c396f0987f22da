//! The probe map (`probe.png`, as the paper's Figs 17–20): at every probed position a square
//! coloured (viridis) by the minimum of def over the probed orientations, and a black segment
//! along the orientation that attains it (the argmin; ties go to the lower code), with a colour
//! bar.

use super::style::{
    colour_bar, font_available, map_chart, map_layout, padded_range, plot_err, viridis, ColourBar,
    MapLayout,
};
use crate::abm::Orientation;
use crate::io::{IoError, ProbeRow};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Per position (i, j): the smallest def over its rows and the orientation of that row.
pub fn probe_minima(rows: &[ProbeRow]) -> BTreeMap<(usize, usize), (f64, Orientation)> {
    let mut best: BTreeMap<(usize, usize), (f64, Orientation)> = BTreeMap::new();
    for r in rows {
        let e = best
            .entry((r.cell.i, r.cell.j))
            .or_insert((r.def, r.cell.orient));
        if r.def < e.0 || (r.def == e.0 && r.cell.orient < e.1) {
            *e = (r.def, r.cell.orient);
        }
    }
    best
}

/// Draw the map of `rows` on the lattice of `n` squares per side, positions `stride` lattice
/// steps apart.
pub fn plot_probe_map(
    path: impl AsRef<Path>,
    n: usize,
    stride: usize,
    rows: &[ProbeRow],
    title: &str,
) -> Result<(), IoError> {
    draw_probe_map(path.as_ref(), n, stride, rows, title, font_available())
}

pub(super) fn draw_probe_map(
    path: &Path,
    n: usize,
    stride: usize,
    rows: &[ProbeRow],
    title: &str,
    text: bool,
) -> Result<(), IoError> {
    let e = plot_err(path);
    let minima = probe_minima(rows);
    let h = 1.0 / n.max(1) as f64;
    let half = 0.5 * stride.max(1) as f64 * h;
    let coord = |(i, j): (usize, usize)| (i as f64 * h, j as f64 * h);
    let (x0, x1) = padded_range(
        minima
            .keys()
            .flat_map(|&p| [coord(p).0 - half, coord(p).0 + half]),
        0.0,
    );
    let (y0, y1) = padded_range(
        minima
            .keys()
            .flat_map(|&p| [coord(p).1 - half, coord(p).1 + half]),
        0.0,
    );
    let (lo, hi) = padded_range(minima.values().map(|v| v.0), 0.0);
    let MapLayout {
        size,
        bar_w,
        top_h,
        bottom_h,
    } = map_layout((x1 - x0, y1 - y0), text, 140, 200.0);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (main, bar) = root.split_horizontally(size.0 - bar_w);
    let mut chart = map_chart(&main, (x0..x1, y0..y1), title, text, path)?;
    let colour = |v: f64| viridis((v - lo) / (hi - lo));
    chart
        .draw_series(minima.iter().map(|(&p, &(v, _))| {
            let (x, y) = coord(p);
            Rectangle::new(
                [(x - half, y - half), (x + half, y + half)],
                colour(v).filled(),
            )
        }))
        .map_err(&e)?;
    // the argmin orientation, 0.8 of the square's side (diagonals as long as the others)
    let len = 0.8 * half;
    chart
        .draw_series(minima.iter().map(|(&p, &(_, o))| {
            let (x, y) = coord(p);
            let (di, dj) = o.offset();
            let norm = ((di * di + dj * dj) as f64).sqrt();
            let (dx, dy) = (len * di as f64 / norm, len * dj as f64 / norm);
            PathElement::new(
                vec![(x - dx, y - dy), (x + dx, y + dy)],
                BLACK.stroke_width(2),
            )
        }))
        .map_err(&e)?;

    let fmt = |v: &f64| format!("{v:.3e}");
    let bar_style = ColourBar {
        caption: "min def",
        margins: (top_h + 10, bottom_h + 10),
        label_width: 85,
        text,
        map: viridis,
    };
    colour_bar(&bar, &bar_style, (lo, hi), &fmt, path)?;
    root.present().map_err(&e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::abm::Cell;

    #[test]
    fn minima_pick_the_smallest_def_and_its_orientation() {
        let row = |i, o, def| ProbeRow {
            cell: Cell::new(i, 1, o),
            def,
            def_fixed: None,
        };
        let rows = vec![
            row(1, Orientation::Vertical, 3.0),
            row(1, Orientation::Horizontal, 2.0),
            row(1, Orientation::Diagonal, 2.5),
            row(2, Orientation::Vertical, 1.0),
            row(2, Orientation::Horizontal, 1.0),
        ];
        let m = probe_minima(&rows);
        assert_eq!(m[&(1, 1)], (2.0, Orientation::Horizontal));
        assert_eq!(m[&(2, 1)], (1.0, Orientation::Vertical));
        let dir = crate::io::test_util::temp_dir("probe_map");
        for text in [false, font_available()] {
            let p = dir.join(format!("probe_{text}.png"));
            draw_probe_map(&p, 4, 1, &rows, "probe", text).unwrap();
            assert!(std::fs::metadata(&p).unwrap().len() > 1000);
        }
        draw_probe_map(&dir.join("empty.png"), 4, 1, &[], "", false).unwrap();
        let _ = std::fs::remove_dir_all(dir);
    }
}
