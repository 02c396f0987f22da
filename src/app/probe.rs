//! `abm-fenicsx probe`: the single- and two-cell probes of MODEL.md §9 into an output
//! directory (`scene.toml`, `probe.csv`, `probe.png`; [`crate::coupling::probe`] computes them).
//!
//! The base state is computed once. With `probe.start = "base"` the probes are independent, so
//! on the native backend the probe list is cut into `threads` contiguous parts, each solved by
//! a backend of its own (built from the scene, the base state restored into it) on a thread of
//! its own; the values come back in the list's order. `start = "previous"` (each probe from the
//! one before) and the fenicsx backend (one Python interpreter per process) run on one thread.

use super::{make_backend, BackendError};
use crate::backend::native::Native;
use crate::backend::Backend;
use crate::config::{BackendKind, ProbeKind, ProbeStart, Scene};
use crate::coupling::probe::{
    base_state, probe_cells, probe_cfg, run_probes, BaseState, ProbeError, ProbePlan, ProbeValue,
};
use crate::io::{plot_probe_map, write_probe_csv, IoError, ProbeRow};
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use thiserror::Error;

/// Why the probe command failed.
#[derive(Debug, Error)]
pub enum ProbeCommandError {
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Probe(#[from] ProbeError),
    #[error(transparent)]
    Output(#[from] IoError),
    #[error("a probe thread stopped unexpectedly")]
    Thread,
}

/// What the caller sees while the probes run (called from every probe thread).
pub struct ProbeHooks<'a> {
    /// The number of probes, once known.
    pub total: &'a (dyn Fn(usize) + Sync),
    /// A load step of the pre-stretch is done.
    pub stretch_step: &'a (dyn Fn(usize) + Sync),
    /// A probe is done.
    pub probe: &'a (dyn Fn() + Sync),
}

/// How the probes went.
#[derive(Debug, Clone)]
pub struct ProbeEnd {
    pub values: Vec<ProbeValue>,
    /// The probes the scene asks for (fewer values when stopped).
    pub total: usize,
    pub base: BaseState,
    pub base_seconds: f64,
    pub probe_seconds: f64,
    pub threads: usize,
    pub stopped: bool,
    pub notes: Vec<String>,
}

/// The probes of `scene` on at most `threads` threads (module docs).
pub fn probe_scene(
    scene: &Scene,
    threads: usize,
    hooks: &ProbeHooks,
    stop: &AtomicBool,
) -> Result<ProbeEnd, ProbeCommandError> {
    let plan = ProbePlan::of(scene);
    let cells = probe_cells(scene);
    (hooks.total)(cells.len());
    let mut backend = make_backend(scene)?;
    let started = Instant::now();
    let base = base_state(scene, backend.as_mut(), &mut |k| (hooks.stretch_step)(k))?;
    let base_seconds = started.elapsed().as_secs_f64();
    let parallel = scene.run.backend == BackendKind::Native && plan.start == ProbeStart::Base;
    let threads = if parallel {
        threads.clamp(1, cells.len().max(1))
    } else {
        1
    };
    let started = Instant::now();
    let chunk = cells.len().div_ceil(threads).max(1);
    let parts: Vec<&[crate::abm::Cell]> = cells.chunks(chunk).collect();
    let mut on_probe = |_: &ProbeValue| (hooks.probe)();
    let (values, notes) = std::thread::scope(|s| {
        let others: Vec<_> = parts
            .iter()
            .enumerate()
            .skip(1)
            .map(|(k, part)| {
                let (plan, base) = (&plan, &base);
                s.spawn(
                    move || -> Result<(Vec<ProbeValue>, Vec<String>), ProbeError> {
                        let mut b = Native::new(scene);
                        let mut on = |_: &ProbeValue| (hooks.probe)();
                        let v = run_probes(plan, &mut b, base, part, k * chunk, &mut on, stop)?;
                        Ok((v, b.notes()))
                    },
                )
            })
            .collect();
        let first = parts.first().copied().unwrap_or(&[]);
        let mine = run_probes(
            &plan,
            backend.as_mut(),
            &base,
            first,
            0,
            &mut on_probe,
            stop,
        );
        let mut values = mine?;
        let mut notes = backend.notes();
        for h in others {
            let (v, n) = h.join().map_err(|_| ProbeCommandError::Thread)??;
            values.extend(v);
            notes.extend(n);
        }
        Ok::<_, ProbeCommandError>((values, notes))
    })?;
    let mut notes = notes;
    notes.dedup();
    Ok(ProbeEnd {
        stopped: values.len() < cells.len(),
        total: cells.len(),
        values,
        base,
        base_seconds,
        probe_seconds: started.elapsed().as_secs_f64(),
        threads,
        notes,
    })
}

/// The rows of `probe.csv` for `values`.
pub fn probe_rows(values: &[ProbeValue]) -> Vec<ProbeRow> {
    values
        .iter()
        .map(|v| ProbeRow {
            cell: v.cell,
            def: v.def,
            def_fixed: v.def_fixed,
        })
        .collect()
}

/// `scene.toml`, `probe.csv` and `probe.png` in the scene's output directory.
pub fn write_probe_outputs(scene: &Scene, values: &[ProbeValue]) -> Result<(), IoError> {
    let dir = &scene.output_dir;
    let io = |source| IoError::Io {
        path: dir.clone(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, scene.to_toml()?).map_err(|source| IoError::Io {
        path: scene_path.clone(),
        source,
    })?;
    let rows = probe_rows(values);
    let n = scene.mesh.n;
    write_probe_csv(&dir.join("probe.csv"), n, &rows)?;
    let cfg = probe_cfg(scene);
    let what = match cfg.kind {
        ProbeKind::Single => "def1, one cell",
        ProbeKind::Pair => "def2, beside a fixed cell",
    };
    let title = format!("{}: min over orientations of {what}", scene.name);
    plot_probe_map(dir.join("probe.png"), n, cfg.stride, &rows, &title)
}
