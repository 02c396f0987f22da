//! PNG plots with `plotters` (bitmap backend, pure-Rust text through `ab_glyph`).
//!
//! - [`plot_stress_strain`]: σ_eng against strain, one or more curves (`plots/stress_strain.png`).
//! - [`plot_orientation`]: vertical / horizontal / diagonal counts (top panel) and N_dipole
//!   (bottom panel) against t, like the paper's Figs 10, 13, 16 (`plots/orientation.png`).
//! - [`plot_final`]: the deformed sheet, triangles at x + u filled by a colour map (viridis) of
//!   tr(C̄ − I₃), cells as red segments (`plots/final.png`).
//!
//! Text needs a TrueType font read at run time: `$ABM_FENICSX_FONT` if set, else DejaVu Sans
//! (Debian/Ubuntu package `fonts-dejavu-core`, `/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf`)
//! or a few other common locations. Without a font the plots are drawn without any text.

use super::timeseries::TimeseriesRow;
use super::vtu::Snapshot;
use super::IoError;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

const FONT: &str = "sans-serif";

/// Where a font is looked for when `$ABM_FENICSX_FONT` is not set.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Register a font for the plots' text once per process; whether one is available.
pub fn font_available() -> bool {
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

fn plot_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> IoError + '_ {
    move |e| IoError::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Finite range of values with a little padding (never empty).
fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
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

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Viridis colour map, s in [0, 1].
pub fn viridis(s: f64) -> RGBColor {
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

/// σ_eng against strain, one curve per series, legend when there is text and several curves.
pub fn plot_stress_strain(path: impl AsRef<Path>, curves: &[Series]) -> Result<(), IoError> {
    let path = path.as_ref();
    draw_stress_strain(path, curves, font_available())
}

fn draw_stress_strain(path: &Path, curves: &[Series], text: bool) -> Result<(), IoError> {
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

/// Orientation counts (top) and N_dipole (bottom) against t.
/// Line series (label, colour, points; non-finite points skipped) and, with `text`, a legend of
/// the labelled ones at `position` in a font of `size`.
fn draw_lines<'a, 'c, 'b: 'c>(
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

fn draw_orientation(path: &Path, rows: &[TimeseriesRow], text: bool) -> Result<(), IoError> {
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

/// The deformed sheet coloured by tr(C̄ − I₃) (flat grey when `snap.trc` is `None`), with the
/// cells as red segments between their deformed end points.
pub fn plot_final(path: impl AsRef<Path>, snap: &Snapshot, title: &str) -> Result<(), IoError> {
    let path = path.as_ref();
    draw_final(path, snap, title, font_available())
}

fn draw_final(path: &Path, snap: &Snapshot, title: &str, text: bool) -> Result<(), IoError> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::vtu::square_triangles;

    fn png_size(path: &Path) -> (u32, u32) {
        let b = std::fs::read(path).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n");
        let be = |o: usize| u32::from_be_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
        (be(16), be(20))
    }

    fn rows() -> Vec<TimeseriesRow> {
        (0..=200)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let v = (180.0 + 150.0 * (1.0 - (-t * 20.0).exp())) as usize;
                let h = (160.0 - 60.0 * (1.0 - (-t * 15.0).exp())) as usize;
                TimeseriesRow {
                    step: k,
                    t,
                    vertical: v,
                    horizontal: h,
                    diagonal: 500 - v - h,
                    n_dipole: 480.0 - 100.0 * (1.0 - (-t * 10.0).exp()),
                    ..TimeseriesRow::default()
                }
            })
            .collect()
    }

    #[allow(clippy::type_complexity)]
    fn sheet(
        n: usize,
    ) -> (
        Vec<[usize; 3]>,
        Vec<[f64; 2]>,
        Vec<f64>,
        Vec<([f64; 2], [f64; 2])>,
    ) {
        let tris = square_triangles(n);
        let m = n + 1;
        let mut u = Vec::new();
        let mut trc = Vec::new();
        for j in 0..m {
            for i in 0..m {
                let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
                u.push([-0.2 * (x - 0.5) * y, 0.5 * y]);
                trc.push(y * y + 0.1 * (6.0 * x).sin());
            }
        }
        let h = 1.0 / n as f64;
        let segs = vec![
            ([0.5, 0.5 - h], [0.5, 0.5 + h]),
            ([0.2 - h, 0.3], [0.2 + h, 0.3]),
            ([0.7 - h, 0.8 - h], [0.7 + h, 0.8 + h]),
            ([0.3 - h, 0.7 + h], [0.3 + h, 0.7 - h]),
        ];
        (tris, u, trc, segs)
    }

    #[test]
    fn plots_are_written_with_and_without_text() {
        let dir = crate::io::test_util::temp_dir("plots");
        let curves = vec![
            Series {
                label: "neo-Hooke".into(),
                points: (0..=50)
                    .map(|k| (k as f64 / 50.0, k as f64 / 50.0 * 1.2))
                    .collect(),
            },
            Series {
                label: "Gent".into(),
                points: (0..=50)
                    .map(|k| {
                        let e = k as f64 / 50.0;
                        (e, e * 1.2 + e.powi(4))
                    })
                    .collect(),
            },
        ];
        let (tris, u, trc, segs) = sheet(20);
        let snap = Snapshot {
            step: 5,
            t: 0.005,
            n: 20,
            triangles: &tris,
            u: &u,
            c: None,
            eta: None,
            p: None,
            trc: Some(&trc),
            segments: &segs,
        };
        let with_font = font_available();
        for text in [false, true] {
            if text && !with_font {
                continue;
            }
            let tag = if text { "text" } else { "plain" };
            let p = dir.join(format!("stress_strain_{tag}.png"));
            draw_stress_strain(&p, &curves, text).unwrap();
            assert_eq!(png_size(&p), (900, 650));
            let p = dir.join(format!("orientation_{tag}.png"));
            draw_orientation(&p, &rows(), text).unwrap();
            assert_eq!(png_size(&p), (900, 900));
            let p = dir.join(format!("final_{tag}.png"));
            draw_final(&p, &snap, "final state", text).unwrap();
            let (w, h) = png_size(&p);
            assert!(w > 300 && h > 300);
        }
        // degenerate inputs still give a picture
        draw_stress_strain(&dir.join("empty.png"), &[], false).unwrap();
        draw_orientation(&dir.join("one.png"), &rows()[..1], with_font).unwrap();
        let flat = Snapshot {
            trc: None,
            segments: &[],
            ..snap
        };
        draw_final(&dir.join("flat.png"), &flat, "", with_font).unwrap();
        if std::env::var_os("ABM_KEEP_PLOTS").is_none() {
            let _ = std::fs::remove_dir_all(dir);
        } else {
            eprintln!("plots kept in {}", dir.display());
        }
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }
}
