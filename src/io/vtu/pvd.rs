//! ParaView `.pvd` collections: one `DataSet` per snapshot, with its time and its file.

use crate::io::fmt_f64;
use std::fmt::Write as _;

/// A complete `.pvd` collection of (time, file relative to the .pvd) entries.
pub(super) fn pvd_document(entries: &[(f64, String)]) -> String {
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
