//! The coupled loop of MODEL.md §6, the load-free stretching runs, and replay of a recorded
//! trajectory (INTERFACE.md, `replay`).
//!
//! Cells ([`run`] with `cells.count > 0`), MODEL.md §6:
//! - Before step 1: seed (§7); one solve (one implicit Euler step, ε = 0, from the reset state)
//!   with the seeded loads gives def_0; row 0 is recorded on that solved state (it is the field the
//!   published `vertex_u.csv` holds for step 0); then the backend is reset, q_0 = undeformed.
//! - Step k+1 at t_k = kτ, ε = ε(t_k): save q_k; proposals (step 1); loads of the moved
//!   configuration, `substeps` implicit Euler steps → q* (step 2); acceptance against def(q*) and
//!   def_k (step 3); if no move was reverted q_{k+1} = q* (the final solve would repeat the same
//!   computation), else restore q_k, loads of the accepted configuration, `substeps` steps → q_{k+1}
//!   (step 4); def_{k+1} from q_{k+1}; the step is recorded; then the predictor (step 5): if
//!   t_k < t_ramp and ε_max ≠ 0, u_y += ε_max τ / t_ramp · y.
//!
//! No cells (`cells.count == 0`, the stretching experiments, §6 last paragraph): the ABM is
//! skipped; load step k = 1..steps does `substeps` implicit Euler steps at ε(t_{k−1}), is recorded
//! with strain ε(t_{k−1}) and t = t_{k−1} (as in the published `stress_strain.csv`: step 1 has
//! t = 0, strain 0), then the predictor if t_{k−1} < t_ramp. Row 0 is the reset state.
//!
//! ε(t) = ε_max · min(t, t_ramp)/t_ramp with t_k = k·τ (not accumulated). Energy and stress of a
//! row are evaluated on the solved state, before the predictor.
//!
//! Resume ([`resume`]): from the solved state of a recorded row (before the predictor), its cells
//! and the random stream after it, the loop continues exactly as after that row: def_k from the
//! state, then the predictor (or, after row 0 of a cell run, the reset to q_0).
//!
//! Every finished row goes to a [`StepSink`] before the next step starts, so on an error (a
//! [`CouplingError::Solve`] naming the step, the strain and the cause) every earlier row has been
//! delivered. A stop flag (Ctrl-C) is checked after each step.

use crate::abm::{
    accept, point_loads, propose, recorded_reverts, revert, AbmError, Cell, Decision, DefMap,
    OrientationCounts, Population, PyRandom,
};
use crate::backend::{Backend, SolveError, VertexLoad};
use crate::config::Scene;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use thiserror::Error;

/// Why a run or replay ended early.
#[derive(Debug, Error)]
pub enum CouplingError {
    #[error("solve failed at step {step} (strain {strain}): {source}")]
    Solve {
        step: usize,
        strain: f64,
        source: SolveError,
    },
    #[error("the scene has mesh.n = {scene} but the backend was built with n = {backend}")]
    MeshMismatch { scene: usize, backend: usize },
    #[error("cells: {0}")]
    Abm(#[from] AbmError),
    #[error("checkpoint at step {step}: {reason}")]
    Checkpoint { step: usize, reason: String },
    #[error("recorded trajectory, step {step}: {reason}")]
    Recording { step: usize, reason: String },
    #[error("output: {0}")]
    Output(String),
    #[error("output: {0}")]
    Io(#[from] std::io::Error),
}

/// One row of the run: the state after step `step` (row 0: the seeded / initial state).
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    pub step: usize,
    /// Cells: t_step = step·τ. No cells: t_{step−1} (the time the strain was taken at), 0 for row 0.
    pub t: f64,
    /// Top boundary value ε of the solved state in this row.
    pub strain: f64,
    pub counts: OrientationCounts,
    /// Moves proposed in step 1 of §6.
    pub proposed: usize,
    /// Moves kept (cells that changed position in this step): `proposed − reverted`.
    pub moved: usize,
    /// Moves undone in step 3 of §6.
    pub reverted: usize,
    /// E (§3) and σ_eng (§8) of the solved state.
    pub energy: f64,
    pub stress: f64,
    /// Newton iterations summed over every implicit Euler step of this row's solves.
    pub newton_iterations: usize,
    /// Wall-clock seconds spent on this row (solves, rules and observables, not the sink).
    pub wall_seconds: f64,
    /// Cells in list order (empty without cells).
    pub cells: Vec<Cell>,
    /// The random stream after this row (None without cells): with the row's solved state and
    /// cells, all a run needs to continue from here ([`resume`]).
    pub rng: Option<PyRandom>,
}

/// Receives every row as soon as it is finished; the backend holds the row's solved state.
pub trait StepSink {
    fn record(&mut self, rec: &StepRecord, backend: &dyn Backend) -> Result<(), CouplingError>;
}

/// A sink that keeps the rows in memory (tests, small runs).
#[derive(Debug, Default, Clone)]
pub struct VecSink {
    pub rows: Vec<StepRecord>,
}

impl StepSink for VecSink {
    fn record(&mut self, rec: &StepRecord, _backend: &dyn Backend) -> Result<(), CouplingError> {
        self.rows.push(rec.clone());
        Ok(())
    }
}

/// How a run ended (when it did not fail).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSummary {
    /// Steps completed (rows written besides row 0).
    pub steps: usize,
    /// The stop flag ended the run early.
    pub stopped: bool,
    pub proposed: usize,
    pub moved: usize,
    pub reverted: usize,
    pub newton_iterations: usize,
    pub wall_seconds: f64,
}

/// The strain ramp of MODEL.md §6 step 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    pub strain_max: f64,
    pub ramp_time: f64,
    pub dt: f64,
}

impl Ramp {
    pub fn of(scene: &Scene) -> Self {
        Ramp {
            strain_max: scene.stretch.strain_max,
            ramp_time: scene.stretch.ramp_time,
            dt: scene.run.dt,
        }
    }

    /// t_k = k·τ.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    /// ε(t) = ε_max · min(t, t_ramp)/t_ramp (ε_max at once for t_ramp ≤ 0).
    pub fn strain(&self, t: f64) -> f64 {
        if self.ramp_time <= 0.0 {
            return self.strain_max;
        }
        self.strain_max * t.min(self.ramp_time) / self.ramp_time
    }

    /// The predictor slope to add after the step that started at t_k, if any.
    pub fn predictor_after(&self, k: usize) -> Option<f64> {
        (self.strain_max != 0.0 && self.ramp_time > 0.0 && self.time(k) < self.ramp_time)
            .then(|| self.strain_max * self.dt / self.ramp_time)
    }
}

/// `substeps` implicit Euler steps at top value `strain`; the summed Newton iterations.
fn solve(
    backend: &mut dyn Backend,
    substeps: usize,
    strain: f64,
    dt: f64,
    step: usize,
) -> Result<usize, CouplingError> {
    let mut its = 0;
    for _ in 0..substeps {
        let rep = backend
            .step(strain, dt)
            .map_err(|source| CouplingError::Solve {
                step,
                strain,
                source,
            })?;
        its += rep.newton_iterations;
    }
    Ok(its)
}

/// The final solve of MODEL.md §6 step 4: back to q_k, the loads of the accepted cells, then
/// [`solve`].
fn solve_from(
    backend: &mut dyn Backend,
    q_k: &[f64],
    loads: &[VertexLoad],
    substeps: usize,
    strain: f64,
    dt: f64,
    step: usize,
) -> Result<usize, CouplingError> {
    backend
        .restore(q_k)
        .map_err(|source| CouplingError::Solve {
            step,
            strain,
            source,
        })?;
    backend.set_loads(loads);
    solve(backend, substeps, strain, dt, step)
}

fn check_mesh(scene: &Scene, backend: &dyn Backend) -> Result<(), CouplingError> {
    if backend.n() != scene.mesh.n {
        return Err(CouplingError::MeshMismatch {
            scene: scene.mesh.n,
            backend: backend.n(),
        });
    }
    Ok(())
}

/// After the row of the step that started at t_k is recorded: the predictor of MODEL.md §6
/// step 5 (if t_k < t_ramp), then the stop flag; `true` ends the loop.
fn end_of_step(backend: &mut dyn Backend, ramp: &Ramp, k: usize, stop: &AtomicBool) -> bool {
    if let Some(slope) = ramp.predictor_after(k) {
        backend.add_predictor(slope);
    }
    stop.load(Ordering::Relaxed)
}

/// Run the scene (`scene.run.steps` steps) on `backend`, delivering row 0 and every step to
/// `sink`. Cells or load-free stretching depending on `scene.cells.count`.
pub fn run(
    scene: &Scene,
    backend: &mut dyn Backend,
    sink: &mut dyn StepSink,
    stop: &AtomicBool,
) -> Result<RunSummary, CouplingError> {
    check_mesh(scene, backend)?;
    let started = Instant::now();
    let mut summary = if scene.cells.count == 0 {
        run_stretch(scene, backend, sink, stop)
    } else {
        run_cells(scene, backend, sink, stop)
    }?;
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}

fn run_cells(
    scene: &Scene,
    backend: &mut dyn Backend,
    sink: &mut dyn StepSink,
    stop: &AtomicBool,
) -> Result<RunSummary, CouplingError> {
    let n = scene.mesh.n;

    // Seeding and the initial solve that defines def_0.
    let t_row = Instant::now();
    let mut rng = PyRandom::new(scene.run.seed);
    let pop = Population::seed(n, scene.cells.count, &mut rng)?;
    backend.reset();
    backend.set_loads(&point_loads(pop.cells(), n, scene.cells.traction));
    let its = solve(backend, 1, 0.0, scene.run.dt, 0)?;
    let def_k = DefMap::compute(&pop, &backend.vertex_u());
    let row0 = StepRecord {
        step: 0,
        t: 0.0,
        strain: 0.0,
        counts: pop.counts(),
        proposed: 0,
        moved: 0,
        reverted: 0,
        energy: backend.energy(),
        stress: backend.stress(),
        newton_iterations: its,
        wall_seconds: t_row.elapsed().as_secs_f64(),
        cells: pop.cells().to_vec(),
        rng: Some(rng.clone()),
    };
    sink.record(&row0, backend)?;
    backend.reset();
    let at = CellsAt {
        step: 0,
        pop,
        rng,
        def_k,
    };
    let mut summary = cells_loop(scene, backend, sink, stop, at)?;
    summary.newton_iterations += its;
    Ok(summary)
}

/// What a cell run carries from one step to the next besides the backend's state: after row
/// `step`, the cells, the random stream and def_step.
struct CellsAt {
    step: usize,
    pop: Population,
    rng: PyRandom,
    def_k: DefMap,
}

/// Steps `at.step + 1 ..= scene.run.steps` of MODEL.md §6 from q_{at.step} (the backend's
/// state, the predictor already applied). The summary counts these steps (no wall time).
fn cells_loop(
    scene: &Scene,
    backend: &mut dyn Backend,
    sink: &mut dyn StepSink,
    stop: &AtomicBool,
    at: CellsAt,
) -> Result<RunSummary, CouplingError> {
    let CellsAt {
        step: from,
        mut pop,
        mut rng,
        mut def_k,
    } = at;
    let mut summary = RunSummary::default();
    let n = scene.mesh.n;
    let dt = scene.run.dt;
    let substeps = scene.run.substeps;
    let traction = scene.cells.traction;
    let ramp = Ramp::of(scene);
    for k in from..scene.run.steps {
        let t_row = Instant::now();
        let step = k + 1;
        let strain = ramp.strain(ramp.time(k));
        let q_k = backend.save();

        let moves = propose(&mut pop, &mut rng)?;
        backend.set_loads(&point_loads(pop.cells(), n, traction));
        let mut its = solve(backend, substeps, strain, dt, step)?;
        let u_star = backend.vertex_u();
        let decisions = accept(&mut pop, &moves, &u_star, &def_k)?;
        let reverted = decisions.iter().filter(|d| d.reverted).count();
        let u = if reverted > 0 {
            let loads = point_loads(pop.cells(), n, traction);
            its += solve_from(backend, &q_k, &loads, substeps, strain, dt, step)?;
            backend.vertex_u()
        } else {
            u_star
        };
        def_k = DefMap::compute(&pop, &u);

        let rec = StepRecord {
            step,
            t: ramp.time(step),
            strain,
            counts: pop.counts(),
            proposed: moves.len(),
            moved: moves.len() - reverted,
            reverted,
            energy: backend.energy(),
            stress: backend.stress(),
            newton_iterations: its,
            wall_seconds: t_row.elapsed().as_secs_f64(),
            cells: pop.cells().to_vec(),
            rng: Some(rng.clone()),
        };
        summary.steps = step;
        summary.proposed += rec.proposed;
        summary.moved += rec.moved;
        summary.reverted += rec.reverted;
        summary.newton_iterations += its;
        sink.record(&rec, backend)?;
        if end_of_step(backend, &ramp, k, stop) {
            summary.stopped = step < scene.run.steps;
            break;
        }
    }
    Ok(summary)
}

/// A row of a run without cells.
fn load_step_record(
    step: usize,
    t: f64,
    strain: f64,
    b: &dyn Backend,
    its: usize,
    wall: f64,
) -> StepRecord {
    StepRecord {
        step,
        t,
        strain,
        counts: OrientationCounts::default(),
        proposed: 0,
        moved: 0,
        reverted: 0,
        energy: b.energy(),
        stress: b.stress(),
        newton_iterations: its,
        wall_seconds: wall,
        cells: Vec::new(),
        rng: None,
    }
}

fn run_stretch(
    scene: &Scene,
    backend: &mut dyn Backend,
    sink: &mut dyn StepSink,
    stop: &AtomicBool,
) -> Result<RunSummary, CouplingError> {
    backend.reset();
    backend.set_loads(&[]);
    sink.record(&load_step_record(0, 0.0, 0.0, backend, 0, 0.0), backend)?;
    stretch_loop(scene, backend, sink, stop, 0)
}

/// Load steps `from + 1 ..= scene.run.steps` from the backend's state (predictor applied). The
/// summary counts these steps (no wall time).
fn stretch_loop(
    scene: &Scene,
    backend: &mut dyn Backend,
    sink: &mut dyn StepSink,
    stop: &AtomicBool,
    from: usize,
) -> Result<RunSummary, CouplingError> {
    let dt = scene.run.dt;
    let ramp = Ramp::of(scene);
    let mut summary = RunSummary::default();
    for step in from + 1..=scene.run.steps {
        let t_row = Instant::now();
        let t = ramp.time(step - 1);
        let strain = ramp.strain(t);
        let its = solve(backend, scene.run.substeps, strain, dt, step)?;
        let rec = load_step_record(step, t, strain, backend, its, t_row.elapsed().as_secs_f64());
        summary.steps = step;
        summary.newton_iterations += its;
        sink.record(&rec, backend)?;
        if end_of_step(backend, &ramp, step - 1, stop) {
            summary.stopped = step < scene.run.steps;
            break;
        }
    }
    Ok(summary)
}

/// Where a stopped run continues: the solved state of row `step` (before the predictor, as the
/// sink saw it), its cells and the random stream after it (see [`StepRecord::rng`]).
#[derive(Debug, Clone)]
pub struct ResumePoint {
    pub step: usize,
    pub state: Vec<f64>,
    pub cells: Vec<(usize, usize, u8)>,
    pub rng: Option<PyRandom>,
}

/// Continue a run from a [`ResumePoint`] through `scene.run.steps`, as if it had not stopped:
/// def from the state and the cells, then what followed the row (the predictor after a step,
/// the reset after row 0 of a cell run). The rows after `at.step` go to `sink`; the summary
/// counts only them. The backend's linear-solver history is not part of the state, so a
/// resumed run agrees with an uninterrupted one to roundoff, not bit for bit.
pub fn resume(
    scene: &Scene,
    backend: &mut dyn Backend,
    sink: &mut dyn StepSink,
    stop: &AtomicBool,
    at: &ResumePoint,
) -> Result<RunSummary, CouplingError> {
    check_mesh(scene, backend)?;
    let started = Instant::now();
    let mut summary = resume_loop(scene, backend, sink, stop, at)?;
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}

fn resume_loop(
    scene: &Scene,
    backend: &mut dyn Backend,
    sink: &mut dyn StepSink,
    stop: &AtomicBool,
    at: &ResumePoint,
) -> Result<RunSummary, CouplingError> {
    let bad = |reason: String| CouplingError::Checkpoint {
        step: at.step,
        reason,
    };
    if at.step > scene.run.steps {
        return Err(bad(format!(
            "the run is already at step {} of the {} asked for",
            at.step, scene.run.steps
        )));
    }
    backend
        .restore(&at.state)
        .map_err(|e| bad(format!("the state does not fit the backend: {e}")))?;
    let ramp = Ramp::of(scene);
    let predictor = |backend: &mut dyn Backend| {
        if let Some(slope) = at.step.checked_sub(1).and_then(|k| ramp.predictor_after(k)) {
            backend.add_predictor(slope);
        }
    };
    if scene.cells.count == 0 {
        if !at.cells.is_empty() || at.rng.is_some() {
            return Err(bad("cells in the checkpoint of a run without cells".into()));
        }
        predictor(backend);
        return stretch_loop(scene, backend, sink, stop, at.step);
    }
    let rng = at
        .rng
        .clone()
        .ok_or_else(|| bad("no random stream in the checkpoint of a cell run".into()))?;
    let pop = Population::from_triples(scene.mesh.n, &at.cells)?;
    if pop.len() != scene.cells.count {
        return Err(bad(format!(
            "{} cells, the scene has cells.count = {}",
            pop.len(),
            scene.cells.count
        )));
    }
    let def_k = DefMap::compute(&pop, &backend.vertex_u());
    if at.step == 0 {
        backend.reset();
    } else {
        predictor(backend);
    }
    let at = CellsAt {
        step: at.step,
        pop,
        rng,
        def_k,
    };
    cells_loop(scene, backend, sink, stop, at)
}

/// Replay results of one recorded step (a row of `replay.csv`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayStep {
    pub step: usize,
    /// Acceptance decisions compared (= proposed moves) = agree + differ + ties.
    pub decisions: usize,
    pub agree: usize,
    pub differ: usize,
    /// Decisions whose two values are within `abm::TIE_TOLERANCE` (whatever the outcome).
    pub ties: usize,
    /// Largest vertex |Δu| against the recorded field of this step, when one was given.
    pub max_du: Option<f64>,
}

/// The whole replay.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayReport {
    /// Row 0 (the initial solve; no decisions) and one row per replayed step.
    pub steps: Vec<ReplayStep>,
    /// Our seeding (same seed and count) reproduces the recorded step-0 list.
    pub seeding_matches: bool,
    /// The stop flag ended the replay early.
    pub stopped: bool,
}

impl ReplayReport {
    /// Number of replayed steps (row 0 excluded).
    pub fn step_count(&self) -> usize {
        self.steps.iter().filter(|s| s.step > 0).count()
    }
    pub fn decisions(&self) -> usize {
        self.steps.iter().map(|s| s.decisions).sum()
    }
    pub fn agree(&self) -> usize {
        self.steps.iter().map(|s| s.agree).sum()
    }
    pub fn differ(&self) -> usize {
        self.steps.iter().map(|s| s.differ).sum()
    }
    pub fn ties(&self) -> usize {
        self.steps.iter().map(|s| s.ties).sum()
    }
    /// `steps=S decisions=D agree=A differ=X ties=T` (INTERFACE.md).
    pub fn summary_line(&self) -> String {
        format!(
            "steps={} decisions={} agree={} differ={} ties={}",
            self.step_count(),
            self.decisions(),
            self.agree(),
            self.differ(),
            self.ties()
        )
    }
}

fn max_du(ours: &[[f64; 2]], reference: Option<&Vec<[f64; 2]>>) -> Option<f64> {
    let r = reference?;
    let mut m: Option<f64> = None;
    for (a, b) in ours.iter().zip(r) {
        let d = (a[0] - b[0]).hypot(a[1] - b[1]);
        if d.is_finite() {
            m = Some(m.map_or(d, |x: f64| x.max(d)));
        }
    }
    m
}

/// Follow a recorded trajectory (INTERFACE.md `replay`, MODEL.md §6 last paragraph).
///
/// `recorded[k]` is the ordered cell list `(i, j, code)` after step k (`recorded[0]` the seeded
/// state), consecutive steps. `reference_u` optionally maps a step to recorded vertex values of u
/// (k = j(n+1) + i; step 0: the initial solve) for `max_du`. Replays
/// `min(recorded.len() − 1, scene.run.steps)` steps:
/// - the stream is seeded and advanced by our own seeding (so it stays in step whatever list 0 is);
///   the initial solve uses the recorded list 0;
/// - step k restarts from the recorded list k−1 with our hydrogel state q_{k−1}, runs the proposals,
///   derives the recorded decisions from list k ([`recorded_reverts`], exact or an error), solves
///   q* and compares each of our decisions, taken against the recorded history of the step so far,
///   with the recorded one; then q_k is the final solve from q_{k−1} with the recorded list k (q*
///   when nothing was reverted), and the predictor as in [`run`].
pub fn replay(
    scene: &Scene,
    backend: &mut dyn Backend,
    recorded: &[Vec<(usize, usize, u8)>],
    reference_u: Option<&BTreeMap<usize, Vec<[f64; 2]>>>,
    stop: &AtomicBool,
) -> Result<ReplayReport, CouplingError> {
    check_mesh(scene, backend)?;
    let n = scene.mesh.n;
    let dt = scene.run.dt;
    let substeps = scene.run.substeps;
    let traction = scene.cells.traction;
    let ramp = Ramp::of(scene);
    let load = |step: usize| -> Result<Population, CouplingError> {
        let cells = recorded.get(step).ok_or_else(|| CouplingError::Recording {
            step,
            reason: "missing".into(),
        })?;
        Population::from_triples(n, cells).map_err(|e| CouplingError::Recording {
            step,
            reason: e.to_string(),
        })
    };
    let mut report = ReplayReport::default();

    let pop0 = load(0)?;
    let mut rng = PyRandom::new(scene.run.seed);
    let ours0 = Population::seed(n, pop0.len(), &mut rng)?;
    report.seeding_matches = ours0.cells() == pop0.cells();
    backend.reset();
    backend.set_loads(&point_loads(pop0.cells(), n, traction));
    solve(backend, 1, 0.0, dt, 0)?;
    let u0 = backend.vertex_u();
    let mut def_k = DefMap::compute(&pop0, &u0);
    report.steps.push(ReplayStep {
        step: 0,
        max_du: max_du(&u0, reference_u.and_then(|m| m.get(&0))),
        ..ReplayStep::default()
    });
    backend.reset();

    let steps = recorded.len().saturating_sub(1).min(scene.run.steps);
    for k in 0..steps {
        let step = k + 1;
        let strain = ramp.strain(ramp.time(k));
        let q_k = backend.save();
        let mut pop = load(k)?;
        let moves = propose(&mut pop, &mut rng)?;
        let next = load(step)?;
        let rec = recorded_reverts(&pop, &moves, &next).map_err(|e| CouplingError::Recording {
            step,
            reason: e.reason,
        })?;

        backend.set_loads(&point_loads(pop.cells(), n, traction));
        solve(backend, substeps, strain, dt, step)?;
        let u_star = backend.vertex_u();
        let mut row = ReplayStep {
            step,
            decisions: moves.len(),
            ..ReplayStep::default()
        };
        let mut hist = pop;
        for (mv, &recorded_revert) in moves.iter().zip(&rec) {
            let d = Decision::evaluate(&hist, mv, &u_star, &def_k);
            if d.is_tie() {
                row.ties += 1;
            } else if d.reverted == recorded_revert {
                row.agree += 1;
            } else {
                row.differ += 1;
            }
            if recorded_revert {
                revert(&mut hist, mv)?;
            }
        }
        let u = if rec.iter().any(|&r| r) {
            let loads = point_loads(next.cells(), n, traction);
            solve_from(backend, &q_k, &loads, substeps, strain, dt, step)?;
            backend.vertex_u()
        } else {
            u_star
        };
        def_k = DefMap::compute(&next, &u);
        row.max_du = max_du(&u, reference_u.and_then(|m| m.get(&step)));
        report.steps.push(row);
        if end_of_step(backend, &ramp, k, stop) {
            report.stopped = step < steps;
            break;
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_matches_published_stretch_rows() {
        // stretch_*/stress_strain.csv: dt = 0.01, step 1 strain 0, step 2 strain 0.01.
        let r = Ramp {
            strain_max: 1.0,
            ramp_time: 1.0,
            dt: 0.01,
        };
        assert_eq!(r.strain(r.time(0)), 0.0);
        assert!((r.strain(r.time(1)) - 0.01).abs() < 1e-15);
        assert_eq!(r.strain(r.time(150)), 1.0);
        assert_eq!(r.predictor_after(99), Some(0.01));
        assert_eq!(r.predictor_after(100), None);
        let flat = Ramp {
            strain_max: 0.0,
            ramp_time: 1.0,
            dt: 0.01,
        };
        assert_eq!(flat.predictor_after(0), None);
    }
}
