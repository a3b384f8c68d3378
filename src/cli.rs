//! The native command line: the window (default), presets and headless runs.

use std::io::{self, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use serde::Serialize;
use web_time::Instant;

use sphere_lab::files::{self, Outputs, printable, read_bounded, say};
use sphere_lab::note;
use sphere_lab::sim::batch::montecarlo::{Bin, MonteCarloResult, MonteCarloSpec};
use sphere_lab::sim::batch::sweep::{Axis, SweepResult, SweepSpec};
use sphere_lab::sim::batch::tune::{Bound, CostWeights, TuneSpec, Tuner};
use sphere_lab::sim::batch::{
    BatchSpec, Digits, MAX_SPEC_BYTES, Metric, RunOutcome, SPEC_VERSION, param_paths, run_all,
    threads_for_memory,
};
use sphere_lab::sim::challenge::{self, Challenge, MAX_CHALLENGE_BYTES};
use sphere_lab::sim::export::write_csv;
use sphere_lab::sim::feasibility::Feasibility;
use sphere_lab::sim::limitations::Limitation;
use sphere_lab::sim::presets::{PRESETS, preset};
use sphere_lab::sim::record::Event;
use sphere_lab::sim::scenario::MAX_SCENARIO_BYTES;
use sphere_lab::sim::{Metrics, Scenario, Simulation};

/// The exit codes, as `--help` and the README give them.
const EXIT_CODES: &str = "Exit codes: 0 completed (for check: passed); 1 bad input or an I/O \
    error (nothing is written); 2 usage (an option unknown, missing or malformed); 3 the run diverged (its report and files are still \
    written); 4 a challenge's check did not pass; 130 interrupted (no partial file is left).";

/// Largest number of histogram bins in a Monte Carlo JSON.
const MAX_BINS: i64 = 1000;

/// A command line that is wrong in a way clap cannot see (an option's value malformed, a
/// needed option missing): exit code 2, as clap's own usage errors.
#[derive(Debug)]
struct Usage(String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// Returns a [`Usage`] error.
macro_rules! usage {
    ($($arg:tt)*) => {
        return Err(Usage(format!($($arg)*)).into())
    };
}

/// How a command ended, when it did not fail.
enum Outcome {
    Completed,
    Diverged,
    NotPassed,
}

#[derive(Parser)]
#[command(
    name = "sphere-lab",
    version,
    about = "Observer-based sliding mode control of a pendulum-driven spherical robot",
    after_help = EXIT_CODES
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    window: WindowArgs,
}

/// Options of the window (when no subcommand is given).
#[derive(Args)]
struct WindowArgs {
    /// Open this preset.
    #[arg(long)]
    preset: Option<String>,
    /// Open a share link's fragment (`preset=…&play=1` or `scenario=…`).
    #[arg(long, conflicts_with = "preset")]
    link: Option<String>,
    /// Start playing.
    #[arg(long)]
    play: bool,
    /// Simulate this far before the first frame, s.
    #[arg(long, default_value_t = 0.0)]
    warm_start: f64,
    /// Close after this many frames.
    #[arg(long)]
    quit_after_frames: Option<u64>,
    /// Print the median CPU time per frame on closing (use with --quit-after-frames).
    #[arg(long)]
    frame_timing: bool,
    /// Playback speed, × real time.
    #[arg(long)]
    speed: Option<f64>,
    /// Ignore the saved state.
    #[arg(long)]
    fresh: bool,
    /// Sweep the timeline back and forth over the history every frame, as a drag would (for
    /// --frame-timing).
    #[arg(long)]
    scrub: bool,
    /// Start the benchmark sweep (20 × 20 runs of 20 s) in the Gain sweep tab.
    #[cfg(feature = "app")]
    #[arg(long, value_enum)]
    start_sweep: Option<sphere_lab::app::BenchmarkSweep>,
    /// Full or lean drawing; auto draws lean on a software renderer.
    #[cfg(feature = "app")]
    #[arg(long, value_enum, default_value = "auto")]
    rendering: sphere_lab::app::platform::lean::Rendering,
    /// Draw only one label every frame: what eframe and wgpu alone reach (for
    /// --frame-timing).
    #[cfg(feature = "app")]
    #[arg(long)]
    render_floor: bool,
}

#[derive(Subcommand)]
enum Command {
    /// List the presets.
    Presets,
    /// Print a preset's scenario as JSON.
    Preset { name: String },
    /// Run a scenario headless.
    Run(RunArgs),
    /// List the scenario parameters that sweeps, tuning and `--param` accept.
    Params,
    /// Sweep two parameters over a grid and write one metric per cell.
    Sweep(SweepArgs),
    /// Auto-tune parameters (bounded Nelder–Mead) for the lowest cost of one run.
    ///
    /// The cost is J = w_e ∫‖G − G_d‖² dt + w_τ ∫‖τ‖² dt + w_s (t − s) + p_top N_top + p_div d:
    /// tracking error, torque, the speed governor's progress lag at the end (so that slowing
    /// down cannot buy small errors), over-tops and divergence.
    Tune(TuneArgs),
    /// Run one design against many randomly perturbed plants.
    Montecarlo(MonteCarloArgs),
    /// Check an answer to a challenge: the challenge's scenario with the fields it allows
    /// taken from the answer, judged by its goal (exit 0 passed, 4 not).
    Check(CheckArgs),
}

#[derive(Args)]
struct CheckArgs {
    /// A shipped challenge's name (settle-in-3-s, upright-on-the-eight, fix-zeta) or a
    /// challenge JSON file.
    #[arg(long)]
    challenge: String,
    /// The answer, a scenario JSON file (`-` reads standard input); without it the
    /// challenge's scenario as it comes.
    #[arg(long)]
    config: Option<PathBuf>,
}

/// The scenario a batch job starts from.
#[derive(Args)]
struct BaseArgs {
    /// A preset name (see `sphere-lab presets`).
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// A scenario JSON file (`-` reads standard input).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Duration of every run, s (default: the scenario's).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
}

#[derive(Args)]
struct SweepArgs {
    /// A sweep spec JSON file (instead of --preset/--config, --x, --y, --metric, --duration).
    #[arg(long, conflicts_with_all = ["preset", "config", "x", "y", "metric", "duration"])]
    spec: Option<PathBuf>,
    #[command(flatten)]
    base: BaseArgs,
    /// The horizontal axis, e.g. `controller.smc.lambda:10:90:20`.
    #[arg(long, value_name = "PARAM:MIN:MAX:STEPS")]
    x: Option<String>,
    /// The vertical axis.
    #[arg(long, value_name = "PARAM:MIN:MAX:STEPS")]
    y: Option<String>,
    #[arg(long, help = metric_help())]
    metric: Option<String>,
    /// Worker threads (default: the machine's cores).
    #[arg(long, allow_negative_numbers = true)]
    threads: Option<i64>,
    /// Write one row per cell as CSV.
    #[arg(long)]
    csv: PathBuf,
    /// Write the whole result (spec, values, every cell's metrics) as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct TuneArgs {
    /// A tune spec JSON file (instead of the other options but --json).
    #[arg(long, conflicts_with_all = ["preset", "config", "param", "iterations", "duration",
        "error_weight", "torque_weight", "lag_weight", "over_top_penalty", "divergence_penalty"])]
    spec: Option<PathBuf>,
    #[command(flatten)]
    base: BaseArgs,
    /// A parameter and its search range, e.g. `controller.smc.lambda:5:100` (1 to 8 times).
    #[arg(long, value_name = "PARAM:MIN:MAX")]
    param: Vec<String>,
    /// Most Nelder–Mead iterations (1–500).
    #[arg(long, default_value_t = 50)]
    iterations: u32,
    /// Weight on ∫‖e‖² dt, per m²·s.
    #[arg(long)]
    error_weight: Option<f64>,
    /// Weight on ∫‖τ‖² dt, per N²·m²·s.
    #[arg(long)]
    torque_weight: Option<f64>,
    /// Weight on the speed governor's progress lag at the end, per s: slowing the desired
    /// point down to shrink the errors costs the time lost.
    #[arg(long)]
    lag_weight: Option<f64>,
    /// Cost added per time a pendulum goes over the top.
    #[arg(long)]
    over_top_penalty: Option<f64>,
    /// Cost of a run that diverges (scaled by 2 − t_end/T).
    #[arg(long)]
    divergence_penalty: Option<f64>,
    /// Write the result (start, best, history, best scenario) as JSON.
    #[arg(long)]
    json: PathBuf,
}

#[derive(Args)]
struct MonteCarloArgs {
    /// A Monte Carlo spec JSON file (instead of --preset/--config, --runs, --spread, --seed,
    /// --metric, --random-noise-seeds, --duration).
    #[arg(long, conflicts_with_all = ["preset", "config", "runs", "spread", "seed", "metric",
        "random_noise_seeds", "duration"])]
    spec: Option<PathBuf>,
    #[command(flatten)]
    base: BaseArgs,
    /// Number of runs (1–10 000).
    #[arg(long)]
    runs: Option<u32>,
    /// Spread of each plant mass and length, ± % (0–50).
    #[arg(long, allow_negative_numbers = true)]
    spread: Option<f64>,
    /// Seed of the study.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The metric of each run (see `sweep --help`). Default rms_error.
    #[arg(long)]
    metric: Option<String>,
    /// Give each run its own noise seed.
    #[arg(long)]
    random_noise_seeds: bool,
    /// Histogram bins in the JSON (1–1000).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
    bins: i64,
    /// Worker threads (default: the machine's cores).
    #[arg(long, allow_negative_numbers = true)]
    threads: Option<i64>,
    /// Write one row per run as CSV.
    #[arg(long)]
    csv: PathBuf,
    /// Write the whole result (runs, histogram, shares) as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct RunArgs {
    /// A preset name (see `sphere-lab presets`).
    #[arg(long, conflicts_with = "config", required_unless_present = "config")]
    preset: Option<String>,
    /// A scenario JSON file (`-` reads standard input).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override the scenario's duration, s.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Write the run's history as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the metrics and events as JSON.
    #[arg(long)]
    metrics: Option<PathBuf>,
}

#[derive(Serialize)]
struct RunReport<'a> {
    scenario: &'a str,
    metrics: Metrics,
    /// The robot's capacity at the tilt limit against the reference's demand.
    feasibility: &'a Feasibility,
    /// Why this combination cannot work, said before the run (empty: nothing known).
    limitations: &'a [Limitation],
    /// The divergence that stopped the run, if any.
    error: Option<String>,
    events: Vec<EventReport<'a>>,
    events_dropped: usize,
    wall_secs: f64,
    steps_per_sec: f64,
}

#[derive(Serialize)]
struct EventReport<'a> {
    #[serde(flatten)]
    event: &'a Event,
    message: String,
}

pub fn main() -> ExitCode {
    if let Err(err) = files::remove_partial_files_on_signal() {
        note!("warning: {err:#}");
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    match run(cli) {
        Ok(Outcome::Completed) => ExitCode::SUCCESS,
        Ok(Outcome::Diverged) => ExitCode::from(3),
        Ok(Outcome::NotPassed) => ExitCode::from(4),
        // The reader went away (`| head`): nothing more to say to it.
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) if err.chain().any(|e| e.is::<Usage>()) => {
            note!("error: {}", printable(&format!("{err:#}")));
            note!("\nFor more information, try '--help'.");
            ExitCode::from(2)
        }
        Err(err) => {
            note!("error: {}", printable(&format!("{err:#}")));
            ExitCode::FAILURE
        }
    }
}

/// Shows clap's help, version or usage error, with any control characters from the command
/// line escaped; help that cannot be written (`> /dev/full`) is a failure.
fn clap_exit(e: &clap::Error) -> ExitCode {
    let lines: Vec<String> = e.render().to_string().lines().map(printable).collect();
    let text = lines.join("\n");
    if e.use_stderr() {
        // A usage error stays one (2) whether or not standard error takes the message.
        files::say(format_args!("{text}\n"));
        return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
    }
    let mut out = io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(err) if err.kind() != io::ErrorKind::BrokenPipe => {
            note!("error: cannot write the help: {err}");
            ExitCode::FAILURE
        }
        _ => ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)),
    }
}

fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<io::Error>()
            .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
    })
}

fn run(cli: Cli) -> Result<Outcome> {
    let Some(command) = cli.command else {
        open_window(cli.window)?;
        return Ok(Outcome::Completed);
    };
    let mut out = io::stdout().lock();
    match command {
        Command::Presets => {
            for p in PRESETS {
                writeln!(out, "{:<28} {}", p.name, p.title)?;
            }
        }
        Command::Preset { name } => writeln!(out, "{}", preset(&name)?.to_json())?,
        Command::Run(args) => return run_scenario(args, &mut out),
        Command::Params => {
            for (path, field, targets) in param_paths() {
                let both = if targets.len() > 1 { ", both axes" } else { "" };
                let unit = if field.unit.is_empty() {
                    "–"
                } else {
                    field.unit
                };
                writeln!(
                    out,
                    "{path:<44} {unit:<9} {}{both}: {}",
                    field.range, field.doc
                )?;
            }
        }
        Command::Sweep(args) => sweep(args, &mut out)?,
        Command::Tune(args) => tune(args, &mut out)?,
        Command::Montecarlo(args) => montecarlo(args, &mut out)?,
        Command::Check(args) => return check(&args, &mut out),
    }
    out.flush()?;
    Ok(Outcome::Completed)
}

#[cfg(feature = "app")]
fn open_window(args: WindowArgs) -> Result<()> {
    use sphere_lab::app::{AppOptions, SphereLabApp, platform::Desktop};
    if let Some(name) = &args.preset {
        preset(name)?;
    }
    let options = AppOptions {
        link: args.link.or(args.preset.map(|p| format!("preset={p}"))),
        play: args.play,
        warm_start_secs: args.warm_start,
        quit_after_frames: args.quit_after_frames,
        frame_timing: args.frame_timing,
        scrub: args.scrub,
        fresh: args.fresh,
        start_sweep: args.start_sweep,
        rendering: args.rendering,
        render_floor: args.render_floor,
    };
    let speed = args.speed;
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Sphere Lab")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([640.0, 480.0]),
        ..eframe::NativeOptions::default()
    };
    eframe::run_native(
        "Sphere Lab",
        native,
        Box::new(move |cc| {
            let mut app = SphereLabApp::new(cc, Box::new(Desktop::default()), options);
            if let Some(speed) = speed {
                app.session_mut().set_speed(speed);
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("the window could not open: {e}"))
}

#[cfg(not(feature = "app"))]
fn open_window(_args: WindowArgs) -> Result<()> {
    anyhow::bail!(
        "this build has no window (built without the `app` feature); see `sphere-lab --help`"
    )
}

fn load_scenario(args: &RunArgs) -> Result<Scenario> {
    let mut scenario = read_scenario(args.preset.as_deref(), args.config.as_deref())?;
    if let Some(duration) = args.duration {
        scenario.set_duration(duration);
    }
    scenario.validate().context("--duration")?;
    Ok(scenario)
}

/// The preset `name` or the scenario in the file `config` (`-`: standard input).
fn read_scenario(name: Option<&str>, config: Option<&Path>) -> Result<Scenario> {
    Ok(match (name, config) {
        (Some(name), _) => preset(name)?,
        (None, Some(path)) => {
            let text = read_bounded(path, MAX_SCENARIO_BYTES, "scenario")?;
            Scenario::from_json(&text).with_context(|| format!("in {}", path.display()))?
        }
        (None, None) => usage!("give --preset NAME or --config FILE"),
    })
}

fn check(args: &CheckArgs, out: &mut impl Write) -> Result<Outcome> {
    let challenge = match challenge::shipped(&args.challenge) {
        Ok(shipped) => shipped,
        Err(not_shipped) => {
            let path = Path::new(&args.challenge);
            if !path.exists() {
                return Err(not_shipped)
                    .context("--challenge: neither a shipped challenge nor a file");
            }
            let text = read_bounded(path, MAX_CHALLENGE_BYTES, "challenge")?;
            Challenge::from_json(&text).with_context(|| format!("in {}", path.display()))?
        }
    };
    let answer = match &args.config {
        Some(path) => {
            let text = read_bounded(path, MAX_SCENARIO_BYTES, "answer")?;
            let answer = challenge
                .answer_document(&text)
                .with_context(|| format!("in {}", path.display()))?;
            if !answer.ignored.is_empty() {
                note!(
                    "note: the challenge locks {}: the answer's values there are ignored",
                    answer.ignored.join(", ")
                );
            }
            answer.scenario
        }
        None => challenge.scenario.clone(),
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let verdict = challenge.check(&answer, threads)?;
    writeln!(
        out,
        "{}: {}",
        printable(&challenge.title),
        verdict.summary()
    )?;
    out.flush()?;
    Ok(if verdict.passed {
        Outcome::Completed
    } else {
        Outcome::NotPassed
    })
}

fn run_scenario(args: RunArgs, out: &mut impl Write) -> Result<Outcome> {
    let mut files = Outputs::plan(
        &given(&[("--csv", &args.csv), ("--metrics", &args.metrics)]),
        &given(&[("--config", &args.config)]),
    )?;
    let scenario = load_scenario(&args)?;
    let mut sim = Simulation::new(scenario)?;
    for l in sim.limitations() {
        note!(
            "warning: this scenario cannot work: {} ({})",
            l.reason,
            l.field
        );
    }
    let start = Instant::now();
    let outcome = sim.run_to_end();
    let wall_secs = start.elapsed().as_secs_f64();
    let steps = sim.records().len().saturating_sub(1);
    let metrics = sim.metrics();
    let report = RunReport {
        scenario: &sim.scenario().name,
        metrics,
        feasibility: sim.feasibility(),
        limitations: sim.limitations(),
        error: outcome.as_ref().err().map(ToString::to_string),
        events: sim
            .monitor()
            .events
            .iter()
            .map(|event| EventReport {
                event,
                message: event.message(),
            })
            .collect(),
        events_dropped: sim.monitor().dropped,
        wall_secs,
        steps_per_sec: steps as f64 / wall_secs.max(1e-9),
    };
    if let Some(path) = &args.csv {
        files.write(path, |w| Ok(write_csv(sim.records(), w)?))?;
    }
    if let Some(path) = &args.metrics {
        files.write(path, |w| Ok(serde_json::to_writer_pretty(w, &report)?))?;
    }
    // The summary first: one that cannot be written (a full disk) replaces no file; a reader
    // that went away (`| head`) does not keep the files from being written.
    match print_summary(&report, out).and_then(|()| out.flush()) {
        Ok(()) => files.commit()?,
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
            files.commit()?;
            return Err(e.into());
        }
        Err(e) => {
            return Err(anyhow::Error::from(e)
                .context("cannot write the summary to standard output: no file was replaced"));
        }
    }
    Ok(match outcome {
        Ok(()) => Outcome::Completed,
        Err(err) => {
            note!("warning: {err} (exit code 3)");
            Outcome::Diverged
        }
    })
}

/// The files that were given, with their options, for [`Outputs::plan`].
fn given<'a>(files: &[(&'a str, &'a Option<PathBuf>)]) -> Vec<(&'a str, &'a Path)> {
    files
        .iter()
        .filter_map(|&(option, path)| path.as_deref().map(|p| (option, p)))
        .collect()
}

/// `--metric`'s help: every metric of [`Metric::ALL`] by name.
fn metric_help() -> String {
    let names = Metric::ALL.map(Metric::name).join(", ");
    format!(
        "The metric per cell ({names}); all lower is better but progress_share. `cost` is \
         tune's, which counts progress, so that a governed run cannot score well by slowing \
         down. Default rms_error"
    )
}

fn print_summary(report: &RunReport<'_>, out: &mut impl Write) -> io::Result<()> {
    let m = &report.metrics;
    writeln!(out, "scenario            {}", printable(report.scenario))?;
    let ended = match (m.completed, &report.error) {
        (true, _) => "completed",
        // The divergence is found in the step after the last state kept.
        (false, Some(_)) => "stopped: the next step diverged",
        (false, None) => "stopped",
    };
    writeln!(
        out,
        "simulated           {:.3} s ({ended})",
        m.simulated_secs
    )?;
    if m.window_secs[0] > m.window_secs[1] {
        writeln!(
            out,
            "window              from {:.1} s, after the run's end: no figure below covers it",
            m.window_secs[0]
        )?;
    } else {
        writeln!(
            out,
            "window              {:.1}–{:.1} s",
            m.window_secs[0], m.window_secs[1]
        )?;
    }
    for metric in Metric::ALL {
        let title = metric.facts().title;
        writeln!(out, "{title:<20}{}", metric.show(m, Digits::Full))?;
    }
    if m.progress_lag_secs != 0.0 {
        writeln!(
            out,
            "behind the clock    {:.3} s (governed)",
            m.progress_lag_secs
        )?;
    }
    writeln!(out, "feasibility         {}", report.feasibility.summary())?;
    writeln!(
        out,
        "plant spread        {}",
        report.feasibility.spread_summary()
    )?;
    for l in report.limitations {
        writeln!(out, "cannot work         {} ({})", l.reason, l.field)?;
    }
    writeln!(
        out,
        "events              {}",
        report.events.len() + report.events_dropped
    )?;
    for e in report.events.iter().take(5) {
        writeln!(out, "  {}", e.message)?;
    }
    writeln!(
        out,
        "wall time           {:.4} s ({:.3e} steps/s)",
        report.wall_secs, report.steps_per_sec
    )?;
    Ok(())
}

/// The base scenario and duration of a batch job given by options.
fn batch_base(args: &BaseArgs) -> Result<(Scenario, f64)> {
    if args.preset.is_none() && args.config.is_none() {
        usage!("give --spec FILE, or --preset NAME or --config FILE");
    }
    let base = read_scenario(args.preset.as_deref(), args.config.as_deref())?;
    let duration = args.duration.unwrap_or(base.duration_secs);
    Ok((base, duration))
}

fn parse_metric(name: Option<&str>) -> Result<Metric> {
    name.map_or(Ok(Metric::RmsError), |n| {
        Metric::from_name(n).context("--metric")
    })
}

fn parse_number<T: std::str::FromStr>(text: &str, what: &str, option: &str) -> Result<T> {
    match text.trim().parse() {
        Ok(n) => Ok(n),
        Err(_) => usage!("{option}: {what} `{text}` is not a valid number"),
    }
}

/// `PARAM:MIN:MAX:STEPS`.
fn parse_axis(text: &str, option: &str) -> Result<Axis> {
    let parts: Vec<&str> = text.rsplitn(4, ':').collect();
    let [steps, max, min, param] = parts[..] else {
        usage!(
            "{option} `{text}`: expected PARAM:MIN:MAX:STEPS, e.g. controller.smc.lambda:10:90:20"
        );
    };
    Ok(Axis {
        param: param.to_string(),
        min: parse_number(min, "MIN", option)?,
        max: parse_number(max, "MAX", option)?,
        steps: parse_number::<usize>(steps, "STEPS (an integer in [2, 40])", option)?,
    })
}

/// `PARAM:MIN:MAX`.
fn parse_bound(text: &str) -> Result<Bound> {
    let parts: Vec<&str> = text.rsplitn(3, ':').collect();
    let [max, min, param] = parts[..] else {
        usage!("--param `{text}`: expected PARAM:MIN:MAX, e.g. controller.smc.lambda:5:100");
    };
    Ok(Bound {
        param: param.to_string(),
        min: parse_number(min, "MIN", "--param")?,
        max: parse_number(max, "MAX", "--param")?,
    })
}

/// The worker threads for `jobs` runs of `steps_per_run` steps: as asked (or the machine's
/// cores), but no more than their histories fit in memory — said when it caps.
fn thread_count(threads: Option<i64>, steps_per_run: f64) -> Result<usize> {
    let wanted = match threads {
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        Some(n @ 1..=256) => n as usize,
        Some(n) => usage!("--threads = {n} is not allowed: an integer in [1, 256]"),
    };
    let fit = threads_for_memory(steps_per_run, wanted);
    if fit < wanted {
        note!(
            "note: {fit} threads instead of {wanted}: each run keeps {:.0} MB of history",
            steps_per_run * std::mem::size_of::<sphere_lab::sim::record::StepRecord>() as f64 / 1e6
        );
    }
    Ok(fit)
}

/// Runs `jobs` on `threads` threads, showing progress on a terminal's stderr.
fn run_jobs(
    label: &str,
    jobs: &[Scenario],
    threads: usize,
    total_steps: u64,
) -> Vec<Option<RunOutcome>> {
    let cancel = AtomicBool::new(false);
    let progress = AtomicUsize::new(0);
    let show = std::io::stderr().is_terminal();
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| run_all(jobs, threads, &cancel, &progress));
        while !worker.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(200));
            if show {
                let done = progress.load(Ordering::Relaxed) as f64;
                say(format_args!(
                    "\r{label}: {:.0} % of {:.3e} steps",
                    100.0 * done / (total_steps.max(1) as f64),
                    total_steps as f64
                ));
            }
        }
        if show {
            say(format_args!("\r"));
        }
        match worker.join() {
            Ok(results) => results,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}

fn sweep(args: SweepArgs, out: &mut impl Write) -> Result<()> {
    let csv = Some(args.csv.clone());
    let mut files = Outputs::plan(
        &given(&[("--csv", &csv), ("--json", &args.json)]),
        &given(&[("--spec", &args.spec), ("--config", &args.base.config)]),
    )?;
    let spec = match &args.spec {
        Some(path) => {
            SweepSpec::from_json(&read_bounded(path, MAX_SPEC_BYTES, SweepSpec::DOCUMENT)?)
                .with_context(|| format!("in {}", path.display()))?
        }
        None => {
            let (base, duration_secs) = batch_base(&args.base)?;
            let (Some(x), Some(y)) = (&args.x, &args.y) else {
                usage!("give --x PARAM:MIN:MAX:STEPS and --y PARAM:MIN:MAX:STEPS (or --spec FILE)");
            };
            let spec = SweepSpec {
                version: SPEC_VERSION,
                base,
                x: parse_axis(x, "--x")?,
                y: parse_axis(y, "--y")?,
                metric: parse_metric(args.metric.as_deref())?,
                duration_secs,
            };
            spec.check()?;
            spec
        }
    };
    let jobs = spec.jobs()?;
    let total = spec.total_steps();
    let threads = thread_count(args.threads, total as f64 / jobs.len().max(1) as f64)?;
    let start = Instant::now();
    let result = SweepResult::new(spec.clone(), run_jobs("sweep", &jobs, threads, total));
    let wall_secs = start.elapsed().as_secs_f64();
    files.write(&args.csv, |w| Ok(w.write_all(result.to_csv().as_bytes())?))?;
    if let Some(path) = &args.json {
        files.write(path, |w| Ok(serde_json::to_writer_pretty(w, &result)?))?;
    }
    files.commit()?;
    let done = result.completed.iter().filter(|&&c| c).count();
    let diverged = result
        .outcomes
        .iter()
        .flatten()
        .filter(|o| !o.metrics.completed)
        .count();
    let best = result
        .best()
        .map_or("no finite value".into(), |(ix, iy, v)| {
            format!(
                "best {} = {v:.6e} at {} = {}, {} = {}",
                spec.metric.name(),
                spec.x.param,
                result.x_values[ix],
                spec.y.param,
                result.y_values[iy]
            )
        });
    writeln!(
        out,
        "sweep: {} cells ({done} completed, {diverged} diverged) in {wall_secs:.2} s on {threads} threads ({:.3e} steps/s); {best}",
        jobs.len(),
        total as f64 / wall_secs.max(1e-9)
    )?;
    Ok(())
}

fn tune(args: TuneArgs, out: &mut impl Write) -> Result<()> {
    let mut files = Outputs::plan(
        &[("--json", args.json.as_path())],
        &given(&[("--spec", &args.spec), ("--config", &args.base.config)]),
    )?;
    let spec = match &args.spec {
        Some(path) => TuneSpec::from_json(&read_bounded(path, MAX_SPEC_BYTES, TuneSpec::DOCUMENT)?)
            .with_context(|| format!("in {}", path.display()))?,
        None => {
            let (base, duration_secs) = batch_base(&args.base)?;
            if args.param.is_empty() {
                usage!("give at least one --param PATH:MIN:MAX (or --spec FILE)");
            }
            let defaults = CostWeights::default();
            let spec = TuneSpec {
                version: SPEC_VERSION,
                base,
                params: args
                    .param
                    .iter()
                    .map(|p| parse_bound(p))
                    .collect::<Result<_>>()?,
                cost: CostWeights {
                    error_weight: args.error_weight.unwrap_or(defaults.error_weight),
                    torque_weight: args.torque_weight.unwrap_or(defaults.torque_weight),
                    lag_weight: args.lag_weight.unwrap_or(defaults.lag_weight),
                    over_top_penalty: args.over_top_penalty.unwrap_or(defaults.over_top_penalty),
                    divergence_penalty: args
                        .divergence_penalty
                        .unwrap_or(defaults.divergence_penalty),
                },
                max_iterations: args.iterations,
                duration_secs,
            };
            spec.check()?;
            spec
        }
    };
    let show = std::io::stderr().is_terminal();
    let start = Instant::now();
    let mut tuner = Tuner::new(spec)?;
    while tuner.step() {
        if show && let Some(&(iteration, cost)) = tuner.history().last() {
            say(format_args!(
                "\rtune: iteration {iteration}, best cost {cost:.6e}   "
            ));
        }
    }
    if show {
        say(format_args!("\r"));
    }
    let result = tuner.result();
    files.write(&args.json, |w| {
        Ok(serde_json::to_writer_pretty(w, &result)?)
    })?;
    files.commit()?;
    let best: Vec<String> = result
        .params
        .iter()
        .zip(&result.best_params)
        .map(|(p, v)| format!("{p} = {v:.6}"))
        .collect();
    writeln!(
        out,
        "tune: {} evaluations, {} iterations in {:.2} s; cost {:.6e} → {:.6e} at {}",
        result.evaluations,
        result.iterations,
        start.elapsed().as_secs_f64(),
        result.start_cost,
        result.best_cost,
        best.join(", ")
    )?;
    Ok(())
}

fn montecarlo(args: MonteCarloArgs, out: &mut impl Write) -> Result<()> {
    let csv = Some(args.csv.clone());
    let mut files = Outputs::plan(
        &given(&[("--csv", &csv), ("--json", &args.json)]),
        &given(&[("--spec", &args.spec), ("--config", &args.base.config)]),
    )?;
    if !(1..=MAX_BINS).contains(&args.bins) {
        usage!(
            "--bins = {} is not allowed: an integer in [1, {MAX_BINS}]",
            args.bins
        );
    }
    let spec = match &args.spec {
        Some(path) => MonteCarloSpec::from_json(&read_bounded(
            path,
            MAX_SPEC_BYTES,
            MonteCarloSpec::DOCUMENT,
        )?)
        .with_context(|| format!("in {}", path.display()))?,
        None => {
            let (base, duration_secs) = batch_base(&args.base)?;
            let (Some(runs), Some(spread_percent)) = (args.runs, args.spread) else {
                usage!("give --runs N and --spread PCT (or --spec FILE)");
            };
            let spec = MonteCarloSpec {
                version: SPEC_VERSION,
                base,
                runs,
                spread_percent,
                random_noise_seeds: args.random_noise_seeds,
                seed: args.seed,
                metric: parse_metric(args.metric.as_deref())?,
                duration_secs,
            };
            spec.check()?;
            spec
        }
    };
    let jobs = spec.jobs()?;
    let total = spec.total_steps();
    let threads = thread_count(args.threads, total as f64 / jobs.len().max(1) as f64)?;
    let start = Instant::now();
    let outcomes = run_jobs("montecarlo", &jobs, threads, total);
    let result = MonteCarloResult::new(spec.clone(), &jobs, outcomes);
    let wall_secs = start.elapsed().as_secs_f64();
    files.write(&args.csv, |w| Ok(w.write_all(result.to_csv().as_bytes())?))?;
    if let Some(path) = &args.json {
        #[derive(Serialize)]
        struct Report<'a> {
            // Its spec at the top, as a sweep's and a tune's are.
            #[serde(flatten)]
            result: &'a MonteCarloResult,
            histogram: Vec<Bin>,
            share_over_top: f64,
            share_diverged: f64,
        }
        let report = Report {
            result: &result,
            histogram: result.histogram(args.bins as usize),
            share_over_top: result.share_over_top(),
            share_diverged: result.share_diverged(),
        };
        files.write(path, |w| Ok(serde_json::to_writer_pretty(w, &report)?))?;
    }
    files.commit()?;
    let finite: Vec<f64> = result
        .runs
        .iter()
        .map(|r| r.value)
        .filter(|v| v.is_finite())
        .collect();
    let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
    writeln!(
        out,
        "montecarlo: {} runs in {wall_secs:.2} s on {threads} threads; {} mean {mean:.6e} over \
         {} finite values; over the top {:.1} %, diverged {:.1} %",
        result.runs.len(),
        spec.metric.name(),
        finite.len(),
        100.0 * result.share_over_top(),
        100.0 * result.share_diverged()
    )?;
    Ok(())
}
