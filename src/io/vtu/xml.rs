//! The `.vtu` text of a snapshot: VTK XML UnstructuredGrid documents in ASCII, the mesh
//! (triangles with the point fields) and the cells (segments with `u` at their end points and
//! their orientation code).

use super::geometry::segment_orientation;
use super::Snapshot;
use crate::io::{fmt_f64, IoError};
use std::fmt::Write as _;

/// VTK cell type codes.
const VTK_LINE: u8 = 3;
const VTK_TRIANGLE: u8 = 5;

/// Values per line inside a `DataArray`.
const VALUES_PER_LINE: usize = 12;

fn data_array(out: &mut String, ty: &str, name: &str, comps: usize, values: &[String]) {
    let comps = if comps > 1 {
        format!(" NumberOfComponents=\"{comps}\"")
    } else {
        String::new()
    };
    let _ = writeln!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{name}\"{comps} format=\"ascii\">"
    );
    for chunk in values.chunks(VALUES_PER_LINE) {
        let _ = writeln!(out, "          {}", chunk.join(" "));
    }
    let _ = writeln!(out, "        </DataArray>");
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

/// The arrays of one UnstructuredGrid piece, values as text.
struct Piece<'a> {
    points: &'a [[f64; 2]],
    /// (name, components, values); the first 3-component and the first scalar array are the
    /// active vectors and scalars.
    point_data: Vec<(&'a str, usize, Vec<String>)>,
    /// (name, VTK type, values); the first is the active scalars.
    cell_data: Vec<(&'a str, &'a str, Vec<String>)>,
    connectivity: Vec<String>,
    offsets: Vec<String>,
    types: Vec<String>,
}

fn vtu_document(t: f64, step: usize, piece: &Piece) -> String {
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
        piece.points.len(),
        piece.types.len()
    );
    let vectors = piece.point_data.iter().find(|d| d.1 == 3).map(|d| d.0);
    let scalars = piece.point_data.iter().find(|d| d.1 == 1).map(|d| d.0);
    let mut attrs = String::new();
    if let Some(v) = vectors {
        let _ = write!(attrs, " Vectors=\"{v}\"");
    }
    if let Some(v) = scalars {
        let _ = write!(attrs, " Scalars=\"{v}\"");
    }
    let _ = writeln!(s, "      <PointData{attrs}>");
    for (name, comps, values) in &piece.point_data {
        data_array(&mut s, "Float64", name, *comps, values);
    }
    s.push_str("      </PointData>\n");
    let scalars = piece
        .cell_data
        .first()
        .map(|d| format!(" Scalars=\"{}\"", d.0))
        .unwrap_or_default();
    let _ = writeln!(s, "      <CellData{scalars}>");
    for (name, ty, values) in &piece.cell_data {
        data_array(&mut s, ty, name, 1, values);
    }
    s.push_str("      </CellData>\n");
    s.push_str("      <Points>\n");
    data_array(&mut s, "Float64", "Points", 3, &vec3(piece.points));
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    data_array(&mut s, "Int64", "connectivity", 1, &piece.connectivity);
    data_array(&mut s, "Int64", "offsets", 1, &piece.offsets);
    data_array(&mut s, "UInt8", "types", 1, &piece.types);
    s.push_str("      </Cells>\n");
    s.push_str("    </Piece>\n");
    s.push_str("  </UnstructuredGrid>\n");
    s.push_str("</VTKFile>\n");
    s
}

/// The mesh file of a snapshot as text.
pub(super) fn mesh_vtu(snap: &Snapshot) -> Result<String, IoError> {
    snap.check()?;
    let points: Vec<[f64; 2]> = (0..snap.num_vertices()).map(|k| snap.vertex(k)).collect();
    let mut point_data: Vec<(&str, usize, Vec<String>)> = vec![("u", 3, vec3(snap.u))];
    for (name, f) in snap.scalar_fields() {
        point_data.push((name, 1, floats(f)));
    }
    let nt = snap.triangles.len();
    let piece = Piece {
        points: &points,
        point_data,
        cell_data: vec![],
        connectivity: ints(snap.triangles.iter().flatten()),
        offsets: ints((1..=nt).map(|k| 3 * k)),
        types: ints(std::iter::repeat_n(VTK_TRIANGLE, nt)),
    };
    Ok(vtu_document(snap.t, snap.step, &piece))
}

/// The cells file of a snapshot as text.
pub(super) fn cells_vtu(snap: &Snapshot) -> Result<String, IoError> {
    snap.check()?;
    let points: Vec<[f64; 2]> = snap.segments.iter().flat_map(|(a, b)| [*a, *b]).collect();
    let u: Vec<[f64; 2]> = points
        .iter()
        .map(|&x| snap.u[snap.nearest_vertex(x)])
        .collect();
    let ns = snap.segments.len();
    let orientation = ints(
        snap.segments
            .iter()
            .map(|(a, b)| segment_orientation(*a, *b)),
    );
    let piece = Piece {
        points: &points,
        point_data: vec![("u", 3, vec3(&u))],
        cell_data: vec![("orientation", "UInt8", orientation)],
        connectivity: ints(0..2 * ns),
        offsets: ints((1..=ns).map(|k| 2 * k)),
        types: ints(std::iter::repeat_n(VTK_LINE, ns)),
    };
    Ok(vtu_document(snap.t, snap.step, &piece))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::square_triangles;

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
            points: None,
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
}
