//! `abm-fenicsx crosscheck` of a `[singlecell]` scene: the refined single cell of Fig. 21 on
//! both backends. The native [`crate::fem::singlecell`] refines the base mesh by the published
//! rule and ramps the traction; dolfinx ([`crate::backend::fenicsx::refine::solve_singlecell`],
//! `fem_py/singlecell.py`) refines it by its own marking and Plaza refinement and solves the same
//! ramp with its UFL forms. The two refinements give the same mesh (tests/fenicsx_backend.rs,
//! `refinement_agrees`), so the final states are compared vertex by vertex: each dolfinx vertex
//! is matched to the native vertex at the same position (within [`VERTEX_MATCH`]), and
//! - `max_du`: the largest |Δu| (Euclidean) over the vertices, judged against tol·max|u| +
//!   [`super::U_ABS_TOL`];
//! - `max_dc`: the largest |Δc| (hydrogels), against tol·max|c| + [`super::C_ABS_TOL`];
//! - the Newton iterations of every load step, reported beside (not judged: the published
//!   stopping rule can take one iteration more on one backend when a residual lands next to its
//!   threshold).
//!
//! tol follows the scene's solver as in a cell crosscheck ([`super::Tolerances::of`]; the single
//! cell runs the `published` rule) or is `--tolerance`. Meshes that differ (another vertex count,
//! or a dolfinx vertex without a native partner, the first such named) fail the check.

use super::{nan_max, Tolerances, C_ABS_TOL, U_ABS_TOL};
use crate::app::singlecell::problem;
use crate::backend::fenicsx::refine::solve_singlecell;
use crate::backend::native::material_of;
use crate::backend::SolveError;
use crate::config::Scene;
use crate::fem::singlecell::SingleCellError;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// Two vertices are the same when their positions differ by at most this (the refinements place
/// them identically to 1e-14; the finest edges of the published mesh are 3e-4 long).
pub const VERTEX_MATCH: f64 = 1e-10;

/// The single cell on both backends.
#[derive(Debug, Clone, PartialEq)]
pub struct SingleCellCrosscheck {
    /// Vertices of the native and the dolfinx mesh.
    pub vertices: [usize; 2],
    /// The first dolfinx vertex with no native vertex at its position (the meshes differ).
    pub unmatched: Option<[f64; 2]>,
    pub max_u: f64,
    pub max_du: f64,
    /// max|c| and max|Δc| (hydrogels).
    pub max_c: Option<f64>,
    pub max_dc: Option<f64>,
    /// Newton iterations per load step, `[native, fenicsx]`.
    pub iterations: [Vec<usize>; 2],
    /// Wall seconds of each backend's whole run, `[native, fenicsx]`.
    pub seconds: [f64; 2],
    /// The relative tolerance of u and c.
    pub tolerance: f64,
    pub passed: bool,
}

impl SingleCellCrosscheck {
    /// One line: `crosscheck PASSED|FAILED singlecell vertices=.. max_du=.. rel_du=.. (tol ..)
    /// max_dc=.. newton=same|differ native=..s fenicsx=..s`, and the unmatched vertex if any.
    pub fn summary_line(&self) -> String {
        let rel = if self.max_u > 0.0 {
            self.max_du / self.max_u
        } else {
            0.0
        };
        let mut line = format!(
            "crosscheck {} singlecell vertices={} max_du={:.3e} rel_du={:.3e} (tol {:.1e}) max_dc={} newton={} native={:.3}s fenicsx={:.3}s",
            if self.passed { "PASSED" } else { "FAILED" },
            self.vertices[0],
            self.max_du,
            rel,
            self.tolerance,
            self.max_dc.map_or("-".to_string(), |d| format!("{d:.3e}")),
            if self.iterations[0] == self.iterations[1] {
                "same".to_string()
            } else {
                format!("differ ({:?} against {:?})", self.iterations[0], self.iterations[1])
            },
            self.seconds[0],
            self.seconds[1],
        );
        if let Some(p) = self.unmatched {
            line += &format!(
                "; the meshes differ: dolfinx vertex ({:.6}, {:.6}) is no native vertex",
                p[0], p[1]
            );
        } else if self.vertices[0] != self.vertices[1] {
            line += &format!(
                "; the meshes differ: {} native vertices, {} dolfinx",
                self.vertices[0], self.vertices[1]
            );
        }
        line
    }
}

/// Why a single-cell crosscheck could not be completed (a disagreement is a result).
#[derive(Debug, thiserror::Error)]
pub enum SingleCellCrosscheckError {
    #[error("the scene has no [singlecell] table")]
    NoTable,
    #[error("native backend: {0}")]
    Native(#[from] SingleCellError),
    #[error("stopped by Ctrl-C during the native run")]
    Stopped,
    #[error("fenicsx backend: {0}")]
    Fenicsx(#[from] SolveError),
}

/// The grid cell of a position for [`VERTEX_MATCH`] lookups.
fn key(p: [f64; 2]) -> (i64, i64) {
    (
        (p[0] / VERTEX_MATCH).floor() as i64,
        (p[1] / VERTEX_MATCH).floor() as i64,
    )
}

/// The native vertex at `p` (within [`VERTEX_MATCH`]), searched in the grid cells around it.
fn matching(
    index: &HashMap<(i64, i64), Vec<usize>>,
    verts: &[[f64; 2]],
    p: [f64; 2],
) -> Option<usize> {
    let (i, j) = key(p);
    (-1..=1)
        .flat_map(|di| (-1..=1).map(move |dj| (i + di, j + dj)))
        .filter_map(|k| index.get(&k))
        .flatten()
        .copied()
        .find(|&v| {
            (verts[v][0] - p[0]).abs() <= VERTEX_MATCH && (verts[v][1] - p[1]).abs() <= VERTEX_MATCH
        })
}

/// Runs the single cell of `scene` on both backends and compares the final states.
/// `tolerance`: the relative tolerance of u and c instead of the solver's.
pub fn crosscheck_singlecell(
    scene: &Scene,
    tolerance: Option<f64>,
    stop: &AtomicBool,
) -> Result<SingleCellCrosscheck, SingleCellCrosscheckError> {
    let cfg = scene
        .singlecell
        .as_ref()
        .ok_or(SingleCellCrosscheckError::NoTable)?;
    let tol = tolerance.unwrap_or_else(|| Tolerances::of(scene).field);
    let p = problem(scene, cfg);

    let t = std::time::Instant::now();
    let native = p.run(material_of(scene), |_, _, _, _, _| {
        !stop.load(Ordering::Relaxed)
    })?;
    if native.stopped {
        return Err(SingleCellCrosscheckError::Stopped);
    }
    let native_seconds = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let fx = solve_singlecell(scene, &p)?;
    let fx_seconds = t.elapsed().as_secs_f64();

    let asm = &native.newton.asm;
    let verts = asm.mesh.vertices();
    let u = asm.vertex_u(&native.state);
    let c = asm.dofs.c.map(|off| &native.state[off..off + verts.len()]);
    let native_side = Side {
        vertices: verts,
        u: &u,
        c,
    };
    let fx_side = Side {
        vertices: &fx.vertices,
        u: &fx.u,
        c: fx.c.as_deref(),
    };
    let cmp = compare(&native_side, &fx_side, tol);
    let iterations = [
        native.reports.iter().map(|r| r.newton_iterations).collect(),
        fx.iterations.clone(),
    ];
    Ok(SingleCellCrosscheck {
        vertices: [verts.len(), fx.vertices.len()],
        iterations,
        seconds: [native_seconds, fx_seconds],
        tolerance: tol,
        ..cmp
    })
}

/// One backend's final state: vertex positions, u and c (hydrogels) at them.
struct Side<'a> {
    vertices: &'a [[f64; 2]],
    u: &'a [[f64; 2]],
    c: Option<&'a [f64]>,
}

/// The vertex-by-vertex comparison of the module doc, of `b`'s vertices against `a`'s; the
/// iterations and seconds are left empty.
fn compare(a: &Side, b: &Side, tol: f64) -> SingleCellCrosscheck {
    let mut index: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (v, &p) in a.vertices.iter().enumerate() {
        index.entry(key(p)).or_default().push(v);
    }
    let mut unmatched = None;
    let mut pairs = Vec::with_capacity(b.vertices.len());
    for (k, &p) in b.vertices.iter().enumerate() {
        match matching(&index, a.vertices, p) {
            Some(v) => pairs.push((v, k)),
            None => {
                unmatched = Some(p);
                break;
            }
        }
    }
    let max_u = nan_max(a.u.iter().chain(b.u).map(|w| w[0].hypot(w[1])));
    let max_du = nan_max(
        pairs
            .iter()
            .map(|&(v, k)| (a.u[v][0] - b.u[k][0]).hypot(a.u[v][1] - b.u[k][1])),
    );
    let (max_c, max_dc) = match (a.c, b.c) {
        (Some(ca), Some(cb)) => (
            Some(nan_max(ca.iter().chain(cb).map(|x| x.abs()))),
            Some(nan_max(pairs.iter().map(|&(v, k)| (ca[v] - cb[k]).abs()))),
        ),
        _ => (None, None),
    };
    let u_ok = max_du <= tol * max_u + U_ABS_TOL; // false for NaN
    let c_ok = match (max_c, max_dc) {
        (Some(m), Some(d)) => d <= tol * m + C_ABS_TOL,
        _ => a.c.is_none() && b.c.is_none(),
    };
    SingleCellCrosscheck {
        vertices: [a.vertices.len(), b.vertices.len()],
        passed: unmatched.is_none() && a.vertices.len() == b.vertices.len() && u_ok && c_ok,
        unmatched,
        max_u,
        max_du,
        max_c,
        max_dc,
        iterations: [Vec::new(), Vec::new()],
        seconds: [0.0; 2],
        tolerance: tol,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertices_match_across_grid_cells_and_only_within_the_tolerance() {
        // a native vertex just below a grid line, its partner just above it
        let g = VERTEX_MATCH;
        let verts = vec![[0.25, 0.5], [3.0 * g - 1e-15, 0.125], [0.75, 0.75]];
        let mut index: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (v, &p) in verts.iter().enumerate() {
            index.entry(key(p)).or_default().push(v);
        }
        assert_eq!(matching(&index, &verts, [3.0 * g + 1e-15, 0.125]), Some(1));
        assert_eq!(
            matching(&index, &verts, [0.25 + 0.5 * g, 0.5 - 0.5 * g]),
            Some(0)
        );
        assert_eq!(matching(&index, &verts, [0.25 + 2.0 * g, 0.5]), None);
        assert_eq!(matching(&index, &verts, [0.5, 0.5]), None);
    }

    /// Three vertices, u = (x, 2y) · 1e-3 and c = 0.2 + x; the other side lists them in another
    /// order.
    fn sides() -> (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<f64>) {
        let v = vec![[0.4, 0.4], [0.6, 0.4], [0.5, 0.6]];
        let u = v.iter().map(|p| [1e-3 * p[0], 2e-3 * p[1]]).collect();
        let c = v.iter().map(|p| 0.2 + p[0]).collect();
        (v, u, c)
    }

    #[test]
    fn compare_pairs_vertices_by_position_and_judges_u_and_c() {
        let (v, u, c) = sides();
        let a = Side {
            vertices: &v,
            u: &u,
            c: Some(&c),
        };
        // the other side: the same vertices in another order
        let order = [2, 0, 1];
        let (vb, mut ub, mut cb): (Vec<_>, Vec<_>, Vec<_>) = (
            order.map(|k| v[k]).to_vec(),
            order.map(|k| u[k]).to_vec(),
            order.map(|k| c[k]).to_vec(),
        );
        let against = |vb: &[[f64; 2]], ub: &[[f64; 2]], cb: Option<&[f64]>, tol| {
            let b = Side {
                vertices: vb,
                u: ub,
                c: cb,
            };
            compare(&a, &b, tol)
        };
        let same = against(&vb, &ub, Some(&cb), 1e-9);
        assert!(same.passed && same.max_du == 0.0 && same.max_dc == Some(0.0));
        // max|u| = |(0.5, 1.2)| 1e-3 = 1.3e-3: a change of 1e-12 in u_y is within 1e-9 (1.3e-12
        // + U_ABS_TOL), not within 1e-10
        assert!((same.max_u - 1.3e-3).abs() < 1e-15);
        ub[0][1] += 1e-12;
        let off = against(&vb, &ub, Some(&cb), 1e-9);
        assert!(off.passed && (off.max_du - 1e-12).abs() < 1e-18);
        assert!(!against(&vb, &ub, Some(&cb), 1e-10).passed);
        // c off by 1e-6 of max|c| = 0.8
        cb[1] += 0.8e-6;
        let dc = against(&vb, &ub, Some(&cb), 1e-7);
        assert!(!dc.passed && (dc.max_dc.unwrap() - 0.8e-6).abs() < 1e-15);
        // a vertex moved off its partner, and a vertex missing: the meshes differ
        let mut moved = vb.clone();
        moved[2][0] += 1e-6;
        let m = against(&moved, &ub, Some(&cb), 1.0);
        assert!(!m.passed && m.unmatched == Some(moved[2]));
        let fewer = against(&vb[..2], &ub[..2], Some(&cb[..2]), 1.0);
        assert!(!fewer.passed && fewer.unmatched.is_none() && fewer.vertices == [3, 2]);
        // c on one side only, and a NaN in u
        assert!(!against(&vb, &ub, None, 1.0).passed);
        ub[1][0] = f64::NAN;
        assert!(!against(&vb, &ub, Some(&cb), 1.0).passed);
    }
}
