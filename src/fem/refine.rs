//! Local mesh refinement: the published marking rule of `highres_singlecell` and Plaza–Carey
//! refinement as legacy DOLFIN's `refine(mesh, markers)` and dolfinx 0.5's `mesh.refine` do it
//! (Plaza & Carey, *Local refinement of simplicial grids based on the skeleton*, Appl. Numer.
//! Math. 32 (2000)).
//!
//! **Marking** ([`mark_variation`]): g = P₁ L² projection of |f_h|² (f_h the P2 interpolant of
//! the load, the right-hand side integrated exactly by the 7-point rule, the consistent P1 mass
//! matrix solved by sparse Cholesky); a triangle is marked when max − min of g over its three
//! vertices exceeds `delta`. The published script calls this with g = |f|² of the full-traction
//! Gaussian dipole and `delta = |f₀|/5` ([`published_threshold`]).
//!
//! **Refinement** ([`plaza`]): every edge of a marked triangle is marked; then, until nothing
//! changes, a triangle with a marked edge gets its longest edge marked; each marked edge gets its
//! midpoint x_a/2 + x_b/2 as a new vertex (numbered after the old vertices, in edge order); a
//! triangle with marked edges is split by bisecting its longest edge (midpoint to the opposite
//! vertex), then each half whose other edge is marked is bisected there: 2, 3 or 4 children. As
//! in dolfinx 0.5 (`plaza.cpp`, `face_long_edge` and `get_triangles`), a triangle with all three
//! edges marked whose shortest/longest edge ratio is at least √2/2 ([`UNIFORM_RATIO`], edge
//! lengths evaluated as dolfinx does) is instead split into the four triangles of its midpoints
//! ("uniform"). The right isosceles triangles of the left/right meshes sit at that ratio in exact
//! arithmetic; whether the floating-point ratio passes is decided per triangle exactly as in
//! dolfinx, so the two refine to the same mesh.

use super::element::{p1_mass, p2_values, EDGES};
use super::mesh::{Mesh, MeshError};
use super::quadrature::triangle7;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;
use std::collections::HashMap;

/// Why a mesh could not be marked or refined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RefineError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("the P1 mass matrix of the marking rule could not be factorized: {0}")]
    Mass(String),
    #[error("markers for {got} triangles on a mesh of {expected}")]
    Markers { got: usize, expected: usize },
}

/// The published threshold of the marking rule for the peak force density f₀: |f₀|/5
/// (`mark_diff(mesh0, ff, abs(f0)/5)` in `highres_singlecell/main_singlecell.py`).
pub fn published_threshold(f0: f64) -> f64 {
    f0.abs() / 5.0
}

/// The vertex values of the P₁ L² projection of |f_h|² (see the module docs).
pub fn projected_square(
    mesh: &Mesh,
    f: impl Fn([f64; 2]) -> [f64; 2],
) -> Result<Vec<f64>, RefineError> {
    let nv = mesh.num_vertices();
    let mut trip = Vec::with_capacity(9 * mesh.triangles.len());
    let mut rhs = faer::Mat::<f64>::zeros(nv, 1);
    let rule = triangle7();
    for (e, t) in mesh.triangles.iter().enumerate() {
        let m = p1_mass(mesh.area[e]);
        for a in 0..3 {
            for b in 0..3 {
                trip.push(Triplet::new(t[a], t[b], m[a][b]));
            }
        }
        let fv = mesh.p2_nodes_of(e).map(|k| f(mesh.p2_coords(k)));
        for (l, w) in rule {
            let phi = p2_values(&l);
            let mut fh = [0.0; 2];
            for a in 0..6 {
                fh[0] += phi[a] * fv[a][0];
                fh[1] += phi[a] * fv[a][1];
            }
            let g = fh[0] * fh[0] + fh[1] * fh[1];
            for a in 0..3 {
                rhs[(t[a], 0)] += w * mesh.area[e] * l[a] * g;
            }
        }
    }
    let mass = SparseColMat::<usize, f64>::try_new_from_triplets(nv, nv, &trip)
        .map_err(|e| RefineError::Mass(format!("{e:?}")))?;
    let llt = mass
        .sp_cholesky(Side::Lower)
        .map_err(|e| RefineError::Mass(format!("{e:?}")))?;
    llt.solve_in_place(rhs.as_mut());
    Ok((0..nv).map(|k| rhs[(k, 0)]).collect())
}

/// The published marking rule: triangles where max − min of the projected |f_h|² exceeds
/// `delta`.
pub fn mark_variation(
    mesh: &Mesh,
    f: impl Fn([f64; 2]) -> [f64; 2],
    delta: f64,
) -> Result<Vec<bool>, RefineError> {
    let g = projected_square(mesh, f)?;
    Ok(mesh
        .triangles
        .iter()
        .map(|t| {
            let v = t.map(|k| g[k]);
            let (lo, hi) = (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]));
            hi - lo > delta
        })
        .collect())
}

/// The edges of a mesh: each triangle's three edge ids (opposite local vertex 0, 1, 2) and each
/// edge's end vertices, in the order the triangles first name them.
pub(crate) fn edges(mesh: &Mesh) -> (Vec<[usize; 3]>, Vec<[usize; 2]>) {
    let mut id: HashMap<(usize, usize), usize> = HashMap::new();
    let mut ends = Vec::new();
    let tri_edges = mesh
        .triangles
        .iter()
        .map(|t| {
            EDGES.map(|(i, j)| {
                let key = (t[i].min(t[j]), t[i].max(t[j]));
                *id.entry(key).or_insert_with(|| {
                    ends.push([key.0, key.1]);
                    ends.len() - 1
                })
            })
        })
        .collect();
    (tri_edges, ends)
}

/// A triangle with all edges marked is split "uniformly" when its shortest/longest edge ratio is
/// at least this (dolfinx 0.5's `min_ratio = sqrt(2.0) / 2.0`).
pub const UNIFORM_RATIO: f64 = std::f64::consts::SQRT_2 / 2.0;

/// dolfinx's edge length: √(((0 + dx²) + dy²) + dz²), dz = 0.
fn edge_length(p: [f64; 2], q: [f64; 2]) -> f64 {
    let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
    (0.0 + dx * dx + dy * dy + 0.0).sqrt()
}

/// For each triangle the local index (0–2, the edge opposite that vertex) of its longest edge
/// (the first of equal lengths; the left/right meshes and their refinements have no ties) and
/// whether its edge ratio allows the uniform split.
fn longest_edges(mesh: &Mesh) -> Vec<(usize, bool)> {
    mesh.triangles
        .iter()
        .map(|t| {
            let len =
                EDGES.map(|(a, b)| edge_length(mesh.vertex_coords(t[a]), mesh.vertex_coords(t[b])));
            let (mut best, mut max, mut min) = (0, 0.0, f64::MAX);
            for (i, &l) in len.iter().enumerate() {
                min = l.min(min);
                if l > max {
                    max = l;
                    best = i;
                }
            }
            (best, min / max >= UNIFORM_RATIO)
        })
        .collect()
}

/// The children of a triangle in local indices 0–2 (its vertices) and 3 + i (the midpoint of
/// the edge opposite vertex i), given its longest edge `le` and which edges are marked (the
/// longest must be) and whether the uniform split is allowed: dolfinx's `get_triangles`.
fn children(le: usize, uniform: bool, marked: [bool; 3]) -> Vec<[usize; 3]> {
    let (v0, v1, v2) = ((le + 1) % 3, (le + 2) % 3, le);
    let (e0, e1, e2) = (v0 + 3, v1 + 3, v2 + 3);
    if uniform && marked[v0] && marked[v1] {
        return vec![[e0, e1, v2], [e1, e2, v0], [e2, e0, v1], [e2, e1, e0]];
    }
    match (marked[v0], marked[v1]) {
        (true, true) => vec![[e2, v2, e0], [e2, e0, v1], [e2, v2, e1], [e2, e1, v0]],
        (true, false) => vec![[e2, v2, e0], [e2, e0, v1], [e2, v2, v0]],
        (false, true) => vec![[e2, v2, v1], [e2, v2, e1], [e2, e1, v0]],
        (false, false) => vec![[e2, v2, v1], [e2, v2, v0]],
    }
}

/// The marked edges of Plaza's rule for the marked triangles: their edges, closed under "a
/// triangle with a marked edge has its longest edge marked".
pub fn marked_edges(mesh: &Mesh, cells: &[bool]) -> Result<Vec<bool>, RefineError> {
    if cells.len() != mesh.triangles.len() {
        return Err(RefineError::Markers {
            got: cells.len(),
            expected: mesh.triangles.len(),
        });
    }
    let (tri_edges, ends) = edges(mesh);
    let long = longest_edges(mesh);
    let mut marked = vec![false; ends.len()];
    for (e, te) in tri_edges.iter().enumerate() {
        if cells[e] {
            for &g in te {
                marked[g] = true;
            }
        }
    }
    loop {
        let mut changed = false;
        for (e, te) in tri_edges.iter().enumerate() {
            let g = te[long[e].0];
            if !marked[g] && te.iter().any(|&x| marked[x]) {
                marked[g] = true;
                changed = true;
            }
        }
        if !changed {
            return Ok(marked);
        }
    }
}

/// Plaza refinement of the triangles marked in `cells` (see the module docs): a general mesh.
pub fn plaza(mesh: &Mesh, cells: &[bool]) -> Result<Mesh, RefineError> {
    let marked = marked_edges(mesh, cells)?;
    let (tri_edges, ends) = edges(mesh);
    let long = longest_edges(mesh);
    let mut vertices = mesh.vertices().to_vec();
    let mut mid = vec![usize::MAX; ends.len()];
    for (g, &[a, b]) in ends.iter().enumerate() {
        if marked[g] {
            mid[g] = vertices.len();
            let (p, q) = (vertices[a], vertices[b]);
            vertices.push([p[0] / 2.0 + q[0] / 2.0, p[1] / 2.0 + q[1] / 2.0]);
        }
    }
    let mut triangles = Vec::with_capacity(mesh.triangles.len() * 2);
    for (e, t) in mesh.triangles.iter().enumerate() {
        let m = tri_edges[e].map(|g| marked[g]);
        if !m.iter().any(|&x| x) {
            triangles.push(*t);
            continue;
        }
        let local = |i: usize| {
            if i < 3 {
                t[i]
            } else {
                mid[tri_edges[e][i - 3]]
            }
        };
        let (le, uniform) = long[e];
        for c in children(le, uniform, m) {
            triangles.push(c.map(local));
        }
    }
    Ok(Mesh::from_triangles(vertices, triangles)?)
}

/// One level of [`refine_by_variation`]: the triangles marked and the mesh size after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Level {
    pub marked_cells: usize,
    pub vertices: usize,
    pub triangles: usize,
}

/// `levels` rounds of [`mark_variation`] with `delta` and [`plaza`], from `mesh` (the published
/// loop: the load projected anew on each refined mesh).
pub fn refine_by_variation(
    mesh: &Mesh,
    f: impl Fn([f64; 2]) -> [f64; 2] + Copy,
    delta: f64,
    levels: usize,
) -> Result<(Mesh, Vec<Level>), RefineError> {
    let mut m = mesh.clone();
    let mut out = Vec::with_capacity(levels);
    for _ in 0..levels {
        let cells = mark_variation(&m, f, delta)?;
        m = plaza(&m, &cells)?;
        out.push(Level {
            marked_cells: cells.iter().filter(|&&c| c).count(),
            vertices: m.num_vertices(),
            triangles: m.triangles.len(),
        });
    }
    Ok((m, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One marked triangle of the 1 × 1 left/right mesh of the unit square (square "right",
    /// cells (v0,v1,v3), (v0,v2,v3), diagonal v0–v3): its three edges are marked, the closure
    /// marks nothing more (the diagonal is the other triangle's longest edge), so the marked
    /// triangle becomes 4 and its neighbour 2: 5 vertices, 6 triangles, area kept.
    #[test]
    fn one_marked_triangle() {
        let m = Mesh::rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
        let r = plaza(&m, &[true, false]).unwrap();
        assert_eq!(r.num_vertices(), 4 + 3);
        // Edges v0-v1 and v1-v3 (of the marked triangle) and the diagonal: midpoints (0.5, 0),
        // (1, 0.5), (0.5, 0.5); the neighbour is bisected on its longest edge, the diagonal.
        let mut got: Vec<_> = r.vertices()[4..].to_vec();
        got.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(got, vec![[0.5, 0.0], [0.5, 0.5], [1.0, 0.5]]);
        assert_eq!(r.triangles.len(), 4 + 2);
        let area: f64 = r.area.iter().sum();
        assert!((area - 1.0).abs() < 1e-15);
    }

    /// A marked edge that is not a neighbour's longest edge forces that longest edge (the
    /// closure): marking the left/right 2 × 2 mesh's triangle 0 marks edges outside it.
    #[test]
    fn closure_marks_longest_edges() {
        let m = Mesh::unit_square(2);
        let g = Mesh::from_triangles(m.vertices().to_vec(), m.triangles.clone()).unwrap();
        let mut cells = vec![false; g.triangles.len()];
        cells[0] = true;
        let marked = marked_edges(&g, &cells).unwrap();
        let (tri_edges, _) = edges(&g);
        let long = longest_edges(&g);
        for (e, te) in tri_edges.iter().enumerate() {
            if te.iter().any(|&x| marked[x]) {
                assert!(marked[te[long[e].0]], "triangle {e}");
            }
        }
        assert!(marked.iter().filter(|&&x| x).count() > 3);
        let r = plaza(&g, &cells).unwrap();
        let area: f64 = r.area.iter().sum();
        assert!((area - 1.0).abs() < 1e-14);
    }

    /// The projection of a constant |f|² is that constant (the mass matrix's rows sum to the
    /// right-hand side's), so nothing is marked for any positive delta.
    #[test]
    fn constant_load_marks_nothing() {
        let m = Mesh::rectangle([0.4, 0.4], [0.6, 0.6], 4, 4).unwrap();
        let g = projected_square(&m, |_| [3.0, 4.0]).unwrap();
        assert!(g.iter().all(|v| (v - 25.0).abs() < 1e-12));
        assert!(mark_variation(&m, |_| [3.0, 4.0], 1e-9)
            .unwrap()
            .iter()
            .all(|&c| !c));
    }
}
