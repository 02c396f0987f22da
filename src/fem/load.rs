//! Dead body loads (MODEL.md §3 with a distributed load): the energy gains −∫ f·u dx, so the
//! residual gains −b with b_{(m,k)} = ∫ f_h,k φ_m dx, f_h the P2 interpolant of f (the published
//! code's `Expression(..., degree=2)`), φ_m the P2 shape functions; the tangent is unchanged (f
//! does not depend on q). b is integrated by the 7-point rule, exact for the degree-4 integrand.
//!
//! [`GaussianDipole`] is the regularized dipole of the paper's Fig. 21 (`highres_singlecell` of
//! the published code): the Dirac measures of a horizontal cell at x₀ and x₁ replaced by
//! Gaussians of variance d₀ = δ₀²,
//!
//! f(x) = (f₀ (exp(−|x − x₀|²/(2d₀)) − exp(−|x − x₁|²/(2d₀))), 0),  f₀ = f_trac / (2π d₀),
//!
//! each Gaussian of total mass f_trac.

use super::element::p2_values;
use super::mesh::Mesh;
use super::quadrature::triangle7;

/// The regularized horizontal dipole (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianDipole {
    /// x₀: the centre of the Gaussian of sign +f₀.
    pub x0: [f64; 2],
    /// x₁: the centre of the Gaussian of sign −f₀.
    pub x1: [f64; 2],
    /// δ₀: the Gaussians' standard deviation (d₀ = δ₀²).
    pub delta0: f64,
    /// f_trac: each Gaussian's total force.
    pub traction: f64,
}

impl GaussianDipole {
    /// f₀ = f_trac / (2π δ₀²), the peak force density.
    pub fn amplitude(&self) -> f64 {
        self.traction / (2.0 * std::f64::consts::PI * self.delta0 * self.delta0)
    }

    /// f(x).
    pub fn value(&self, x: [f64; 2]) -> [f64; 2] {
        let d0 = self.delta0 * self.delta0;
        let g = |c: [f64; 2]| (-((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)) / (2.0 * d0)).exp();
        [self.amplitude() * (g(self.x0) - g(self.x1)), 0.0]
    }
}

/// b of the module docs for the load `f` on `mesh`, in the u dofs `2m + k` of P2 node m (length
/// `2 · num_p2_nodes`; the caller pads it to the full dof vector).
pub fn body_load(mesh: &Mesh, f: impl Fn([f64; 2]) -> [f64; 2]) -> Vec<f64> {
    let mut b = vec![0.0; 2 * mesh.num_p2_nodes()];
    let rule = triangle7();
    let phi: Vec<[f64; 6]> = rule.iter().map(|(l, _)| p2_values(l)).collect();
    for e in 0..mesh.triangles.len() {
        let nodes = mesh.p2_nodes_of(e);
        let fv = nodes.map(|m| f(mesh.p2_coords(m)));
        if fv.iter().all(|v| v[0] == 0.0 && v[1] == 0.0) {
            continue;
        }
        for (q, (_, w)) in rule.iter().enumerate() {
            let mut fh = [0.0; 2];
            for a in 0..6 {
                fh[0] += phi[q][a] * fv[a][0];
                fh[1] += phi[q][a] * fv[a][1];
            }
            let wa = w * mesh.area[e];
            for a in 0..6 {
                b[2 * nodes[a]] += wa * phi[q][a] * fh[0];
                b[2 * nodes[a] + 1] += wa * phi[q][a] * fh[1];
            }
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The P2 load of a quadratic f is exact: Σ b · (u interpolating a linear u) = ∫ f·u, here
    /// f = (x², xy), u = (1, y) on the unit square: ∫ x² + x y² = 1/3 + 1/6.
    #[test]
    fn load_integrates_quadratics_exactly() {
        let mesh = Mesh::unit_square(3);
        let b = body_load(&mesh, |x| [x[0] * x[0], x[0] * x[1]]);
        let mut total = 0.0;
        for m in 0..mesh.num_p2_nodes() {
            let y = mesh.p2_coords(m)[1];
            total += b[2 * m] + b[2 * m + 1] * y;
        }
        assert!((total - 0.5).abs() < 1e-14, "{total}");
    }

    /// Each Gaussian carries the total force f_trac: the first moment ∫ f_x x = f_trac (x₀ − x₁)
    /// (x is interpolated exactly, so it is Σ_m b_(m,x) x_m), and ∫ f_x = 0, on a mesh of the
    /// published box with h = δ₀/4.
    #[test]
    fn dipole_gaussians_carry_the_traction() {
        let dip = GaussianDipole {
            x0: [0.51, 0.5],
            x1: [0.49, 0.5],
            delta0: 0.004,
            traction: -0.04,
        };
        let mesh = Mesh::rectangle([0.4, 0.4], [0.6, 0.6], 200, 200).unwrap();
        let b = body_load(&mesh, |x| dip.value(x));
        let (mut moment, mut total) = (0.0, 0.0);
        for m in 0..mesh.num_p2_nodes() {
            moment += b[2 * m] * mesh.p2_coords(m)[0];
            total += b[2 * m];
        }
        let want = dip.traction * 0.02;
        assert!((moment - want).abs() < 1e-3 * want.abs(), "{moment} {want}");
        assert!(total.abs() < 1e-10, "{total}");
    }
}
