//! The meshes of the native solver (MODEL.md §1).
//!
//! **Structured** ([`Mesh::unit_square`]): Ω = (0,1)², `n × n` squares, each split by a diagonal
//! in the "left/right" pattern of dolfinx's `DiagonalType.left_right` and legacy DOLFIN: each row
//! starts "right" (iy even) or "left" (iy odd) and the diagonal alternates from square to square
//! along the row, a checkerboard: square (ix, iy) is "right", cells (v0,v1,v3),(v0,v2,v3), when
//! ix + iy is even, and "left", cells (v0,v1,v2),(v1,v2,v3), when it is odd. Vertices are indexed
//! `k = j (n+1) + i` at (i/n, j/n): the cell lattice of §5. P2 nodes are the points of the
//! twice-refined grid, `m = b (2n+1) + a` at (a/2n, b/2n): vertex (i, j) is node (2i, 2j), and
//! every edge midpoint (horizontal, vertical or the square's one diagonal) is a distinct grid
//! point.
//!
//! **General** ([`Mesh::from_triangles`]): any conforming triangulation of an axis-parallel
//! rectangle, given by its vertex coordinates and triangles (e.g. the locally refined meshes of
//! [`super::refine`]). P2 node `k < n_v` is vertex k; the edge midpoints follow, numbered in the
//! order the triangles first name their edges (local edges (1,2), (0,2), (0,1)). Γ_bot and Γ_top
//! are the nodes at the lowest and highest y of the vertices (within [`EDGE_TOL`] of the
//! rectangle's height). A general mesh has no vertex lattice: cells and everything indexed by
//! the lattice need the structured mesh ([`Mesh::grid`] is `None`).

use std::collections::HashMap;

/// A node is on Γ_bot (Γ_top) when its y is within this share of the mesh's height of the lowest
/// (highest) vertex y.
pub const EDGE_TOL: f64 = 1e-10;

/// Why vertex coordinates and triangles are not a mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("a mesh needs at least one triangle")]
    Empty,
    #[error("triangle {e} names vertex {k}, the mesh has {nv} vertices")]
    VertexOutOfRange { e: usize, k: usize, nv: usize },
    #[error("triangle {e} has area {area:e} (degenerate or repeated vertices)")]
    Degenerate { e: usize, area: f64 },
    #[error("vertex {k} has a non-finite coordinate")]
    NonFinite { k: usize },
    #[error("edge ({a}, {b}) belongs to {count} triangles (not a conforming triangulation)")]
    NonConforming { a: usize, b: usize, count: usize },
}

/// The mesh and its P2 node numbering.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// `Some(n)` for the structured `n × n` mesh, `None` for a general one.
    grid: Option<usize>,
    /// Vertex ids of each triangle.
    pub triangles: Vec<[usize; 3]>,
    /// P2 node ids of each triangle: vertices 0–2, then the midpoints of the edges opposite
    /// vertex 0, 1, 2 (edges (1,2), (0,2), (0,1)).
    pub(crate) p2: Vec<[usize; 6]>,
    /// ∇λ_a of the barycentric coordinates, constant per triangle.
    pub(crate) grad_lambda: Vec<[[f64; 2]; 3]>,
    /// Area of each triangle.
    pub(crate) area: Vec<f64>,
    /// Triangles with an edge on Γ_top, with the local vertex indices of that edge and its
    /// length.
    pub(crate) top_edges: Vec<(usize, [usize; 2], f64)>,
    /// Vertex coordinates.
    vertices: Vec<[f64; 2]>,
    /// P2 node coordinates.
    nodes: Vec<[f64; 2]>,
    /// The P2 nodes of Γ_bot, then those of Γ_top (`true`), in node order within each edge.
    pub(crate) clamped: Vec<(usize, bool)>,
}

/// ∇λ_a (rows of the inverse Jacobian) and the area of the triangle with corners `x`.
fn geometry(x: [[f64; 2]; 3]) -> ([[f64; 2]; 3], f64) {
    let (e1, e2) = (
        [x[1][0] - x[0][0], x[1][1] - x[0][1]],
        [x[2][0] - x[0][0], x[2][1] - x[0][1]],
    );
    let det = e1[0] * e2[1] - e1[1] * e2[0];
    // λ1, λ2 gradients: rows of the inverse Jacobian [e1 e2]^{-1}.
    let gl1 = [e2[1] / det, -e2[0] / det];
    let gl2 = [-e1[1] / det, e1[0] / det];
    let gl0 = [-gl1[0] - gl2[0], -gl1[1] - gl2[1]];
    ([gl0, gl1, gl2], 0.5 * det.abs())
}

/// The triangles of the `nx × ny` left/right pattern (module docs) on the vertices
/// k = j (nx+1) + i, row by row.
fn left_right_triangles(nx: usize, ny: usize) -> Vec<[usize; 3]> {
    let nv = nx + 1;
    let mut triangles = Vec::with_capacity(2 * nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let v0 = iy * nv + ix;
            let (v1, v2, v3) = (v0 + 1, v0 + nv, v0 + 1 + nv);
            if (ix + iy) % 2 == 1 {
                triangles.push([v0, v1, v2]);
                triangles.push([v1, v2, v3]);
            } else {
                triangles.push([v0, v1, v3]);
                triangles.push([v0, v2, v3]);
            }
        }
    }
    triangles
}

/// The local vertex pairs of the edges opposite vertex 0, 1, 2 (P2 slots 3, 4, 5).
pub(crate) const LOCAL_EDGES: [(usize, usize); 3] = [(1, 2), (0, 2), (0, 1)];

impl Mesh {
    /// The `n × n` left/right mesh (`n ≥ 1`).
    pub fn unit_square(n: usize) -> Mesh {
        let nv = n + 1;
        let triangles = left_right_triangles(n, n);
        let ng = 2 * n + 1;
        let grid = |k: usize| (2 * (k % nv), 2 * (k / nv));
        let mut p2 = Vec::with_capacity(triangles.len());
        let mut grad_lambda = Vec::with_capacity(triangles.len());
        let mut area = Vec::with_capacity(triangles.len());
        let mut top_edges = Vec::new();
        let h = 1.0 / n as f64;
        for (e, t) in triangles.iter().enumerate() {
            let g = t.map(grid);
            let mid = |a: usize, b: usize| {
                let (ma, mb) = ((g[a].0 + g[b].0) / 2, (g[a].1 + g[b].1) / 2);
                mb * ng + ma
            };
            p2.push([
                g[0].1 * ng + g[0].0,
                g[1].1 * ng + g[1].0,
                g[2].1 * ng + g[2].0,
                mid(1, 2),
                mid(0, 2),
                mid(0, 1),
            ]);
            let (gl, a) = geometry(g.map(|(a, b)| [a as f64 * 0.5 * h, b as f64 * 0.5 * h]));
            grad_lambda.push(gl);
            area.push(a);
            let on_top: Vec<usize> = (0..3).filter(|&a| t[a] / nv == n).collect();
            if on_top.len() == 2 {
                top_edges.push((e, [on_top[0], on_top[1]], h));
            }
        }
        let nf = n as f64;
        let vertices = (0..nv * nv)
            .map(|k| [(k % nv) as f64 / nf, (k / nv) as f64 / nf])
            .collect();
        let s = 0.5 / nf;
        let nodes = (0..ng * ng)
            .map(|m| [(m % ng) as f64 * s, (m / ng) as f64 * s])
            .collect();
        let clamped = [0, ng - 1]
            .into_iter()
            .flat_map(|b| (0..ng).map(move |a| (b * ng + a, b == ng - 1)))
            .collect();
        Mesh {
            grid: Some(n),
            triangles,
            p2,
            grad_lambda,
            area,
            top_edges,
            vertices,
            nodes,
            clamped,
        }
    }

    /// The `nx × ny` left/right mesh of the rectangle [x0, x1] × [y0, y1] as a general mesh
    /// (vertex k = j (nx+1) + i at (x0 + i (x1−x0)/nx, y0 + j (y1−y0)/ny), the triangles of
    /// [`Mesh::unit_square`]'s pattern): the published code's `RectangleMesh(..., "left/right")`.
    pub fn rectangle(lo: [f64; 2], hi: [f64; 2], nx: usize, ny: usize) -> Result<Mesh, MeshError> {
        let nvx = nx + 1;
        let triangles = left_right_triangles(nx, ny);
        let (hx, hy) = ((hi[0] - lo[0]) / nx as f64, (hi[1] - lo[1]) / ny as f64);
        let vertices = (0..nvx * (ny + 1))
            .map(|k| [lo[0] + hx * (k % nvx) as f64, lo[1] + hy * (k / nvx) as f64])
            .collect();
        Mesh::from_triangles(vertices, triangles)
    }

    /// A general mesh: any conforming triangulation of an axis-parallel rectangle (see the
    /// module docs for the node numbering and the clamped edges).
    pub fn from_triangles(
        vertices: Vec<[f64; 2]>,
        triangles: Vec<[usize; 3]>,
    ) -> Result<Mesh, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        let nv = vertices.len();
        if let Some(k) = vertices
            .iter()
            .position(|v| !(v[0].is_finite() && v[1].is_finite()))
        {
            return Err(MeshError::NonFinite { k });
        }
        let mut edge_id: HashMap<(usize, usize), usize> = HashMap::new();
        let mut edge_count: Vec<usize> = Vec::new();
        let mut edge_ends: Vec<[usize; 2]> = Vec::new();
        let mut p2 = Vec::with_capacity(triangles.len());
        let mut grad_lambda = Vec::with_capacity(triangles.len());
        let mut area = Vec::with_capacity(triangles.len());
        for (e, t) in triangles.iter().enumerate() {
            if let Some(&k) = t.iter().find(|&&k| k >= nv) {
                return Err(MeshError::VertexOutOfRange { e, k, nv });
            }
            let (gl, a) = geometry(t.map(|k| vertices[k]));
            let scale = LOCAL_EDGES
                .iter()
                .map(|&(i, j)| dist(vertices[t[i]], vertices[t[j]]))
                .fold(0.0, f64::max);
            if !(a > 1e-14 * scale * scale) {
                return Err(MeshError::Degenerate { e, area: a });
            }
            let mut p = [t[0], t[1], t[2], 0, 0, 0];
            for (slot, &(i, j)) in LOCAL_EDGES.iter().enumerate() {
                let key = (t[i].min(t[j]), t[i].max(t[j]));
                let id = *edge_id.entry(key).or_insert_with(|| {
                    edge_count.push(0);
                    edge_ends.push([key.0, key.1]);
                    edge_count.len() - 1
                });
                edge_count[id] += 1;
                p[3 + slot] = nv + id;
            }
            p2.push(p);
            grad_lambda.push(gl);
            area.push(a);
        }
        if let Some(id) = edge_count.iter().position(|&c| c > 2) {
            let [a, b] = edge_ends[id];
            return Err(MeshError::NonConforming {
                a,
                b,
                count: edge_count[id],
            });
        }
        let mut nodes = vertices.clone();
        nodes.extend(edge_ends.iter().map(|&[a, b]| {
            let (x, y) = (vertices[a], vertices[b]);
            [0.5 * (x[0] + y[0]), 0.5 * (x[1] + y[1])]
        }));
        let (ymin, ymax) = vertices
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[1]), hi.max(v[1]))
            });
        let tol = EDGE_TOL * (ymax - ymin);
        let on = |y: f64, at: f64| (y - at).abs() <= tol;
        let mut clamped: Vec<(usize, bool)> = (0..nodes.len())
            .filter(|&m| on(nodes[m][1], ymin))
            .map(|m| (m, false))
            .collect();
        clamped.extend(
            (0..nodes.len())
                .filter(|&m| on(nodes[m][1], ymax))
                .map(|m| (m, true)),
        );
        let mut top_edges = Vec::new();
        for (e, t) in triangles.iter().enumerate() {
            for &(i, j) in &LOCAL_EDGES {
                let (a, b) = (vertices[t[i]], vertices[t[j]]);
                if on(a[1], ymax) && on(b[1], ymax) {
                    top_edges.push((e, [i, j], dist(a, b)));
                }
            }
        }
        Ok(Mesh {
            grid: None,
            triangles,
            p2,
            grad_lambda,
            area,
            top_edges,
            vertices,
            nodes,
            clamped,
        })
    }

    /// `Some(n)` for the structured `n × n` mesh of the unit square (the cell lattice), `None`
    /// for a general mesh.
    pub fn grid(&self) -> Option<usize> {
        self.grid
    }

    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }

    pub fn num_p2_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Coordinates of P2 node `m`.
    pub fn p2_coords(&self, m: usize) -> [f64; 2] {
        self.nodes[m]
    }

    /// Coordinates of vertex `k`.
    pub fn vertex_coords(&self, k: usize) -> [f64; 2] {
        self.vertices[k]
    }

    /// All vertex coordinates.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    /// The P2 node of vertex `k`.
    pub fn vertex_node(&self, k: usize) -> usize {
        match self.grid {
            Some(n) => {
                let nv = n + 1;
                let (i, j) = (k % nv, k / nv);
                2 * j * (2 * n + 1) + 2 * i
            }
            None => k,
        }
    }

    /// The P2 node ids of triangle `e` (vertices, then the midpoints of edges (1,2), (0,2), (0,1)).
    pub fn p2_nodes_of(&self, e: usize) -> [usize; 6] {
        self.p2[e]
    }

    /// The triangle containing `p` and `p`'s barycentric coordinates there (the first triangle
    /// whose coordinates are all ≥ −1e-12; a linear search), None outside the mesh.
    pub fn locate(&self, p: [f64; 2]) -> Option<(usize, [f64; 3])> {
        (0..self.triangles.len()).find_map(|e| {
            let x0 = self.vertices[self.triangles[e][0]];
            let d = [p[0] - x0[0], p[1] - x0[1]];
            let g = &self.grad_lambda[e];
            let l1 = g[1][0] * d[0] + g[1][1] * d[1];
            let l2 = g[2][0] * d[0] + g[2][1] * d[1];
            let l = [1.0 - l1 - l2, l1, l2];
            l.iter().all(|&v| v >= -1e-12).then_some((e, l))
        })
    }

    /// Physical point of barycentric coordinates `l` in triangle `e`.
    pub(crate) fn point(&self, e: usize, l: &[f64; 3]) -> [f64; 2] {
        let t = self.triangles[e];
        let mut x = [0.0; 2];
        for a in 0..3 {
            let v = self.vertices[t[a]];
            x[0] += l[a] * v[0];
            x[1] += l[a] * v[1];
        }
        x
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn areas_sum_to_one_and_nodes_are_consistent() {
        let m = Mesh::unit_square(6);
        assert_eq!(m.triangles.len(), 72);
        let total: f64 = m.area.iter().sum();
        assert!((total - 1.0).abs() < 1e-14);
        // Every P2 node is used, and each vertex node sits at its vertex.
        let mut used = vec![false; m.num_p2_nodes()];
        for (e, p) in m.p2.iter().enumerate() {
            for a in 0..3 {
                assert_eq!(p[a], m.vertex_node(m.triangles[e][a]));
            }
            for &q in p {
                used[q] = true;
            }
            // Midpoint nodes are at the edge midpoints.
            let x = |a: usize| m.vertex_coords(m.triangles[e][a]);
            for (slot, (a, b)) in [(3, (1, 2)), (4, (0, 2)), (5, (0, 1))] {
                let c = m.p2_coords(p[slot]);
                assert!((c[0] - 0.5 * (x(a)[0] + x(b)[0])).abs() < 1e-14);
                assert!((c[1] - 0.5 * (x(a)[1] + x(b)[1])).abs() < 1e-14);
            }
        }
        assert!(used.iter().all(|&u| u));
        assert_eq!(m.top_edges.len(), 6);
    }

    /// Square (0,0) is "right" (diagonal v0–v3), its neighbours in x and y "left" (diagonal
    /// v1–v2), as DiagonalType.left_right.
    #[test]
    fn diagonal_pattern_is_left_right() {
        let m = Mesh::unit_square(2);
        assert_eq!(m.triangles[0], [0, 1, 4]);
        assert_eq!(m.triangles[1], [0, 3, 4]);
        assert_eq!(m.triangles[2], [1, 2, 4]);
        assert_eq!(m.triangles[3], [2, 4, 5]);
        assert_eq!(m.triangles[4], [3, 4, 6]);
        assert_eq!(m.triangles[5], [4, 6, 7]);
        assert_eq!(m.triangles[6], [4, 5, 8]);
        assert_eq!(m.triangles[7], [4, 7, 8]);
    }

    /// The structured mesh's triangles as a general mesh: the same number of P2 nodes at the
    /// same points (as a set), the same clamped nodes and top edges; each triangle's midpoint
    /// nodes at its edge midpoints.
    #[test]
    fn general_mesh_of_the_structured_triangles() {
        let s = Mesh::unit_square(5);
        let g = Mesh::from_triangles(s.vertices().to_vec(), s.triangles.clone()).unwrap();
        assert_eq!(g.grid(), None);
        assert_eq!(g.num_p2_nodes(), s.num_p2_nodes());
        let key = |m: &Mesh, k: usize| {
            let c = m.p2_coords(k);
            ((c[0] * 1e9).round() as i64, (c[1] * 1e9).round() as i64)
        };
        let set = |m: &Mesh| {
            let mut v: Vec<_> = (0..m.num_p2_nodes()).map(|k| key(m, k)).collect();
            v.sort_unstable();
            v
        };
        assert_eq!(set(&g), set(&s));
        let clamped = |m: &Mesh| {
            let mut v: Vec<_> = m.clamped.iter().map(|&(k, top)| (key(m, k), top)).collect();
            v.sort_unstable();
            v
        };
        assert_eq!(clamped(&g), clamped(&s));
        assert_eq!(g.top_edges.len(), s.top_edges.len());
        for e in 0..g.triangles.len() {
            assert!((g.area[e] - s.area[e]).abs() < 1e-15);
            for (slot, &(a, b)) in LOCAL_EDGES.iter().enumerate() {
                let (x, y) = (
                    g.vertex_coords(g.triangles[e][a]),
                    g.vertex_coords(g.triangles[e][b]),
                );
                let c = g.p2_coords(g.p2[e][3 + slot]);
                assert!((c[0] - 0.5 * (x[0] + y[0])).abs() < 1e-15);
                assert!((c[1] - 0.5 * (x[1] + y[1])).abs() < 1e-15);
                assert_eq!(key(&g, g.p2[e][3 + slot]), key(&s, s.p2[e][3 + slot]));
            }
        }
    }

    /// Bad input is refused by name: a vertex out of range, a degenerate triangle, an edge of
    /// three triangles.
    #[test]
    fn bad_triangulations_are_refused() {
        let v = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [0.5, -1.0]];
        assert!(matches!(
            Mesh::from_triangles(v.clone(), vec![[0, 1, 7]]),
            Err(MeshError::VertexOutOfRange { e: 0, k: 7, nv: 5 })
        ));
        assert!(matches!(
            Mesh::from_triangles(v.clone(), vec![[0, 1, 1]]),
            Err(MeshError::Degenerate { e: 0, .. })
        ));
        assert!(matches!(
            Mesh::from_triangles(v, vec![[0, 1, 2], [0, 1, 3], [0, 1, 4]]),
            Err(MeshError::NonConforming {
                a: 0,
                b: 1,
                count: 3
            })
        ));
    }
}
