//! Mesh convergence of the engineering stress (MODEL.md §8) at ε = 0.3 on the elastic Gent
//! plane-stress sheet, n = 25, 50, 100: the differences between successive meshes must shrink
//! at an observed order p = log2(|σ₂₅ − σ₅₀| / |σ₅₀ − σ₁₀₀|) of at least 1 (the clamped corners
//! are singular, so less than the smooth-solution P2 rate), and the Richardson estimate of the
//! n = 100 error must be small. The expected behaviour is convergence itself, not a stored value.

use abm_fenicsx::backend::native::Native;
use abm_fenicsx::config::{Law, Scene};
use abm_fenicsx::coupling::{run, VecSink};
use std::sync::atomic::AtomicBool;

fn stress_at_0p3(n: usize) -> f64 {
    let mut s = Scene::default();
    s.mesh.n = n;
    s.material.law = Law::Gent;
    s.cells.count = 0;
    s.stretch.strain_max = 1.0;
    s.stretch.ramp_time = 1.0;
    s.run.dt = 0.1;
    s.run.steps = 4; // strains 0, 0.1, 0.2, 0.3
    s.run.substeps = 1;
    s.solver.mode = abm_fenicsx::config::SolverMode::Published;
    s.solver.atol = 1e-11;
    s.solver.rtol = 1e-12;
    s.solver.max_iterations = 25;
    let mut b = Native::new(&s);
    let mut sink = VecSink::default();
    run(&s, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
    let last = sink.rows.last().unwrap();
    assert!((last.strain - 0.3).abs() < 1e-12);
    last.stress
}

#[test]
fn engineering_stress_converges_under_refinement() {
    let s: Vec<f64> = [25, 50, 100].iter().map(|&n| stress_at_0p3(n)).collect();
    let (d1, d2) = ((s[0] - s[1]).abs(), (s[1] - s[2]).abs());
    let order = (d1 / d2).log2();
    let richardson = d2 / (2f64.powf(order) - 1.0);
    println!(
        "sigma_eng(0.3): n=25 {:.12}, n=50 {:.12}, n=100 {:.12}; observed order {order:.3}; \
         estimated n=100 error {richardson:.3e} (relative {:.3e})",
        s[0],
        s[1],
        s[2],
        richardson / s[2].abs()
    );
    assert!(d2 < d1, "no convergence: {s:?}");
    assert!(order > 1.0, "observed order {order} below 1: {s:?}");
    assert!(
        richardson / s[2].abs() < 1e-2,
        "n = 100 error estimate {richardson} too large"
    );
}
