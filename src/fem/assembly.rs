//! Global assembly (MODEL.md §3–4, §8): energy E, the residual R and its Jacobian, the
//! engineering stress, all by the 7-point rule, with a local/global split.
//!
//! Per element, the energy part comes from the derivatives of [`Material::density`] in the
//! variables z = (F₁₁, F₁₂, F₂₁, F₂₂ [, c, ∂ₓc, ∂ᵧc] [, p]) ([`Material::derivs`], hand-derived
//! and tested against the density over [`Dual2`]): r_e = Σ_q w_q Bᵀ ∂W/∂z,
//! K_e = Σ_q w_q Bᵀ ∂²W/∂z² B, with B = ∂z/∂(local dofs). E and σ_eng use the density itself.
//! The solvent evolution adds the bilinear terms −∫ η δc, ∫ (c − c_old)/τ δη, ∫ m ∇η·∇δη and
//! ∫ n η δη with exact P1 mass and stiffness.
//! Point loads and Dirichlet rows are the Newton solver's business ([`super::newton`]).
//!
//! The sparsity pattern and the element-to-CSC map are computed once per mesh.

use super::dofs::{DofMap, MAX_LOCAL};
use super::dual::Dual2;
use super::element::{p2_grads, p2_values};
use super::material::{Material, PointError, PointState, Z_P};
use super::mesh::Mesh;
use super::quadrature::{line3, triangle7};

/// A density undefined at a physical point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    pub err: PointError,
    pub x: [f64; 2],
}

/// What varies between assemblies: the state, the old concentration (vertex array) and τ.
#[derive(Debug, Clone, Copy)]
pub struct EvalInput<'a> {
    pub x: &'a [f64],
    pub x_old: &'a [f64],
    pub dt: f64,
}

/// Mesh, material, dofs and the fixed CSC pattern of the Jacobian.
#[derive(Debug, Clone)]
pub struct Assembler {
    pub mesh: Mesh,
    pub mat: Material,
    pub dofs: DofMap,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    /// Value index of local entry (r, c) of element e at `e·nloc² + r·nloc + c`.
    elem_map: Vec<u32>,
    /// Dirichlet dofs (u on Γ_bot and Γ_top) and, for each, its prescribed factor of the top value:
    /// g = top · factor (1 for u_y on Γ_top, 0 otherwise).
    pub dirichlet: Vec<(usize, f64)>,
    pub is_dirichlet: Vec<bool>,
    /// Which variable of [`super::material::Derivs`] each element point variable is (F: 0–3,
    /// then c, ∇c, then p, as the scene has them; unused entries 0).
    zmap: [usize; 8],
}

/// Nested dissection of the grid-point rectangle [a0, a1) × [b0, b1) (see
/// [`Assembler::nested_dissection`]).
fn dissect(a0: usize, a1: usize, b0: usize, b1: usize, ng: usize, out: &mut Vec<usize>) {
    let (wa, wb) = (a1 - a0, b1 - b0);
    let all = |out: &mut Vec<usize>| {
        for b in b0..b1 {
            for a in a0..a1 {
                out.push(b * ng + a);
            }
        }
    };
    if wa * wb <= 48 {
        return all(out);
    }
    // An even line strictly inside the longer side.
    let split = |lo: usize, hi: usize| {
        let mut m = (lo + hi) / 2;
        if m % 2 == 1 {
            m += 1;
        }
        (m > lo && m + 1 < hi).then_some(m)
    };
    if wa >= wb {
        let Some(m) = split(a0, a1) else {
            return all(out);
        };
        dissect(a0, m, b0, b1, ng, out);
        dissect(m + 1, a1, b0, b1, ng, out);
        for b in b0..b1 {
            out.push(b * ng + m);
        }
    } else {
        let Some(m) = split(b0, b1) else {
            return all(out);
        };
        dissect(a0, a1, b0, m, ng, out);
        dissect(a0, a1, m + 1, b1, ng, out);
        for a in a0..a1 {
            out.push(m * ng + a);
        }
    }
}

/// Threads for assembly (fixed, so that sums are the same on every machine).
pub const ASSEMBLY_THREADS: usize = 2;

/// The residual and Jacobian arrays the assembly threads add into, shared between the threads of
/// [`Assembler::assemble`], which give them element sets without a common dof: no entry is
/// touched by two threads. Indices are bounds-checked.
#[derive(Clone, Copy)]
struct Out {
    res: *mut f64,
    n_res: usize,
    vals: *mut f64,
    n_vals: usize,
}

// SAFETY: the pointers come from `&mut` slices borrowed for the whole of `assemble`, and the
// threads write disjoint entries (see `assemble`).
unsafe impl Send for Out {}

impl Out {
    fn new(res: &mut [f64], vals: Option<&mut [f64]>) -> Out {
        let (vals, n_vals) = match vals {
            Some(v) => (v.as_mut_ptr(), v.len()),
            None => (std::ptr::null_mut(), 0),
        };
        Out {
            res: res.as_mut_ptr(),
            n_res: res.len(),
            vals,
            n_vals,
        }
    }

    fn has_vals(&self) -> bool {
        !self.vals.is_null()
    }

    #[inline]
    fn add_res(&self, i: usize, v: f64) {
        assert!(i < self.n_res);
        // SAFETY: in bounds; no other thread writes entry i (see `Out`).
        unsafe { *self.res.add(i) += v }
    }

    #[inline]
    fn add_val(&self, i: usize, v: f64) {
        assert!(i < self.n_vals);
        // SAFETY: in bounds (n_vals is 0 without a matrix); no other thread writes entry i.
        unsafe { *self.vals.add(i) += v }
    }
}

type Local = [f64; MAX_LOCAL];
type LocalMat = [[f64; MAX_LOCAL]; MAX_LOCAL];

impl Assembler {
    pub fn new(mesh: Mesh, mat: Material) -> Assembler {
        let dofs = DofMap::new(&mesh, mat.plane_strain, mat.solvent.is_some());
        let nloc = dofs.nloc;
        let ne = mesh.triangles.len();
        let mut pairs: Vec<u64> = Vec::with_capacity(ne * nloc * nloc);
        for e in 0..ne {
            let (d, _) = dofs.element_dofs(&mesh, e);
            for &c in &d[..nloc] {
                for &r in &d[..nloc] {
                    pairs.push(((c as u64) << 32) | r as u64);
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut col_ptr = vec![0usize; dofs.ndof + 1];
        let mut row_idx = Vec::with_capacity(pairs.len());
        for p in &pairs {
            col_ptr[(p >> 32) as usize + 1] += 1;
            row_idx.push((p & 0xffff_ffff) as usize);
        }
        drop(pairs);
        for k in 0..dofs.ndof {
            col_ptr[k + 1] += col_ptr[k];
        }
        let mut elem_map = vec![0u32; ne * nloc * nloc];
        for e in 0..ne {
            let (d, _) = dofs.element_dofs(&mesh, e);
            for c in 0..nloc {
                let rows = &row_idx[col_ptr[d[c]]..col_ptr[d[c] + 1]];
                for r in 0..nloc {
                    // The pattern holds every element pair by construction.
                    let pos = rows.binary_search(&d[r]).unwrap_or(0);
                    elem_map[e * nloc * nloc + r * nloc + c] = (col_ptr[d[c]] + pos) as u32;
                }
            }
        }
        let ng = 2 * mesh.n + 1;
        let mut dirichlet = Vec::new();
        let mut is_dirichlet = vec![false; dofs.ndof];
        for b in [0, ng - 1] {
            for a in 0..ng {
                let m = b * ng + a;
                for k in 0..2 {
                    let factor = if b == ng - 1 && k == 1 { 1.0 } else { 0.0 };
                    dirichlet.push((2 * m + k, factor));
                    is_dirichlet[2 * m + k] = true;
                }
            }
        }
        let zmap = Self::point_variables(&mat);
        Assembler {
            mesh,
            mat,
            dofs,
            col_ptr,
            row_idx,
            elem_map,
            dirichlet,
            is_dirichlet,
            zmap,
        }
    }

    /// The variables of [`super::material::Derivs`] a material's point state has, in element
    /// order: F, then c and ∇c with a solvent, then p in plane strain.
    fn point_variables(mat: &Material) -> [usize; 8] {
        let hyd = mat.solvent.is_some();
        let present = [true, true, true, true, hyd, hyd, hyd, mat.plane_strain];
        let mut map = [0; 8];
        for (k, z) in (0..8).filter(|&z| present[z]).enumerate() {
            map[k] = z;
        }
        map
    }

    /// A nested-dissection elimination order of the dofs (old indices in elimination order),
    /// from the grid geometry: a region of P2 nodes is split by a line of vertex nodes (an even
    /// grid line, which no element crosses, so it separates the two halves of the matrix graph),
    /// halves first, separator last; small regions in grid order. Each node's dofs (u, then the
    /// P1 unknowns of a vertex) stay together.
    pub fn nested_dissection(&self) -> Vec<usize> {
        let ng = 2 * self.mesh.n + 1;
        let mut nodes = Vec::with_capacity(ng * ng);
        dissect(0, ng, 0, ng, ng, &mut nodes);
        let nv = self.mesh.n + 1;
        let mut order = Vec::with_capacity(self.dofs.ndof);
        for m in nodes {
            order.push(2 * m);
            order.push(2 * m + 1);
            let (a, b) = (m % ng, m / ng);
            if a % 2 == 0 && b % 2 == 0 {
                let k = (b / 2) * nv + a / 2;
                for off in [self.dofs.p, self.dofs.eta, self.dofs.c]
                    .into_iter()
                    .flatten()
                {
                    order.push(off + k);
                }
            }
        }
        order
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// The reference state: u = 0, p = 0, η = 0, c = c̄.
    pub fn reference_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.dofs.ndof];
        if let (Some(off), Some(s)) = (self.dofs.c, &self.mat.solvent) {
            x[off..off + self.dofs.n_vertices].fill(s.c_bar);
        }
        x
    }

    /// Residual (without point loads and Dirichlet rows) into `res`, and, when `vals` is given,
    /// the Jacobian values in the CSC pattern. Both are overwritten.
    ///
    /// Two threads assemble the lower and the upper half of the element rows; the middle row of
    /// squares is left out and assembled after them. The two halves share no node, so they add
    /// into disjoint entries of `res` and `vals`, and every entry receives its contributions in
    /// the same order on every run and machine.
    pub fn assemble(
        &self,
        inp: &EvalInput,
        res: &mut [f64],
        vals: Option<&mut [f64]>,
    ) -> Result<(), Located> {
        res.fill(0.0);
        let out = match vals {
            Some(v) => {
                v.fill(0.0);
                Out::new(res, Some(v))
            }
            None => Out::new(res, None),
        };
        let ne = self.mesh.triangles.len();
        let n = self.mesh.n;
        if ASSEMBLY_THREADS < 2 || n < 4 {
            return self.assemble_range(0..ne, inp, out);
        }
        let row = 2 * n;
        let m = n / 2;
        let (lower, middle, upper) = (0..m * row, m * row..(m + 1) * row, (m + 1) * row..ne);
        let (a, b) = std::thread::scope(|scope| {
            let h = scope.spawn(move || self.assemble_range(upper, inp, out));
            let a = self.assemble_range(lower, inp, out);
            (a, h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
        });
        a?;
        b?;
        self.assemble_range(middle, inp, out)
    }

    fn assemble_range(
        &self,
        range: std::ops::Range<usize>,
        inp: &EvalInput,
        out: Out,
    ) -> Result<(), Located> {
        let nloc = self.dofs.nloc;
        let mut rl: Local = [0.0; MAX_LOCAL];
        let mut kl: LocalMat = [[0.0; MAX_LOCAL]; MAX_LOCAL];
        let want_k = out.has_vals();
        for e in range {
            let (d, _) = self.dofs.element_dofs(&self.mesh, e);
            match (self.mat.solvent.is_some(), self.mat.plane_strain) {
                (false, false) => self.element::<4>(e, &d, inp, want_k, &mut rl, &mut kl)?,
                (false, true) => self.element::<5>(e, &d, inp, want_k, &mut rl, &mut kl)?,
                (true, false) => self.element::<7>(e, &d, inp, want_k, &mut rl, &mut kl)?,
                (true, true) => self.element::<8>(e, &d, inp, want_k, &mut rl, &mut kl)?,
            }
            for r in 0..nloc {
                out.add_res(d[r], rl[r]);
            }
            if want_k {
                let map = &self.elem_map[e * nloc * nloc..(e + 1) * nloc * nloc];
                for r in 0..nloc {
                    for c in 0..nloc {
                        out.add_val(map[r * nloc + c] as usize, kl[r][c]);
                    }
                }
            }
        }
        Ok(())
    }

    /// Field values of element `e` at barycentric point `l` in the fixed variables of
    /// [`super::material::Derivs`]: F, c, ∇c, p (0 where the scene has no such field).
    fn point_values(&self, e: usize, xl: &Local, l: &[f64; 3]) -> [f64; 8] {
        let gl = &self.mesh.grad_lambda[e];
        let g2 = p2_grads(l, gl);
        let mut z = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        for a in 0..6 {
            for i in 0..2 {
                for j in 0..2 {
                    z[2 * i + j] += xl[2 * a + i] * g2[a][j];
                }
            }
        }
        if let Some(o) = self.dofs.local_c() {
            for a in 0..3 {
                z[4] += l[a] * xl[o + a];
                z[5] += gl[a][0] * xl[o + a];
                z[6] += gl[a][1] * xl[o + a];
            }
        }
        if let Some(o) = self.dofs.local_p() {
            for a in 0..3 {
                z[Z_P] += l[a] * xl[o + a];
            }
        }
        z
    }

    /// The point values as `Dual2` variables for E (N = 0: all constants) and σ_eng (N = 4: the
    /// F entries are the variables, the other fields constants).
    fn point_state<const N: usize>(&self, e: usize, xl: &Local, l: &[f64; 3]) -> PointState<N> {
        let z = self.point_values(e, xl, l);
        let cst = |k: usize| Dual2::cst(z[k]);
        PointState {
            f: [0, 1, 2, 3].map(|k| Dual2::var(z[k], k)),
            c: cst(4),
            grad_c: [cst(5), cst(6)],
            p: cst(Z_P),
        }
    }

    fn gather(&self, d: &[usize; MAX_LOCAL], x: &[f64]) -> Local {
        let mut xl = [0.0; MAX_LOCAL];
        for r in 0..self.dofs.nloc {
            xl[r] = x[d[r]];
        }
        xl
    }

    fn element<const N: usize>(
        &self,
        e: usize,
        d: &[usize; MAX_LOCAL],
        inp: &EvalInput,
        want_k: bool,
        rl: &mut Local,
        kl: &mut LocalMat,
    ) -> Result<(), Located> {
        let nloc = self.dofs.nloc;
        let xl = self.gather(d, inp.x);
        rl[..nloc].fill(0.0);
        if want_k {
            for row in kl[..nloc].iter_mut() {
                row[..nloc].fill(0.0);
            }
        }
        let gl = &self.mesh.grad_lambda[e];
        let area = self.mesh.area[e];
        let lc = self.dofs.local_c();
        let lp = self.dofs.local_p();
        let hyd = lc.is_some();
        let zmap = &self.zmap;
        for (l, w) in triangle7() {
            let z = self.point_values(e, &xl, &l);
            let dens = self.mat.derivs(&z).map_err(|err| Located {
                err,
                x: self.mesh.point(e, &l),
            })?;
            let wq = w * area;
            // B = ∂z/∂(local dofs), N × nloc, by rows: the F rows have 6 entries (the u dofs of
            // one component), the c, ∇c and p rows 3 (the P1 dofs).
            let g2 = p2_grads(&l, gl);
            let mut b = [([0usize; 6], [0.0; 6], 0usize); N];
            for i in 0..2 {
                for j in 0..2 {
                    let row = &mut b[2 * i + j];
                    for a in 0..6 {
                        row.0[a] = 2 * a + i;
                        row.1[a] = g2[a][j];
                    }
                    row.2 = 6;
                }
            }
            let mut p1_row = |z: usize, o: usize, v: [f64; 3]| {
                for a in 0..3 {
                    b[z].0[a] = o + a;
                    b[z].1[a] = v[a];
                }
                b[z].2 = 3;
            };
            if let Some(o) = lc {
                p1_row(4, o, l);
                p1_row(5, o, [gl[0][0], gl[1][0], gl[2][0]]);
                p1_row(6, o, [gl[0][1], gl[1][1], gl[2][1]]);
            }
            if let Some(o) = lp {
                p1_row(if hyd { 7 } else { 4 }, o, l);
            }
            for (z, (cols, vals, len)) in b.iter().enumerate() {
                let gz = dens.g[zmap[z]];
                for k in 0..*len {
                    rl[cols[k]] += wq * gz * vals[k];
                }
            }
            if want_k {
                // (H B)[z][c], then the upper triangle of Bᵀ H B (K is symmetric: mirrored below).
                let mut hb = [[0.0; MAX_LOCAL]; N];
                for (z, hbz) in hb.iter_mut().enumerate() {
                    for (z2, (cols, vals, len)) in b.iter().enumerate() {
                        let h = dens.h[zmap[z]][zmap[z2]];
                        if h != 0.0 {
                            for k in 0..*len {
                                hbz[cols[k]] += h * vals[k];
                            }
                        }
                    }
                }
                for (z, (cols, vals, len)) in b.iter().enumerate() {
                    for k in 0..*len {
                        let r = cols[k];
                        let s = wq * vals[k];
                        for c in r..nloc {
                            kl[r][c] += s * hb[z][c];
                        }
                    }
                }
            }
        }
        if want_k {
            for r in 0..nloc {
                for c in 0..r {
                    kl[r][c] = kl[c][r];
                }
            }
        }
        // Solvent evolution terms (bilinear, exact P1 mass and stiffness).
        if let (Some(s), Some(le), Some(lc)) = (&self.mat.solvent, self.dofs.local_eta(), lc) {
            let tri = &self.mesh.triangles[e];
            let c_off = self.dofs.c.unwrap_or(0);
            for a in 0..3 {
                for bb in 0..3 {
                    let m = area / 12.0 * if a == bb { 2.0 } else { 1.0 };
                    let k = area * (gl[a][0] * gl[bb][0] + gl[a][1] * gl[bb][1]);
                    let eta_b = xl[le + bb];
                    let dc = xl[lc + bb] - inp.x_old[c_off + tri[bb]];
                    rl[lc + a] -= m * eta_b;
                    rl[le + a] += m * dc / inp.dt + (s.mobility * k + s.reaction * m) * eta_b;
                    if want_k {
                        kl[lc + a][le + bb] -= m;
                        kl[le + a][lc + bb] += m / inp.dt;
                        kl[le + a][le + bb] += s.mobility * k + s.reaction * m;
                    }
                }
            }
        }
        Ok(())
    }

    /// R(x; q_old′) from R(x; q_old) (as [`Assembler::assemble`] writes it): q_old enters R only
    /// through the term ∫ (c − c_old)/τ δη, so the η rows change by Σ_b M_ab (c_old − c_old′)_b/τ,
    /// M the exact P1 mass matrix. A no-op without a solvent.
    pub fn change_old_state(&self, res: &mut [f64], x_old: &[f64], x_old_new: &[f64], dt: f64) {
        let (Some(c_off), Some(eta_off)) = (self.dofs.c, self.dofs.eta) else {
            return;
        };
        for (e, tri) in self.mesh.triangles.iter().enumerate() {
            let area = self.mesh.area[e];
            for a in 0..3 {
                let mut s = 0.0;
                for bb in 0..3 {
                    let m = area / 12.0 * if a == bb { 2.0 } else { 1.0 };
                    s += m * (x_old[c_off + tri[bb]] - x_old_new[c_off + tri[bb]]);
                }
                res[eta_off + tri[a]] += s / dt;
            }
        }
    }

    /// det F > 0 at every quadrature point (checked on converged states).
    pub fn check_state(&self, x: &[f64]) -> Result<(), Located> {
        for e in 0..self.mesh.triangles.len() {
            let (d, _) = self.dofs.element_dofs(&self.mesh, e);
            let xl = self.gather(&d, x);
            for (l, _) in triangle7() {
                let z = self.point_values(e, &xl, &l);
                self.mat
                    .check_det([z[0], z[1], z[2], z[3]])
                    .map_err(|err| Located {
                        err,
                        x: self.mesh.point(e, &l),
                    })?;
            }
        }
        Ok(())
    }

    /// E = ∫ W (MODEL.md §3).
    pub fn energy(&self, x: &[f64]) -> Result<f64, Located> {
        let mut total = 0.0;
        for e in 0..self.mesh.triangles.len() {
            let (d, _) = self.dofs.element_dofs(&self.mesh, e);
            let xl = self.gather(&d, x);
            for (l, w) in triangle7() {
                let q = self.point_state::<0>(e, &xl, &l);
                let dens = self.mat.density(&q).map_err(|err| Located {
                    err,
                    x: self.mesh.point(e, &l),
                })?;
                total += w * self.mesh.area[e] * dens.v;
            }
        }
        Ok(total)
    }

    /// σ_eng = ∫_{Γ_top} n·P n ds = ∫ ∂W/∂F₂₂ ds (MODEL.md §8), 3-point Gauss per edge.
    pub fn stress(&self, x: &[f64]) -> Result<f64, Located> {
        let h = 1.0 / self.mesh.n as f64;
        let mut total = 0.0;
        for &(e, [a, b]) in &self.mesh.top_edges {
            let (d, _) = self.dofs.element_dofs(&self.mesh, e);
            let xl = self.gather(&d, x);
            for (s, w) in line3() {
                let mut l = [0.0; 3];
                l[a] = 1.0 - s;
                l[b] = s;
                let q = self.point_state::<4>(e, &xl, &l);
                let dens = self.mat.density(&q).map_err(|err| Located {
                    err,
                    x: self.mesh.point(e, &l),
                })?;
                total += w * h * dens.g[3];
            }
        }
        Ok(total)
    }

    /// tr(C̄ − I₃) at each vertex, averaged over the triangles that share it.
    pub fn vertex_trace(&self, x: &[f64]) -> Vec<f64> {
        let nv = self.dofs.n_vertices;
        let mut sum = vec![0.0; nv];
        let mut count = vec![0usize; nv];
        for e in 0..self.mesh.triangles.len() {
            let (d, _) = self.dofs.element_dofs(&self.mesh, e);
            let xl = self.gather(&d, x);
            for a in 0..3 {
                let mut l = [0.0; 3];
                l[a] = 1.0;
                let z = self.point_values(e, &xl, &l);
                let k = self.mesh.triangles[e][a];
                sum[k] += self.mat.trace_c([z[0], z[1], z[2], z[3]], z[4]);
                count[k] += 1;
            }
        }
        sum.iter()
            .zip(&count)
            .map(|(s, &c)| s / c.max(1) as f64)
            .collect()
    }

    /// Vertex values of u.
    pub fn vertex_u(&self, x: &[f64]) -> Vec<[f64; 2]> {
        (0..self.dofs.n_vertices)
            .map(|k| {
                let m = self.mesh.vertex_node(k);
                [x[2 * m], x[2 * m + 1]]
            })
            .collect()
    }

    /// u(x) at a point of element `e` (P2 interpolation), for tests.
    pub fn u_at(&self, x: &[f64], e: usize, l: &[f64; 3]) -> [f64; 2] {
        let (d, _) = self.dofs.element_dofs(&self.mesh, e);
        let v = p2_values(l);
        let mut u = [0.0; 2];
        for a in 0..6 {
            u[0] += v[a] * x[d[2 * a]];
            u[1] += v[a] * x[d[2 * a + 1]];
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::material::test_material;
    use crate::model::{Dynamics, Kinematics, Law};

    /// u = (−2x, 0) folds the sheet over (F₁₁ = −1, det F = −1): the state check names it, with
    /// a location inside the sheet; the undeformed state passes.
    #[test]
    fn inverted_states_are_rejected() {
        let a = Assembler::new(
            Mesh::unit_square(3),
            test_material(Law::NeoHooke, Kinematics::PlaneStress, None),
        );
        let mut x = a.reference_state();
        assert!(a.check_state(&x).is_ok());
        for m in 0..a.mesh.num_p2_nodes() {
            x[2 * m] = -2.0 * a.mesh.p2_coords(m)[0];
        }
        match a.check_state(&x) {
            Err(Located {
                err: PointError::DetF(det),
                x: [px, py],
            }) => {
                assert!((det + 1.0).abs() < 1e-12, "{det}");
                assert!((0.0..=1.0).contains(&px) && (0.0..=1.0).contains(&py));
            }
            other => panic!("expected det F error, got {other:?}"),
        }
    }

    /// The two assembly threads get element sets without a common dof, and the threaded
    /// assembly equals a serial pass over all elements (to roundoff: only the order of the
    /// sums differs), for the largest element (hydrogel, plane strain) at n = 8.
    #[test]
    fn threaded_assembly_matches_serial() {
        let n = 8;
        let mat = test_material(
            Law::NeoHooke,
            Kinematics::PlaneStrain,
            Some(Dynamics::AllenCahn),
        );
        let a = Assembler::new(Mesh::unit_square(n), mat);
        let (row, m) = (2 * n, n / 2);
        let dofs_of = |r: std::ops::Range<usize>| {
            let mut set = std::collections::BTreeSet::new();
            for e in r {
                let (d, _) = a.dofs.element_dofs(&a.mesh, e);
                set.extend(d[..a.dofs.nloc].iter().copied());
            }
            set
        };
        let lower = dofs_of(0..m * row);
        let upper = dofs_of((m + 1) * row..a.mesh.triangles.len());
        assert!(!lower.is_empty() && !upper.is_empty());
        assert!(lower.is_disjoint(&upper));
        let mut x = a.reference_state();
        for (k, v) in x.iter_mut().enumerate() {
            *v += 1e-2 * ((k as f64) * 0.37).sin();
        }
        let old = a.reference_state();
        let inp = EvalInput {
            x: &x,
            x_old: &old,
            dt: 1e-3,
        };
        let (mut r1, mut v1) = (vec![0.0; a.dofs.ndof], vec![0.0; a.nnz()]);
        a.assemble(&inp, &mut r1, Some(&mut v1)).unwrap();
        let (mut r2, mut v2) = (vec![0.0; a.dofs.ndof], vec![0.0; a.nnz()]);
        a.assemble_range(
            0..a.mesh.triangles.len(),
            &inp,
            Out::new(&mut r2, Some(&mut v2)),
        )
        .unwrap();
        let close = |p: &[f64], q: &[f64]| {
            let scale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            p.iter().zip(q).all(|(u, v)| (u - v).abs() <= 1e-13 * scale)
        };
        assert!(close(&r1, &r2) && close(&v1, &v2));
        assert!(r1.iter().any(|v| *v != 0.0) && v1.iter().any(|v| *v != 0.0));
    }

    /// Changing q_old in a residual by the mass-matrix term equals assembling it anew at the
    /// other q_old (to roundoff), for a hydrogel; elastic residuals do not depend on q_old.
    #[test]
    fn old_state_enters_the_residual_linearly() {
        for solvent in [true, false] {
            let dynamics = solvent.then_some(Dynamics::AllenCahn);
            let mat = test_material(Law::NeoHooke, Kinematics::PlaneStress, dynamics);
            let a = Assembler::new(Mesh::unit_square(5), mat);
            let wig = |k: usize, s: f64| 1e-2 * ((k as f64) * s).sin();
            let base = a.reference_state();
            let x: Vec<f64> = base
                .iter()
                .enumerate()
                .map(|(k, v)| v + wig(k, 0.37))
                .collect();
            let o1: Vec<f64> = base
                .iter()
                .enumerate()
                .map(|(k, v)| v + wig(k, 1.1))
                .collect();
            let o2: Vec<f64> = base
                .iter()
                .enumerate()
                .map(|(k, v)| v + wig(k, 2.3))
                .collect();
            let dt = 1e-3;
            let mut r1 = vec![0.0; a.dofs.ndof];
            a.assemble(
                &EvalInput {
                    x: &x,
                    x_old: &o1,
                    dt,
                },
                &mut r1,
                None,
            )
            .unwrap();
            let mut r2 = vec![0.0; a.dofs.ndof];
            a.assemble(
                &EvalInput {
                    x: &x,
                    x_old: &o2,
                    dt,
                },
                &mut r2,
                None,
            )
            .unwrap();
            let changed = r1 != r2;
            assert_eq!(changed, solvent);
            a.change_old_state(&mut r1, &o1, &o2, dt);
            let scale = r2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (p, q) in r1.iter().zip(&r2) {
                assert!((p - q).abs() <= 1e-13 * scale, "{p} {q}");
            }
        }
    }
}
