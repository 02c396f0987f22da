//! ParaView output: VTK XML UnstructuredGrid files (ASCII) and `.pvd` collections.
//!
//! Each snapshot writes two files under `fields/`:
//! - `fields/step_NNNNNN.vtu`: the reference mesh, points (x, y, 0) at the vertices
//!   k = j (n+1) + i, (x, y) = (i/n, j/n), triangles (VTK_TRIANGLE), point data `u` (3
//!   components, z = 0) and, where given, `c`, `eta`, `p`, `trC` (tr(C̄ − I₃)); field data
//!   `TimeValue` and `step`. Use *Warp By Vector* on `u` to see the deformed sheet.
//! - `fields/cells_NNNNNN.vtu`: the cells as segments x̂ − d → x̂ + d (VTK_LINE) in reference
//!   coordinates, point data `u` at the segment end points (they are mesh vertices, so the same
//!   warp applies), cell data `orientation` (1 vertical, 2 horizontal, 3 diagonal,
//!   4 anti-diagonal, from the segment direction).
//!
//! and rewrites `fields.pvd` (the meshes) and `cells.pvd` (the cells) in the output directory,
//! each a complete collection with the snapshot times, so they are always valid. Files are
//! written to a temporary name and renamed into place.

use super::{fmt_f64, write_atomically, IoError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// VTK cell type codes.
const VTK_LINE: u8 = 3;
const VTK_TRIANGLE: u8 = 5;

/// One snapshot of the sheet and its cells, as plain arrays.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    pub step: usize,
    pub t: f64,
    /// Mesh squares per side; vertex k = j (n+1) + i is at (i/n, j/n).
    pub n: usize,
    /// Triangles as vertex indices (the FEM's mesh; see [`square_triangles`] for a stand-in).
    pub triangles: &'a [[usize; 3]],
    /// Displacement at the vertices.
    pub u: &'a [[f64; 2]],
    pub c: Option<&'a [f64]>,
    pub eta: Option<&'a [f64]>,
    pub p: Option<&'a [f64]>,
    /// tr(C̄ − I₃) at the vertices.
    pub trc: Option<&'a [f64]>,
    /// Cells as segments (x̂ − d, x̂ + d) in reference coordinates.
    pub segments: &'a [([f64; 2], [f64; 2])],
}

impl Snapshot<'_> {
    /// Number of mesh vertices, (n+1)².
    pub fn num_vertices(&self) -> usize {
        (self.n + 1) * (self.n + 1)
    }

    /// Reference position of vertex k.
    pub fn vertex(&self, k: usize) -> [f64; 2] {
        let m = self.n + 1;
        let n = self.n.max(1) as f64;
        [(k % m) as f64 / n, (k / m) as f64 / n]
    }

    /// The vertex nearest to a point (clamped to the sheet).
    pub fn nearest_vertex(&self, x: [f64; 2]) -> usize {
        let n = self.n as f64;
        let idx = |v: f64| (v * n).round().clamp(0.0, n) as usize;
        idx(x[1]) * (self.n + 1) + idx(x[0])
    }

    /// Check array lengths and triangle indices.
    pub fn check(&self) -> Result<(), IoError> {
        let nv = self.num_vertices();
        if self.n == 0 {
            return Err(IoError::Data("snapshot: mesh n must be >= 1".into()));
        }
        if self.u.len() != nv {
            return Err(IoError::Data(format!(
                "snapshot step {}: u has {} values, the mesh has {nv} vertices",
                self.step,
                self.u.len()
            )));
        }
        for (name, field) in self.scalar_fields() {
            if field.len() != nv {
                return Err(IoError::Data(format!(
                    "snapshot step {}: {name} has {} values, the mesh has {nv} vertices",
                    self.step,
                    field.len()
                )));
            }
        }
        if let Some(t) = self.triangles.iter().find(|t| t.iter().any(|&k| k >= nv)) {
            return Err(IoError::Data(format!(
                "snapshot step {}: triangle {t:?} refers to a vertex >= {nv}",
                self.step
            )));
        }
        Ok(())
    }

    /// The scalar point fields present, with their VTK names.
    pub fn scalar_fields(&self) -> Vec<(&'static str, &[f64])> {
        [
            ("c", self.c),
            ("eta", self.eta),
            ("p", self.p),
            ("trC", self.trc),
        ]
        .into_iter()
        .filter_map(|(name, f)| f.map(|f| (name, f)))
        .collect()
    }
}

/// A triangulation of the (n+1)² vertex grid, two triangles per square with alternating
/// diagonals (diagonal (i,j)–(i+1,j+1) when i + j is even, else (i+1,j)–(i,j+1)).
/// A stand-in for tests and pictures; pass the FEM's own triangles when they are at hand.
pub fn square_triangles(n: usize) -> Vec<[usize; 3]> {
    let m = n + 1;
    let mut t = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            let v0 = j * m + i;
            let (v1, v2, v3) = (v0 + 1, v0 + m, v0 + m + 1);
            if (i + j) % 2 == 0 {
                t.push([v0, v1, v3]);
                t.push([v0, v3, v2]);
            } else {
                t.push([v0, v1, v2]);
                t.push([v1, v3, v2]);
            }
        }
    }
    t
}

/// The segments (x̂ − d, x̂ + d) of lattice cells (i, j, o) on an n-square mesh, h = 1/n
/// (MODEL.md §5): 1 d = (0, h), 2 d = (h, 0), 3 d = (h, h), 4 d = (h, −h).
/// Codes outside 1–4 are drawn as points (d = 0).
pub fn lattice_segments(n: usize, cells: &[super::LatticeCell]) -> Vec<([f64; 2], [f64; 2])> {
    let h = 1.0 / n.max(1) as f64;
    cells
        .iter()
        .map(|&(i, j, o)| {
            let x = [i as f64 * h, j as f64 * h];
            let d = match o {
                1 => [0.0, h],
                2 => [h, 0.0],
                3 => [h, h],
                4 => [h, -h],
                _ => [0.0, 0.0],
            };
            ([x[0] - d[0], x[1] - d[1]], [x[0] + d[0], x[1] + d[1]])
        })
        .collect()
}

/// Orientation code of a segment from its direction (1 vertical, 2 horizontal, 3 diagonal,
/// 4 anti-diagonal).
pub fn segment_orientation(a: [f64; 2], b: [f64; 2]) -> u8 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let tol = 1e-9 * (dx.abs() + dy.abs()).max(f64::MIN_POSITIVE);
    if dx.abs() <= tol {
        1
    } else if dy.abs() <= tol {
        2
    } else if dx * dy > 0.0 {
        3
    } else {
        4
    }
}

fn data_array(out: &mut String, ty: &str, name: Option<&str>, comps: usize, values: &[String]) {
    let name = name.map(|n| format!(" Name=\"{n}\"")).unwrap_or_default();
    let comps = if comps > 1 {
        format!(" NumberOfComponents=\"{comps}\"")
    } else {
        String::new()
    };
    let _ = writeln!(
        out,
        "        <DataArray type=\"{ty}\"{name}{comps} format=\"ascii\">"
    );
    for chunk in values.chunks(comps_per_line(values.len())) {
        let _ = writeln!(out, "          {}", chunk.join(" "));
    }
    let _ = writeln!(out, "        </DataArray>");
}

fn comps_per_line(_len: usize) -> usize {
    12
}

fn vec3(v: &[[f64; 2]]) -> Vec<String> {
    v.iter()
        .flat_map(|p| [fmt_f64(p[0]), fmt_f64(p[1]), "0".to_string()])
        .collect()
}

fn floats(v: &[f64]) -> Vec<String> {
    v.iter().map(|&x| fmt_f64(x)).collect()
}

fn ints<T: ToString>(v: impl IntoIterator<Item = T>) -> Vec<String> {
    v.into_iter().map(|x| x.to_string()).collect()
}

#[allow(clippy::too_many_arguments)]
fn vtu_document(
    t: f64,
    step: usize,
    points: &[[f64; 2]],
    point_data: &[(&str, usize, Vec<String>)],
    cell_data: &[(&str, &str, Vec<String>)],
    connectivity: Vec<String>,
    offsets: Vec<String>,
    types: Vec<String>,
) -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    s.push_str("    <FieldData>\n");
    let _ = writeln!(
        s,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" \
         format=\"ascii\">{}</DataArray>",
        fmt_f64(t)
    );
    let _ = writeln!(
        s,
        "      <DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" \
         format=\"ascii\">{step}</DataArray>"
    );
    s.push_str("    </FieldData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        types.len()
    );
    let vectors = point_data.iter().find(|d| d.1 == 3).map(|d| d.0);
    let scalars = point_data.iter().find(|d| d.1 == 1).map(|d| d.0);
    let mut attrs = String::new();
    if let Some(v) = vectors {
        let _ = write!(attrs, " Vectors=\"{v}\"");
    }
    if let Some(v) = scalars {
        let _ = write!(attrs, " Scalars=\"{v}\"");
    }
    let _ = writeln!(s, "      <PointData{attrs}>");
    for (name, comps, values) in point_data {
        data_array(&mut s, "Float64", Some(name), *comps, values);
    }
    s.push_str("      </PointData>\n");
    let scalars = cell_data
        .first()
        .map(|d| format!(" Scalars=\"{}\"", d.0))
        .unwrap_or_default();
    let _ = writeln!(s, "      <CellData{scalars}>");
    for (name, ty, values) in cell_data {
        data_array(&mut s, ty, Some(name), 1, values);
    }
    s.push_str("      </CellData>\n");
    s.push_str("      <Points>\n");
    data_array(&mut s, "Float64", Some("Points"), 3, &vec3(points));
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    data_array(&mut s, "Int64", Some("connectivity"), 1, &connectivity);
    data_array(&mut s, "Int64", Some("offsets"), 1, &offsets);
    data_array(&mut s, "UInt8", Some("types"), 1, &types);
    s.push_str("      </Cells>\n");
    s.push_str("    </Piece>\n");
    s.push_str("  </UnstructuredGrid>\n");
    s.push_str("</VTKFile>\n");
    s
}

/// The mesh file of a snapshot as text.
pub fn mesh_vtu(snap: &Snapshot) -> Result<String, IoError> {
    snap.check()?;
    let points: Vec<[f64; 2]> = (0..snap.num_vertices()).map(|k| snap.vertex(k)).collect();
    let mut pd: Vec<(&str, usize, Vec<String>)> = vec![("u", 3, vec3(snap.u))];
    for (name, f) in snap.scalar_fields() {
        pd.push((name, 1, floats(f)));
    }
    let nt = snap.triangles.len();
    Ok(vtu_document(
        snap.t,
        snap.step,
        &points,
        &pd,
        &[],
        ints(snap.triangles.iter().flatten()),
        ints((1..=nt).map(|k| 3 * k)),
        ints(std::iter::repeat_n(VTK_TRIANGLE, nt)),
    ))
}

/// The cells file of a snapshot as text.
pub fn cells_vtu(snap: &Snapshot) -> Result<String, IoError> {
    snap.check()?;
    let points: Vec<[f64; 2]> = snap.segments.iter().flat_map(|(a, b)| [*a, *b]).collect();
    let u: Vec<[f64; 2]> = points
        .iter()
        .map(|&x| snap.u[snap.nearest_vertex(x)])
        .collect();
    let ns = snap.segments.len();
    let orient = ints(
        snap.segments
            .iter()
            .map(|(a, b)| segment_orientation(*a, *b)),
    );
    Ok(vtu_document(
        snap.t,
        snap.step,
        &points,
        &[("u", 3, vec3(&u))],
        &[("orientation", "UInt8", orient)],
        ints(0..2 * ns),
        ints((1..=ns).map(|k| 2 * k)),
        ints(std::iter::repeat_n(VTK_LINE, ns)),
    ))
}

/// A complete `.pvd` collection of (time, file relative to the .pvd) entries.
pub fn pvd_document(entries: &[(f64, String)]) -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <Collection>\n");
    for (t, file) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{file}\"/>",
            fmt_f64(*t)
        );
    }
    s.push_str("  </Collection>\n");
    s.push_str("</VTKFile>\n");
    s
}

/// Writes the snapshots of one run and keeps `fields.pvd` / `cells.pvd` up to date.
#[derive(Debug)]
pub struct FieldsWriter {
    root: PathBuf,
    /// (step, t) of every snapshot written, in order.
    written: Vec<(usize, f64)>,
}

impl FieldsWriter {
    /// Snapshots go to `root/fields/`, the collections to `root/fields.pvd`, `root/cells.pvd`.
    pub fn new(root: impl AsRef<Path>) -> Result<FieldsWriter, IoError> {
        let root = root.as_ref().to_path_buf();
        let fields = root.join("fields");
        std::fs::create_dir_all(&fields).map_err(|e| IoError::io(&fields, e))?;
        Ok(FieldsWriter {
            root,
            written: Vec::new(),
        })
    }

    /// The writer of a resumed run: `snapshots` are the (step, t) already on disk, up to
    /// `step`; files of later steps are removed and both collections rewritten.
    pub fn reopen(
        root: impl AsRef<Path>,
        snapshots: &[(usize, f64)],
        step: usize,
    ) -> Result<FieldsWriter, IoError> {
        let mut w = FieldsWriter::new(root)?;
        let fields = w.root.join("fields");
        let entries = std::fs::read_dir(&fields).map_err(|e| IoError::io(&fields, e))?;
        for entry in entries {
            let path = entry.map_err(|e| IoError::io(&fields, e))?.path();
            let later = path
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.strip_prefix("step_").or_else(|| s.strip_prefix("cells_")))
                .and_then(|k| k.parse::<usize>().ok())
                .is_some_and(|k| k > step);
            if later && path.extension().is_some_and(|e| e == "vtu") {
                std::fs::remove_file(&path).map_err(|e| IoError::io(&path, e))?;
            }
        }
        w.written = snapshots.iter().copied().filter(|s| s.0 <= step).collect();
        w.write_collections()?;
        Ok(w)
    }

    pub fn mesh_file(step: usize) -> String {
        format!("fields/step_{step:06}.vtu")
    }
    pub fn cells_file(step: usize) -> String {
        format!("fields/cells_{step:06}.vtu")
    }

    /// Write both files of a snapshot and rewrite both collections. Writing the same step
    /// again replaces it.
    pub fn write(&mut self, snap: &Snapshot) -> Result<(), IoError> {
        let mesh = mesh_vtu(snap)?;
        let cells = cells_vtu(snap)?;
        write_atomically(&self.root.join(Self::mesh_file(snap.step)), mesh.as_bytes())?;
        write_atomically(
            &self.root.join(Self::cells_file(snap.step)),
            cells.as_bytes(),
        )?;
        match self.written.iter_mut().find(|w| w.0 == snap.step) {
            Some(w) => w.1 = snap.t,
            None => self.written.push((snap.step, snap.t)),
        }
        self.write_collections()
    }

    fn write_collections(&self) -> Result<(), IoError> {
        let entries = |f: fn(usize) -> String| -> Vec<(f64, String)> {
            self.written.iter().map(|&(s, t)| (t, f(s))).collect()
        };
        write_atomically(
            &self.root.join("fields.pvd"),
            pvd_document(&entries(Self::mesh_file)).as_bytes(),
        )?;
        write_atomically(
            &self.root.join("cells.pvd"),
            pvd_document(&entries(Self::cells_file)).as_bytes(),
        )?;
        Ok(())
    }

    /// (step, t) of the snapshots written so far.
    pub fn written(&self) -> &[(usize, f64)] {
        &self.written
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_numbers(node: roxmltree::Node) -> Vec<f64> {
        node.text()
            .unwrap_or("")
            .split_whitespace()
            .map(|w| w.parse::<f64>().unwrap())
            .collect()
    }

    fn array<'a>(doc: &'a roxmltree::Document, name: &str) -> roxmltree::Node<'a, 'a> {
        doc.descendants()
            .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
            .unwrap_or_else(|| panic!("no DataArray {name}"))
    }

    #[test]
    fn vtu_is_well_formed_with_the_right_counts() {
        let n = 4;
        let nv = (n + 1) * (n + 1);
        let tris = square_triangles(n);
        let u: Vec<[f64; 2]> = (0..nv)
            .map(|k| [k as f64 * 1e-3, -(k as f64) / 3.0])
            .collect();
        let trc: Vec<f64> = (0..nv).map(|k| k as f64 * 0.5).collect();
        let c = vec![0.2; nv];
        let h = 1.0 / n as f64;
        let segs = [
            ([0.5, 0.5 - h], [0.5, 0.5 + h]),
            ([0.25 - h, 0.75 + h], [0.25 + h, 0.75 - h]),
        ];
        let snap = Snapshot {
            step: 7,
            t: 0.007,
            n,
            triangles: &tris,
            u: &u,
            c: Some(&c),
            eta: None,
            p: None,
            trc: Some(&trc),
            segments: &segs,
        };
        let text = mesh_vtu(&snap).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
        assert_eq!(piece.attribute("NumberOfPoints"), Some("25"));
        assert_eq!(piece.attribute("NumberOfCells"), Some("32"));
        assert_eq!(parse_numbers(array(&doc, "Points")).len(), 3 * nv);
        let uu = parse_numbers(array(&doc, "u"));
        assert_eq!(uu.len(), 3 * nv);
        assert_eq!(array(&doc, "u").attribute("NumberOfComponents"), Some("3"));
        assert_eq!(
            (uu[3 * 5], uu[3 * 5 + 1], uu[3 * 5 + 2]),
            (u[5][0], u[5][1], 0.0)
        );
        assert_eq!(parse_numbers(array(&doc, "trC")), trc);
        assert_eq!(parse_numbers(array(&doc, "c")).len(), nv);
        assert!(doc
            .descendants()
            .all(|n| n.attribute("Name") != Some("eta")));
        let pts = parse_numbers(array(&doc, "Points"));
        assert_eq!((pts[3 * 7], pts[3 * 7 + 1]), (0.5, 0.25)); // k = 7: i = 2, j = 1
        assert_eq!(parse_numbers(array(&doc, "connectivity")).len(), 3 * 32);
        assert_eq!(parse_numbers(array(&doc, "offsets")).last(), Some(&96.0));
        assert!(parse_numbers(array(&doc, "types"))
            .iter()
            .all(|&t| t == 5.0));
        assert_eq!(parse_numbers(array(&doc, "TimeValue")), vec![0.007]);

        let text = cells_vtu(&snap).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
        assert_eq!(piece.attribute("NumberOfPoints"), Some("4"));
        assert_eq!(piece.attribute("NumberOfCells"), Some("2"));
        assert_eq!(parse_numbers(array(&doc, "orientation")), vec![1.0, 4.0]);
        assert!(parse_numbers(array(&doc, "types"))
            .iter()
            .all(|&t| t == 3.0));
        let cu = parse_numbers(array(&doc, "u"));
        // first end point (0.5, 0.25) is vertex 7
        assert_eq!((cu[0], cu[1]), (u[7][0], u[7][1]));

        let bad = Snapshot { u: &u[..3], ..snap };
        assert!(matches!(mesh_vtu(&bad), Err(IoError::Data(_))));
    }

    #[test]
    fn pvd_is_rewritten_and_valid() {
        let dir = crate::io::test_util::temp_dir("vtu");
        let n = 2;
        let tris = square_triangles(n);
        let u = vec![[0.0; 2]; 9];
        let mut w = FieldsWriter::new(&dir).unwrap();
        for (step, t) in [(0, 0.0), (5, 0.005), (5, 0.005), (9, 0.009)] {
            let snap = Snapshot {
                step,
                t,
                n,
                triangles: &tris,
                u: &u,
                c: None,
                eta: None,
                p: None,
                trc: None,
                segments: &[],
            };
            w.write(&snap).unwrap();
            let pvd = std::fs::read_to_string(dir.join("fields.pvd")).unwrap();
            roxmltree::Document::parse(&pvd).unwrap();
        }
        let pvd = std::fs::read_to_string(dir.join("fields.pvd")).unwrap();
        let doc = roxmltree::Document::parse(&pvd).unwrap();
        let sets: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("DataSet"))
            .collect();
        assert_eq!(sets.len(), 3);
        assert_eq!(sets[1].attribute("file"), Some("fields/step_000005.vtu"));
        assert_eq!(sets[2].attribute("timestep"), Some("0.009"));
        for s in &sets {
            assert!(dir.join(s.attribute("file").unwrap()).is_file());
        }
        let cpvd = std::fs::read_to_string(dir.join("cells.pvd")).unwrap();
        assert!(cpvd.contains("fields/cells_000009.vtu"));
        assert!(dir.join("fields/cells_000000.vtu").is_file());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn lattice_segments_follow_the_orientation_codes() {
        let cells = [(5, 5, 1), (5, 5, 2), (5, 5, 3), (5, 5, 4)];
        let s = lattice_segments(10, &cells);
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() + (a[1] - b[1]).abs() < 1e-15;
        assert!(close(s[0].0, [0.5, 0.4]) && close(s[0].1, [0.5, 0.6]));
        assert!(close(s[1].0, [0.4, 0.5]) && close(s[1].1, [0.6, 0.5]));
        assert!(close(s[2].0, [0.4, 0.4]) && close(s[2].1, [0.6, 0.6]));
        assert!(close(s[3].0, [0.4, 0.6]) && close(s[3].1, [0.6, 0.4]));
        for (k, (a, b)) in s.iter().enumerate() {
            assert_eq!(segment_orientation(*a, *b) as usize, k + 1);
        }
    }

    #[test]
    fn square_triangles_cover_the_square() {
        let n = 3;
        let tris = square_triangles(n);
        assert_eq!(tris.len(), 2 * n * n);
        let snap_v = |k: usize| {
            [
                (k % (n + 1)) as f64 / n as f64,
                (k / (n + 1)) as f64 / n as f64,
            ]
        };
        let area: f64 = tris
            .iter()
            .map(|t| {
                let (a, b, c) = (snap_v(t[0]), snap_v(t[1]), snap_v(t[2]));
                0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
            })
            .sum();
        assert!((area - 1.0).abs() < 1e-12, "{area}"); // all counter-clockwise
    }
}
