//! The `abm-fenicsx` command line (INTERFACE.md): `run`, `resume`, `plot`, `ensemble`, `crosscheck`,
//! `replay`, `precision`, `probe`. It
//! parses the arguments, calls [`abm_fenicsx::app`] and the coupled loop, draws the progress
//! bar and prints the one-line results; errors end in one line on stderr and a non-zero exit
//! (130 after Ctrl-C, as shells expect).
//!
//! Under `mpirun -n P` (P > 1; README, "Parallel (MPI)") only `run` and `resume` with the
//! fenicsx backend run; rank 0 prints and writes, the other ranks have their stdout and stderr
//! on /dev/null ([`silence`]). A successful rank finalizes MPI; a failed one exits non-zero
//! without it, which makes `mpirun` end every rank (no rank is left waiting in a collective):
//! rank 0 at once, after its error line; another rank after [`FOLLOWER_ERROR_WAIT`], so that
//! rank 0, which fails at the same point in the same way, finishes its outputs first, and it
//! prints its error only if it is still running then (the error was its own).

use abm_fenicsx::app::replay::replay_file;
use abm_fenicsx::app::resume::resume_point;
use abm_fenicsx::app::run::{run_in_dir, RunEnd, RunEvent};
use abm_fenicsx::app::scene::load_scene;
use abm_fenicsx::backend::mpi::{self, World};
use abm_fenicsx::config::{BackendKind, ProbeStart, Scene};
use abm_fenicsx::coupling::RunSummary;
use anyhow::{bail, Result};
use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The exit status of a run stopped by Ctrl-C (128 + SIGINT; also after SIGTERM, which stops it
/// the same way).
const EXIT_INTERRUPTED: u8 = 130;

/// How long a rank > 0 that failed waits for rank 0 to end the job (module doc).
const FOLLOWER_ERROR_WAIT: std::time::Duration = std::time::Duration::from_secs(120);

#[macro_use]
mod cli;
use cli::{BackendArg, Cli, Command, ModeArg, StartArg};

/// How a command ended when it did not fail.
enum Outcome {
    Done,
    /// Stopped by Ctrl-C: exit status 130.
    Interrupted,
    /// A result that fails the command (decisions or backends differ): exit status 1.
    Disagrees,
}

/// Command-line values that override the scene's.
#[derive(Default)]
struct Overrides {
    output: Option<PathBuf>,
    backend: Option<BackendArg>,
    steps: Option<usize>,
    mode: Option<ModeArg>,
    /// `probe --start`.
    start: Option<ProbeStart>,
}

/// The scene file with the command-line overrides, validated and checked against the memory
/// this machine has.
fn load(path: &Path, o: Overrides) -> Result<Scene> {
    let Overrides {
        output,
        backend,
        steps,
        mode,
        start,
    } = o;
    let scene = load_scene(path, |scene| {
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
        if let Some(m) = mode {
            scene.solver.mode = m.mode();
        }
        if let Some(start) = start {
            scene.probe.get_or_insert_with(Default::default).start = start;
        }
    })?;
    Ok(scene)
}

fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    if World::current().parallel() {
        // under mpirun the ranks must stop at the same step: Ctrl-C ends the job (mpirun's
        // default), and `resume` continues from the last checkpoint
        return stop;
    }
    let s = stop.clone();
    // Ctrl-C: finish the current step (or give it up at its next cutback, if it is being
    // recovered), then stop with all outputs consistent. A second Ctrl-C after the flag is set
    // is ignored.
    let _ = ctrlc::set_handler(move || s.store(true, Ordering::Relaxed));
    term_as_interrupt();
    stop
}

/// SIGTERM, what a scheduler sends at a job's time limit (Slurm: 30 s before SIGKILL by
/// default), is turned into SIGINT, so that it stops a run as Ctrl-C does. SIGHUP is left alone,
/// so that a `nohup` run keeps going (ctrlc's `termination` feature would take over both), and
/// so is a SIGTERM that the parent set to be ignored.
fn term_as_interrupt() {
    extern "C" fn raise_interrupt(_: libc::c_int) {
        // SAFETY: raise(3) is async-signal-safe; SIGINT goes to ctrlc's handler.
        unsafe {
            libc::raise(libc::SIGINT);
        }
    }
    let handler = raise_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: signal(2) with a valid signal number and a handler that only calls an
    // async-signal-safe function; the previous disposition is put back if it was SIG_IGN.
    unsafe {
        if libc::signal(libc::SIGTERM, handler) == libc::SIG_IGN {
            libc::signal(libc::SIGTERM, libc::SIG_IGN);
        }
    }
}

/// Advances the progress bar by one row: steps, and the share of moves kept (cells) or the
/// strain and stress (stretching).
fn progress(bar: &ProgressBar) -> impl FnMut(RunEvent) + '_ {
    let (mut proposed, mut moved) = (0, 0);
    move |event: RunEvent| {
        let rec = match event {
            RunEvent::Row(rec) => rec,
            // printed when they happen, above the bar (also when the bar is hidden)
            RunEvent::Note(note) => return bar.suspend(|| warn!("note: {note}")),
        };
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
            " (stopped by Ctrl-C or SIGTERM)"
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
        warn!("note: {note}");
    }
    let dir = scene.output_dir.display();
    match end.result {
        Ok(s) => {
            end.finish?;
            say!("{}", summary_line(scene, &s, from))?;
            if s.stopped {
                warn!(
                    "stopped after step {}: continue with `abm-fenicsx resume {dir}`",
                    s.steps
                );
                return Ok(Outcome::Interrupted);
            }
            Ok(Outcome::Done)
        }
        Err(e) => {
            if let Err(f) = end.finish {
                warn!("note: could not finish the outputs: {f}");
            }
            bail!("{e} (outputs up to the last good step are in {dir})")
        }
    }
}

fn run(scene: Scene, quiet: bool) -> Result<Outcome> {
    if scene.singlecell.is_some() {
        return cli::singlecell::singlecell(scene, quiet);
    }
    let bar = progress_bar(scene.run.steps, 0, quiet);
    let stop = stop_flag();
    let end = run_in_dir(&scene, None, &mut progress(&bar), &stop);
    bar.finish_and_clear();
    report(&scene, end?, None)
}

fn resume(dir: &Path, steps: Option<usize>, start: bool, quiet: bool) -> Result<Outcome> {
    if start && !dir.join("checkpoint.bin").exists() {
        let o = Overrides {
            output: Some(dir.to_path_buf()),
            steps,
            ..Overrides::default()
        };
        return load(&dir.join("scene.toml"), o).and_then(|s| run(s, quiet));
    }
    let (scene, at) = resume_point(dir, steps)?;
    if at.step == scene.run.steps {
        say!(
            "{}: the run in {} is complete at step {}; `--steps N` extends it",
            scene.name,
            dir.display(),
            at.step
        )?;
        return Ok(Outcome::Done);
    }
    let bar = progress_bar(scene.run.steps, at.step, quiet);
    let stop = stop_flag();
    let end = run_in_dir(&scene, Some(&at), &mut progress(&bar), &stop);
    bar.finish_and_clear();
    report(&scene, end?, Some(at.step))
}

fn plot(dir: &Path) -> Result<Outcome> {
    let p = abm_fenicsx::app::plot::plot_dir(dir)?;
    let files: Vec<String> = p.files.iter().map(|f| f.display().to_string()).collect();
    say!(
        "{}: drawn at step {}: {}",
        p.scene,
        p.step,
        files.join(", ")
    )?;
    Ok(Outcome::Done)
}

fn replay(mut scene: Scene, default_output: bool, trajectory: &Path) -> Result<Outcome> {
    if default_output {
        scene.output_dir = scene.output_dir.join("replay");
    }
    let stop = stop_flag();
    let report = replay_file(&scene, trajectory, &stop)?;
    say!("{}", report.summary_line())?;
    Ok(if report.differ() > 0 {
        Outcome::Disagrees
    } else if report.stopped {
        Outcome::Interrupted
    } else {
        Outcome::Done
    })
}

#[cfg(feature = "fenicsx")]
fn crosscheck(scene: Scene, output: Option<PathBuf>, tolerance: Option<f64>) -> Result<Outcome> {
    use abm_fenicsx::app::crosscheck::{crosscheck, step_line};
    if let Some(t) = tolerance.filter(|t| t.is_nan() || *t <= 0.0) {
        bail!("--tolerance must be > 0, got {t}");
    }
    if scene.singlecell.is_some() {
        use abm_fenicsx::app::crosscheck::singlecell::crosscheck_singlecell;
        if output.is_some() {
            bail!("crosscheck of a [singlecell] scene writes no files: --output is not used");
        }
        use abm_fenicsx::app::crosscheck::singlecell::SingleCellCrosscheckError;
        let report = match crosscheck_singlecell(&scene, tolerance, &stop_flag()) {
            Err(SingleCellCrosscheckError::Stopped) => {
                warn!("crosscheck stopped by Ctrl-C during the native run; nothing compared");
                return Ok(Outcome::Interrupted);
            }
            r => r?,
        };
        say!("{}", report.summary_line())?;
        if !report.passed {
            bail!("crosscheck: the backends disagree beyond tolerance");
        }
        return Ok(Outcome::Done);
    }
    let report = crosscheck(&scene, scene.run.steps, tolerance, output.as_deref())?;
    for s in &report.steps {
        say!("{}", step_line(s))?;
    }
    say!("{}", report.summary_line())?;
    if !report.passed {
        bail!("crosscheck: the backends disagree beyond tolerance");
    }
    Ok(Outcome::Done)
}

#[cfg(not(feature = "fenicsx"))]
fn crosscheck(_scene: Scene, _output: Option<PathBuf>, _tolerance: Option<f64>) -> Result<Outcome> {
    bail!("crosscheck needs the fenicsx backend: rebuild with the default feature `fenicsx`")
}

fn stderr_is_terminal() -> bool {
    std::io::stderr().is_terminal()
}

/// Ranks > 0 under mpirun print nothing: their stdout and stderr (Python's too) go to
/// /dev/null. Returns the original stderr, for an error only this rank has.
fn silence() -> Option<std::fs::File> {
    use std::os::fd::{AsRawFd, FromRawFd};
    let null = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/null")
        .ok()?;
    // SAFETY: plain descriptor calls on descriptors this process owns; `saved` is a new
    // descriptor that only the returned File owns.
    unsafe {
        let saved = libc::dup(2);
        if saved < 0 {
            return None;
        }
        libc::dup2(null.as_raw_fd(), 1);
        libc::dup2(null.as_raw_fd(), 2);
        Some(std::fs::File::from_raw_fd(saved))
    }
}

/// A `[singlecell]` scene (Fig. 21) is computed by `run` and compared by `crosscheck`; the
/// commands of cell runs (`replay`, `precision`, `probe`, `ensemble`) refuse it, naming the
/// file, instead of running the scene's other tables.
fn cell_scene(scene: Scene, path: &Path, command: &str) -> Result<Scene> {
    if scene.singlecell.is_some() {
        bail!(
            "{}: a [singlecell] scene is run by `run` and compared across backends by `crosscheck`; `{command}` needs a cell or stretching scene",
            path.display()
        );
    }
    Ok(scene)
}

/// Under mpirun with P > 1: only `run` and `resume` (module doc).
fn parallel_refusal(command: &Command) -> Option<&'static str> {
    let name = match command {
        Command::Run { .. } | Command::Resume { .. } => return None,
        Command::Plot { .. } => "plot",
        Command::Ensemble(_) => "ensemble",
        Command::Probe { .. } => "probe",
        Command::Replay { .. } => "replay",
        Command::Crosscheck { .. } => "crosscheck",
        Command::Precision { .. } => "precision",
    };
    Some(name)
}

/// MPI_Finalize before a successful exit (a rank of an mpirun job must call it).
fn finalize() -> Result<()> {
    #[cfg(feature = "fenicsx")]
    abm_fenicsx::backend::fenicsx::finalize_mpi()?;
    Ok(())
}

/// The exit of a failed command (module doc): the error line, or under mpirun on a rank > 0
/// first the wait for rank 0.
fn fail(e: &anyhow::Error, world: World, stderr: Option<std::fs::File>) -> ExitCode {
    use std::io::Write;
    let line = format!("{e}").replace('\n', " ");
    if world.is_lead() {
        warn!("error: {line}");
        return ExitCode::FAILURE;
    }
    if !mpi::mpi_started() {
        // before MPI every rank runs the same deterministic code: rank 0 has said it
        return ExitCode::FAILURE;
    }
    std::thread::sleep(FOLLOWER_ERROR_WAIT);
    if let Some(mut f) = stderr {
        let _ = writeln!(f, "error (rank {} of {}): {line}", world.rank, world.size);
    }
    ExitCode::FAILURE
}

fn main() -> ExitCode {
    #[cfg(feature = "fenicsx")]
    abm_fenicsx::backend::fenicsx::pin_python_home();
    let cli = Cli::parse();
    let world = World::current();
    let stderr = if world.is_lead() { None } else { silence() };
    if world.parallel() {
        if let Some(name) = parallel_refusal(&cli.command) {
            let e = anyhow::anyhow!(
                "`{name}` runs on one process; under mpirun only `run` and `resume` (--backend fenicsx)"
            );
            return fail(&e, world, stderr);
        }
    }
    let outcome = match cli.command {
        Command::Run {
            scene,
            output,
            backend,
            steps,
            mode,
            quiet,
        } => {
            let o = Overrides {
                output,
                backend,
                steps,
                mode,
                start: None,
            };
            load(&scene, o).and_then(|s| run(s, quiet))
        }
        Command::Resume {
            dir,
            steps,
            start,
            quiet,
        } => resume(&dir, steps, start, quiet),
        Command::Plot { dir } => plot(&dir),
        Command::Ensemble(args) => cli::ensemble::ensemble(args),
        Command::Probe {
            scene,
            output,
            backend,
            mode,
            start,
            threads,
            quiet,
        } => {
            let o = Overrides {
                output,
                backend,
                mode,
                start: start.map(|s| match s {
                    StartArg::Base => ProbeStart::Base,
                    StartArg::Previous => ProbeStart::Previous,
                }),
                ..Overrides::default()
            };
            load(&scene, o)
                .and_then(|s| cell_scene(s, &scene, "probe"))
                .and_then(|s| cli::probe::probe(s, threads, quiet))
        }
        Command::Replay {
            scene,
            trajectory,
            backend,
            output,
            mode,
        } => {
            let default_output = output.is_none();
            let o = Overrides {
                output,
                backend,
                mode,
                ..Overrides::default()
            };
            load(&scene, o)
                .and_then(|s| cell_scene(s, &scene, "replay"))
                .and_then(|s| replay(s, default_output, &trajectory))
        }
        Command::Crosscheck {
            scene,
            steps,
            output,
            tolerance,
        } => {
            let o = Overrides {
                steps,
                ..Overrides::default()
            };
            load(&scene, o).and_then(|s| crosscheck(s, output, tolerance))
        }
        Command::Precision {
            scene,
            modes,
            tolerances,
            steps,
            seeds,
            first_seed,
            field_steps,
            trajectory,
            output,
            quiet,
        } => {
            let default_output = output.is_none();
            let o = Overrides {
                output,
                ..Overrides::default()
            };
            let args = cli::precision::PrecisionArgs {
                modes,
                tolerances,
                steps,
                seeds,
                first_seed,
                field_steps,
                trajectory,
                default_output,
                quiet,
            };
            load(&scene, o)
                .and_then(|s| cell_scene(s, &scene, "precision"))
                .and_then(|s| cli::precision::precision(s, args))
        }
    };
    let outcome = outcome.and_then(|o| {
        if world.parallel() {
            finalize()?;
        }
        Ok(o)
    });
    match outcome {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::Interrupted) => ExitCode::from(EXIT_INTERRUPTED),
        Ok(Outcome::Disagrees) => ExitCode::FAILURE,
        Err(e) => fail(&e, world, stderr),
    }
}
