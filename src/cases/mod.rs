//! Reference cases for `bubbly validate`: each drives a [`Simulation`] of a shipped scene
//! and compares what it measures with an analytic or published number.

mod capillary_wave;
pub mod heat;
mod hysing;
mod laplace;
mod lens;
mod oscillation;
mod period;
mod prosperetti;

use crate::{Scene, SimulationError};
use serde::Serialize;

/// One measured metric against its reference (the `bubbly validate --json` contract).
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub case: String,
    /// Metric name.
    pub metric: String,
    /// Measured value.
    pub value: f64,
    /// Reference value.
    pub reference: f64,
    /// `|value - reference| / |reference|`.
    pub rel_error: f64,
    /// Allowed relative error.
    pub tolerance: f64,
    /// `rel_error <= tolerance`.
    pub pass: bool,
    /// Fluid and solid particles at the end (walls not counted).
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Wall-clock seconds of the run.
    pub wall_s: f64,
    /// Bytes the solver holds per particle at the end (per-particle storage and neighbour
    /// lists, by capacity; walls and ghosts count towards the bytes, not the particles).
    pub bytes_per_particle: f64,
}

/// A case's knobs: resolution and how strict to be.
#[derive(Clone, Debug)]
pub struct CaseOptions {
    /// R/Δx (droplet and bubble cases), L/Δx (heat cases) or λ/Δx (the capillary wave);
    /// `None` keeps the scene's.
    pub resolution: Option<f64>,
    /// Stop at this time instead of the case's end (for short test runs).
    pub end_time: Option<f64>,
    /// Scales every tolerance (1 for the stated targets; tests use looser).
    pub tolerance_scale: f64,
    /// Extra `KEY=VALUE` scene overrides.
    pub overrides: Vec<String>,
    /// Write the sampled time series of the case's measures to this CSV file.
    pub series: Option<std::path::PathBuf>,
    /// Resume from this checkpoint if it exists, and save to it as the run goes.
    pub checkpoint: Option<std::path::PathBuf>,
    /// Draw the run as it goes.
    pub pictures: Option<Pictures>,
}

/// Pictures of a case as it runs (`bubbly validate --pictures DIR`): `bubbly render`'s
/// picture (particles by phase, contours) of the whole simulation, without a recording.
#[derive(Clone, Debug)]
pub struct Pictures {
    /// Where the PNGs go, as `<scene>_t<time>.png`.
    pub dir: std::path::PathBuf,
    /// Simulated seconds between two pictures; a picture is drawn at each output time
    /// that is a multiple of it.
    pub interval: f64,
}

impl Pictures {
    /// Draws `sim` if `t` is a picture time.
    fn draw_if_due(&self, sim: &crate::Simulation, t: f64) -> Result<(), CaseError> {
        let k = (t / self.interval).round();
        if k < 1.0 || (t - k * self.interval).abs() > 1e-9 * t.abs().max(1.0) {
            return Ok(());
        }
        let snapshot = crate::cosim::convert::snapshot(sim);
        let picture = crate::render::render(&snapshot, &Default::default())
            .map_err(|e| CaseError::Measurement(format!("picture at t = {t}: {e}")))?;
        std::fs::create_dir_all(&self.dir)?;
        let time = (t * 1e6).round() / 1e6;
        let path = self.dir.join(format!("{}_t{time}.png", sim.scene().name));
        picture
            .write_png(&path)
            .map_err(|e| CaseError::Measurement(format!("cannot write {}: {e}", path.display())))?;
        tracing::info!("drew t = {time} into {}", path.display());
        Ok(())
    }
}

impl Default for CaseOptions {
    fn default() -> Self {
        CaseOptions {
            resolution: None,
            end_time: None,
            tolerance_scale: 1.0,
            overrides: Vec::new(),
            series: None,
            checkpoint: None,
            pictures: None,
        }
    }
}

/// Called with (sim time, end time) as a case runs.
pub type Progress<'a> = &'a mut dyn FnMut(f64, f64);

/// The case names `bubbly validate` accepts.
pub const CASES: [&str; 12] = [
    "laplace",
    "lens",
    "oscillating_drop",
    "capillary_wave",
    "hysing1",
    "hysing2",
    "pysph_square",
    "conduction",
    "stefan",
    "cavity",
    "adiabatic_box",
    "melting_box",
];

/// Runs case `name`.
pub fn run(
    name: &str,
    opts: &CaseOptions,
    progress: Progress,
) -> Result<Vec<CaseResult>, CaseError> {
    match name {
        "laplace" => laplace::run(laplace::SQUARE_DROPLET, "laplace", opts, progress),
        "lens" => lens::run(opts, progress),
        "oscillating_drop" => oscillation::run(opts, progress),
        "capillary_wave" => capillary_wave::run(opts, progress),
        "pysph_square" => laplace::run(laplace::PYSPH_SQUARE, "pysph_square", opts, progress),
        "hysing1" => hysing::run(&hysing::CASE_1, opts, progress),
        "hysing2" => hysing::run(&hysing::CASE_2, opts, progress),
        "conduction" => heat::conduction(opts, progress),
        "stefan" => heat::stefan(opts, progress),
        "cavity" => heat::cavity(opts, progress),
        "adiabatic_box" | "melting_box" => heat::energy_box(name, opts, progress),
        other => Err(CaseError::Unknown(other.to_string())),
    }
}

/// The scene case `name` runs under `opts`, built (its overrides applied and checked) but
/// not run, as its run builds it.
pub fn scene_of(name: &str, opts: &CaseOptions) -> Result<Scene, CaseError> {
    use Scale::{Radius, Width};
    let (scene, scale) = match name {
        "laplace" => (laplace::SQUARE_DROPLET, Radius),
        "pysph_square" => (laplace::PYSPH_SQUARE, Radius),
        "lens" => (lens::LENS, Radius),
        "oscillating_drop" => (oscillation::OSCILLATING_DROP, Radius),
        "capillary_wave" => (capillary_wave::CAPILLARY_WAVE, Width),
        "hysing1" => (hysing::CASE_1.scene(), Radius),
        "hysing2" => (hysing::CASE_2.scene(), Radius),
        "conduction" => (heat::CONDUCTION, Width),
        "stefan" => (heat::STEFAN, Width),
        "cavity" => (heat::CAVITY, Width),
        "adiabatic_box" => (heat::ADIABATIC_BOX, Width),
        "melting_box" => (heat::MELTING_BOX, Width),
        other => return Err(CaseError::Unknown(other.to_string())),
    };
    scene.load_scaled(scale, opts)
}

/// Why a case could not produce its metrics.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// Not a known case.
    #[error("unknown case `{0}`; known cases: {CASES:?}")]
    Unknown(String),
    /// The scene failed to build or the run stopped.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The time series could not be written.
    #[error("cannot write the time series: {0}")]
    Io(#[from] std::io::Error),
    /// The measurement itself failed.
    #[error("{0}")]
    Measurement(String),
}

/// Writes a `--series` CSV: `header`, then one row a sample; a NaN is an empty cell (a
/// reference that has no value there). A column `X_reference` is the reference of `X`, which
/// `bubbly plot` draws dashed beside it.
pub(crate) fn write_series(
    path: &std::path::Path,
    header: &str,
    rows: impl IntoIterator<Item = Vec<f64>>,
) -> Result<(), CaseError> {
    use std::io::Write;
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "{header}")?;
    for row in rows {
        let cells: Vec<String> = row
            .iter()
            .map(|v| {
                if v.is_nan() {
                    String::new()
                } else {
                    v.to_string()
                }
            })
            .collect();
        writeln!(f, "{}", cells.join(","))?;
    }
    f.flush()?;
    Ok(())
}

/// What a case's resolution divides: R/Δx the scene's characteristic radius (the
/// two-phase cases and the lens), L/Δx its domain's width (the heat cases and the
/// capillary wave, whose box is one wavelength across).
#[derive(Clone, Copy)]
pub(crate) enum Scale {
    Radius,
    Width,
}

/// A shipped scene embedded in the binary, so `validate` runs from any directory.
#[derive(Clone, Copy)]
pub(crate) struct EmbeddedScene {
    pub file: &'static str,
    pub text: &'static str,
}

impl EmbeddedScene {
    /// The scene with Δx set from `resolution = R/Δx` and the extra overrides applied.
    /// The scene with `opts`, its resolution taken against the length `scale` names in the
    /// shipped scene.
    pub(crate) fn load_scaled(&self, scale: Scale, opts: &CaseOptions) -> Result<Scene, CaseError> {
        let base = Scene::parse(self.text, self.file, &[]).map_err(SimulationError::from)?;
        let length = match scale {
            Scale::Radius => base.characteristic.radius,
            Scale::Width => base.domain.max[0] - base.domain.min[0],
        };
        Ok(self.load(length, opts)?)
    }

    pub(crate) fn load(&self, radius: f64, opts: &CaseOptions) -> Result<Scene, SimulationError> {
        let mut overrides = opts.overrides.clone();
        if let Some(n) = opts.resolution {
            overrides.push(format!("numerics.dx={}", radius / n));
        }
        if let Some(t) = opts.end_time {
            overrides.push(format!("numerics.end_time={t}"));
        }
        Ok(Scene::parse(self.text, self.file, &overrides)?)
    }
}

/// Wall time between two checkpoints of a case run.
pub const CHECKPOINT_EVERY: std::time::Duration = std::time::Duration::from_secs(300);

/// What a case's checkpoint holds besides the simulation: its running measurements and the
/// wall time spent so far.
#[derive(Serialize, serde::Deserialize)]
struct Saved<S> {
    case: S,
    wall_s: f64,
}

/// Runs `scene` through its output times, calling `sample(sim, t, state)` at each. With
/// `opts.checkpoint`, it resumes from that file when it exists (a run continued further, or
/// one that was stopped), and saves to it every few minutes and at the end.
pub(crate) fn drive<S>(
    scene: Scene,
    opts: &CaseOptions,
    progress: Progress,
    mut sample: impl FnMut(&crate::Simulation, f64, &mut S) -> Result<(), CaseError>,
) -> Result<(crate::Simulation, S, RunStats), CaseError>
where
    S: Serialize + serde::de::DeserializeOwned + Default,
{
    use crate::checkpoint::Checkpoint;
    let (end, interval) = (scene.numerics.end_time, scene.numerics.output_interval);
    let start = std::time::Instant::now();
    let path = opts.checkpoint.as_deref();
    let (mut sim, mut state, wall_before) = match path.filter(|p| p.exists()) {
        Some(path) => {
            let checkpoint = Checkpoint::read(path).map_err(SimulationError::from)?;
            let saved: Saved<S> = checkpoint.extra().clone().try_into().map_err(|e| {
                CaseError::Measurement(format!(
                    "checkpoint {} holds another case's state: {e}",
                    path.display()
                ))
            })?;
            let sim = crate::Simulation::resume(scene, &checkpoint, path)?;
            tracing::info!(
                "resuming from {} at t = {} (step {})",
                path.display(),
                checkpoint.time(),
                checkpoint.step()
            );
            (sim, saved.case, saved.wall_s)
        }
        None => (
            crate::Simulation::new(scene).map_err(SimulationError::from)?,
            S::default(),
            0.0,
        ),
    };
    let save = |sim: &crate::Simulation, state: &S| -> Result<(), CaseError> {
        let Some(path) = path else { return Ok(()) };
        let saved = Saved {
            case: state,
            wall_s: wall_before + start.elapsed().as_secs_f64(),
        };
        let extra = toml::Value::try_from(&saved).expect("case state serialises");
        sim.checkpoint(extra)
            .write(path)
            .map_err(|e| CaseError::Simulation(e.into()))
    };
    let mut last_save = std::time::Instant::now();
    let resumed_at = sim.time();
    // Output times up to the resumed time were sampled before (`k Δt` may differ from the
    // saved time by round-off when the old run ended on `end`).
    let done = |t: f64| t <= resumed_at + 1e-9 * t.abs().max(1.0);
    for t in crate::Simulation::output_times(end, interval).filter(|&t| !done(t)) {
        sim.advance_to(t).map_err(SimulationError::from)?;
        progress(t, end);
        sample(&sim, t, &mut state)?;
        if let Some(pictures) = &opts.pictures {
            pictures.draw_if_due(&sim, t)?;
        }
        if last_save.elapsed() >= CHECKPOINT_EVERY {
            save(&sim, &state)?;
            last_save = std::time::Instant::now();
            // The log line is the progress of a run whose stderr is not a terminal (the
            // bar is hidden there).
            if let Some(path) = path {
                let rate = (t - resumed_at) / start.elapsed().as_secs_f64().max(1e-9);
                tracing::info!(
                    "saved t = {t} of {end} s (step {}) to {}; about {:.0} s of wall time to go",
                    sim.diagnostics().step,
                    path.display(),
                    (end - t) / rate.max(1e-300),
                );
            }
        }
    }
    save(&sim, &state)?;
    let mut stats = RunStats::of(&sim, start);
    stats.wall_s += wall_before;
    Ok((sim, state, stats))
}

/// `(density, viscosity)` of the phase `name` of a case's scene, or the error naming it.
pub(crate) fn phase_properties(
    scene: &Scene,
    case: &str,
    name: &str,
) -> Result<(f64, f64), CaseError> {
    scene
        .phase
        .get(name)
        .map(|p| (p.density, p.viscosity))
        .ok_or_else(|| CaseError::Measurement(format!("the {case} case needs a phase `{name}`")))
}

/// The kinetic energy of the fluid particles of `phase` and of all the others, J/m.
pub(crate) fn kinetic_energies(p: &crate::sph::particles::Particles, phase: u8) -> [f64; 2] {
    let mut kinetic = [0.0; 2];
    for i in 0..p.n_fluid {
        let v = p.vel[i].length() as f64;
        kinetic[usize::from(p.phase[i] != phase)] += 0.5 * p.mass[i] as f64 * v * v;
    }
    kinetic
}

/// Builds a result row.
pub(crate) fn result(
    case: &str,
    metric: &str,
    value: f64,
    reference: f64,
    tolerance: f64,
    run: &RunStats,
) -> CaseResult {
    let rel_error = ((value - reference) / reference).abs();
    CaseResult {
        case: case.to_string(),
        metric: metric.to_string(),
        value,
        reference,
        rel_error,
        tolerance,
        pass: rel_error <= tolerance,
        particles: run.particles,
        steps: run.steps,
        wall_s: run.wall_s,
        bytes_per_particle: run.bytes_per_particle,
    }
}

/// Size and cost of a case run.
pub(crate) struct RunStats {
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub bytes_per_particle: f64,
}

impl RunStats {
    /// The simulation's size and steps, and the wall time since `start`.
    pub(crate) fn of(sim: &crate::Simulation, start: std::time::Instant) -> Self {
        let particles = sim.shown_particles().len(); // fluid and solid, not walls
        RunStats {
            particles,
            steps: sim.solver().step_count(),
            wall_s: start.elapsed().as_secs_f64(),
            bytes_per_particle: sim.solver().heap_bytes() as f64 / particles.max(1) as f64,
        }
    }
}
