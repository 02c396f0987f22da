//! The command line's grammar (INTERFACE.md, README "Command line"): the subcommands, their
//! arguments and help lines, parsed by clap; `main.rs` carries them out.

use abm_fenicsx::config::SolverMode;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "abm-fenicsx",
    version,
    about = "Cells migrating on a nonlinear hydrogel sheet: agent-based model + finite elements"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum BackendArg {
    /// The Rust P2/P1 solver (faer sparse factorizations).
    Native,
    /// The published formulation in UFL on dolfinx 0.5.2 (needs python3-dolfinx).
    Fenicsx,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
        /// Solver mode [default: the scene's `solver.mode`].
        #[arg(long, value_enum)]
        mode: Option<ModeArg>,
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
        /// Relative tolerance of every compared quantity [default: from the scene's solver
        /// tolerance and mode].
        #[arg(long)]
        tolerance: Option<f64>,
    },
    /// Work-precision benchmark of the solver modes: time per step against error, decision
    /// agreement and ensemble statistics; writes precision.csv and precision.png.
    Precision {
        /// The scene file (a scene with cells).
        scene: PathBuf,
        /// Modes to compare, comma-separated [default: published,converged,linear].
        #[arg(long, value_enum, value_delimiter = ',')]
        modes: Option<Vec<ModeArg>>,
        /// Tolerances of the converged mode, comma-separated [default: 1e-4,1e-6,1e-8,1e-10,1e-12].
        #[arg(long, value_delimiter = ',')]
        tolerances: Option<Vec<f64>>,
        /// ABM steps per run.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Ensemble size: the scene's seed and the seeds after it.
        #[arg(long, default_value_t = 4)]
        seeds: u64,
        /// Steps of the reference run whose states the field errors start from.
        #[arg(long, default_value_t = 5)]
        field_steps: usize,
        /// A recorded trajectory.jsonl for the decision agreement [default: the published-mode
        /// run of the scene].
        #[arg(long)]
        trajectory: Option<PathBuf>,
        /// Output directory [default: <scene output directory>/precision].
        #[arg(long)]
        output: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Single- and two-cell probes (the scene's [probe] table): def of a cell at every probed
    /// position and orientation; writes probe.csv and probe.png.
    Probe {
        /// The scene file (its [probe] table; the defaults without one).
        scene: PathBuf,
        /// Output directory [default: the scene's `output`, else out/<scene name>].
        #[arg(long)]
        output: Option<PathBuf>,
        /// Hydrogel backend [default: the scene's `run.backend`, else native].
        #[arg(long, value_enum)]
        backend: Option<BackendArg>,
        /// Solver mode [default: the scene's `solver.mode`].
        #[arg(long, value_enum)]
        mode: Option<ModeArg>,
        /// What each probe starts from [default: the scene's `probe.start`].
        #[arg(long, value_enum)]
        start: Option<StartArg>,
        /// Threads for independent native probes [default: the available cores].
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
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
        /// Solver mode [default: the scene's `solver.mode`].
        #[arg(long, value_enum)]
        mode: Option<ModeArg>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ModeArg {
    /// Newton with the published stopping rule: the published iterates.
    Published,
    /// Each step solved to `solver.tolerance` with kept factorizations as preconditioners.
    Converged,
    /// One step with the tangent of a base state per solve.
    Linear,
}

impl ModeArg {
    pub(crate) fn mode(self) -> SolverMode {
        match self {
            ModeArg::Published => SolverMode::Published,
            ModeArg::Converged => SolverMode::Converged,
            ModeArg::Linear => SolverMode::Linear,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum StartArg {
    /// Every probe from the base state (independent probes).
    Base,
    /// Every probe from the previous probe's result (the published script).
    Previous,
}
