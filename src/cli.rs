//! The native command line: the window (default), presets and headless runs.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use serde::Serialize;
use web_time::Instant;

use sphere_lab::sim::export::write_csv;
use sphere_lab::sim::presets::{PRESETS, preset};
use sphere_lab::sim::record::Event;
use sphere_lab::sim::{Metrics, Scenario, Simulation};

#[derive(Parser)]
#[command(
    name = "sphere-lab",
    version,
    about = "Observer-based sliding mode control of a pendulum-driven spherical robot"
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
}

#[derive(Subcommand)]
enum Command {
    /// List the presets.
    Presets,
    /// Print a preset's scenario as JSON.
    Preset { name: String },
    /// Run a scenario headless.
    Run(RunArgs),
}

#[derive(Args)]
struct RunArgs {
    /// A preset name (see `sphere-lab presets`).
    #[arg(long, conflicts_with = "config", required_unless_present = "config")]
    preset: Option<String>,
    /// A scenario JSON file.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override the scenario's duration, s.
    #[arg(long)]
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
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let Some(command) = cli.command else {
        return open_window(cli.window);
    };
    match command {
        Command::Presets => {
            for p in PRESETS {
                println!("{:<28} {}", p.name, p.title);
            }
            Ok(())
        }
        Command::Preset { name } => {
            println!("{}", preset(&name)?.to_json());
            Ok(())
        }
        Command::Run(args) => run_scenario(args),
    }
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
        fresh: args.fresh,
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
            let mut app = SphereLabApp::new(cc, Box::new(Desktop), options);
            if let Some(speed) = speed {
                app.set_speed(speed);
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("the window could not open: {e}"))
}

#[cfg(not(feature = "app"))]
fn open_window(_args: WindowArgs) -> Result<()> {
    bail!("this build has no window (built without the `app` feature); see `sphere-lab --help`")
}

fn load_scenario(args: &RunArgs) -> Result<Scenario> {
    let mut scenario = match (&args.preset, &args.config) {
        (Some(name), _) => preset(name)?,
        (None, Some(path)) => {
            let meta =
                fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
            if meta.len() > sphere_lab::sim::scenario::MAX_SCENARIO_BYTES as u64 {
                bail!(
                    "{} is {} bytes, more than a scenario may be",
                    path.display(),
                    meta.len()
                );
            }
            let text = fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Scenario::from_json(&text).with_context(|| format!("in {}", path.display()))?
        }
        (None, None) => bail!("give --preset NAME or --config FILE"),
    };
    if let Some(duration) = args.duration {
        scenario.set_duration(duration);
    }
    scenario.validate().context("--duration")?;
    Ok(scenario)
}

fn run_scenario(args: RunArgs) -> Result<()> {
    let scenario = load_scenario(&args)?;
    let mut sim = Simulation::new(scenario)?;
    let start = Instant::now();
    let outcome = sim.run_to_end();
    let wall_secs = start.elapsed().as_secs_f64();
    let steps = sim.records().len().saturating_sub(1);
    let metrics = sim.metrics();
    let report = RunReport {
        scenario: &sim.scenario().name,
        metrics,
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
        write_atomically(path, |w| Ok(write_csv(sim.records(), w)?))?;
    }
    if let Some(path) = &args.metrics {
        write_atomically(path, |w| Ok(serde_json::to_writer_pretty(w, &report)?))?;
    }
    print_summary(&report);
    if let Err(err) = outcome {
        eprintln!("warning: {err}");
    }
    Ok(())
}

fn print_summary(report: &RunReport<'_>) {
    let m = &report.metrics;
    println!("scenario            {}", report.scenario);
    println!(
        "simulated           {:.3} s ({})",
        m.simulated_secs,
        if m.completed { "completed" } else { "stopped" }
    );
    println!(
        "window              {:.1}–{:.1} s",
        m.window_secs[0], m.window_secs[1]
    );
    let windowed = |v: f64| {
        if v.is_finite() {
            format!("{v:.6e}")
        } else {
            "— (run ends before the window)".into()
        }
    };
    println!("RMS error           {} m", windowed(m.rms_error_m));
    println!("max error           {} m", windowed(m.max_error_m));
    match m.settling_time_secs {
        Some(t) => println!("settling time       {t:.3} s"),
        None => println!("settling time       not settled"),
    }
    println!("peak torque         {:.4} N·m", m.peak_torque_nm);
    println!("saturation          {:.2} %", 100.0 * m.saturation_share);
    println!("∫τ² dt              {:.4} N²m²s", m.torque_energy);
    println!(
        "tilt estimate RMS   {} rad",
        windowed(m.tilt_estimate_rms_rad)
    );
    println!("max |tilt|          {:.4} rad", m.max_tilt_rad);
    println!("over the top        {}", m.over_top_count);
    println!(
        "events              {}",
        report.events.len() + report.events_dropped
    );
    for e in report.events.iter().take(5) {
        println!("  {}", e.message);
    }
    println!(
        "wall time           {:.4} s ({:.3e} steps/s)",
        report.wall_secs, report.steps_per_sec
    );
}

/// Writes through a temporary file beside `path` and renames it, so a failure never leaves a
/// partial file under the final name.
fn write_atomically(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let file_name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?;
    let tmp = dir.join(format!(".{}.partial", file_name.to_string_lossy()));
    let result = (|| {
        let file =
            fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        w.flush()?;
        drop(w);
        fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}
