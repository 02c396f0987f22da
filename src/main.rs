//! The `abm-fenicsx` command line (INTERFACE.md): `run`, `crosscheck`, `replay`.

use abm_fenicsx::backend::{native::Native, Backend};
use abm_fenicsx::config::{BackendKind, Scene};
use abm_fenicsx::coupling::{self, CouplingError, StepRecord, StepSink};
use abm_fenicsx::io::sink::OutputSink;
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

fn run(scene: Scene, quiet: bool) -> Result<()> {
    let mut backend = make_backend(&scene)?;
    let mut sink = OutputSink::create(&scene).map_err(|e| anyhow::anyhow!("{e}"))?;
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
    let stop = stop_flag();
    let result = {
        let mut progress = Progress {
            inner: &mut sink,
            bar: bar.clone(),
            proposed: 0,
            moved: 0,
        };
        coupling::run(&scene, backend.as_mut(), &mut progress, &stop)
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
            println!(
                "{}: {} steps{} in {:.1} s ({} Newton iterations{kept}); output in {dir}",
                scene.name,
                s.steps,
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
        } => run(load(&scene, output, backend, steps)?, quiet),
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
