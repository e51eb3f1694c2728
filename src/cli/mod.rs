//! Argument parsing and dispatch. Exit codes: 0 success, 1 run failure, 2 bad input (scene,
//! arguments), 3 store damage, 130 interrupted (checkpoint written; rerun to resume).

mod analyze;
mod bench;
mod du;
mod gc;
mod import;
mod pack;
mod report;
mod store_cmds;
mod sweep;
mod tradeoff;
mod traverse;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use dragnet::scene::{self, Scene, SceneError};
use dragnet::stages::StageError;
use dragnet::store::{Store, StoreError};
use dragnet::study::run::StudyError;

/// Event-sourced DEM pipeline: an intruder dragged through a granular monolayer.
#[derive(Parser, Debug)]
#[command(
    name = "dragnet",
    version,
    about,
    long_about = None,
    after_help = "Every command that reads or writes results takes --store DIR (or \
                  DRAGNET_STORE; default ./dragnet-store).\n\n\
                  Examples:\n  \
                  dragnet run data/scenes/paper.toml --set integration.dt=2.56e-5 --set traverse.distance=0.120\n  \
                  dragnet validate RUN_ID            (RUN_ID or the stage key a stage printed)\n  \
                  dragnet show RUN_ID                (its stored states, with ids and times)\n  \
                  dragnet export STATE_ID --format csv\n  \
                  dragnet run data/scenes/two-grains.toml\n  \
                  dragnet sweep pipeline/paper.toml --plan\n  \
                  dragnet verify; dragnet du RUN_ID; dragnet gc --dry-run\n  \
                  dragnet import OTHER_STORE         (its finished stages: merge a sweep run elsewhere)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by every command that touches the store.
#[derive(Args, Debug, Clone)]
pub struct StoreArgs {
    /// Store directory.
    #[arg(
        long,
        env = "DRAGNET_STORE",
        default_value = "dragnet-store",
        global = true
    )]
    pub store: PathBuf,
}

/// Options of commands that read a scene.
#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene value, e.g. `--set pack.phi=0.80` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

impl SceneArgs {
    /// Loads and validates the scene.
    pub fn load(&self) -> Result<Scene, SceneError> {
        scene::load(&self.scene, &self.overrides)
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Make (or fetch from the store) the scene's packing: insertion, compression, relaxation.
    Pack(pack::PackArgs),
    /// Drive the intruder through the scene's packing (made first if needed).
    Traverse(traverse::TraverseArgs),
    /// The whole job: pack → traverse → analyze, each stage cached.
    Run(traverse::RunArgs),
    /// Networks, fabric by region, chain reach, cavity and drag statistics of a run.
    Analyze(analyze::AnalyzeArgs),
    /// The paper's targets beside a run's values, as a Markdown table.
    Validate(analyze::ValidateArgs),
    /// Run a study: every point of a sweep file, sharing packings, resumable.
    Sweep(sweep::SweepArgs),
    /// Speed–accuracy study: cheaper variants of a reference, errors with error bars, cost.
    Tradeoff(tradeoff::TradeoffArgs),
    /// One self-contained HTML page for a run or a finished study.
    Report(report::ReportArgs),
    /// Print the journal.
    Log(store_cmds::LogArgs),
    /// Describe a stored object.
    Show(store_cmds::ShowArgs),
    /// Re-hash every object and check the journal chain.
    Verify(store_cmds::VerifyArgs),
    /// Export a stored state as a grain table (CSV or Parquet).
    Export(store_cmds::ExportArgs),
    /// Time the step on a scene's packing at several thread counts.
    Bench(bench::BenchArgs),
    /// Where a run's stored bytes are: by kind, and by field of its delta snapshots.
    Du(du::DuArgs),
    /// Remove orphan objects and stray temporary files (`--dry-run` lists them).
    Gc(gc::GcArgs),
    /// Copy another store's finished stages into this one (to merge the stores of a sweep).
    Import(import::ImportArgs),
}

/// Errors of the command line, sorted by exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad scene.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Bad argument.
    #[error("{0}")]
    Usage(String),
    /// Store error.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Stage error.
    #[error(transparent)]
    Stage(#[from] StageError),
    /// A study that could not be collected or written.
    #[error(transparent)]
    Study(#[from] dragnet::study::run::StudyError),
    /// An output file that could not be written.
    #[error(transparent)]
    Output(#[from] dragnet::output::OutputError),
    /// Anything else.
    #[error("{0}")]
    Other(String),
    /// Store damage found by a command that reports it (`log`, `verify`).
    #[error("{0}")]
    Damage(String),
}

impl From<dragnet::output::WriteError> for CliError {
    fn from(e: dragnet::output::WriteError) -> Self {
        match e {
            dragnet::output::WriteError::Store(e) => CliError::Store(e),
            dragnet::output::WriteError::Output(e) => CliError::Output(e),
        }
    }
}

impl CliError {
    /// The exit status the README promises: 2 bad input (a scene, an argument, an id that
    /// names nothing or the wrong kind of thing), 3 store damage, 130 interrupted, 1 a run
    /// that failed.
    pub fn exit_code(&self) -> u8 {
        let store = |e: &StoreError| match e {
            StoreError::Corrupt { .. }
            | StoreError::Journal { .. }
            | StoreError::OtherFormat { .. } => 3,
            StoreError::NotFound { .. }
            | StoreError::WrongKind { .. }
            | StoreError::Ambiguous(_)
            | StoreError::Missing(_) => 2,
            StoreError::Io { .. } => 1,
        };
        match self {
            CliError::Scene(_) | CliError::Usage(_) => 2,
            CliError::Study(StudyError::Scene(_)) => 2,
            CliError::Study(StudyError::Store(e)) => store(e),
            CliError::Store(e) | CliError::Stage(StageError::Store(e)) => store(e),
            CliError::Stage(StageError::Interrupted { .. }) => 130,
            CliError::Damage(_) => 3,
            _ => 1,
        }
    }
}

/// Opens (creating) the store named by `args`; call only after the input validated, so that
/// bad input leaves nothing behind.
pub fn create_store(args: &StoreArgs) -> Result<Store, CliError> {
    Ok(Store::create(&args.store)?)
}

/// Entry point.
pub fn main() -> ExitCode {
    // Output piped into a program that stops reading (`dragnet show RUN | head`) ends the
    // process quietly, as with any Unix tool, instead of a panic report.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default_hook(info);
    }));
    let cli = Cli::parse();
    // The lane choice is read once inside the step; a bad value is refused here, before any
    // work.
    if let Err(e) = dragnet::physics::lanes::lanes_from_env() {
        let e = CliError::Usage(e.to_string());
        eprintln!("error: {e}");
        return ExitCode::from(e.exit_code());
    }
    let result = match cli.command {
        Command::Pack(a) => in_pool(|| pack::cmd_pack(a)).map_err(|e| io_in_stage("pack", e)),
        Command::Traverse(a) => {
            in_pool(|| traverse::cmd_traverse(a)).map_err(|e| io_in_stage("traverse", e))
        }
        Command::Run(a) => in_pool(|| traverse::cmd_run(a)).map_err(|e| io_in_stage("run", e)),
        Command::Analyze(a) => {
            in_pool(|| analyze::cmd_analyze(a)).map_err(|e| io_in_stage("analyze", e))
        }
        Command::Validate(a) => analyze::cmd_validate(a),
        // `sweep` and `bench` build a pool per job or per thread count themselves.
        Command::Sweep(a) => sweep::cmd_sweep(a),
        Command::Tradeoff(a) => tradeoff::cmd_tradeoff(a),
        Command::Report(a) => in_pool(|| report::cmd_report(a)),
        Command::Log(a) => store_cmds::cmd_log(a),
        Command::Show(a) => store_cmds::cmd_show(a),
        Command::Verify(a) => store_cmds::cmd_verify(a),
        Command::Export(a) => store_cmds::cmd_export(a),
        Command::Bench(a) => bench::cmd_bench(a),
        Command::Du(a) => du::cmd_du(a),
        Command::Gc(a) => gc::cmd_gc(a),
        Command::Import(a) => import::cmd_import(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// An I/O error of a stage command, said as what it means for the user: which stage met it
/// and that a rerun resumes from what was checkpointed (the store is never half-written).
fn io_in_stage(command: &str, e: CliError) -> CliError {
    match e {
        CliError::Store(StoreError::Io { .. })
        | CliError::Stage(StageError::Store(StoreError::Io { .. })) => CliError::Other(format!(
            "`dragnet {command}` stopped on an I/O error: {e}. Every object and checkpoint \
             written before it is intact (the store writes whole files only); free the space \
             or fix the path and rerun the same command to resume"
        )),
        other => other,
    }
}

/// Runs a stage command on a worker of a rayon pool (`RAYON_NUM_THREADS` threads, default one
/// per core) instead of the main thread. From the main thread every parallel section of the
/// step is a cross-thread hand-off: on 2 cores the sleeping and waking main thread cost the
/// paper's traverse 45 ns per particle-step instead of the 29 ns `bench` measures (which
/// already ran inside a pool). Results are the same bits either way.
fn in_pool(command: impl FnOnce() -> Result<(), CliError> + Send) -> Result<(), CliError> {
    match rayon::ThreadPoolBuilder::new().build() {
        Ok(pool) => pool.install(command),
        Err(e) => Err(CliError::Other(format!(
            "cannot start the thread pool: {e}"
        ))),
    }
}

/// Prints a progress line to stderr (plain lines: the output is often a log file).
pub fn progress_line(stage: &str, text: &str) {
    eprintln!("[{stage}] {text}");
}
