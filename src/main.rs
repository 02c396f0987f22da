//! The `abm-fenicsx` command line (INTERFACE.md): `run`, `resume`, `crosscheck`, `replay`.

use abm_fenicsx::abm::PyRandom;
use abm_fenicsx::backend::{native::Native, Backend};
use abm_fenicsx::config::{BackendKind, Scene};
use abm_fenicsx::coupling::{self, CouplingError, ResumePoint, StepRecord, StepSink};
use abm_fenicsx::io::sink::OutputSink;
use abm_fenicsx::io::Checkpoint;
use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "abm-fenicsx",
    version,
    about = "Cells migrating on a nonlinear hydrogel sheet: agent-based model + finite elements"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    Native,
    Fenicsx,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its output directory.
    Run {
        scene: PathBuf,
        #[arg(long)]
        output: Option<PathBuf>,
        #[arg(long, value_enum)]
        backend: Option<BackendArg>,
        #[arg(long)]
        steps: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Continue a stopped run in its output directory from its checkpoint (the last row).
    Resume {
        dir: PathBuf,
        /// Total steps to reach (default: the run's `run.steps`); more extends a finished run.
        #[arg(long)]
        steps: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Both backends from the same state through the same steps; non-zero exit past tolerance.
    Crosscheck {
        scene: PathBuf,
        #[arg(long)]
        steps: Option<usize>,
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Follow a recorded trajectory and compare every acceptance decision.
    Replay {
        scene: PathBuf,
        trajectory: PathBuf,
        #[arg(long, value_enum)]
        backend: Option<BackendArg>,
        #[arg(long)]
        output: Option<PathBuf>,
    },
}

fn load(
    path: &PathBuf,
    output: Option<PathBuf>,
    backend: Option<BackendArg>,
    steps: Option<usize>,
) -> Result<Scene> {
    let mut scene = Scene::load(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if let Some(o) = output {
        scene.output_dir = o;
    }
    if let Some(b) = backend {
        scene.run.backend = match b {
            BackendArg::Native => BackendKind::Native,
            BackendArg::Fenicsx => BackendKind::Fenicsx,
        };
    }
    if let Some(s) = steps {
        scene.run.steps = s;
    }
    scene
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(scene)
}

fn make_backend(scene: &Scene) -> Result<Box<dyn Backend>> {
    match scene.run.backend {
        BackendKind::Native => Ok(Box::new(Native::new(scene))),
        #[cfg(feature = "fenicsx")]
        BackendKind::Fenicsx => Ok(Box::new(
            abm_fenicsx::backend::fenicsx::Fenicsx::new(scene)
                .map_err(|e| anyhow::anyhow!("{e}"))?,
        )),
        #[cfg(not(feature = "fenicsx"))]
        BackendKind::Fenicsx => {
            bail!("this build has no fenicsx backend (rebuild with the default feature `fenicsx`)")
        }
    }
}

fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    // Ctrl-C: finish the current step, then stop with all outputs consistent. A second Ctrl-C
    // after the flag is set is ignored (the step in flight is always completed).
    let _ = ctrlc::set_handler(move || s.store(true, Ordering::Relaxed));
    stop
}

/// Forwards rows to the output sink and drives the progress bar.
struct Progress<'a> {
    inner: &'a mut OutputSink,
    bar: ProgressBar,
    proposed: usize,
    moved: usize,
}

impl StepSink for Progress<'_> {
    fn record(&mut self, rec: &StepRecord, backend: &dyn Backend) -> Result<(), CouplingError> {
        self.inner.record(rec, backend)?;
        self.proposed += rec.proposed;
        self.moved += rec.moved;
        if rec.step > 0 {
            self.bar.inc(1);
        }
        if self.proposed > 0 {
            self.bar.set_message(format!(
                "kept {:.1}% of moves",
                100.0 * self.moved as f64 / self.proposed as f64
            ));
        } else {
            self.bar.set_message(format!(
                "strain {:.4}, stress {:.5}",
                rec.strain, rec.stress
            ));
        }
        Ok(())
    }
}

/// `run` (from the start) or `resume` (from `from`): the coupled loop into the output directory,
/// progress bar, notes and the summary line.
fn run(scene: Scene, quiet: bool, from: Option<ResumePoint>) -> Result<()> {
    let mut backend = make_backend(&scene)?;
    let mut sink = match &from {
        None => OutputSink::create(&scene),
        Some(at) => OutputSink::resume(&scene, at.step),
    }
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let first = from.as_ref().map_or(0, |at| at.step);
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(scene.run.steps as u64), ProgressDrawTarget::hidden())
    } else {
        let b = ProgressBar::new(scene.run.steps as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    bar.set_position(first as u64);
    bar.reset_eta(); // steps before a resume are not this run's speed
    let stop = stop_flag();
    let result = {
        let mut progress = Progress {
            inner: &mut sink,
            bar: bar.clone(),
            proposed: 0,
            moved: 0,
        };
        match &from {
            None => coupling::run(&scene, backend.as_mut(), &mut progress, &stop),
            Some(at) => coupling::resume(&scene, backend.as_mut(), &mut progress, &stop, at),
        }
    };
    bar.finish_and_clear();
    for note in backend.notes() {
        eprintln!("note: {note}");
    }
    let finished = sink.finish(backend.as_mut());
    let dir = scene.output_dir.display();
    match result {
        Ok(s) => {
            finished.map_err(|e| anyhow::anyhow!("{e}"))?;
            let kept = if s.proposed > 0 {
                format!(", {} of {} moves kept", s.moved, s.proposed)
            } else {
                String::new()
            };
            let resumed = if from.is_some() {
                format!(
                    " (resumed after step {first}, now at {})",
                    s.steps.max(first)
                )
            } else {
                String::new()
            };
            println!(
                "{}: {} steps{resumed}{} in {:.1} s ({} Newton iterations{kept}); output in {dir}",
                scene.name,
                s.steps.saturating_sub(first),
                if s.stopped {
                    " (stopped by Ctrl-C)"
                } else {
                    ""
                },
                s.wall_seconds,
                s.newton_iterations
            );
            Ok(())
        }
        Err(e) => {
            if let Err(f) = finished {
                eprintln!("note: could not finish the outputs: {f}");
            }
            bail!("{e} (outputs up to the last good step are in {dir})")
        }
    }
}

/// The scene and the resume point of `resume DIR`: `DIR/scene.toml` (the scene as run) must be
/// the scene stored in `DIR/checkpoint.bin` up to `run.steps`, `[solver]` and `[output]`, and
/// the checkpoint's backend the scene's.
fn resume_point(dir: &std::path::Path, steps: Option<usize>) -> Result<(Scene, ResumePoint)> {
    let scene_path = dir.join("scene.toml");
    let scene = load(&scene_path, Some(dir.to_path_buf()), None, steps)?;
    let ck_path = dir.join("checkpoint.bin");
    if !ck_path.exists() {
        bail!(
            "{}: no checkpoint (is {} the output directory of a run?)",
            ck_path.display(),
            dir.display()
        );
    }
    let ck = Checkpoint::read(&ck_path).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut stored = Scene::from_toml_str(&ck.scene_toml, &scene.name)
        .map_err(|e| anyhow::anyhow!("{}: stored scene: {e}", ck_path.display()))?;
    // What may change on resume: how long, what is written, and the Newton settings (e.g. more
    // iterations after a solve that did not converge). The model itself may not.
    stored.output_dir = scene.output_dir.clone();
    stored.run.steps = scene.run.steps;
    stored.output = scene.output.clone();
    stored.solver = scene.solver.clone();
    if stored != scene {
        let key = first_difference(&stored, &scene).unwrap_or_else(|| "?".into());
        bail!(
            "{}: `{key}` differs from the scene the run was started with (on resume only run.steps, [solver] and [output] may change)",
            scene_path.display()
        );
    }
    if ck.step > scene.run.steps {
        bail!(
            "{}: the run is already at step {}; --steps must be at least that",
            dir.display(),
            ck.step
        );
    }
    let backend = scene.run.backend.name();
    if ck.backend != backend || ck.n != scene.mesh.n {
        bail!(
            "{}: written by the {} backend at n = {}, the scene asks for {backend} at n = {}",
            ck_path.display(),
            ck.backend,
            ck.n,
            scene.mesh.n
        );
    }
    let rng = match &ck.rng {
        Some((words, index)) => Some(PyRandom::from_state(words, *index).ok_or_else(|| {
            anyhow::anyhow!("{}: malformed random-stream state", ck_path.display())
        })?),
        None => None,
    };
    let at = ResumePoint {
        step: ck.step,
        state: ck.state,
        cells: ck.cells,
        rng,
    };
    Ok((scene, at))
}

/// The dotted key of the first value that differs between two scenes (as TOML tables).
fn first_difference(a: &Scene, b: &Scene) -> Option<String> {
    fn walk(a: &toml::Table, b: &toml::Table, prefix: &str) -> Option<String> {
        let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
        for k in keys {
            let path = format!("{prefix}{k}");
            match (a.get(k), b.get(k)) {
                (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                    if let Some(p) = walk(x, y, &format!("{path}.")) {
                        return Some(p);
                    }
                }
                (x, y) if x != y => return Some(path),
                _ => {}
            }
        }
        None
    }
    let table = |s: &Scene| s.to_toml().ok()?.parse::<toml::Table>().ok();
    walk(&table(a)?, &table(b)?, "")
}

fn replay(scene: Scene, trajectory: PathBuf) -> Result<()> {
    let records =
        abm_fenicsx::io::read_trajectory(&trajectory).map_err(|e| anyhow::anyhow!("{e}"))?;
    let recorded: Vec<Vec<(usize, usize, u8)>> = records.into_iter().map(|(_, c)| c).collect();
    let vertex_u = trajectory.with_file_name("vertex_u.csv");
    let reference_u = if vertex_u.exists() {
        Some(
            abm_fenicsx::io::read_vertex_u(&vertex_u, scene.mesh.n)
                .map_err(|e| anyhow::anyhow!("{e}"))?,
        )
    } else {
        None
    };
    let mut backend = make_backend(&scene)?;
    let stop = stop_flag();
    let report = coupling::replay(
        &scene,
        backend.as_mut(),
        &recorded,
        reference_u.as_ref(),
        &stop,
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    std::fs::create_dir_all(&scene.output_dir)
        .with_context(|| format!("creating {}", scene.output_dir.display()))?;
    let mut csv = String::from("step,decisions,agree,differ,ties,max_du\n");
    for s in &report.steps {
        let du = s.max_du.map(|v| format!("{v:e}")).unwrap_or_default();
        csv.push_str(&format!(
            "{},{},{},{},{},{du}\n",
            s.step, s.decisions, s.agree, s.differ, s.ties
        ));
    }
    let path = scene.output_dir.join("replay.csv");
    std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
    println!("{}", report.summary_line());
    if report.differ() > 0 {
        std::process::exit(1);
    }
    Ok(())
}

/// Errors end in one line on stderr (no backtrace) and a non-zero exit code.
fn main() -> std::process::ExitCode {
    match real_main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            std::process::ExitCode::FAILURE
        }
    }
}

fn real_main() -> Result<()> {
    #[cfg(feature = "fenicsx")]
    abm_fenicsx::backend::fenicsx::pin_python_home();
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scene,
            output,
            backend,
            steps,
            quiet,
        } => run(load(&scene, output, backend, steps)?, quiet, None),
        Command::Resume { dir, steps, quiet } => {
            let (scene, at) = resume_point(&dir, steps)?;
            if at.step == scene.run.steps {
                println!(
                    "{}: the run in {} is complete at step {}; `--steps N` extends it",
                    scene.name,
                    dir.display(),
                    at.step
                );
                return Ok(());
            }
            run(scene, quiet, Some(at))
        }
        Command::Replay {
            scene,
            trajectory,
            backend,
            output,
        } => {
            let mut s = load(&scene, output.clone(), backend, None)?;
            if output.is_none() {
                s.output_dir = s.output_dir.join("replay");
            }
            replay(s, trajectory)
        }
        Command::Crosscheck {
            scene,
            steps,
            output,
        } => {
            let s = load(&scene, None, None, steps)?;
            let report = abm_fenicsx::crosscheck::crosscheck(&s, s.run.steps, output.as_deref())
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            if !report.passed {
                bail!("crosscheck: the backends disagree beyond tolerance");
            }
            Ok(())
        }
    }
}
