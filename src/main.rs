//! The `bubbly` command line: a thin layer over the library.

use anyhow::{Context, Result};
use bubbly::cases::{self, CaseOptions, Pictures};
use bubbly::cosim::runtime::Runtime;
use bubbly::cosim::{CoSim, NodeConfig};
use bubbly::output::DiagnosticsCsv;
use bubbly::render::RenderOptions;
use bubbly::scene::preset;
use bubbly::{Scene, Simulation, bench};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod cli;
use cli::{BenchArgs, Cli, Command, RunArgs};

/// Logs of the library (and of the middleware crates) to stderr: warnings and bubbly's own
/// notes by default.
fn init_logging(verbose: u8) {
    // RustDDS logs its discovery chatter at warn level (a line per sample on a loopback-only
    // domain) and its own teardown at error level ("Cannot remove Writer GUID"): noise to a
    // user, shown from -v (errors) and -vv (all) on.
    let level = match verbose {
        0 => "warn,bubbly=info,rustdds=off,ros2_client=error",
        1 => "info,bubbly=debug,rustdds=error",
        _ => "debug,bubbly=trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .without_time()
        .init();
}

/// What `bubbly` exits with (README, "Exit codes"), so that a script tells a missed target
/// from bad input from a run that stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Exit {
    /// Done, every validation target met.
    Done = 0,
    /// Ran to its end, but a validation case missed its target (or `bench --hash-steps`
    /// found the state depending on the thread count).
    Missed = 1,
    /// Could not start: the command line (clap exits with 2 as well), the scene, a `--set`,
    /// the node configuration, a checkpoint of another scene.
    BadInput = 2,
    /// The solver stopped on a bad state: non-finite, a particle out of the domain, the
    /// density bound.
    Stopped = 3,
    /// Anything else: a file that cannot be written, a transport that cannot open.
    Failed = 4,
}

/// An argument the command line accepts but the command cannot use.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct BadArgument(String);

/// Fails with a [`BadArgument`] unless `ok`.
fn require(ok: bool, message: impl FnOnce() -> String) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(BadArgument(message()).into())
    }
}

impl Exit {
    /// The exit status of an error: the first cause in its chain that says which it is.
    fn of(error: &anyhow::Error) -> Exit {
        use bubbly::cases::CaseError;
        use bubbly::checkpoint::CheckpointError;
        use bubbly::cosim::runtime::RuntimeError;
        use bubbly::study::StudyError;
        use bubbly::{SceneError, SimError, SimulationError};
        fn checkpoint(e: &CheckpointError) -> Exit {
            match e {
                CheckpointError::Io { .. } => Exit::Failed,
                CheckpointError::Invalid { .. } | CheckpointError::SceneMismatch { .. } => {
                    Exit::BadInput
                }
            }
        }
        fn simulation(e: &SimulationError) -> Exit {
            match e {
                SimulationError::Scene(_) => Exit::BadInput,
                SimulationError::Sim(_) => Exit::Stopped,
                SimulationError::Checkpoint(c) => checkpoint(c),
            }
        }
        fn case(e: &CaseError) -> Exit {
            match e {
                CaseError::Unknown(_) => Exit::BadInput,
                CaseError::Simulation(s) => simulation(s),
                CaseError::Io(_) | CaseError::Measurement(_) => Exit::Failed,
            }
        }
        for cause in error.chain() {
            // The wrappers are `#[error(transparent)]`, so their inner errors are not links of
            // the chain of their own: each wrapper is asked.
            if cause.is::<BadArgument>()
                || cause.is::<SceneError>()
                || cause.is::<bubbly::contract::NodeConfigError>()
                || cause.is::<bubbly::cosim::replay::ReplayError>()
            {
                return Exit::BadInput;
            }
            if cause.is::<SimError>() {
                return Exit::Stopped;
            }
            if let Some(e) = cause.downcast_ref::<CheckpointError>() {
                return checkpoint(e);
            }
            if let Some(e) = cause.downcast_ref::<SimulationError>() {
                return simulation(e);
            }
            if let Some(e) = cause.downcast_ref::<CaseError>() {
                return case(e);
            }
            if let Some(e) = cause.downcast_ref::<StudyError>() {
                return match e {
                    StudyError::Grid { .. } | StudyError::Choice { .. } | StudyError::Other(_) => {
                        Exit::BadInput
                    }
                    StudyError::Run { cause, .. } => case(cause),
                    StudyError::Io { .. } => Exit::Failed,
                };
            }
            if let Some(e) = cause.downcast_ref::<RuntimeError>() {
                return match e {
                    RuntimeError::Sim(_) => Exit::Stopped,
                    RuntimeError::Checkpoint(c) => checkpoint(c),
                    RuntimeError::Record(_) | RuntimeError::Transport(_) => Exit::Failed,
                };
            }
        }
        Exit::Failed
    }
}

fn main() -> std::process::ExitCode {
    // Errors are for users: the message chain, never a backtrace.
    let cli = Cli::parse();
    init_logging(cli.verbose);
    let exit = match dispatch(cli.command) {
        Ok(exit) => exit,
        Err(e) => {
            eprintln!("error: {e:#}");
            Exit::of(&e)
        }
    };
    std::process::ExitCode::from(exit as u8)
}

fn dispatch(command: Command) -> Result<Exit> {
    match command {
        Command::Run(args) => run(args).map(|()| Exit::Done),
        Command::Validate {
            case,
            resolution,
            json,
            overrides,
            preset,
            series,
            checkpoint,
            pictures,
            picture_interval,
        } => {
            let overrides = preset::with_overrides(preset.as_deref(), &overrides)?;
            require(
                picture_interval > 0.0 && picture_interval.is_finite(),
                || {
                    format!(
                        "--picture-interval must be a positive number of seconds, not {picture_interval}"
                    )
                },
            )?;
            let pictures = pictures.map(|dir| Pictures {
                dir,
                interval: picture_interval,
            });
            let opts = CaseOptions {
                resolution,
                overrides,
                series,
                checkpoint,
                pictures,
                ..Default::default()
            };
            validate(&case, &opts, json)
        }
        Command::Topics { node, json } => topics(node, json).map(|()| Exit::Done),
        Command::Replay {
            recording,
            rebless: true,
            ..
        } => rebless(&recording),
        Command::Replay {
            recording,
            compare,
            until,
            json,
            ..
        } => replay(&recording, compare, until, json),
        Command::Render {
            recording,
            time,
            out,
            color,
            width,
        } => render(&recording, time, &out, RenderOptions { color, width }).map(|()| Exit::Done),
        Command::Study {
            case,
            grid,
            out,
            resolution,
            quick,
        } => {
            if case == "extremes" {
                require(grid.is_none() && resolution.is_none(), || {
                    "the extremes matrix is fixed: it takes no --grid or --resolution".into()
                })?;
                extremes(out, quick)
            } else {
                require(!quick, || "--quick is for `study extremes` only".into())?;
                require(resolution.is_none_or(|r| r > 0.0 && r.is_finite()), || {
                    "--resolution must be a positive number".into()
                })?;
                study(&case, grid.as_deref(), resolution, out).map(|()| Exit::Done)
            }
        }
        Command::Plot {
            input, out, series, ..
        } => plot(&input, out.as_deref(), &series).map(|()| Exit::Done),
        Command::Export {
            recording,
            vtk,
            json,
        } => export_vtk(&recording, &vtk, json).map(|()| Exit::Done),
        Command::Bench(args) => run_bench(args),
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

/// `since`: a wall-clock instant and the sim time then, for the real-time factor.
fn update_bar(bar: &ProgressBar, t: f64, end: f64, since: (Instant, f64)) {
    let (started, t0) = since;
    bar.set_position((t * 1e6).round() as u64);
    let rtf = (t - t0) / started.elapsed().as_secs_f64().max(1e-9);
    bar.set_message(format!("t = {t:.4}/{end} s, real-time factor {rtf:.3}"));
}

/// `out`, unless it holds a recording of other settings (scene or node): then the first
/// free `<out>.N.mcap`, said on stderr. A recording of the same settings is a rerun and is
/// overwritten.
fn free_recording_name(out: PathBuf, scene_text: &str, config_text: &str) -> PathBuf {
    let same = |path: &Path| {
        let texts = bubbly::record::read::attachments_of(path, &["scene.toml", "node.toml"]);
        texts[0].as_deref() == Some(scene_text) && texts[1].as_deref() == Some(config_text)
    };
    if !out.exists() || same(&out) {
        return out;
    }
    let stem = out.with_extension("");
    let free = (1..)
        .map(|k| PathBuf::from(format!("{}.{k}.mcap", stem.display())))
        .find(|p| !p.exists())
        .expect("a free name");
    eprintln!(
        "note: {} holds a recording of other settings: recording to {} (--force overwrites)",
        out.display(),
        free.display()
    );
    free
}

fn run(args: RunArgs) -> Result<()> {
    let RunArgs {
        scene: scene_path,
        node,
        out,
        overrides,
        preset,
        offline,
        checkpoint,
        force,
        commands,
        remap,
    } = args;
    let overrides = preset::with_overrides(preset.as_deref(), &overrides)?;
    // The inputs of another recording to drive this run with, read before anything starts.
    let remap: Vec<(String, String)> = remap
        .iter()
        .map(|r| match r.split_once('=') {
            Some((from, to)) if !from.is_empty() && !to.is_empty() => {
                Ok((from.to_string(), to.to_string()))
            }
            _ => Err(BadArgument(format!("--remap {r}: expected FROM=TO"))),
        })
        .collect::<Result<_, _>>()?;
    let inputs = match &commands {
        Some(bag) => {
            let inputs = bubbly::cosim::replay::recorded_inputs(bag)?;
            let inputs: Vec<_> = inputs
                .into_iter()
                .map(|i| bubbly::cosim::replay::remap_input(i, &remap))
                .collect();
            eprintln!(
                "driven by {}: {} received messages, each at the time it came",
                bag.display(),
                inputs.len()
            );
            inputs
        }
        None => Vec::new(),
    };
    let scene = Scene::load(&scene_path, &overrides)?;
    let mut config = match &node {
        Some(path) => NodeConfig::load(path)?,
        None => NodeConfig::default(),
    };
    if offline {
        config.disable_transports();
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}.mcap", scene.name)));
    if out.extension().is_none_or(|e| e != "mcap") {
        return Err(BadArgument(format!(
            "--out {}: the recording must end in .mcap",
            out.display()
        ))
        .into());
    }
    let (end, interval) = (scene.numerics.end_time, scene.numerics.output_interval);
    let name = scene.name.clone();
    let scene_text = toml::to_string(&scene).context("scene as TOML")?;
    let config_text = toml::to_string(&config).context("node config as TOML")?;
    let resumed = match checkpoint.as_deref().filter(|p| p.exists()) {
        Some(path) => {
            let saved = bubbly::checkpoint::Checkpoint::read(path)?;
            let (cosim, follows) = CoSim::resume(scene.clone(), config.clone(), &saved, path)?;
            eprintln!(
                "resuming from {} at t = {} (step {})",
                path.display(),
                saved.time(),
                saved.step()
            );
            Some((cosim, follows))
        }
        None => None,
    };
    // A resumed run records into a new file beside the first: <stem>.partN.mcap.
    let out = match &resumed {
        Some(_) => {
            let stem = out.with_extension("");
            (2..)
                .map(|k| PathBuf::from(format!("{}.part{k}.mcap", stem.display())))
                .find(|p| !p.exists())
                .expect("a free name")
        }
        None if force => out,
        None => free_recording_name(out, &scene_text, &config_text),
    };
    let (cosim, follows) = match resumed {
        Some((cosim, follows)) => (cosim, Some(follows.unwrap_or_default())),
        None => (CoSim::new(Simulation::new(scene)?, config.clone()), None),
    };
    let sim = cosim.simulation();
    eprintln!(
        "{name}: {} particles, phases {:?}, Δx = {:.6}, h = {:.6}, first dt = {:.3e}, pacing {:?}",
        sim.particle_count(),
        sim.phase_names(),
        sim.solver().config().dx,
        sim.solver().config().kernel.h(),
        sim.solver().stable_time_step(),
        config.pacing.mode,
    );
    let transports: Vec<&str> = [
        (config.ros2.enabled, "ROS 2 (DDS)"),
        (config.zenoh.enabled, "Zenoh"),
        (config.shm.enabled, "iceoryx2"),
        (config.foxglove.enabled, "Foxglove WebSocket"),
    ]
    .iter()
    .filter(|(on, _)| *on)
    .map(|(_, n)| *n)
    .collect();
    eprintln!(
        "  transports: {}",
        if transports.is_empty() {
            "none".into()
        } else {
            transports.join(", ")
        }
    );
    let csv_path = out.with_extension("diagnostics.csv");
    if let Some(dir) = csv_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mut diagnostics = DiagnosticsCsv::create(&csv_path)
        .with_context(|| format!("cannot create {}", csv_path.display()))?;
    diagnostics.write(&sim.diagnostics())?;
    let source = std::fs::read_to_string(&scene_path).unwrap_or_default();
    let attachments = [
        ("scene.toml", scene_text.as_str()),
        ("scene_source.toml", source.as_str()),
        ("node.toml", config_text.as_str()),
    ];
    let mut metadata = std::collections::BTreeMap::new();
    if let Some(bag) = &commands {
        metadata.insert("commands_from".to_string(), bag.display().to_string());
    }
    let mut runtime = match &follows {
        Some(previous) => Runtime::continuing(cosim, Some(&out), &attachments, previous, metadata)?,
        None => Runtime::with_metadata(cosim, Some(&out), &attachments, metadata)?,
    };
    // A resumed run has received what came before its time already.
    let now = runtime.cosim().simulation().time();
    for (at, topic, cdr) in inputs {
        if at >= now {
            runtime.inject(at, topic, cdr);
        }
    }
    if let Some(path) = &checkpoint {
        runtime.save_checkpoints(path, bubbly::cases::CHECKPOINT_EVERY);
    }
    // Ctrl-C or SIGTERM ends the run cleanly, with a finished recording.
    let stop = runtime.stop_flag();
    ctrlc::set_handler(move || stop.store(true, std::sync::atomic::Ordering::Relaxed))
        .context("installing the signal handler")?;
    let bar = progress_bar(end);
    // A resumed run's rates count this run's steps and simulated time only.
    let (t_start, step_start) = {
        let sim = runtime.cosim().simulation();
        (sim.time(), sim.solver().step_count())
    };
    let started = Instant::now();
    let mut next_row = interval;
    let mut csv_error = None;
    let mut last: Option<(f64, u64, usize)> = None;
    let mut counters = None;
    let result = runtime.run(&mut |cosim| {
        let sim = cosim.simulation();
        let t = sim.time();
        if t >= next_row - 1e-12 {
            if let Err(e) = diagnostics.write(&sim.diagnostics()) {
                csv_error.get_or_insert(e);
            }
            next_row = (((t / interval) + 1e-9).floor() + 1.0) * interval;
        }
        last = Some((t, sim.solver().step_count(), sim.particle_count()));
        counters = Some(sim.solver().counters().clone());
        update_bar(&bar, t, end, (started, t_start));
    });
    bar.finish_and_clear();
    let summary =
        result.with_context(|| format!("{name}: run stopped ({} is finished)", out.display()))?;
    if let Some(e) = csv_error {
        eprintln!("warning: {}: {e}", csv_path.display());
    }
    let wall = started.elapsed().as_secs_f64();
    let (t, steps, particles) = last.unwrap_or((0.0, 0, 0));
    let how = if summary.stopped {
        "stopped by signal"
    } else {
        "done"
    };
    println!("{name}: {how}, t = {t} in {steps} steps, {wall:.1} s wall");
    let (run_steps, run_time) = (steps.saturating_sub(step_start), t - t_start);
    println!(
        "  {:.3e} particle-steps/s, real-time factor {:.4}; outputs, publishing and recording took {:.2} % of the step time",
        particles as f64 * run_steps as f64 / wall,
        run_time / wall,
        100.0 * (summary.output_s + summary.io_s) / summary.step_s.max(1e-9)
    );
    println!(
        "  {} messages published, {} received ({} rejected), {} iceoryx2 frames, {} transport errors",
        summary.published,
        summary.received,
        summary.rejected,
        summary.frames,
        summary.transport_errors
    );
    if let Some(c) = counters {
        println!("  step time by pass: {}", c.summary());
    }
    println!(
        "  recording {}, diagnostics {}",
        out.display(),
        csv_path.display()
    );
    Ok(())
}

fn validate(case: &str, opts: &CaseOptions, json: bool) -> Result<Exit> {
    let bar = progress_bar(1.0);
    // The real-time factor counts from the first sample: a resumed run starts late.
    let mut first_sample = None;
    let results = cases::run(case, opts, &mut |t, end| {
        bar.set_length((end * 1e6).round() as u64);
        let since = *first_sample.get_or_insert((Instant::now(), t));
        update_bar(&bar, t, end, since);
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
            let verdict = if r.pass { "PASS" } else { "FAIL" };
            if r.reference == 0.0 {
                // A quantity that must stay small (an error, a drift), or one only reported.
                let limit = if r.tolerance.is_finite() {
                    format!("must stay below {:.1e}", r.tolerance)
                } else {
                    "reported, no target".to_string()
                };
                println!(
                    "{} {:<24} {:>10.3e} ({limit}) {verdict}",
                    r.case, r.metric, r.value
                );
                continue;
            }
            println!(
                "{} {:<24} {:>10.5} (reference {:>8.4}): error {:>6.2} % (tolerance {:.1} %) {verdict}",
                r.case,
                r.metric,
                r.value,
                r.reference,
                100.0 * r.rel_error,
                100.0 * r.tolerance,
            );
        }
        if let Some(r) = results.first() {
            println!(
                "{} particles, {} steps, {:.1} s wall",
                r.particles, r.steps, r.wall_s
            );
        }
    }
    if !opts.overrides.is_empty() {
        eprintln!(
            "note: --set changed the case; its references and targets are for the case as shipped"
        );
    }
    let missed = results.iter().filter(|r| !r.pass).count();
    if missed > 0 {
        eprintln!("{missed} of {} metrics missed their targets", results.len());
        return Ok(Exit::Missed);
    }
    Ok(Exit::Done)
}

fn replay(path: &Path, compare: bool, until: Option<f64>, json: bool) -> Result<Exit> {
    use bubbly::cosim::replay::{Recording, replay};
    let recording = Recording::read(path)?;
    let (messages, received) = recording.counts();
    let parts = match recording.parts.len() {
        1 => String::new(),
        n => format!(" in {n} parts"),
    };
    eprintln!(
        "{}: {messages} messages{parts} to t = {} s, {received} received; scene {}",
        path.display(),
        recording.end(),
        recording.scene.name
    );
    let this = env!("BUBBLY_GIT_COMMIT");
    match recording.commit.as_deref() {
        Some(commit) if commit == this => {}
        Some(commit) => eprintln!(
            "note: recorded by the build of commit {commit}, replayed by {this}: a difference \
             may come from the build"
        ),
        None => eprintln!("note: the recording names no build; replayed by {this}"),
    }
    if recording.undecodable > 0 {
        eprintln!(
            "note: {} received inputs did not decode (kept as attachments) and are not replayed: \
             a comparison differs from the first of them on",
            recording.undecodable
        );
    }
    if recording.truncated {
        eprintln!("note: the recording breaks off (a killed run?): replayed up to the break");
    }
    let report = replay(&recording, compare, until);
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    }
    let reached = format!(
        "{} messages, {} received re-applied, t = {} s, {} steps",
        report.messages, report.commands, report.time, report.steps
    );
    let exit = match (&report.divergence, compare) {
        (Some(d), _) => {
            if !json {
                println!(
                    "diverged at t = {} s (step {}) on {}: {} recorded {}, replayed {}",
                    d.time, d.step, d.topic, d.field, d.recorded, d.replayed
                );
            }
            Exit::Missed
        }
        (None, true) => {
            if !json {
                println!("identical: {reached}");
            }
            Exit::Done
        }
        (None, false) => {
            if !json {
                println!("replayed: {reached}");
            }
            Exit::Done
        }
    };
    if let Some(failure) = &report.failed {
        eprintln!("the replay stopped on the solver's failure (as the recording does): {failure}");
    }
    Ok(exit)
}

/// Records `path` again with this build, from its own scene, node settings and inputs.
fn rebless(path: &Path) -> Result<Exit> {
    use bubbly::cosim::replay::{Recording, recorded_inputs};
    let recording = Recording::read(path)?;
    require(recording.parts.len() == 1, || {
        format!(
            "{} is one part of a resumed run: record it again in one piece to rebless it",
            path.display()
        )
    })?;
    let inputs = recorded_inputs(path)?;
    let scene_source = bubbly::record::read::attachments_of(path, &["scene_source.toml"])
        .pop()
        .flatten()
        .unwrap_or_default();
    let scene_text = toml::to_string(&recording.scene).context("scene as TOML")?;
    let config_text = toml::to_string(&recording.config).context("node config as TOML")?;
    // The run itself opens no transport; a lockstep run whose grants stop ends there.
    let mut config = recording.config.clone();
    config.disable_transports();
    if config.pacing.lockstep_timeout_s == 0.0 {
        config.pacing.lockstep_timeout_s = 1.0;
    }
    let cosim = CoSim::new(Simulation::new(recording.scene.clone())?, config);
    let fresh = path.with_extension("rebless.mcap");
    let attachments = [
        ("scene.toml", scene_text.as_str()),
        ("scene_source.toml", scene_source.as_str()),
        ("node.toml", config_text.as_str()),
    ];
    let metadata = [("reblessed".to_string(), "true".to_string())].into();
    let mut runtime = Runtime::with_metadata(cosim, Some(&fresh), &attachments, metadata)?;
    let count = inputs.len();
    for (at, topic, cdr) in inputs {
        runtime.inject(at, topic, cdr);
    }
    let summary = runtime.run(&mut |_| {})?;
    std::fs::rename(&fresh, path)
        .with_context(|| format!("cannot replace {} with {}", path.display(), fresh.display()))?;
    println!(
        "reblessed {}: {} messages published, {count} received re-applied, {:.1} s wall",
        path.display(),
        summary.published,
        summary.wall_s
    );
    Ok(Exit::Done)
}

fn topics(node: Option<PathBuf>, json: bool) -> Result<()> {
    let config = match &node {
        Some(path) => NodeConfig::load(path)?,
        None => NodeConfig::default(),
    };
    let topics = bubbly::cosim::Topics::new(&config);
    let rows: Vec<serde_json::Value> = topics
        .outputs()
        .chain(topics.inputs())
        .map(|t| {
            serde_json::json!({
                "name": t.name,
                "direction": if t.kind.is_input() { "in" } else { "out" },
                "type": t.type_name,
                "dds_topic": t.dds_topic(),
                "dds_type": t.dds_type,
                "type_hash": t.type_hash,
                "zenoh_key": t.zenoh_key(config.zenoh.domain_id),
            })
        })
        .collect();
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        for r in &rows {
            println!(
                "{:<4} {:<26} {}",
                r["direction"].as_str().unwrap_or(""),
                r["name"].as_str().unwrap_or(""),
                r["type"].as_str().unwrap_or("")
            );
            println!("     zenoh {}", r["zenoh_key"].as_str().unwrap_or(""));
        }
    }
    Ok(())
}

fn study(
    case: &str,
    grid: Option<&Path>,
    resolution: Option<f64>,
    out: Option<PathBuf>,
) -> Result<()> {
    use bubbly::study::{Grid, StudyEvent};
    let mut grid = match grid {
        Some(path) => Grid::read(path)?,
        None => Grid::default_grid(),
    };
    if let Some(r) = resolution {
        grid.resolution = vec![r];
    }
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("out/study_{case}")));
    let total = grid.choices().len() as u64;
    let grid_bar = ProgressBar::new(total);
    grid_bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] choice {pos}/{len} {wide_bar} {msg}",
        )
        .expect("valid template"),
    );
    let mut since = None;
    let report = bubbly::study::run(case, &grid, &dir, &mut |event| match event {
        StudyEvent::Start { index, label, .. } => {
            grid_bar.set_position(index as u64);
            grid_bar.set_message(label.to_string());
            since = None;
        }
        StudyEvent::Progress(t, end) => {
            let (started, t0) = *since.get_or_insert((Instant::now(), t));
            let rate = (t - t0) / started.elapsed().as_secs_f64().max(1e-9);
            let left = if rate > 0.0 {
                (end - t) / rate
            } else {
                f64::NAN
            };
            grid_bar.set_message(format!("t = {t:.3}/{end} s, {left:.0} s left in this run"));
        }
    });
    grid_bar.finish_and_clear();
    let report = report?;
    println!(
        "{case}: {} choices ({} run now, {} done before) in {}",
        report.choices,
        report.ran,
        report.skipped,
        report.csv.display()
    );
    for plot in &report.plots {
        println!("  {}", plot.display());
    }
    Ok(())
}

/// `study extremes`: every case of the matrix, its table on stdout and in DIR/extremes.md,
/// its rows in DIR/extremes.csv; exit 1 when a case gave a silent wrong answer.
fn extremes(out: Option<PathBuf>, quick: bool) -> Result<Exit> {
    use bubbly::extremes::{self, Outcome, Size};
    let size = if quick { Size::Ci } else { Size::Full };
    let dir = out.unwrap_or_else(|| PathBuf::from("out/study_extremes"));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let cases = extremes::matrix(size);
    let bar = ProgressBar::new(cases.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] case {pos}/{len} {wide_bar} {msg}",
        )
        .expect("valid template"),
    );
    let mut reports = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        bar.set_position(k as u64);
        let label = format!("{} {}", case.axis, case.value);
        bar.set_message(label.clone());
        let report = extremes::run(case, &mut |t, end| {
            bar.set_message(format!("{label}: t = {t:.3}/{end} s"));
        });
        let line = format!(
            "{label}: {} in {:.0} s {}",
            report.outcome.label(),
            report.wall_s,
            report.outcome.detail()
        );
        // A hidden bar (stderr not a terminal) prints nothing: the log gets the line.
        if bar.is_hidden() {
            eprintln!("{line}");
        } else {
            bar.println(line);
        }
        reports.push(report);
    }
    bar.finish_and_clear();
    let table = extremes::table(&reports);
    let md = dir.join("extremes.md");
    std::fs::write(&md, &table).with_context(|| format!("writing {}", md.display()))?;
    let csv = dir.join("extremes.csv");
    std::fs::write(&csv, extremes::csv(&reports))
        .with_context(|| format!("writing {}", csv.display()))?;
    println!("{table}");
    println!("{} and {}", md.display(), csv.display());
    let failed = reports
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Failed(_)))
        .count();
    if failed > 0 {
        eprintln!("{failed} case(s) ran on past a failed check: a silent wrong answer");
        return Ok(Exit::Missed);
    }
    Ok(Exit::Done)
}

fn plot(input: &Path, out: Option<&Path>, series: &[String]) -> Result<()> {
    use bubbly::plot::Table;
    let table = Table::read(input)?;
    // clap asks for --out unless --list, and takes no --out beside it.
    let Some(out) = out else {
        println!("{}: {} samples", table.source, table.time.len());
        for s in &table.series {
            let reference = if s.reference.is_some() {
                ", with a reference"
            } else {
                ""
            };
            let varies = if s.varies() { "" } else { " (constant)" };
            println!("  {}{varies}{reference}", s.name);
        }
        return Ok(());
    };
    let varying = table.series.iter().filter(|s| s.varies()).count();
    let table = table.select(series)?;
    bubbly::plot::draw(&table, out)?;
    if series.is_empty() && varying > table.series.len() {
        eprintln!(
            "note: drew the first {} of {varying} series that vary; `--list` names them, `--series` picks",
            table.series.len()
        );
    }
    println!(
        "{}: {} series over {} samples drawn to {}",
        table.source,
        table.series.len(),
        table.time.len(),
        out.display()
    );
    Ok(())
}

fn export_vtk(recording: &Path, dir: &Path, json: bool) -> Result<()> {
    let report = bubbly::paraview::export_vtk(recording, dir)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    let (first, last) = report.span;
    println!(
        "{}: {} clouds of {} ({first} to {last} s) and {} contour sets written to {}",
        recording.display(),
        report.clouds,
        report.topic,
        report.contours,
        dir.display()
    );
    println!("  point arrays: {}", report.fields.join(", "));
    println!(
        "  open {} in ParaView (and contours.pvd beside it)",
        dir.join("particles.pvd").display()
    );
    Ok(())
}

fn render(recording: &Path, time: f64, out: &Path, options: RenderOptions) -> Result<()> {
    require(
        out.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png")),
        || {
            format!(
                "--out {}: the picture is a PNG, its name must end in .png",
                out.display()
            )
        },
    )?;
    let snapshot = bubbly::record::read::snapshot_at(recording, time)?;
    let picture = bubbly::render::render(&snapshot, &options)
        .with_context(|| format!("{} at t = {} s", snapshot.topic, snapshot.time()))?;
    picture
        .write_png(out)
        .with_context(|| format!("cannot write {}", out.display()))?;
    let (first, last) = snapshot.span;
    let drawn = snapshot.time();
    if time < first || time > last {
        eprintln!(
            "note: t = {time} s is outside the recording ({} clouds from {first} to {last} s): drew the nearest",
            snapshot.clouds
        );
    }
    let contours = match &snapshot.contours {
        Some(c) => format!("{} contours", c.contours.len()),
        None => "no contours".into(),
    };
    println!(
        "{}: drew {} at t = {drawn} s ({} particles, {contours}, by {}) into {} ({}x{} px)",
        recording.display(),
        snapshot.topic,
        snapshot.cloud.point_count(),
        options.color,
        out.display(),
        picture.width(),
        picture.height()
    );
    Ok(())
}

fn run_bench(args: BenchArgs) -> Result<Exit> {
    let BenchArgs {
        json,
        quick,
        node: node_only,
        dispersed: dispersed_only,
        separator: separator_only,
        scene,
        overrides,
        preset,
        steps,
        threads,
        compare,
        pairs,
        hash_steps,
        hash_checkpoint,
        compare_args,
    } = args;
    let overrides = preset::with_overrides(preset.as_deref(), &overrides)?;
    if let Some(threads) = &threads {
        require(!threads.is_empty() && !threads.contains(&0), || {
            "--threads takes thread counts of at least 1".into()
        })?;
        require(compare.is_none(), || {
            "--threads with --compare: give it to both builds after `--`".into()
        })?;
    }
    if let Some(other) = compare {
        let args = if compare_args.is_empty() {
            vec!["--quick".to_string()]
        } else {
            compare_args
        };
        let this = std::env::current_exe().context("cannot find this binary")?;
        let report =
            bench::compare::compare(&this, &other, &args, pairs, &mut |line| eprintln!("{line}"))?;
        if json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", report.table());
        }
        return Ok(Exit::Done);
    }
    if !hash_checkpoint.is_empty() {
        for path in &hash_checkpoint {
            let saved = bubbly::checkpoint::Checkpoint::read(path)?;
            println!(
                "{}  {} (t = {} s, step {})",
                saved.state_hash(),
                path.display(),
                saved.time(),
                saved.step()
            );
        }
        return Ok(Exit::Done);
    }
    if let Some(n) = hash_steps {
        let scene = match &scene {
            Some(path) => Scene::load(path, &overrides)?,
            None => bench::hash_scene(),
        };
        let threads = threads.unwrap_or_else(|| vec![1, 2]);
        let hashes = bench::state_hashes(&scene, n, &threads)?;
        for (t, hash) in &hashes {
            println!("{hash}  {} after {n} steps, {t} thread(s)", scene.name);
        }
        if hashes.windows(2).any(|w| w[0].1 != w[1].1) {
            eprintln!("the state after {n} steps depends on the thread count");
            return Ok(Exit::Missed);
        }
        return Ok(Exit::Done);
    }
    let mut opts = bench::BenchOptions::default();
    if let Some(threads) = threads {
        opts.threads = threads;
    }
    if quick {
        opts.sizes = vec![10_000, 100_000];
        opts.peer = false;
        opts.node = false;
        opts.dispersed = false;
        opts.separator = false;
    }
    if node_only || dispersed_only || separator_only || scene.is_some() {
        opts.sizes.clear();
        opts.peer = false;
        opts.node = node_only;
        opts.dispersed = dispersed_only;
        opts.separator = separator_only;
    }
    opts.scene = scene.map(|path| (path, overrides));
    opts.scene_steps = steps;
    let report = bench::run(&opts, &mut |line| eprintln!("{line}"))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    }
    Ok(Exit::Done)
}
