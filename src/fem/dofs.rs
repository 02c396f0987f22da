//! Unknowns of MODEL.md §2 and their global numbering.
//!
//! u (P2 vector): dof `2m + k` for P2 node m, component k; then, where the scene has them, one P1
//! block each for p (plane strain), η and c (hydrogel), indexed by vertex. Elastic scenes have no
//! η, c blocks at all. Element-local order: the 12 u dofs (node a, component k → 2a + k), then
//! 3 p, 3 η, 3 c.

use super::mesh::Mesh;

pub(crate) const MAX_LOCAL: usize = 21;

#[derive(Debug, Clone, PartialEq)]
pub struct DofMap {
    pub n_u: usize,
    pub n_vertices: usize,
    pub p: Option<usize>,
    pub eta: Option<usize>,
    pub c: Option<usize>,
    pub ndof: usize,
    /// Dofs per element.
    pub(crate) nloc: usize,
}

impl DofMap {
    pub(crate) fn new(mesh: &Mesh, plane_strain: bool, hydrogel: bool) -> DofMap {
        let n_u = 2 * mesh.num_p2_nodes();
        let nv = mesh.num_vertices();
        let mut next = n_u;
        let mut block = |on: bool| {
            on.then(|| {
                let off = next;
                next += nv;
                off
            })
        };
        let p = block(plane_strain);
        let eta = block(hydrogel);
        let c = block(hydrogel);
        let nloc = 12 + 3 * (p.is_some() as usize + 2 * hydrogel as usize);
        DofMap {
            n_u,
            n_vertices: nv,
            p,
            eta,
            c,
            ndof: next,
            nloc,
        }
    }

    /// `(ndof, nloc)` (all dofs, dofs per element) of the dof map on the `n`×`n` unit-square
    /// mesh, computed without building the mesh; `ndof` as a float so that any `n` fits (for
    /// memory estimates).
    pub fn count(n: usize, plane_strain: bool, hydrogel: bool) -> (f64, usize) {
        let n = n as f64;
        let blocks = plane_strain as usize + 2 * hydrogel as usize;
        let p2_nodes = (2.0 * n + 1.0).powi(2);
        let vertices = (n + 1.0).powi(2);
        (2.0 * p2_nodes + blocks as f64 * vertices, 12 + 3 * blocks)
    }

    /// Global dofs of element `e` in local order.
    pub(crate) fn element_dofs(&self, mesh: &Mesh, e: usize) -> ([usize; MAX_LOCAL], usize) {
        let mut d = [0usize; MAX_LOCAL];
        let nodes = &mesh.p2[e];
        for a in 0..6 {
            d[2 * a] = 2 * nodes[a];
            d[2 * a + 1] = 2 * nodes[a] + 1;
        }
        let mut k = 12;
        for off in [self.p, self.eta, self.c].into_iter().flatten() {
            for a in 0..3 {
                d[k] = off + mesh.triangles[e][a];
                k += 1;
            }
        }
        (d, k)
    }

    /// Local offset of the p, η, c blocks within an element.
    pub(crate) fn local_p(&self) -> Option<usize> {
        self.p.map(|_| 12)
    }
    pub(crate) fn local_eta(&self) -> Option<usize> {
        self.eta.map(|_| 12 + 3 * self.p.is_some() as usize)
    }
    pub(crate) fn local_c(&self) -> Option<usize> {
        self.c.map(|_| 15 + 3 * self.p.is_some() as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MODEL.md §2: elastic plane stress carries u only, plane strain adds p, hydrogels η and c;
    /// elastic scenes have no solvent unknowns at all.
    #[test]
    fn unknowns_per_variant() {
        let m = Mesh::unit_square(5);
        let (nu, nv) = (2 * 11 * 11, 36);
        let cases = [
            (false, false, nu, 12),
            (true, false, nu + nv, 15),
            (false, true, nu + 2 * nv, 18),
            (true, true, nu + 3 * nv, 21),
        ];
        for (ps, hyd, ndof, nloc) in cases {
            let d = DofMap::new(&m, ps, hyd);
            assert_eq!((d.ndof, d.nloc), (ndof, nloc));
            assert_eq!(d.eta.is_some() || d.c.is_some(), hyd);
            assert_eq!(d.p.is_some(), ps);
            assert_eq!(DofMap::count(5, ps, hyd), (ndof as f64, nloc));
        }
    }
}
