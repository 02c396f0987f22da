//! A cheap deterministic stand-in for the hydrogel backend (the real FEM is developed elsewhere).
//!
//! Each `step(top, dt)` relaxes u halfway towards a target field: the nodal loads smoothed over
//! the 3×3 vertex neighbourhood (scaled by `gain`) plus the affine stretch (0, top·y); the rows
//! j = 0 and j = n are clamped exactly to (0, 0) and (0, top) like Dirichlet rows. It counts its
//! calls and can be told to fail at a given `step` call (and then to set a flag, as a Ctrl-C
//! during the recovery of that step would).

use abm_fenicsx::backend::{
    Backend, FemError, SolveError, Start, StepReport, VertexFields, VertexLoad,
};

pub struct FakeBackend {
    pub n: usize,
    pub u: Vec<[f64; 2]>,
    pub loads: Vec<VertexLoad>,
    pub gain: f64,
    pub step_calls: usize,
    pub fail_at_call: Option<usize>,
    /// Set when the call of `fail_at_call` fails.
    pub on_failure: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    pub predictors: Vec<f64>,
    pub tops: Vec<f64>,
    /// The start of the last `Start::New` solve.
    pub solve_start: Vec<[f64; 2]>,
    /// The `Start` of every step call, in order.
    pub starts: Vec<Start>,
}

impl FakeBackend {
    pub fn new(n: usize) -> Self {
        FakeBackend {
            n,
            u: vec![[0.0; 2]; (n + 1) * (n + 1)],
            loads: Vec::new(),
            gain: 10.0,
            step_calls: 0,
            fail_at_call: None,
            on_failure: None,
            predictors: Vec::new(),
            tops: Vec::new(),
            solve_start: vec![[0.0; 2]; (n + 1) * (n + 1)],
            starts: Vec::new(),
        }
    }

    fn target(&self, top: f64) -> Vec<[f64; 2]> {
        let n = self.n;
        let m = n + 1;
        let mut f = vec![[0.0; 2]; m * m];
        for l in &self.loads {
            f[l.j * m + l.i][0] += l.f[0];
            f[l.j * m + l.i][1] += l.f[1];
        }
        let mut t = vec![[0.0; 2]; m * m];
        for j in 0..=n {
            for i in 0..=n {
                let mut s = [0.0; 2];
                for dj in -1i64..=1 {
                    for di in -1i64..=1 {
                        let a = i as i64 + di;
                        let b = j as i64 + dj;
                        if a < 0 || b < 0 || a > n as i64 || b > n as i64 {
                            continue;
                        }
                        let w = if di == 0 && dj == 0 { 1.0 } else { 0.25 };
                        let v = f[b as usize * m + a as usize];
                        s[0] += w * v[0];
                        s[1] += w * v[1];
                    }
                }
                let y = j as f64 / n as f64;
                t[j * m + i] = [self.gain * s[0], self.gain * s[1] + top * y];
            }
        }
        t
    }
}

impl Backend for FakeBackend {
    fn name(&self) -> &'static str {
        "fake"
    }
    fn n(&self) -> usize {
        self.n
    }
    fn reset(&mut self) -> Result<(), SolveError> {
        self.u.iter_mut().for_each(|v| *v = [0.0; 2]);
        Ok(())
    }
    fn save(&self) -> Result<Vec<f64>, SolveError> {
        Ok(self.u.iter().flat_map(|v| [v[0], v[1]]).collect())
    }
    fn restore(&mut self, state: &[f64]) -> Result<(), SolveError> {
        if state.len() != 2 * self.u.len() {
            return Err(SolveError::StateLength {
                got: state.len(),
                expected: 2 * self.u.len(),
            });
        }
        for (k, v) in self.u.iter_mut().enumerate() {
            *v = [state[2 * k], state[2 * k + 1]];
        }
        Ok(())
    }
    fn set_loads(&mut self, loads: &[VertexLoad]) -> Result<(), SolveError> {
        self.loads = loads.to_vec();
        Ok(())
    }
    fn step(&mut self, top: f64, _dt: f64, start: Start) -> Result<StepReport, SolveError> {
        self.step_calls += 1;
        self.starts.push(start);
        match start {
            Start::New => self.solve_start.clone_from(&self.u),
            Start::Next => {}
            // the fake step depends on its start only: a correction is the repeated step
            Start::Repeat | Start::Correct => self.u.clone_from(&self.solve_start),
        }
        if self.fail_at_call == Some(self.step_calls) {
            if let Some(flag) = &self.on_failure {
                flag.store(true, std::sync::atomic::Ordering::Relaxed);
            }
            return Err(SolveError::Fem(FemError::NotConverged {
                iterations: 3,
                residual: 1.0,
                initial: 2.0,
            }));
        }
        self.tops.push(top);
        let t = self.target(top);
        let n = self.n;
        for (k, v) in self.u.iter_mut().enumerate() {
            let j = k / (n + 1);
            if j == 0 {
                *v = [0.0, 0.0];
            } else if j == n {
                *v = [0.0, top];
            } else {
                *v = [0.5 * (v[0] + t[k][0]), 0.5 * (v[1] + t[k][1])];
            }
        }
        Ok(StepReport {
            newton_iterations: 2,
            initial_residual: 1.0,
            final_residual: 1e-9,
            damped: false,
        })
    }
    fn add_predictor(&mut self, slope: f64) -> Result<(), SolveError> {
        self.predictors.push(slope);
        let n = self.n;
        for (k, v) in self.u.iter_mut().enumerate() {
            v[1] += slope * (k / (n + 1)) as f64 / n as f64;
        }
        Ok(())
    }
    fn vertex_u(&self) -> Result<Vec<[f64; 2]>, SolveError> {
        Ok(self.u.clone())
    }
    fn vertex_fields(&self) -> Result<VertexFields, SolveError> {
        Ok(VertexFields {
            u: self.u.clone(),
            trc: vec![0.0; self.u.len()],
            ..VertexFields::default()
        })
    }
    fn energy(&self) -> Result<f64, SolveError> {
        Ok(self.u.iter().map(|v| v[0] * v[0] + v[1] * v[1]).sum())
    }
    fn stress(&self) -> Result<f64, SolveError> {
        Ok(self.tops.last().copied().unwrap_or(0.0))
    }
}
