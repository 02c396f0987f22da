//! dolfinx's own refinement of the published single-cell mesh (`fem_py.refine`): the published
//! marking rule evaluated by dolfinx and `dolfinx.mesh.refine` (Plaza) on the marked cells'
//! edges, for comparison with the native [`crate::fem::refine`].

use super::convert::{describe, to_vec};
use super::python;
use crate::backend::SolveError;
use crate::fem::load::GaussianDipole;
use pyo3::prelude::*;

/// A mesh refined by dolfinx: vertex coordinates, triangles (vertex indices) and per level
/// (marked cells, vertices, cells).
#[derive(Debug, Clone)]
pub struct RefinedMesh {
    pub vertices: Vec<[f64; 2]>,
    pub triangles: Vec<[usize; 3]>,
    pub levels: Vec<(usize, usize, usize)>,
}

/// `levels` rounds of the marking rule (threshold `delta` on the projected |f|² of `dipole`)
/// and dolfinx's Plaza refinement from the `nx × ny` left/right mesh of [lo, hi].
pub fn published_refinement(
    lo: [f64; 2],
    hi: [f64; 2],
    nx: usize,
    ny: usize,
    dipole: &GaussianDipole,
    delta: f64,
    levels: usize,
) -> Result<RefinedMesh, SolveError> {
    let dir = python::locate_fem_py();
    Python::attach(|py| -> Result<RefinedMesh, SolveError> {
        let err = |e: PyErr| describe(py, &e);
        if let Some(d) = &dir {
            python::prepend_sys_path(py, d)?;
        }
        python::check_dolfinx(py)?;
        let np = py.import("numpy").map_err(err)?;
        let m = py.import("fem_py.refine").map_err(err)?;
        let out = m
            .getattr("published_refinement")
            .and_then(|f| {
                f.call1((
                    lo.to_vec(),
                    hi.to_vec(),
                    nx,
                    ny,
                    dipole.x0.to_vec(),
                    dipole.x1.to_vec(),
                    dipole.delta0,
                    dipole.traction,
                    delta,
                    levels,
                ))
            })
            .map_err(err)?;
        let x = to_vec(np.as_any(), &out.get_item(0).map_err(err)?).map_err(err)?;
        let t = to_vec(np.as_any(), &out.get_item(1).map_err(err)?).map_err(err)?;
        let levels: Vec<(usize, usize, usize)> =
            out.get_item(2).and_then(|s| s.extract()).map_err(err)?;
        Ok(RefinedMesh {
            vertices: x.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            // Vertex indices arrive as floats (exact below 2^53).
            triangles: t
                .chunks_exact(3)
                .map(|c| [c[0] as usize, c[1] as usize, c[2] as usize])
                .collect(),
            levels,
        })
    })
}
