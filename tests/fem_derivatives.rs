//! Residual and Jacobian of the native discretization against finite differences, for every
//! variant {neo-Hooke, Gent} × {plane stress, plane strain} × {elastic, hydrogel (Allen–Cahn,
//! Cahn–Hilliard)} at a perturbed, loaded, stretched state on a 4 × 4 mesh (MODEL.md §3–4).
//!
//! Expected values are independent of the assembly: central differences of the energy E
//! (a plain sum of density values at quadrature points) and of the residual itself.

use abm_fenicsx::backend::{native::Native, Backend, VertexLoad};
use abm_fenicsx::fem::assembly::EvalInput;

mod common;
use common::variants::{all_variants, label};

/// A deterministic pseudo-random sequence in (−1, 1).
fn wiggle(k: usize) -> f64 {
    common::variants::wiggle(k, 12.9898)
}

/// A perturbed state: u stretched by 0.1 plus noise, c = c̄ + noise, η and p noise.
fn perturbed(b: &mut Native) -> Vec<f64> {
    b.add_predictor(0.1).unwrap();
    let mut x = b.save().unwrap();
    let d = b.asm().dofs.clone();
    for (k, v) in x.iter_mut().enumerate() {
        let amp = if k < d.n_u {
            0.01
        } else if Some(k) >= d.c {
            0.005
        } else {
            0.05
        };
        *v += amp * wiggle(k);
    }
    x
}

#[test]
fn residual_is_the_energy_gradient_and_jacobian_its_derivative() {
    // Soften the mobility so the η terms are of the size of the others.
    for s in all_variants(4, 3.0) {
        let mut b = Native::new(&s);
        b.set_loads(&[
            VertexLoad {
                i: 1,
                j: 2,
                f: [1e-2, -2e-2],
            },
            VertexLoad {
                i: 3,
                j: 1,
                f: [-3e-2, 1e-2],
            },
        ])
        .unwrap();
        let x = perturbed(&mut b);
        let asm = b.asm();
        let d = asm.dofs.clone();
        let x_old: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, v)| v + 0.003 * wiggle(k + 7))
            .collect();
        let dt = 0.05;
        let loads = b.loads().to_vec();
        let res_of = |x: &[f64]| {
            let mut r = vec![0.0; d.ndof];
            asm.assemble(
                &EvalInput {
                    x,
                    x_old: &x_old,
                    dt,
                },
                &mut r,
                None,
            )
            .unwrap();
            for (ri, fi) in r.iter_mut().zip(&loads) {
                *ri -= fi;
            }
            r
        };
        // With η = 0 the u, p and c rows are the gradient of E − ⟨f, u⟩ (E does not involve η).
        let mut x0 = x.clone();
        if let Some(o) = d.eta {
            x0[o..o + d.n_vertices].fill(0.0);
        }
        let r0 = res_of(&x0);
        let pi = |x: &[f64]| {
            asm.energy(x).unwrap() - x.iter().zip(&loads).map(|(a, f)| a * f).sum::<f64>()
        };
        let h = 1e-6;
        let scale = r0.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for k in 0..d.ndof {
            if Some(k) >= d.eta && Some(k) < d.c {
                continue; // η rows are checked through the Jacobian below
            }
            let (mut xp, mut xm) = (x0.clone(), x0.clone());
            xp[k] += h;
            xm[k] -= h;
            let fd = (pi(&xp) - pi(&xm)) / (2.0 * h);
            assert!(
                (r0[k] - fd).abs() < 1e-6 * scale,
                "{}: dof {k}: R = {} but dE = {fd}",
                label(&s),
                r0[k]
            );
        }
        // J v against central differences of R along a few directions.
        let mut r = vec![0.0; d.ndof];
        let mut vals = vec![0.0; asm.nnz()];
        asm.assemble(
            &EvalInput {
                x: &x,
                x_old: &x_old,
                dt,
            },
            &mut r,
            Some(&mut vals),
        )
        .unwrap();
        for dir in 0..3 {
            let v: Vec<f64> = (0..d.ndof).map(|k| wiggle(k * 3 + dir + 11)).collect();
            let mut jv = vec![0.0; d.ndof];
            let (col_ptr, row_idx) = (asm.pattern().col_ptr(), asm.pattern().row_idx());
            for (c, vc) in v.iter().enumerate() {
                for p in col_ptr[c]..col_ptr[c + 1] {
                    jv[row_idx[p]] += vals[p] * vc;
                }
            }
            let h = 1e-6;
            let xp: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + h * b).collect();
            let xm: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a - h * b).collect();
            let (rp, rm) = (res_of(&xp), res_of(&xm));
            let scale = jv.iter().map(|a| a.abs()).fold(0.0, f64::max);
            for k in 0..d.ndof {
                let fd = (rp[k] - rm[k]) / (2.0 * h);
                assert!(
                    (jv[k] - fd).abs() < 1e-6 * scale,
                    "{}: row {k}: Jv = {} but dR = {fd}",
                    label(&s),
                    jv[k]
                );
            }
        }
    }
}
