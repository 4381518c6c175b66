//! `bubbly bench`: throughput (particle-steps per second) and memory per particle of the
//! square droplet at several sizes and thread counts, the PySPH side-by-side case, and the
//! co-simulation node's cost: publishing and recording at the default rates as a share of
//! the step time, and iceoryx2 frame throughput at 10^6 particles.

pub mod compare;

use crate::cases::{self, CaseOptions};
use crate::{Scene, Simulation};
use serde::Serialize;
use std::time::Instant;

/// The peer's measured figure that the side-by-side compares with: an input with its
/// source and date (`config/peers/pysph_square.toml`), not a measurement of this run.
pub const PYSPH_SQUARE_TOML: &str = include_str!("../../config/peers/pysph_square.toml");

/// A peer's throughput as measured once, with where and how.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeerFigure {
    /// The code and its version.
    pub peer: String,
    /// Its example and scheme.
    pub case: String,
    /// The physical and numerical set-up.
    pub setup: String,
    /// How it was run.
    pub command: String,
    /// Particles.
    pub particles: usize,
    /// Steps to the end time.
    pub steps: u64,
    /// Threads.
    pub threads: usize,
    /// Its wall time.
    pub wall_s: f64,
    /// `particles × steps / wall_s`.
    pub particle_steps_per_s: f64,
    /// Where.
    pub machine: String,
    /// When (ISO date).
    pub measured: String,
    /// Caveats.
    pub note: String,
}

impl PeerFigure {
    /// The shipped PySPH square-droplet figure.
    pub fn pysph_square() -> PeerFigure {
        toml::from_str(PYSPH_SQUARE_TOML).expect("the shipped peer figure parses")
    }
}

const SQUARE_DROPLET: &str = include_str!("../../config/scenes/square_droplet.toml");
const BUBBLE_SET: &str = include_str!("../../config/scenes/bubble_set.toml");
const SEPARATOR: &str = include_str!("../../config/scenes/separator.toml");

/// One throughput measurement.
#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    /// What ran.
    pub case: String,
    /// Fluid particles.
    pub particles: usize,
    /// Worker threads.
    pub threads: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall seconds of the timed steps.
    pub wall_s: f64,
    /// `particles × steps / wall_s`.
    pub particle_steps_per_s: f64,
    /// Heap bytes of the solver per fluid particle.
    pub bytes_per_particle: f64,
    /// Each pass's share of the step time (`[name, share]`, largest first).
    pub pass_shares: Vec<(String, f64)>,
}

impl BenchRow {
    /// `    step time by pass: name share %, …`, largest first.
    fn pass_line(&self) -> String {
        let shares: Vec<String> = self
            .pass_shares
            .iter()
            .map(|(name, share)| format!("{name} {:.1} %", 100.0 * share))
            .collect();
        format!("    step time by pass: {}", shares.join(", "))
    }
}

/// The side-by-side with PySPH.
#[derive(Clone, Debug, Serialize)]
pub struct PeerComparison {
    /// Our run of the PySPH set-up to t = 1.
    pub bubbly: BenchRow,
    /// Relative pressure-jump error of that run.
    pub pressure_jump_error: f64,
    /// PySPH's throughput on the same set-up, as measured once (with source and date).
    pub pysph: PeerFigure,
    /// Ours over theirs.
    pub speedup: f64,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Square droplet throughput rows.
    pub square_droplet: Vec<BenchRow>,
    /// PySPH side-by-side.
    pub pysph_square: Option<PeerComparison>,
    /// Node overhead.
    pub node: Option<NodeOverhead>,
    /// iceoryx2 frames.
    pub frames: Option<FrameThroughput>,
    /// One 10 000-point cloud on each output path.
    pub output_paths: Vec<OutputPathCost>,
    /// The random bubble set with two and three phases, and its tracking.
    pub dispersed: Option<DispersedCost>,
    /// The separator scene with its feed and outlets on, one row per thread count.
    pub separator: Vec<SeparatorRow>,
    /// A scene file of the user's (`bench --scene`), one row per thread count.
    pub scene: Vec<SceneRow>,
}

/// A scene from its start: throughput, and how long its whole run would take at that rate.
/// The projection assumes the timed steps' mean length holds to the end: a flow that speeds
/// up shortens the acoustic step, so the whole run can take longer.
#[derive(Clone, Debug, Serialize)]
pub struct SceneRow {
    /// Throughput and pass shares.
    pub row: BenchRow,
    /// Mean step length of the timed steps (s).
    pub mean_dt: f64,
    /// The limit that set the last timed step.
    pub limited_by: String,
    /// The scene's end time (s).
    pub end_time: f64,
    /// `end_time / mean_dt`.
    pub projected_steps: f64,
    /// `projected_steps × wall_s / steps`: the run to the end time at this rate (s).
    pub projected_wall_s: f64,
}

/// The separator scene (`separator`, 5785 particles at the start) with its feed, valve and
/// outlets on: throughput and what the openings' passes cost.
#[derive(Clone, Debug, Serialize)]
pub struct SeparatorRow {
    /// Throughput and pass shares.
    pub row: BenchRow,
    /// Share of the step time in the openings' passes: `openings` (buffer motion, insertion
    /// and removal) and `buffer_pressure` (the buffers' extrapolated pressure).
    pub openings_share: f64,
}

/// The 80 000-particle random bubble set (`bubble_set`): the step with two phases and with a
/// third (oil droplets among the bubbles), and what one contour output's bodies and tracking
/// cost against a step.
#[derive(Clone, Debug, Serialize)]
pub struct DispersedCost {
    /// Gas bubbles in water.
    pub two_phase: Vec<BenchRow>,
    /// The same with oil droplets added (σ split over the three phase boundaries).
    pub three_phase: Vec<BenchRow>,
    /// Bodies found in one output of the three-phase set.
    pub bodies: usize,
    /// Milliseconds to find the bodies (indicator grids, contours) of one output (median).
    pub bodies_ms: f64,
    /// Milliseconds for the tracker to match them to the last output's (median).
    pub tracking_ms: f64,
    /// `(bodies_ms + tracking_ms)` over one three-phase step at the first thread count.
    pub output_in_steps: f64,
}

/// What one 10 000-point `PointCloud2` costs on one output path.
#[derive(Clone, Debug, Serialize)]
pub struct OutputPathCost {
    /// The path: building the message, encoding it, a transport, the recorder.
    pub path: String,
    /// Bytes handled per message (the CDR message, or the frame).
    pub bytes: usize,
    /// Messages timed.
    pub messages: usize,
    /// Microseconds per message (median of the timed ones).
    pub us_per_message: f64,
    /// What the figure does not include.
    pub note: String,
}

/// The node's cost at the default rates, against the same run with no outputs.
#[derive(Clone, Debug, Serialize)]
pub struct NodeOverhead {
    /// Scene and particles.
    pub case: String,
    /// Fluid particles.
    pub particles: usize,
    /// Simulated seconds of each run.
    pub sim_time: f64,
    /// Wall seconds with no outputs, no transports, no recording.
    pub bare_wall_s: f64,
    /// Wall seconds at the default rates with ROS 2, Zenoh, iceoryx2 and the recorder.
    pub node_wall_s: f64,
    /// Seconds of the node run spent in solver steps.
    pub step_s: f64,
    /// Seconds building outputs (clouds, contours, metrics, frames).
    pub output_s: f64,
    /// Seconds publishing and recording.
    pub io_s: f64,
    /// `(output_s + io_s) / step_s`.
    pub overhead_share: f64,
    /// `node_wall_s / bare_wall_s - 1`: also counts the transports' background threads.
    pub wall_overhead: f64,
    /// Messages published in the node run.
    pub published: u64,
}

/// iceoryx2 publishing of full-resolution frames.
#[derive(Clone, Debug, Serialize)]
pub struct FrameThroughput {
    /// Particles per frame.
    pub particles: usize,
    /// Bytes per frame.
    pub frame_bytes: usize,
    /// Frames timed.
    pub frames: usize,
    /// Frames per second (loan, write in place, send).
    pub frames_per_s: f64,
    /// Bytes per second.
    pub bytes_per_s: f64,
    /// Share of the time spent exporting the state (the rest: loan, write, send).
    pub export_share: f64,
}

/// Bench settings.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Particle counts of the square droplet.
    pub sizes: Vec<usize>,
    /// Thread counts.
    pub threads: Vec<usize>,
    /// Particle-steps to time per row (steps = this / particles, at least 3).
    pub work: f64,
    /// Run the PySPH side-by-side (about a minute).
    pub peer: bool,
    /// Run the node benchmarks (about a minute).
    pub node: bool,
    /// Run the bubble-set benchmarks (a few minutes).
    pub dispersed: bool,
    /// Run the separator benchmark (about a minute).
    pub separator: bool,
    /// A scene file to bench from its start, with its `--set` overrides.
    pub scene: Option<(std::path::PathBuf, Vec<String>)>,
    /// Steps to time per row of `scene` (default: `work / particles`, at least 3).
    pub scene_steps: Option<u64>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            sizes: vec![10_000, 100_000, 1_000_000],
            threads: vec![1, 2],
            work: 1.5e7,
            peer: true,
            node: true,
            dispersed: true,
            separator: true,
            scene: None,
            scene_steps: None,
        }
    }
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

/// Square droplet with about `particles` particles.
fn square_droplet(particles: usize) -> Simulation {
    let dx = 2.0 / (particles as f64).sqrt();
    let scene = Scene::parse(
        SQUARE_DROPLET,
        "square_droplet.toml",
        &[format!("numerics.dx={dx}")],
    )
    .expect("shipped scene");
    Simulation::new(scene).expect("shipped scene builds")
}

/// Runs the benchmark; `log` receives one line per finished row.
/// Each pass's share of the step time, largest first.
/// The bubble set, with oil droplets added as a third phase when `three`.
fn bubble_set(three: bool) -> anyhow::Result<Simulation> {
    let mut text = BUBBLE_SET.to_string();
    if three {
        text.push_str(
            "\n[phase.oil]\ndensity = 800.0\nviscosity = 0.005\n\n[[body]]\nphase = \"oil\"\n\
             droplets = { region = { min = [0.0, 0.002], max = [0.04, 0.013] }, \
             mean_diameter = 0.002, volume_fraction = 0.05, min_gap = 0.0005, seed = 2 }\n",
        );
        text = text.replace("phases = [\"gas\"]", "phases = [\"gas\", \"oil\"]");
    }
    Ok(Simulation::new(Scene::parse(
        &text,
        "bubble_set.toml",
        &[],
    )?)?)
}

/// Times `steps` steps of a fresh `sim` after one warm-up step (buffers reach their size).
fn time_steps(
    case: &str,
    sim: Simulation,
    threads: usize,
    steps: u64,
) -> anyhow::Result<(BenchRow, Simulation)> {
    time_steps_with(case, sim, threads, steps, &mut |_| {})
}

/// [`time_steps`], handing each timed step's report to `each`.
fn time_steps_with(
    case: &str,
    mut sim: Simulation,
    threads: usize,
    steps: u64,
    each: &mut dyn FnMut(&crate::sph::solver::StepReport),
) -> anyhow::Result<(BenchRow, Simulation)> {
    let n = sim.particle_count();
    sim.step()?;
    let start = Instant::now();
    for _ in 0..steps {
        each(&sim.step()?);
    }
    let wall_s = start.elapsed().as_secs_f64();
    let row = BenchRow {
        case: case.into(),
        particles: n,
        threads,
        steps,
        wall_s,
        particle_steps_per_s: (n as f64 * steps as f64) / wall_s,
        bytes_per_particle: sim.solver().heap_bytes() as f64 / n as f64,
        pass_shares: pass_shares(sim.solver().counters()),
    };
    Ok((row, sim))
}

fn dispersed(opts: &BenchOptions, log: &mut dyn FnMut(&str)) -> anyhow::Result<DispersedCost> {
    let (mut two_phase, mut three_phase) = (Vec::new(), Vec::new());
    let mut last = None;
    for &threads in &opts.threads {
        for three in [false, true] {
            let case = if three {
                "bubble_set_3"
            } else {
                "bubble_set_2"
            };
            let (row, sim) = pool(threads).install(|| -> anyhow::Result<_> {
                let sim = bubble_set(three)?;
                let steps = ((opts.work / sim.particle_count() as f64).round() as u64).max(3);
                time_steps(case, sim, threads, steps)
            })?;
            log(&format!(
                "{case} {:>8} particles, {} thread(s): {:.3e} particle-steps/s, {:.0} B/particle",
                row.particles, row.threads, row.particle_steps_per_s, row.bytes_per_particle
            ));
            if three {
                if last.is_none() {
                    last = Some((sim, row.wall_s / row.steps as f64));
                }
                three_phase.push(row);
            } else {
                two_phase.push(row);
            }
        }
    }
    let (mut sim, step_s) = last.ok_or_else(|| anyhow::anyhow!("no thread count to bench"))?;
    let threads = opts.threads[0];
    let (bodies, bodies_ms, tracking_ms) = pool(threads).install(|| -> anyhow::Result<_> {
        let mut tracker = crate::analysis::tracking::Tracker::default();
        let (mut found, mut tracked) = (Vec::new(), Vec::new());
        let mut count = 0;
        for k in 0..5 {
            if k > 0 {
                sim.step()?;
            }
            let start = Instant::now();
            let bodies = sim.bodies();
            found.push(start.elapsed().as_secs_f64() * 1e3);
            let start = Instant::now();
            tracker.update(sim.time(), &bodies);
            tracked.push(start.elapsed().as_secs_f64() * 1e3);
            count = bodies.len();
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        Ok((count, median(&mut found), median(&mut tracked)))
    })?;
    let cost = DispersedCost {
        two_phase,
        three_phase,
        bodies,
        bodies_ms,
        tracking_ms,
        output_in_steps: (bodies_ms + tracking_ms) * 1e-3 / step_s,
    };
    log(&format!(
        "bubble_set_3 output, {} thread(s): {} bodies in {:.1} ms, tracked in {:.2} ms: {:.2} steps' time",
        threads, cost.bodies, cost.bodies_ms, cost.tracking_ms, cost.output_in_steps
    ));
    Ok(cost)
}

/// The separator from its start, at each thread count, without its start ramps: its first
/// steps already carry the whole feed and the valve's flow.
fn separator(opts: &BenchOptions, log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<SeparatorRow>> {
    let mut rows = Vec::new();
    let at_once = ["inlet.feed.start_ramp=0.0", "outlet.water.start_ramp=0.0"].map(String::from);
    for &threads in &opts.threads {
        let (row, _) = pool(threads).install(|| -> anyhow::Result<_> {
            let sim = Simulation::new(Scene::parse(SEPARATOR, "separator.toml", &at_once)?)?;
            let steps = ((opts.work / sim.particle_count() as f64).round() as u64).max(3);
            time_steps("separator", sim, threads, steps)
        })?;
        let openings_share = row
            .pass_shares
            .iter()
            .filter(|(pass, _)| pass == "openings" || pass == "buffer_pressure")
            .map(|(_, share)| share)
            .sum();
        log(&format!(
            "separator {:>8} particles, {} thread(s), {} steps: {:.3e} particle-steps/s, openings' passes {:.1} % of the step",
            row.particles,
            row.threads,
            row.steps,
            row.particle_steps_per_s,
            100.0 * openings_share
        ));
        rows.push(SeparatorRow {
            row,
            openings_share,
        });
    }
    Ok(rows)
}

/// The user's scene from its start at each thread count, with the run time it projects.
fn scene_rows(
    path: &std::path::Path,
    overrides: &[String],
    opts: &BenchOptions,
    log: &mut dyn FnMut(&str),
) -> anyhow::Result<Vec<SceneRow>> {
    let mut rows = Vec::new();
    for &threads in &opts.threads {
        let scene = Scene::load(path, overrides)?;
        let (name, end_time) = (scene.name.clone(), scene.numerics.end_time);
        let (mut dt_sum, mut limited_by) = (0.0, "");
        let (row, _) = pool(threads).install(|| -> anyhow::Result<_> {
            let sim = Simulation::new(scene)?;
            let steps = opts.scene_steps.unwrap_or_else(|| {
                ((opts.work / sim.particle_count() as f64).round() as u64).max(3)
            });
            time_steps_with(&name, sim, threads, steps, &mut |step| {
                dt_sum += step.dt;
                limited_by = step.limited_by;
            })
        })?;
        let mean_dt = dt_sum / row.steps as f64;
        let projected_steps = end_time / mean_dt;
        let projected_wall_s = projected_steps * row.wall_s / row.steps as f64;
        log(&format!(
            "{name} {:>8} particles, {} thread(s), {} steps: {:.3e} particle-steps/s, {:.0} B/particle; \
             mean dt {mean_dt:.3e} s ({limited_by}): to its end time, {end_time} s, about {projected_steps:.0} steps, \
             {:.2} h at this rate (a projection)",
            row.particles,
            row.threads,
            row.steps,
            row.particle_steps_per_s,
            row.bytes_per_particle,
            projected_wall_s / 3600.0
        ));
        log(&row.pass_line());
        rows.push(SceneRow {
            row,
            mean_dt,
            limited_by: limited_by.to_string(),
            end_time,
            projected_steps,
            projected_wall_s,
        });
    }
    Ok(rows)
}

/// The state hash ([`crate::checkpoint::Checkpoint::state_hash`]) of `scene` after `steps`
/// steps, once per thread count: equal hashes mean bit-identical runs.
pub fn state_hashes(
    scene: &Scene,
    steps: u64,
    threads: &[usize],
) -> anyhow::Result<Vec<(usize, String)>> {
    threads
        .iter()
        .map(|&t| {
            pool(t).install(|| -> anyhow::Result<_> {
                let mut sim = Simulation::new(scene.clone())?;
                for _ in 0..steps {
                    sim.step()?;
                }
                let extra = toml::Value::Table(Default::default());
                Ok((t, sim.checkpoint(extra).state_hash()))
            })
        })
        .collect()
}

/// The square droplet at 10^4 particles, the default scene of `bench --hash-steps`.
pub fn hash_scene() -> Scene {
    let dx = 2.0 / 100.0;
    Scene::parse(
        SQUARE_DROPLET,
        "square_droplet.toml",
        &[format!("numerics.dx={dx}")],
    )
    .expect("shipped scene")
}

fn pass_shares(counters: &crate::sph::solver::Counters) -> Vec<(String, f64)> {
    counters
        .shares()
        .into_iter()
        .map(|(pass, _, share)| (pass.name().to_string(), share))
        .collect()
}

pub fn run(opts: &BenchOptions, log: &mut dyn FnMut(&str)) -> anyhow::Result<BenchReport> {
    let mut rows = Vec::new();
    for &size in &opts.sizes {
        for &threads in &opts.threads {
            let (row, _) = pool(threads).install(|| {
                let sim = square_droplet(size);
                let steps = ((opts.work / sim.particle_count() as f64).round() as u64).max(3);
                time_steps("square_droplet", sim, threads, steps)
            })?;
            log(&format!(
                "square_droplet {:>8} particles, {} thread(s): {:.3e} particle-steps/s, {:.0} B/particle",
                row.particles, row.threads, row.particle_steps_per_s, row.bytes_per_particle
            ));
            log(&row.pass_line());
            rows.push(row);
        }
    }
    let peer = if opts.peer {
        let threads = 2;
        let results = pool(threads)
            .install(|| cases::run("pysph_square", &CaseOptions::default(), &mut |_, _| {}))?;
        let r = &results[0];
        let row = BenchRow {
            case: "pysph_square".into(),
            particles: r.particles,
            threads,
            steps: r.steps,
            wall_s: r.wall_s,
            particle_steps_per_s: r.particles as f64 * r.steps as f64 / r.wall_s,
            bytes_per_particle: f64::NAN,
            pass_shares: Vec::new(),
        };
        let pysph = PeerFigure::pysph_square();
        let cmp = PeerComparison {
            speedup: row.particle_steps_per_s / pysph.particle_steps_per_s,
            pressure_jump_error: (r.value - r.reference) / r.reference,
            pysph,
            bubbly: row,
        };
        log(&format!(
            "pysph_square {} particles, {} steps to t = 1, 2 threads: {:.3e} particle-steps/s ({:.1}x PySPH's {:.2e}, measured {} on {}), pressure jump {:+.2} %",
            cmp.bubbly.particles,
            cmp.bubbly.steps,
            cmp.bubbly.particle_steps_per_s,
            cmp.speedup,
            cmp.pysph.particle_steps_per_s,
            cmp.pysph.measured,
            cmp.pysph.machine,
            100.0 * cmp.pressure_jump_error
        ));
        Some(cmp)
    } else {
        None
    };
    let mut output_paths_report = Vec::new();
    let (node, frames) = if opts.node {
        let node = node_overhead()?;
        log(&format!(
            "node {} particles, {} s simulated at the default rates: publishing + recording {:.2} % of step time ({} messages); wall {:+.2} % against no outputs",
            node.particles,
            node.sim_time,
            100.0 * node.overhead_share,
            node.published,
            100.0 * node.wall_overhead
        ));
        let frames = frame_throughput(1_000_000)?;
        if let Some(f) = &frames {
            log(&format!(
                "iceoryx2 frames of {} particles ({:.1} MB): {:.1} frames/s, {:.2} GB/s ({:.0} % exporting the state)",
                f.particles,
                f.frame_bytes as f64 / 1e6,
                f.frames_per_s,
                f.bytes_per_s / 1e9,
                100.0 * f.export_share
            ));
        }
        // After the frames: the DDS participant it opens keeps threads busy for a while.
        let paths = output_paths()?;
        for c in &paths {
            log(&format!(
                "10 000-point cloud, {:<28} {:>9} bytes: {:>9.1} us per message{}",
                c.path,
                c.bytes,
                c.us_per_message,
                if c.note.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", c.note)
                }
            ));
        }
        output_paths_report = paths;
        (Some(node), frames)
    } else {
        (None, None)
    };
    let dispersed = if opts.dispersed {
        Some(dispersed(opts, log)?)
    } else {
        None
    };
    let separator = if opts.separator {
        separator(opts, log)?
    } else {
        Vec::new()
    };
    let scene = match &opts.scene {
        Some((path, overrides)) => scene_rows(path, overrides, opts, log)?,
        None => Vec::new(),
    };
    Ok(BenchReport {
        dispersed,
        separator,
        scene,
        square_droplet: rows,
        pysph_square: peer,
        node,
        frames,
        output_paths: output_paths_report,
    })
}

/// The node settings of the node benchmarks: topics of their own and any free Zenoh port (a
/// bench must not collide with a node already running here, nor feed its tools), every
/// transport the build has but Foxglove, on loopback.
fn bench_node_config() -> crate::contract::NodeConfig {
    let mut config = crate::contract::NodeConfig::default();
    config.node.namespace = format!("/bubbly_bench_{}", std::process::id());
    config.zenoh.listen = vec!["tcp/127.0.0.1:0".into()];
    config.ros2.enabled = cfg!(feature = "ros2");
    config.zenoh.enabled = cfg!(feature = "zenoh");
    config.shm.enabled = cfg!(feature = "shm");
    config
}

/// Median wall microseconds of `f` over `n` calls (after one untimed call).
fn median_us(n: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..n)
        .map(|_| {
            let start = Instant::now();
            f();
            1e6 * start.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[n / 2]
}

/// A 10 000-particle square droplet's cloud (every particle) through each output path: built
/// from the state, encoded, sent by each transport the build has (loopback, nobody
/// subscribed), written by the recorder; and its full frame into shared memory.
fn output_paths() -> anyhow::Result<Vec<OutputPathCost>> {
    use crate::contract::{TopicKind, Topics};
    use crate::cosim::convert::particle_cloud;
    use crate::msgs::RosMessage;
    let n = 200;
    let sim = square_droplet(10_000);
    let mut config = bench_node_config();
    config.foxglove.enabled = cfg!(feature = "foxglove");
    config.foxglove.port = 0;
    let topics = Topics::new(&config);
    let topic = topics.get(TopicKind::Particles);
    let cloud = particle_cloud(&sim, 0, "map");
    let cdr = cloud.to_cdr();
    let row = |path: &str, bytes: usize, us: f64, note: &str| OutputPathCost {
        path: path.into(),
        bytes,
        messages: n,
        us_per_message: us,
        note: note.into(),
    };
    let mut out = vec![
        row(
            "build from the state",
            cdr.len(),
            median_us(n, || drop(particle_cloud(&sim, 0, "map"))),
            "",
        ),
        row(
            "encode CDR",
            cdr.len(),
            median_us(n, || drop(cloud.to_cdr())),
            "",
        ),
    ];
    let mut transports = crate::transport::open_enabled(&config, &topics)?;
    let frame = sim.export_all();
    for t in &mut transports {
        let name = t.name();
        if t.takes_frames() {
            let bytes = crate::msgs::frame::FrameHeader::frame_size(
                frame.columns.len(),
                frame.particle_count(),
            );
            let us = median_us(n, || {
                t.publish_frame(&frame).expect("frame sent");
            });
            out.push(row(
                &format!("{name} frame"),
                bytes,
                us,
                "export not included",
            ));
        } else {
            let mut failed = 0;
            let us = median_us(n, || {
                failed += usize::from(t.publish(topic, 0.0, &cdr).is_err())
            });
            let note = match (name, failed) {
                ("foxglove", 0) => "no client connected: nothing is sent".to_string(),
                (_, 0) => String::new(),
                (_, k) => format!("{k} sends failed"),
            };
            out.push(row(&format!("{name} publish"), cdr.len(), us, &note));
        }
    }
    drop(transports);
    let dir = std::env::temp_dir().join(format!("bubbly-bench-paths-{}", std::process::id()));
    let mut recorder = crate::record::Recorder::create(
        &dir.join("paths.mcap"),
        &crate::record::RecordOptions::default(),
        &[],
        Default::default(),
    )?;
    let channel = recorder.channel(topic, crate::contract::Direction::Out)?;
    let us = median_us(n, || {
        recorder.record(channel, 0, &cdr).expect("recorded");
    });
    out.push(row("record (MCAP, LZ4 chunks)", cdr.len(), us, ""));
    recorder.finish()?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(out)
}

const HYSING1: &str = include_str!("../../config/scenes/hysing1.toml");

/// The Hysing bubble at R/Δx = 25 (20 000 particles) for 0.15 s of simulated time, once with
/// no outputs and once as a node at the default rates with every transport and the recorder.
fn node_overhead() -> anyhow::Result<NodeOverhead> {
    use crate::contract::NodeConfig;
    use crate::cosim::CoSim;
    use crate::cosim::runtime::Runtime;
    let sim_time = 0.15;
    let scene = || {
        Scene::parse(
            HYSING1,
            "hysing1.toml",
            &[format!("numerics.end_time={sim_time}")],
        )
        .expect("shipped scene")
    };
    let mut bare = NodeConfig::default();
    for r in [
        &mut bare.rates.particles,
        &mut bare.rates.contours,
        &mut bare.rates.metrics,
        &mut bare.rates.status,
        &mut bare.rates.clock,
    ] {
        *r = 0.0;
    }
    bare.record.enabled = false;
    bare.ros2.enabled = false;
    bare.zenoh.enabled = false;
    bare.shm.enabled = false;
    let node = bench_node_config();
    let dir = std::env::temp_dir().join(format!("bubbly-bench-{}", std::process::id()));
    let mcap = dir.join("node.mcap");
    let timed = |config: NodeConfig, record: Option<&std::path::Path>| {
        let sim = Simulation::new(scene())?;
        let particles = sim.particle_count();
        let runtime = Runtime::new(CoSim::new(sim, config), record, &[])?;
        let start = Instant::now();
        let summary = runtime.run(&mut |_| {})?;
        anyhow::Ok((start.elapsed().as_secs_f64(), summary, particles))
    };
    let (bare_wall_s, _, particles) = timed(bare, None)?;
    let (node_wall_s, s, _) = timed(node, Some(&mcap))?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(NodeOverhead {
        case: "hysing1 R/dx 25".into(),
        particles,
        sim_time,
        bare_wall_s,
        node_wall_s,
        step_s: s.step_s,
        output_s: s.output_s,
        io_s: s.io_s,
        overhead_share: (s.output_s + s.io_s) / s.step_s,
        wall_overhead: node_wall_s / bare_wall_s - 1.0,
        published: s.published,
    })
}

/// Publishes full-resolution frames of a square droplet of about `particles` particles.
#[cfg(feature = "shm")]
fn frame_throughput(particles: usize) -> anyhow::Result<Option<FrameThroughput>> {
    use crate::contract::NodeConfig;
    use crate::transport::shm::ShmTransport;
    let sim = square_droplet(particles);
    let mut config = NodeConfig::default();
    config.shm.service = format!("bubbly/bench_frames_{}", std::process::id());
    let mut shm = ShmTransport::open(&config)?;
    shm.send_frame(&sim.export_all())?; // warm-up: the publisher's segment grows to fit
    let frames = 20;
    let (mut export_s, mut send_s) = (0.0, 0.0);
    for _ in 0..frames {
        // Exported and written each time, as the node does at each particle output.
        let start = Instant::now();
        let frame = sim.export_all();
        export_s += start.elapsed().as_secs_f64();
        let start = Instant::now();
        shm.send_frame(&frame)?;
        send_s += start.elapsed().as_secs_f64();
    }
    let wall = export_s + send_s;
    let frame = sim.export_all();
    let frame_bytes =
        crate::msgs::frame::FrameHeader::frame_size(frame.columns.len(), frame.particle_count());
    Ok(Some(FrameThroughput {
        particles: sim.particle_count(),
        frame_bytes,
        frames,
        frames_per_s: frames as f64 / wall,
        bytes_per_s: (frames * frame_bytes) as f64 / wall,
        export_share: export_s / wall,
    }))
}

#[cfg(not(feature = "shm"))]
fn frame_throughput(_particles: usize) -> anyhow::Result<Option<FrameThroughput>> {
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scene's row projects its end time from the timed steps' own mean length.
    #[test]
    fn a_scene_projects_its_run_from_the_timed_steps() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("config/scenes/square_droplet.toml");
        let opts = BenchOptions {
            threads: vec![1],
            scene_steps: Some(5),
            ..Default::default()
        };
        let overrides = [
            "numerics.dx=0.1".to_string(),
            "numerics.end_time=0.5".into(),
        ];
        let rows = scene_rows(&path, &overrides, &opts, &mut |_| {}).expect("the scene benches");
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!((r.row.steps, r.row.threads, r.end_time), (5, 1, 0.5));
        // The square droplet starts at rest: its first steps have one length.
        let mut sim = Simulation::new(Scene::load(&path, &overrides).unwrap()).unwrap();
        let first = sim.step().unwrap();
        let dt = first.dt;
        assert_eq!(r.limited_by, first.limited_by);
        assert!((r.mean_dt - dt).abs() < 1e-3 * dt, "{} vs {dt}", r.mean_dt);
        assert!((r.projected_steps - 0.5 / r.mean_dt).abs() < 1e-9 * r.projected_steps);
        let per_step = r.row.wall_s / 5.0;
        assert!(
            (r.projected_wall_s - r.projected_steps * per_step).abs() < 1e-9 * r.projected_wall_s
        );
    }
}
