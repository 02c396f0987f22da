//! [`Snapshot`]: one state of the sheet and its cells as plain arrays, checked before it is
//! written or drawn.

use crate::io::IoError;

/// One snapshot of the sheet and its cells, as plain arrays.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    pub step: usize,
    pub t: f64,
    /// Mesh squares per side; vertex k = j (n+1) + i is at (i/n, j/n) (unless `points` is
    /// given).
    pub n: usize,
    /// The vertex positions of a general mesh (`None`: the lattice of `n`).
    pub points: Option<&'a [[f64; 2]]>,
    /// Triangles as vertex indices (the FEM's mesh).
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
    /// Number of mesh vertices, (n+1)² on the lattice.
    pub(crate) fn num_vertices(&self) -> usize {
        match self.points {
            Some(p) => p.len(),
            None => (self.n + 1) * (self.n + 1),
        }
    }

    /// Reference position of vertex k.
    pub(crate) fn vertex(&self, k: usize) -> [f64; 2] {
        if let Some(p) = self.points {
            return p[k];
        }
        let m = self.n + 1;
        let n = self.n.max(1) as f64;
        [(k % m) as f64 / n, (k / m) as f64 / n]
    }

    /// The vertex nearest to a point (clamped to the sheet).
    pub(crate) fn nearest_vertex(&self, x: [f64; 2]) -> usize {
        if let Some(p) = self.points {
            let d = |v: &[f64; 2]| (v[0] - x[0]).hypot(v[1] - x[1]);
            return (0..p.len())
                .min_by(|&a, &b| d(&p[a]).total_cmp(&d(&p[b])))
                .unwrap_or(0);
        }
        let n = self.n as f64;
        let idx = |v: f64| (v * n).round().clamp(0.0, n) as usize;
        idx(x[1]) * (self.n + 1) + idx(x[0])
    }

    /// Check array lengths and triangle indices.
    pub(crate) fn check(&self) -> Result<(), IoError> {
        let nv = self.num_vertices();
        if self.n == 0 && self.points.is_none() {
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
    pub(super) fn scalar_fields(&self) -> Vec<(&'static str, &[f64])> {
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
