//! `bubbly bench`: throughput (particle-steps per second) and memory per particle of the
//! square droplet at several sizes and thread counts, and the PySPH side-by-side case.

use crate::cases::{self, CaseOptions};
use crate::{Scene, Simulation};
use serde::Serialize;
use std::time::Instant;

/// PySPH 1.0b2 on its square droplet, 2 threads, this machine kind (shared/PEERS.md).
pub const PYSPH_PARTICLE_STEPS_PER_S: f64 = 1.17e5;

const SQUARE_DROPLET: &str = include_str!("../config/scenes/square_droplet.toml");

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
}

/// The side-by-side with PySPH.
#[derive(Clone, Debug, Serialize)]
pub struct PeerComparison {
    /// Our run of the PySPH set-up to t = 1.
    pub bubbly: BenchRow,
    /// Relative pressure-jump error of that run.
    pub pressure_jump_error: f64,
    /// PySPH's throughput on the same set-up.
    pub pysph_particle_steps_per_s: f64,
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
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            sizes: vec![10_000, 100_000, 1_000_000],
            threads: vec![1, 2],
            work: 1.5e7,
            peer: true,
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
pub fn run(opts: &BenchOptions, log: &mut dyn FnMut(&str)) -> anyhow::Result<BenchReport> {
    let mut rows = Vec::new();
    for &size in &opts.sizes {
        for &threads in &opts.threads {
            let row = pool(threads).install(|| -> anyhow::Result<BenchRow> {
                let mut sim = square_droplet(size);
                let n = sim.particle_count();
                sim.step()?; // warm-up: buffers reach their size
                let steps = ((opts.work / n as f64).round() as u64).max(3);
                let start = Instant::now();
                for _ in 0..steps {
                    sim.step()?;
                }
                let wall_s = start.elapsed().as_secs_f64();
                Ok(BenchRow {
                    case: "square_droplet".into(),
                    particles: n,
                    threads,
                    steps,
                    wall_s,
                    particle_steps_per_s: (n as f64 * steps as f64) / wall_s,
                    bytes_per_particle: sim.solver().heap_bytes() as f64 / n as f64,
                })
            })?;
            log(&format!(
                "square_droplet {:>8} particles, {} thread(s): {:.3e} particle-steps/s, {:.0} B/particle",
                row.particles, row.threads, row.particle_steps_per_s, row.bytes_per_particle
            ));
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
        };
        let cmp = PeerComparison {
            speedup: row.particle_steps_per_s / PYSPH_PARTICLE_STEPS_PER_S,
            pressure_jump_error: (r.value - r.reference) / r.reference,
            pysph_particle_steps_per_s: PYSPH_PARTICLE_STEPS_PER_S,
            bubbly: row,
        };
        log(&format!(
            "pysph_square {} particles, {} steps to t = 1, 2 threads: {:.3e} particle-steps/s ({:.1}x PySPH), pressure jump {:+.2} %",
            cmp.bubbly.particles,
            cmp.bubbly.steps,
            cmp.bubbly.particle_steps_per_s,
            cmp.speedup,
            100.0 * cmp.pressure_jump_error
        ));
        Some(cmp)
    } else {
        None
    };
    Ok(BenchReport {
        square_droplet: rows,
        pysph_square: peer,
    })
}
