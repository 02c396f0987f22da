//! Thermodynamic consistency (MODEL.md §4): with fixed loads and boundary data, an implicit
//! Euler step never increases E − ⟨f, u⟩ (without loads: E itself), for every variant. The
//! expected behaviour is the dissipation inequality of the model, not a stored number.

use abm_fenicsx::backend::{native::Native, Backend, Start, VertexLoad};
use abm_fenicsx::config::Scene;

mod common;
use common::variants::{all_variants, label};

fn wiggle(k: usize) -> f64 {
    common::variants::wiggle(k, 78.233)
}

fn run(mut s: Scene, loaded: bool) {
    s.solver.mode = abm_fenicsx::config::SolverMode::Published;
    s.solver.atol = 1e-12;
    s.solver.rtol = 1e-12;
    let mut b = Native::new(&s);
    if loaded {
        b.set_loads(&[
            VertexLoad {
                i: 2,
                j: 3,
                f: [0.0, 0.02],
            },
            VertexLoad {
                i: 2,
                j: 4,
                f: [0.0, -0.02],
            },
            VertexLoad {
                i: 4,
                j: 2,
                f: [0.03, 0.0],
            },
        ])
        .unwrap();
    }
    // Start away from equilibrium: interior u and c perturbed, boundary data u = 0 met.
    let mut x = b.save().unwrap();
    let asm = b.asm();
    for (k, xk) in x.iter_mut().enumerate() {
        let interior_u = k < asm.dofs.n_u && !asm.is_dirichlet[k];
        if interior_u {
            *xk += 0.01 * wiggle(k);
        } else if asm.dofs.c.is_some_and(|o| k >= o) {
            *xk += 0.004 * wiggle(k);
        }
    }
    let loads = b.loads().to_vec();
    b.restore(&x).unwrap();
    let work = |b: &Native| {
        b.state()
            .iter()
            .zip(&loads)
            .map(|(u, f)| u * f)
            .sum::<f64>()
    };
    let mut last = b.energy().unwrap() - work(&b);
    for step in 0..6 {
        b.step(0.0, 0.05, Start::Next).unwrap();
        let pi = b.energy().unwrap() - work(&b);
        assert!(
            pi <= last + 1e-13 * last.abs().max(1.0),
            "{} loaded={loaded}: step {step} raised E - <f,u> from {last} to {pi}",
            label(&s)
        );
        last = pi;
    }
}

#[test]
fn implicit_euler_steps_never_increase_the_energy() {
    for s in all_variants(6, 1.0) {
        for loaded in [false, true] {
            run(s.clone(), loaded);
        }
    }
}
