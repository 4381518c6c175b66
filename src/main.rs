//! The `bubbly` command line: a thin layer over the library.

use anyhow::{Context, Result, bail};
use bubbly::cases::{self, CaseOptions};
use bubbly::output::{DiagnosticsCsv, FrameWriter};
use bubbly::{Scene, Simulation, bench};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "bubbly",
    version,
    about = "Multiphase oil–water–gas SPH solver and co-simulation component"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: diagnostics CSV and particle frames every output interval.
    Run {
        /// Scene file (TOML), e.g. config/scenes/square_droplet.toml.
        scene: PathBuf,
        /// Output folder (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scene value, e.g. --set numerics.dx=0.01 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Skip particle frames (diagnostics only).
        #[arg(long)]
        no_frames: bool,
    },
    /// Run a reference case and compare with its reference values.
    Validate {
        /// Case: laplace, hysing1 or pysph_square.
        case: String,
        /// Resolution R/Δx (bubble radius over particle spacing).
        #[arg(long)]
        resolution: Option<f64>,
        /// Print one JSON object (or an array for several metrics).
        #[arg(long)]
        json: bool,
        /// Override a scene value of the case (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Write the sampled time series to this CSV file (hysing1).
        #[arg(long)]
        series: Option<PathBuf>,
    },
    /// Measure throughput and memory per particle.
    Bench {
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Only 10^4 and 10^5 particles, no PySPH side-by-side.
        #[arg(long)]
        quick: bool,
    },
}

fn main() -> std::process::ExitCode {
    // Errors are for users: the message chain, never a backtrace.
    match dispatch(Cli::parse().command) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn dispatch(command: Command) -> Result<()> {
    match command {
        Command::Run {
            scene,
            out,
            overrides,
            no_frames,
        } => run(scene, out, overrides, no_frames),
        Command::Validate {
            case,
            resolution,
            json,
            overrides,
            series,
        } => validate(&case, resolution, json, overrides, series),
        Command::Bench { json, quick } => run_bench(json, quick),
    }
}

fn progress_bar(end: f64) -> ProgressBar {
    let bar = ProgressBar::new((end * 1e6).round() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} ETA {eta} {msg}")
            .expect("valid template"),
    );
    bar
}

fn update_bar(bar: &ProgressBar, t: f64, end: f64, started: Instant) {
    bar.set_position((t * 1e6).round() as u64);
    let rtf = t / started.elapsed().as_secs_f64().max(1e-9);
    bar.set_message(format!("t = {t:.4}/{end} s, real-time factor {rtf:.3}"));
}

fn run(
    scene_path: PathBuf,
    out: Option<PathBuf>,
    overrides: Vec<String>,
    no_frames: bool,
) -> Result<()> {
    let scene = Scene::load(&scene_path, &overrides)?;
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let (end, interval) = (scene.numerics.end_time, scene.numerics.output_interval);
    let name = scene.name.clone();
    let mut sim = Simulation::new(scene)?;
    eprintln!(
        "{name}: {} particles, phases {:?}, Δx = {:.6}, h = {:.6}, first dt = {:.3e}",
        sim.particle_count(),
        sim.phase_names(),
        sim.solver().config().dx,
        sim.solver().config().kernel.h(),
        sim.solver().stable_time_step()
    );
    let mut diagnostics = DiagnosticsCsv::create(&out.join("diagnostics.csv"))?;
    let frames = (!no_frames)
        .then(|| FrameWriter::create(&out.join("frames")))
        .transpose()?;
    diagnostics.write(&sim.diagnostics())?;
    if let Some(f) = &frames {
        f.write(0, &sim)?;
    }
    let bar = progress_bar(end);
    let started = Instant::now();
    for (k, t) in Simulation::output_times(end, interval).enumerate() {
        if let Err(e) = sim.advance_to(t) {
            bar.abandon();
            bail!("{name}: run stopped: {e}");
        }
        diagnostics.write(&sim.diagnostics())?;
        if let Some(f) = &frames {
            f.write(k + 1, &sim)?;
        }
        update_bar(&bar, t, end, started);
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let d = sim.diagnostics();
    let steps = sim.solver().step_count();
    println!(
        "{name}: done, t = {} in {steps} steps, {wall:.1} s wall",
        d.time
    );
    println!(
        "  {:.3e} particle-steps/s, real-time factor {:.4}, kinetic energy {:.4e}, max |v| {:.4e}, max density error {:.3e}",
        sim.particle_count() as f64 * steps as f64 / wall,
        d.time / wall,
        d.kinetic_energy,
        d.max_speed,
        d.max_density_error
    );
    println!("  outputs in {}", out.display());
    Ok(())
}

fn validate(
    case: &str,
    resolution: Option<f64>,
    json: bool,
    overrides: Vec<String>,
    series: Option<PathBuf>,
) -> Result<()> {
    let opts = CaseOptions {
        resolution,
        overrides,
        series,
        ..Default::default()
    };
    let started = Instant::now();
    let bar = progress_bar(1.0);
    let results = cases::run(case, &opts, &mut |t, end| {
        bar.set_length((end * 1e6).round() as u64);
        update_bar(&bar, t, end, started);
    });
    bar.finish_and_clear();
    let results = results?;
    if json {
        let text = if results.len() == 1 {
            serde_json::to_string_pretty(&results[0])?
        } else {
            serde_json::to_string_pretty(&results)?
        };
        println!("{text}");
    } else {
        for r in &results {
            println!(
                "{} {:<24} {:>10.5} (reference {:>8.4}): error {:>6.2} % (tolerance {:.1} %) {}",
                r.case,
                r.metric,
                r.value,
                r.reference,
                100.0 * r.rel_error,
                100.0 * r.tolerance,
                if r.pass { "PASS" } else { "FAIL" }
            );
        }
        if let Some(r) = results.first() {
            println!(
                "{} particles, {} steps, {:.1} s wall",
                r.particles, r.steps, r.wall_s
            );
        }
    }
    Ok(())
}

fn run_bench(json: bool, quick: bool) -> Result<()> {
    let mut opts = bench::BenchOptions::default();
    if quick {
        opts.sizes = vec![10_000, 100_000];
        opts.peer = false;
    }
    let report = bench::run(&opts, &mut |line| eprintln!("{line}"))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    }
    Ok(())
}
