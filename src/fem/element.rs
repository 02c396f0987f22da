//! Lagrange shape functions on an affine triangle in barycentric coordinates λ (MODEL.md §2):
//! P1 ψ_a = λ_a; P2 vertex φ_a = λ_a(2λ_a − 1), edge φ_{3+a} = 4 λ_b λ_c for the edge (b, c)
//! opposite vertex a; and the exact P1 mass matrix ∫ ψ_a ψ_b = |T|/12 (1 + δ_ab).

/// The edges (b, c) opposite vertex 0, 1, 2: local P2 nodes 3, 4, 5.
pub(crate) const EDGES: [(usize, usize); 3] = [(1, 2), (0, 2), (0, 1)];

/// The exact P1 element mass matrix of a triangle of area `area`: ∫ ψ_a ψ_b = area/12 (1 + δ_ab).
/// Used by the solvent terms of the residual (MODEL.md §4) and by the L² projection of the
/// dipole count (§8).
#[inline]
pub(crate) fn p1_mass(area: f64) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            m[a][b] = area / 12.0 * if a == b { 2.0 } else { 1.0 };
        }
    }
    m
}

/// The P2 shape functions at `l`: vertices 0–2, then the edge midpoints opposite vertex 0, 1, 2.
pub(crate) fn p2_values(l: &[f64; 3]) -> [f64; 6] {
    let mut v = [0.0; 6];
    for a in 0..3 {
        v[a] = l[a] * (2.0 * l[a] - 1.0);
        let (b, c) = EDGES[a];
        v[3 + a] = 4.0 * l[b] * l[c];
    }
    v
}

/// ∇ of the P2 shape functions at `l`, from the constant ∇λ `gl` of the triangle.
pub(crate) fn p2_grads(l: &[f64; 3], gl: &[[f64; 2]; 3]) -> [[f64; 2]; 6] {
    let mut g = [[0.0; 2]; 6];
    for a in 0..3 {
        for d in 0..2 {
            g[a][d] = (4.0 * l[a] - 1.0) * gl[a][d];
            let (b, c) = EDGES[a];
            g[3 + a][d] = 4.0 * (l[b] * gl[c][d] + l[c] * gl[b][d]);
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The P1 mass matrix integrates 1: its entries sum to the area; the rows to area/3.
    #[test]
    fn p1_mass_sums_to_the_area() {
        let m = p1_mass(0.3);
        let total: f64 = m.iter().flatten().sum();
        assert!((total - 0.3).abs() < 1e-15);
        for row in m {
            assert!((row.iter().sum::<f64>() - 0.1).abs() < 1e-15);
        }
    }

    #[test]
    fn p2_is_nodal_and_a_partition_of_unity() {
        let nodes = [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.5, 0.5],
            [0.5, 0.0, 0.5],
            [0.5, 0.5, 0.0],
        ];
        for (i, l) in nodes.iter().enumerate() {
            let v = p2_values(l);
            for (j, vj) in v.iter().enumerate() {
                assert!((vj - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15);
            }
        }
        let gl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
        let l = [0.2, 0.3, 0.5];
        let g = p2_grads(&l, &gl);
        for d in 0..2 {
            assert!(g.iter().map(|x| x[d]).sum::<f64>().abs() < 1e-14);
        }
    }
}
