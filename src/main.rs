//! The `abm-fenicsx` command line (INTERFACE.md): `run`, `resume`, `crosscheck`, `replay`. It
//! parses the arguments, calls [`abm_fenicsx::app`] and the coupled loop, draws the progress
//! bar and prints the one-line results; errors end in one line on stderr and a non-zero exit
//! (130 after Ctrl-C, as shells expect).

use abm_fenicsx::app::replay::replay_file;
use abm_fenicsx::app::resume::resume_point;
use abm_fenicsx::app::run::{run_in_dir, RunEnd};
use abm_fenicsx::config::{BackendKind, Scene};
use abm_fenicsx::coupling::{RunSummary, StepRecord};
use anyhow::{anyhow, bail, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The exit status of a run stopped by Ctrl-C (128 + SIGINT).
const EXIT_INTERRUPTED: u8 = 130;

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
    /// The Rust P2/P1 solver (faer sparse factorizations).
    Native,
    /// The published formulation in UFL on dolfinx 0.5.2 (needs python3-dolfinx).
    Fenicsx,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its output directory.
    Run {
        /// The scene file (TOML; INTERFACE.md, "Scene file").
        scene: PathBuf,
        /// Output directory [default: the scene's `output`, else out/<scene name>].
        #[arg(long)]
        output: Option<PathBuf>,
        /// Hydrogel backend [default: the scene's `run.backend`, else native].
        #[arg(long, value_enum)]
        backend: Option<BackendArg>,
        /// Number of ABM (or load) steps [default: the scene's `run.steps`].
        #[arg(long)]
        steps: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Continue a stopped run in its output directory from its checkpoint (the last row).
    Resume {
        /// The output directory of the run (holds scene.toml and checkpoint.bin).
        dir: PathBuf,
        /// Total steps to reach [default: the run's `run.steps`]; more extends a finished run.
        #[arg(long)]
        steps: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Both backends from the same state through the same steps; non-zero exit past tolerance.
    Crosscheck {
        /// The scene file.
        scene: PathBuf,
        /// Number of steps to compare [default: the scene's `run.steps`].
        #[arg(long)]
        steps: Option<usize>,
        /// Directory for crosscheck.csv [default: none written].
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Follow a recorded trajectory and compare every acceptance decision.
    Replay {
        /// The scene file of the recorded run.
        scene: PathBuf,
        /// The recording: trajectory.jsonl (a vertex_u.csv beside it is compared too).
        trajectory: PathBuf,
        /// Hydrogel backend [default: the scene's `run.backend`, else native].
        #[arg(long, value_enum)]
        backend: Option<BackendArg>,
        /// Directory for replay.csv [default: <scene output directory>/replay].
        #[arg(long)]
        output: Option<PathBuf>,
    },
}

/// How a command ended when it did not fail.
enum Outcome {
    Done,
    /// Stopped by Ctrl-C: exit status 130.
    Interrupted,
    /// A result that fails the command (decisions or backends differ): exit status 1.
    Disagrees,
}

/// The scene file with the command-line overrides, validated.
fn load(
    path: &Path,
    output: Option<PathBuf>,
    backend: Option<BackendArg>,
    steps: Option<usize>,
) -> Result<Scene> {
    let mut scene = Scene::load(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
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
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(scene)
}

fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    // Ctrl-C: finish the current step, then stop with all outputs consistent. A second Ctrl-C
    // after the flag is set is ignored (the step in flight is always completed).
    let _ = ctrlc::set_handler(move || s.store(true, Ordering::Relaxed));
    stop
}

/// Advances the progress bar by one row: steps, and the share of moves kept (cells) or the
/// strain and stress (stretching).
fn progress(bar: &ProgressBar) -> impl FnMut(&StepRecord) + '_ {
    let (mut proposed, mut moved) = (0, 0);
    move |rec: &StepRecord| {
        proposed += rec.proposed;
        moved += rec.moved;
        if rec.step > 0 {
            bar.inc(1);
        }
        if proposed > 0 {
            bar.set_message(format!(
                "kept {:.1}% of moves",
                100.0 * moved as f64 / proposed as f64
            ));
        } else {
            bar.set_message(format!(
                "strain {:.4}, stress {:.5}",
                rec.strain, rec.stress
            ));
        }
    }
}

fn progress_bar(steps: usize, first: usize, quiet: bool) -> ProgressBar {
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(steps as u64), ProgressDrawTarget::hidden())
    } else {
        let b = ProgressBar::new(steps as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    bar.set_position(first as u64);
    bar.reset_eta(); // steps before a resume are not this run's speed
    bar
}

/// The summary line of a finished (or stopped) run.
fn summary_line(scene: &Scene, s: &RunSummary, from: Option<usize>) -> String {
    let first = from.unwrap_or(0);
    let kept = if s.proposed > 0 {
        format!(", {} of {} moves kept", s.moved, s.proposed)
    } else {
        String::new()
    };
    let resumed = match from {
        Some(f) => format!(" (resumed after step {f}, now at {})", s.steps.max(f)),
        None => String::new(),
    };
    format!(
        "{}: {} steps{resumed}{} in {:.1} s ({} Newton iterations{kept}); output in {}",
        scene.name,
        s.steps.saturating_sub(first),
        if s.stopped {
            " (stopped by Ctrl-C)"
        } else {
            ""
        },
        s.wall_seconds,
        s.newton_iterations,
        scene.output_dir.display()
    )
}

/// The notes, the summary line or the error of a run that started.
fn report(scene: &Scene, end: RunEnd, from: Option<usize>) -> Result<Outcome> {
    for note in &end.notes {
        eprintln!("note: {note}");
    }
    let dir = scene.output_dir.display();
    match end.result {
        Ok(s) => {
            end.finish?;
            println!("{}", summary_line(scene, &s, from));
            if s.stopped {
                eprintln!(
                    "stopped after step {}: continue with `abm-fenicsx resume {dir}`",
                    s.steps
                );
                return Ok(Outcome::Interrupted);
            }
            Ok(Outcome::Done)
        }
        Err(e) => {
            if let Err(f) = end.finish {
                eprintln!("note: could not finish the outputs: {f}");
            }
            bail!("{e} (outputs up to the last good step are in {dir})")
        }
    }
}

fn run(scene: Scene, quiet: bool) -> Result<Outcome> {
    let bar = progress_bar(scene.run.steps, 0, quiet);
    let stop = stop_flag();
    let end = run_in_dir(&scene, None, &mut progress(&bar), &stop);
    bar.finish_and_clear();
    report(&scene, end?, None)
}

fn resume(dir: &Path, steps: Option<usize>, quiet: bool) -> Result<Outcome> {
    let (scene, at) = resume_point(dir, steps)?;
    if at.step == scene.run.steps {
        println!(
            "{}: the run in {} is complete at step {}; `--steps N` extends it",
            scene.name,
            dir.display(),
            at.step
        );
        return Ok(Outcome::Done);
    }
    let bar = progress_bar(scene.run.steps, at.step, quiet);
    let stop = stop_flag();
    let end = run_in_dir(&scene, Some(&at), &mut progress(&bar), &stop);
    bar.finish_and_clear();
    report(&scene, end?, Some(at.step))
}

fn replay(mut scene: Scene, default_output: bool, trajectory: &Path) -> Result<Outcome> {
    if default_output {
        scene.output_dir = scene.output_dir.join("replay");
    }
    let stop = stop_flag();
    let report = replay_file(&scene, trajectory, &stop)?;
    println!("{}", report.summary_line());
    Ok(if report.differ() > 0 {
        Outcome::Disagrees
    } else if report.stopped {
        Outcome::Interrupted
    } else {
        Outcome::Done
    })
}

#[cfg(feature = "fenicsx")]
fn crosscheck(scene: Scene, output: Option<PathBuf>) -> Result<Outcome> {
    use abm_fenicsx::app::crosscheck::{crosscheck, step_line};
    let report = crosscheck(&scene, scene.run.steps, output.as_deref())?;
    for s in &report.steps {
        println!("{}", step_line(s));
    }
    println!("{}", report.summary_line());
    if !report.passed {
        bail!("crosscheck: the backends disagree beyond tolerance");
    }
    Ok(Outcome::Done)
}

#[cfg(not(feature = "fenicsx"))]
fn crosscheck(_scene: Scene, _output: Option<PathBuf>) -> Result<Outcome> {
    bail!("crosscheck needs the fenicsx backend: rebuild with the default feature `fenicsx`")
}

fn main() -> ExitCode {
    #[cfg(feature = "fenicsx")]
    abm_fenicsx::backend::fenicsx::pin_python_home();
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Run {
            scene,
            output,
            backend,
            steps,
            quiet,
        } => load(&scene, output, backend, steps).and_then(|s| run(s, quiet)),
        Command::Resume { dir, steps, quiet } => resume(&dir, steps, quiet),
        Command::Replay {
            scene,
            trajectory,
            backend,
            output,
        } => {
            let default_output = output.is_none();
            load(&scene, output, backend, None).and_then(|s| replay(s, default_output, &trajectory))
        }
        Command::Crosscheck {
            scene,
            steps,
            output,
        } => load(&scene, None, None, steps).and_then(|s| crosscheck(s, output)),
    };
    match outcome {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::Interrupted) => ExitCode::from(EXIT_INTERRUPTED),
        Ok(Outcome::Disagrees) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}
