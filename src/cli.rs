//! The `bubbly` command line's arguments, apart from what runs them (`main.rs`), so that a
//! test can parse the commands the docs show with the same definitions.

use bubbly::render::ColorBy;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "bubbly",
    version = bubbly::VERSION,
    about = "Multiphase oil–water–gas SPH solver and co-simulation component"
)]
pub struct Cli {
    /// More log output (-v: debug, -vv: trace); RUST_LOG (e.g. `bubbly=debug,zenoh=info`)
    /// chooses per module and overrides it.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run a scene as a co-simulation node: publish on the configured transports and record
    /// every message to an MCAP file.
    Run(RunArgs),
    /// Run a reference case and compare with its reference values.
    Validate {
        /// Case: laplace, hysing1, hysing2, pysph_square, oscillating_drop, capillary_wave
        /// (two-phase); lens (three-phase); conduction, stefan, cavity, adiabatic_box,
        /// melting_box (heat).
        case: String,
        /// Resolution: R/Δx (bubble radius over particle spacing) for the two-phase cases and
        /// the lens (the radius of the disc it starts from), L/Δx (particles across the
        /// domain) for the heat cases and the capillary wave (whose box is a wavelength).
        #[arg(long)]
        resolution: Option<f64>,
        /// Print one JSON object (or an array for several metrics).
        #[arg(long)]
        json: bool,
        /// Override a scene value of the case (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Numerical choices by name (fast, balanced, accurate) or from a file, applied
        /// before --set.
        #[arg(long, value_name = "NAME|FILE")]
        preset: Option<String>,
        /// Draw the run into this directory as it goes (PNGs as `bubbly render` draws them,
        /// `<scene>_t<time>.png`).
        #[arg(long, value_name = "DIR")]
        pictures: Option<PathBuf>,
        /// Simulated seconds between two pictures of `--pictures`.
        #[arg(long, default_value_t = 0.5, value_name = "S")]
        picture_interval: f64,
        /// Write the sampled time series to this CSV file (hysing1, hysing2 and their TP2D
        /// reference series, lens, laplace, pysph_square, oscillating_drop, capillary_wave,
        /// conduction and stefan with their analytic ones) for `bubbly plot`.
        #[arg(long)]
        series: Option<PathBuf>,
        /// Save the run to this file every 5 minutes and at the end, and resume from it when
        /// it exists (long runs over several sittings; a later end time continues a run).
        #[arg(long)]
        checkpoint: Option<PathBuf>,
    },
    /// Run a validation case over a grid of choices (resolution and any scene value, e.g.
    /// kernel, h/Δx, scheme, CFL, shifting): each choice's error per metric and its cost
    /// into DIR/study.csv, and per metric DIR/pareto_<metric>.png, error against cost with
    /// the Pareto front marked. Started again with the same grid and DIR, it skips the
    /// choices done and resumes a run cut off from its checkpoint.
    Study {
        /// Case, as `validate` takes it.
        case: String,
        /// The grid (TOML: `resolution = [..]`, optional `end_time`, and a `[set]` table of
        /// scene keys, each with a list of values); default: the shipped resolution under
        /// both time-stepping schemes.
        #[arg(long, value_name = "FILE")]
        grid: Option<PathBuf>,
        /// The study's directory (default: out/study_<case>).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Run every choice at this resolution instead of the grid's (R/Δx, or L/Δx for
        /// the heat cases).
        #[arg(long)]
        resolution: Option<f64>,
        /// With `extremes`: the matrix at the size CI runs (R/Δx 8 to t = 0.15 s) instead of
        /// the full one (R/Δx 16 to t = 1 s).
        #[arg(long)]
        quick: bool,
    },
    /// List the node's topics: ROS names, types, DDS names, RIHS01 hashes and Zenoh keys.
    Topics {
        /// Node settings (default: the shipped config/node.toml).
        #[arg(long)]
        node: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Draw a recorded moment as a PNG: the particle cloud stamped nearest to --time, with
    /// the contours of the same stamp.
    Render {
        /// The MCAP recording of a `bubbly run`.
        recording: PathBuf,
        /// Simulation time in s; the cloud stamped nearest to it is drawn.
        #[arg(long)]
        time: f64,
        /// The PNG file to write.
        #[arg(long)]
        out: PathBuf,
        /// Colour the particles by phase, temperature (K), pressure (Pa) or speed (m/s).
        #[arg(long, default_value = "phase")]
        color: ColorBy,
        /// Picture width in pixels; the height follows from the domain's aspect ratio.
        #[arg(long, default_value_t = 800)]
        width: u32,
    },
    /// Plot time series as PNG or SVG: the columns of a `validate --series` CSV (each with
    /// its `<name>_reference` column dashed beside it, where the case writes one) or the
    /// metrics of a recording (levels, rise velocity, heater zones' temperature and heat
    /// flow, ...), one panel a series over time.
    Plot {
        /// A `validate --series` CSV, or the MCAP recording of a `bubbly run`.
        input: PathBuf,
        /// The picture to write, .png or .svg.
        #[arg(long, required_unless_present = "list")]
        out: Option<PathBuf>,
        /// The series to plot, in this order (default: every one that varies).
        #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
        series: Vec<String>,
        /// Print the input's series (those that vary marked) and draw nothing.
        #[arg(long, conflicts_with = "out")]
        list: bool,
    },
    /// Write a recording's particle clouds and contours as a ParaView time series: one
    /// .vtp file per output (every cloud field a point array) and a .pvd per series. A
    /// resumed run's parts are separate recordings: export each.
    Export {
        /// The MCAP recording of a `bubbly run`.
        recording: PathBuf,
        /// The directory to write (created if need be): particles.pvd, contours.pvd and
        /// their particles_NNNNN.vtp, contours_NNNNN.vtp.
        #[arg(long, value_name = "DIR")]
        vtk: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Replay a recording of `bubbly run`: rebuild the scene and node settings stored in it,
    /// feed every message the node received again at the simulation time it arrived, and
    /// run offline as fast as the solver goes (a resumed part replays from the first part).
    Replay {
        /// The MCAP recording.
        recording: PathBuf,
        /// Compare every message with the recorded one (statuses but for their wall-clock
        /// real-time factor); print `identical` or the first difference, and exit 1 on one.
        #[arg(long)]
        compare: bool,
        /// Stop at this simulation time in s (default: the recording's end).
        #[arg(long, value_name = "T")]
        until: Option<f64>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Record the recording again, on purpose, with this build: its scene and node
        /// settings, fed its received messages at their times, offline; the file is
        /// replaced (a golden recording whose results a change was meant to alter).
        #[arg(long, conflicts_with_all = ["compare", "until", "json"])]
        rebless: bool,
    },
    /// Measure throughput and memory per particle.
    Bench(BenchArgs),
}

/// What `bubbly run` takes.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene file (TOML), e.g. config/scenes/square_droplet.toml.
    pub scene: PathBuf,
    /// Node settings (default: the shipped config/node.toml, loopback only).
    #[arg(long)]
    pub node: Option<PathBuf>,
    /// The MCAP recording (default: out/<scene name>.mcap); a diagnostics CSV goes beside it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scene value, e.g. --set numerics.dx=0.01 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Numerical choices by name (fast, balanced, accurate) or from a file, applied before
    /// --set.
    #[arg(long, value_name = "NAME|FILE")]
    pub preset: Option<String>,
    /// Open no transport (ROS 2, Zenoh, iceoryx2, Foxglove): record only.
    #[arg(long)]
    pub offline: bool,
    /// Save the state here every 5 minutes and at a clean stop (Ctrl-C, end); when the
    /// file exists, resume from it (same scene and node settings): the recording then
    /// goes to a new file, <out>.partN.mcap, whose metadata names the one it follows.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Overwrite --out even when it holds a recording of other settings (without it such
    /// a run records to the first free <out>.N.mcap instead and says so).
    #[arg(long)]
    pub force: bool,
    /// Drive the run with the messages the node of this recording received (commands and
    /// step requests, accepted or rejected), each at the simulation time it came at; the
    /// new recording names it (metadata `commands_from`).
    #[arg(long, value_name = "RECORDING")]
    pub commands: Option<PathBuf>,
    /// With --commands: rename a heater zone, inlet or outlet the recorded commands name
    /// (repeatable), e.g. --remap pipe_wall=bottom_wall.
    #[arg(long, value_name = "FROM=TO", requires = "commands")]
    pub remap: Vec<String>,
}

/// What `bubbly bench` measures.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Only 10^4 and 10^5 particles, no PySPH side-by-side, no node or bubble-set
    /// benchmarks.
    #[arg(long)]
    pub quick: bool,
    /// Only the node benchmarks (publishing and recording overhead, iceoryx2 frames).
    #[arg(long)]
    pub node: bool,
    /// Only the bubble-set benchmarks (80 000 particles, two against three phases, the
    /// cost of finding and tracking the bodies per output).
    #[arg(long)]
    pub dispersed: bool,
    /// Only the separator benchmark (its feed and outlets on; the openings' share of
    /// the step time).
    #[arg(long)]
    pub separator: bool,
    /// Only this scene file, from its start: throughput at 1 and 2 threads and how long
    /// its run to the end time would take at that rate (a projection).
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
    /// Override a value of --scene's scene, as `run --set` does (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "scene")]
    pub overrides: Vec<String>,
    /// Numerical choices for --scene by name (fast, balanced, accurate) or from a file,
    /// applied before --set.
    #[arg(long, value_name = "NAME|FILE", requires = "scene")]
    pub preset: Option<String>,
    /// Steps to time per thread count with --scene (default: 1.5e7 particle-steps' worth,
    /// at least 3).
    #[arg(long, requires = "scene")]
    pub steps: Option<u64>,
    /// Thread counts of the throughput rows (default: 1,2).
    #[arg(long, value_delimiter = ',', value_name = "N,...")]
    pub threads: Option<Vec<usize>>,
    /// Time this build against another one: `bench ARGS --json` of each in turn (other,
    /// this, other, this, ...), then the median and range of the per-pair ratios of every
    /// throughput row and of the processes' CPU and wall time. ARGS follow `--`
    /// (default: --quick).
    #[arg(long, value_name = "OTHER_BINARY")]
    pub compare: Option<PathBuf>,
    /// Pairs of runs with --compare.
    #[arg(long, default_value_t = 3, requires = "compare")]
    pub pairs: usize,
    /// Print the state hash after this many steps of --scene (default: the square droplet
    /// at 10^4 particles) at each thread count; exits with 1 when they differ.
    #[arg(long, value_name = "N")]
    pub hash_steps: Option<u64>,
    /// Print the state hash of a checkpoint file (as `run --checkpoint` writes it, by this
    /// version or an earlier one of the same format): compares builds bit for bit.
    #[arg(long, value_name = "CHECKPOINT")]
    pub hash_checkpoint: Vec<PathBuf>,
    /// The bench arguments of --compare.
    #[arg(last = true, value_name = "ARGS")]
    pub compare_args: Vec<String>,
}
