//! The structured mesh of MODEL.md §1: Ω = (0,1)², `n × n` squares, each split by a diagonal in
//! the "left/right" pattern of dolfinx's `DiagonalType.left_right` and legacy DOLFIN: each row
//! starts "right" (iy even) or "left" (iy odd) and the diagonal alternates from square to square
//! along the row, a checkerboard: square (ix, iy) is "right", cells (v0,v1,v3),(v0,v2,v3), when
//! ix + iy is even, and "left", cells (v0,v1,v2),(v1,v2,v3), when it is odd.
//!
//! Vertices are indexed `k = j (n+1) + i` at (i/n, j/n): the cell lattice of §5. P2 nodes are the
//! points of the twice-refined grid, `m = b (2n+1) + a` at (a/2n, b/2n): vertex (i, j) is node
//! (2i, 2j), and every edge midpoint (horizontal, vertical or the square's one diagonal) is a
//! distinct grid point.

/// The mesh and its P2 node numbering.
#[derive(Debug, Clone)]
pub struct Mesh {
    pub n: usize,
    /// Vertex ids of each triangle.
    pub triangles: Vec<[usize; 3]>,
    /// P2 node ids of each triangle: vertices 0–2, then the midpoints of the edges opposite
    /// vertex 0, 1, 2 (edges (1,2), (0,2), (0,1)).
    pub(crate) p2: Vec<[usize; 6]>,
    /// ∇λ_a of the barycentric coordinates, constant per triangle.
    pub(crate) grad_lambda: Vec<[[f64; 2]; 3]>,
    /// Area of each triangle.
    pub(crate) area: Vec<f64>,
    /// Triangles with an edge on Γ_top, with the local vertex indices of that edge.
    pub(crate) top_edges: Vec<(usize, [usize; 2])>,
}

impl Mesh {
    /// The `n × n` left/right mesh (`n ≥ 1`).
    pub fn unit_square(n: usize) -> Mesh {
        let nv = n + 1;
        let mut triangles = Vec::with_capacity(2 * n * n);
        for iy in 0..n {
            for ix in 0..n {
                let v0 = iy * nv + ix;
                let v1 = v0 + 1;
                let v2 = v0 + nv;
                let v3 = v1 + nv;
                if (ix + iy) % 2 == 1 {
                    triangles.push([v0, v1, v2]);
                    triangles.push([v1, v2, v3]);
                } else {
                    triangles.push([v0, v1, v3]);
                    triangles.push([v0, v2, v3]);
                }
            }
        }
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
            let x = g.map(|(a, b)| [a as f64 * 0.5 * h, b as f64 * 0.5 * h]);
            let (e1, e2) = (
                [x[1][0] - x[0][0], x[1][1] - x[0][1]],
                [x[2][0] - x[0][0], x[2][1] - x[0][1]],
            );
            let det = e1[0] * e2[1] - e1[1] * e2[0];
            // λ1, λ2 gradients: rows of the inverse Jacobian [e1 e2]^{-1}.
            let gl1 = [e2[1] / det, -e2[0] / det];
            let gl2 = [-e1[1] / det, e1[0] / det];
            let gl0 = [-gl1[0] - gl2[0], -gl1[1] - gl2[1]];
            grad_lambda.push([gl0, gl1, gl2]);
            area.push(0.5 * det.abs());
            let on_top: Vec<usize> = (0..3).filter(|&a| t[a] / nv == n).collect();
            if on_top.len() == 2 {
                top_edges.push((e, [on_top[0], on_top[1]]));
            }
        }
        Mesh {
            n,
            triangles,
            p2,
            grad_lambda,
            area,
            top_edges,
        }
    }

    pub(crate) fn num_vertices(&self) -> usize {
        (self.n + 1) * (self.n + 1)
    }

    pub fn num_p2_nodes(&self) -> usize {
        (2 * self.n + 1) * (2 * self.n + 1)
    }

    /// Coordinates of P2 node `m`.
    pub fn p2_coords(&self, m: usize) -> [f64; 2] {
        let ng = 2 * self.n + 1;
        let s = 0.5 / self.n as f64;
        [(m % ng) as f64 * s, (m / ng) as f64 * s]
    }

    /// Coordinates of vertex `k`.
    pub(crate) fn vertex_coords(&self, k: usize) -> [f64; 2] {
        let nv = self.n + 1;
        [
            (k % nv) as f64 / self.n as f64,
            (k / nv) as f64 / self.n as f64,
        ]
    }

    /// The P2 node of vertex `k`.
    pub fn vertex_node(&self, k: usize) -> usize {
        let nv = self.n + 1;
        let (i, j) = (k % nv, k / nv);
        2 * j * (2 * self.n + 1) + 2 * i
    }

    /// Physical point of barycentric coordinates `l` in triangle `e`.
    pub(crate) fn point(&self, e: usize, l: &[f64; 3]) -> [f64; 2] {
        let t = self.triangles[e];
        let mut x = [0.0; 2];
        for a in 0..3 {
            let v = self.vertex_coords(t[a]);
            x[0] += l[a] * v[0];
            x[1] += l[a] * v[1];
        }
        x
    }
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
}
