use abm_fenicsx::backend::{native::Native, Backend};
use abm_fenicsx::config::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut s = Scene::default();
    s.material.law = Law::Gent;
    s.mesh.n = args.get(1).map(|v| v.parse().unwrap()).unwrap_or(100);
    let steps: usize = args.get(2).map(|v| v.parse().unwrap()).unwrap_or(5);
    if args.get(3).map(|s| s.as_str()) == Some("ac") {
        s.solvent = Some(SolventCfg::default());
    }
    s.solver = SolverCfg {
        atol: 1e-6,
        rtol: 1e-9,
        max_iterations: 10,
    };
    let mut b = Native::new(&s);
    let dt = 0.01;
    for k in 1..=steps {
        let t = (k - 1) as f64 * dt;
        let eps = t.min(1.0);
        let t0 = std::time::Instant::now();
        let r = b.step(eps, dt);
        println!(
            "{k} {eps} E={:.17e} S={:.17e} {:?} {:.3}s",
            b.energy(),
            b.stress(),
            r,
            t0.elapsed().as_secs_f64()
        );
        if t < 1.0 {
            b.add_predictor(dt);
        }
    }
    println!(
        "{:?} {:?} nnz={} ndof={}",
        b.newton.timings,
        b.newton.kind,
        b.newton.asm.nnz(),
        b.newton.asm.dofs.ndof
    );
}
