//! The effective dipole count of MODEL.md §8 (paper eq. 31):
//! N_dipole = ∫ ‖f_h‖ dx / N₁, f_h the L² projection (consistent P1 mass matrix) of the nodal
//! point forces onto continuous P1 vectors, integrated by the 7-point rule; N₁ the same integral
//! for one isolated interior horizontal dipole on the same mesh, so a lone cell counts 1 and
//! overlapping aligned dipoles count less. Every load counts, also those on clamped vertices
//! (they are the cells' traction, whether or not the sheet there can respond).

use super::element::p1_mass;
use super::mesh::Mesh;
use super::quadrature::triangle7;
use crate::model::VertexLoad;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;

/// P1 mass matrix (factored once per mesh) and the one-dipole normalisation N₁.
pub struct DipoleCounter {
    n: usize,
    mesh: Mesh,
    mass: Llt<usize, f64>,
    n1: f64,
}

impl DipoleCounter {
    /// `None` only if the mass matrix cannot be factored (it is SPD on every valid mesh).
    pub fn new(n: usize, traction: f64) -> Option<DipoleCounter> {
        let mesh = Mesh::unit_square(n);
        let nv = mesh.num_vertices();
        let mut trip = Vec::with_capacity(9 * mesh.triangles.len());
        for (e, t) in mesh.triangles.iter().enumerate() {
            let m = p1_mass(mesh.area[e]);
            for a in 0..3 {
                for b in 0..3 {
                    trip.push(Triplet::new(t[a], t[b], m[a][b]));
                }
            }
        }
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(nv, nv, &trip).ok()?;
        let mass = m.sp_cholesky(Side::Lower).ok()?;
        let mut c = DipoleCounter {
            n,
            mesh,
            mass,
            n1: 1.0,
        };
        let (i, j) = (n / 2, n / 2);
        let lone = [
            VertexLoad {
                i: i - 1,
                j,
                f: [traction, 0.0],
            },
            VertexLoad {
                i: i + 1,
                j,
                f: [-traction, 0.0],
            },
        ];
        c.n1 = c.integral(&lone);
        Some(c)
    }

    /// ∫ ‖f_h‖ dx for these loads.
    fn integral(&self, loads: &[VertexLoad]) -> f64 {
        let nv = self.mesh.num_vertices();
        let mut rhs = faer::Mat::<f64>::zeros(nv, 2);
        for l in loads {
            let k = l.j * (self.n + 1) + l.i;
            if k < nv {
                rhs[(k, 0)] += l.f[0];
                rhs[(k, 1)] += l.f[1];
            }
        }
        self.mass.solve_in_place(rhs.as_mut());
        let mut total = 0.0;
        for (e, t) in self.mesh.triangles.iter().enumerate() {
            if t.iter().all(|&k| rhs[(k, 0)] == 0.0 && rhs[(k, 1)] == 0.0) {
                continue;
            }
            for (l, w) in triangle7() {
                let mut f = [0.0; 2];
                for a in 0..3 {
                    f[0] += l[a] * rhs[(t[a], 0)];
                    f[1] += l[a] * rhs[(t[a], 1)];
                }
                total += w * self.mesh.area[e] * f[0].hypot(f[1]);
            }
        }
        total
    }

    /// N_dipole = ∫ ‖f_h‖ / N₁.
    pub fn count(&self, loads: &[VertexLoad]) -> f64 {
        self.integral(loads) / self.n1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two point loads of a dipole centred at vertex (i, j) along the lattice direction
    /// (di, dj) ∈ {(1, 0), (0, 1)}, pulling its ends towards the centre (MODEL.md §5).
    fn dipole(i: usize, j: usize, (di, dj): (usize, usize), t: f64) -> [VertexLoad; 2] {
        let e = [di as f64, dj as f64];
        [
            VertexLoad {
                i: i - di,
                j: j - dj,
                f: [t * e[0], t * e[1]],
            },
            VertexLoad {
                i: i + di,
                j: j + dj,
                f: [-t * e[0], -t * e[1]],
            },
        ]
    }

    /// 1 for a lone interior cell, less than 2 for two cells sharing a vertex, 2 for two far
    /// apart. N₁ is the cell at the centre; the L² projection is global (M⁻¹ has a decaying
    /// tail), so elsewhere a lone cell counts 1 only to the size of that tail (below 1e-3 here).
    #[test]
    fn dipole_count_normalisation() {
        let n = 40;
        let t = 1e-3;
        let c = DipoleCounter::new(n, t).unwrap();
        let count = |cells: &[(usize, usize, (usize, usize))]| {
            let loads: Vec<VertexLoad> = cells
                .iter()
                .flat_map(|&(i, j, d)| dipole(i, j, d, t))
                .collect();
            c.count(&loads)
        };
        let (h, v) = ((1, 0), (0, 1));
        let one = count(&[(20, 20, h)]);
        assert!((one - 1.0).abs() < 1e-12, "{one}");
        let off_centre = count(&[(13, 25, h)]);
        assert!((off_centre - 1.0).abs() < 1e-3, "{off_centre}");
        let sharing = count(&[(20, 20, h), (22, 20, h)]);
        assert!(sharing < 2.0 - 1e-3 && sharing > 1.0, "{sharing}");
        let apart = count(&[(10, 10, h), (30, 30, h)]);
        assert!((apart - 2.0).abs() < 2e-3, "{apart}");
        // A vertical dipole has the same magnitude pattern rotated: counts 1 as well.
        let vertical = count(&[(20, 20, v)]);
        assert!((vertical - 1.0).abs() < 1e-3, "{vertical}");
    }
}
