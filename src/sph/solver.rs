//! The solver, in three parts: the state a checkpoint holds ([`State`]: particles and
//! clock), the pipeline of the scene's physics over it (`pipeline.rs`: modules, their
//! evaluation passes in order, the lists and scratch), and the time scheme that orders the
//! pipeline's passes and stages into a step (`scheme.rs`, one file per scheme: the
//! dual-criteria scheme's advection step, `dual_time.rs`, the default, or the
//! predictor–corrector, `predictor_corrector.rs`, Eqs 40–41; registered in [`integrator`]).
//! What passes and stages there are, and their counters, is `passes.rs`; the configuration
//! and set points are `config.rs`. Files import only the files below them: `config`,
//! `state`, `passes` → `pipeline` → `scheme` → the schemes → this one.
//!
//! Either step starts from a state evaluated at its own positions and ends with the openings,
//! the mirror sides, the health checks and, at the new positions, the reorder by cell (every
//! few steps), ghosts and neighbour lists, and the evaluation of the new state. That last
//! evaluation is the next step's first one, so every field published, analysed or saved
//! between steps belongs to the time of the positions, at no extra cost.

use crate::real::Real;
use crate::sph::fields::ParticleKind;
use crate::sph::health::SimError;
use crate::sph::neighbours::NeighbourList;
use crate::sph::particles::{NewParticle, Particles, SavedState, StateMismatch};
use crate::sph::physics::heat::Thermal;
use crate::sph::physics::openings::{Openings, OpeningsReport, OpeningsState};
use crate::sph::physics::surface_tension::SurfaceTension;
use pipeline::Pipeline;
use rayon::prelude::*;
use scheme::TimeScheme;

mod config;
mod dual_time;
mod passes;
mod pipeline;
mod predictor_corrector;
mod scheme;
mod state;
pub use config::{InletSetPoint, OutletSetPoint, Scheme, SetPoints, SolverConfig, TimeStepLimit};
pub use passes::{Counters, Pass, Stage, Timed};
pub use state::Clock;
pub(crate) use state::State;

/// A particle that cannot be inserted: only fluid particles inside the domain and of a phase
/// of the scene can.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "a {kind} particle of phase {phase} at {position:?}: only fluid particles inside the domain \
     and of a phase of the scene can be inserted"
)]
pub struct InsertError {
    /// Its kind's name.
    pub kind: &'static str,
    /// Its phase index.
    pub phase: u8,
    /// Its position in m.
    pub position: [f64; 2],
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The step length taken.
    pub dt: f64,
    /// Simulation time after the step.
    pub time: f64,
    /// Steps taken so far.
    pub step: u64,
    /// The limit that set `dt` (a [`TimeStepLimit`] name, or `"target"` when the step was
    /// shortened to land on a time).
    pub limited_by: &'static str,
}
/// Global quantities of the current state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics {
    /// Simulation time.
    pub time: f64,
    /// Last step length.
    pub dt: f64,
    /// Steps taken.
    pub step: u64,
    /// `Σ ½ m v²`.
    pub kinetic_energy: f64,
    /// `max |v|`.
    pub max_speed: f64,
    /// `max |ρ/ρ0 - 1|` over the fluid (inlet and outlet buffers left out, as in the
    /// health check).
    pub max_density_error: f64,
    /// `Σ m` (fluid and buffers: the mass held).
    pub total_mass: f64,
    /// Number of real particles.
    pub particles: usize,
}

/// Global thermal quantities of the current state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatDiagnostics {
    /// `Σ m h` over fluid and solids in J per metre of depth (latent heat included).
    pub thermal_energy: f64,
    /// Mass of the solid particles in kg per metre of depth.
    pub solid_mass: f64,
    /// Solid mass over the solid mass at the start (NaN without solids at the start).
    pub solid_fraction: f64,
    /// Liquid fraction times mass, summed over the phases that melt (kg per metre of
    /// depth): it grows smoothly as the solid melts, before particles turn fluid.
    pub melted_mass: f64,
}

/// The multiphase WCSPH solver: the state, the pipeline of the scene's physics over it, and
/// the scheme that orders the pipeline's passes into steps.
pub struct Solver {
    state: State,
    pipeline: Pipeline,
    scheme: Box<dyn TimeScheme>,
    /// The limit that set the last step's length (`""` before the first step).
    last_limit: &'static str,
}

impl Solver {
    /// A solver over the given initial particles.
    pub fn new(cfg: SolverConfig, mut particles: Particles) -> Self {
        let scheme = integrator(cfg.scheme);
        let pipeline = Pipeline::new(cfg, &mut particles, scheme.force_split());
        let state = State {
            particles,
            clock: Clock::default(),
        };
        let mut solver = Solver {
            state,
            pipeline,
            scheme,
            last_limit: "",
        };
        // Initial pressures, so the first outputs and dt are meaningful.
        let (pl, state) = (&mut solver.pipeline, &mut solver.state);
        pl.refresh(state);
        if pl.cfg.walls.any_summed() {
            let (p, cfg) = (&mut state.particles, &pl.cfg);
            let gravity = cfg.momentum.gravity;
            let neighbours = &pl.work.neighbours;
            cfg.walls
                .weigh_summed(p, neighbours, &cfg.kernel, &cfg.eos, gravity);
            pl.evaluate(p);
        }
        solver
    }

    /// Builds the neighbour lists again at every step instead of keeping them while the
    /// skin allows: the results are the same bit for bit (tested), only slower.
    pub fn rebuild_lists_every_step(&mut self) {
        self.pipeline.work.always_rebuild = true;
    }

    /// Configuration in use.
    pub fn config(&self) -> &SolverConfig {
        &self.pipeline.cfg
    }

    /// Particle state (real particles first, then the current ghosts).
    pub fn particles(&self) -> &Particles {
        &self.state.particles
    }

    /// The evaluation passes, in the order they run.
    pub fn passes(&self) -> &[Pass] {
        &self.pipeline.passes
    }

    /// Time per pass and stage, and neighbour-list builds so far.
    pub fn counters(&self) -> &Counters {
        &self.pipeline.counters
    }

    /// The surface-tension module, when it is on (its fields are in the particles).
    pub fn surface_tension(&self) -> Option<&SurfaceTension> {
        self.pipeline.modules.surface_tension.as_ref()
    }

    /// The thermal module, when the scene has heat (its fields are in the particles).
    pub fn thermal(&self) -> Option<&Thermal> {
        self.pipeline.modules.thermal.as_ref()
    }

    /// Heat flow from each heater zone into the fluid and solids now, in W per metre of
    /// depth (empty without heat).
    pub fn zone_heat_flows(&self) -> Vec<f64> {
        self.thermal().map_or_else(Vec::new, |t| {
            t.zone_heat_flows(&self.state.particles, &self.pipeline.work.neighbours)
        })
    }

    /// Per heater zone, `[wall, fluid]` temperatures measured from the particles (see
    /// [`Thermal::zone_measured_temperatures`]; empty without heat).
    pub fn zone_measured_temperatures(&self) -> Vec<[f64; 2]> {
        let w = &self.pipeline.work;
        self.thermal().map_or_else(Vec::new, |t| {
            t.zone_measured_temperatures(&self.state.particles, &w.neighbours, &w.ghost_maps)
        })
    }

    /// Current neighbour lists (for analysis that wants to reuse them).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.pipeline.work.neighbours
    }

    /// Simulation time.
    pub fn time(&self) -> f64 {
        self.state.clock.time
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.state.clock.step
    }

    /// Acoustic sub-steps since the run started, resumed runs included (0 with the
    /// predictor–corrector).
    pub fn substep_count(&self) -> u64 {
        self.state.clock.substeps
    }

    /// The limit that set the last step's length (`""` before the first step).
    pub fn last_limit(&self) -> &'static str {
        self.last_limit
    }

    /// Density `ρ_i = m_i σ_i` of particle `i`.
    pub fn density(&self, i: usize) -> Real {
        self.state.particles.density(i)
    }

    /// Every bound on the next step: the scheme's limit on the flow of the current state
    /// (acoustic, or with the dual-criteria scheme the advection limit), then the fixed ones.
    pub fn time_step_limits(&self) -> Vec<TimeStepLimit> {
        let pl = &self.pipeline;
        let flow = self
            .scheme
            .flow_limit(pl, pl.flow_speed(&self.state.particles));
        std::iter::once(flow)
            .chain(pl.fixed_limits.iter().copied())
            .collect()
    }

    /// Largest stable step for the current state (the four limits of Eq 41).
    pub fn stable_time_step(&self) -> f64 {
        self.tightest_limit().0
    }

    /// Largest stable step for the current state and the name of the limit that sets it.
    pub fn tightest_limit(&self) -> (f64, &'static str) {
        let tightest = self
            .time_step_limits()
            .into_iter()
            .reduce(|a, b| if b.dt < a.dt { b } else { a })
            .expect("the flow's limit is always there");
        (tightest.dt as f64, tightest.name)
    }

    /// Advances by the stable step, or by `max_dt` if that is shorter (to land on a time).
    /// A `max_dt` that is not positive is an error.
    pub fn step(&mut self, max_dt: Option<f64>) -> Result<StepReport, SimError> {
        let (mut dt, mut limited_by) = self.tightest_limit();
        if let Some(m) = max_dt {
            if m.is_nan() || m <= 0.0 {
                return Err(SimError::BadTimeStep {
                    step: self.state.clock.step,
                    time: self.state.clock.time,
                    dt: m,
                });
            }
            if m < dt {
                (dt, limited_by) = (m, "target");
            }
        }
        let (pl, state) = (&mut self.pipeline, &mut self.state);
        if !pl.work.evaluated {
            pl.refresh(state); // a^n at (r^n, v^n)
        }
        let substeps = self.scheme.advance(pl, &mut state.particles, dt as Real);

        let clock = &mut state.clock;
        clock.time += dt;
        clock.step += 1;
        clock.last_dt = dt;
        clock.substeps += substeps;
        self.last_limit = limited_by;
        pl.counters.steps += 1;
        pl.pass_openings(state, dt);
        pl.reflect_at_mirrors(state);
        pl.check_kinematics(state)?;
        pl.melt(state);
        pl.refresh(state);
        pl.check_fields(state)?;
        Ok(StepReport {
            dt,
            time: state.clock.time,
            step: state.clock.step,
            limited_by,
        })
    }

    /// With the particles, all a checkpoint needs of the solver.
    pub fn clock(&self) -> Clock {
        self.state.clock
    }

    /// Replaces the evolving state with a saved one of the same scene: the state columns
    /// (real particles, in the saved order) are taken, the scratch ones, ghosts and lists
    /// recomputed, bit-identically to the run that saved it. The particle count may differ
    /// from the scene's initial one.
    pub fn restore(
        &mut self,
        saved: &SavedState,
        clock: Clock,
        openings: Option<&OpeningsState>,
    ) -> Result<(), StateMismatch> {
        let pl = &mut self.pipeline;
        let mut particles = self.state.particles.clone();
        particles.restore_state(saved)?;
        // The walls come first in the fixed range, then the solids that have not melted.
        let fixed = &particles.kind[particles.n_fluid..particles.n_real()];
        let walls = pl.cfg.walls.len();
        if fixed.len() < walls
            || fixed[..walls].iter().any(|&k| k != ParticleKind::Wall)
            || fixed[walls..].iter().any(|&k| k != ParticleKind::Solid)
        {
            return Err(StateMismatch::Walls {
                saved: fixed.iter().filter(|&&k| k == ParticleKind::Wall).count(),
                scene: walls,
            });
        }
        let phases = pl.cfg.phases.len();
        if let Some(&bad) = particles.phase.iter().find(|&&ph| ph as usize >= phases) {
            return Err(StateMismatch::Phase { index: bad, phases });
        }
        if let Some(o) = &mut pl.modules.openings {
            let saved = openings.ok_or(StateMismatch::Openings)?;
            let same = saved.inlets.len() == o.config().inlets.len()
                && saved.outlets.len() == o.config().outlets.len();
            if !same {
                return Err(StateMismatch::Openings);
            }
            o.restore(saved.clone());
        }
        self.state = State { particles, clock };
        pl.build_lists(&mut self.state.particles, false);
        pl.evaluate(&mut self.state.particles);
        pl.work.evaluated = true;
        Ok(())
    }

    /// Appends real particles between steps (each gets a fresh id). The fields, ghosts and
    /// lists are recomputed before the next step or on [`Solver::refresh_if_stale`].
    pub fn insert(&mut self, new: &[NewParticle]) -> Result<(), InsertError> {
        let cfg = &self.pipeline.cfg;
        if let Some(bad) = new.iter().find(|p| {
            p.phase as usize >= cfg.phases.len()
                || !cfg.boundaries.contains(p.pos)
                || !p.kind.participation().accelerates
        }) {
            return Err(InsertError {
                kind: bad.kind.name(),
                phase: bad.phase,
                position: [bad.pos.x as f64, bad.pos.y as f64],
            });
        }
        let p = &mut self.state.particles;
        p.clear_ghosts();
        self.pipeline.work.lists_stale = true;
        let first = p.insert(new);
        if let Some(thermal) = &self.pipeline.modules.thermal {
            // They arrive at the reference temperature (inflow sets its own later).
            let t = thermal.config().reference_temperature;
            thermal.set_temperature(p, first..first + new.len(), t);
        }
        self.pipeline.work.evaluated = false;
        Ok(())
    }

    /// Removes the real particles with the given ids between steps (ids not present are
    /// ignored; returns how many were removed). Their ids are never given out again.
    pub fn remove(&mut self, ids: &[u32]) -> usize {
        let gone: std::collections::HashSet<u32> = ids.iter().copied().collect();
        let p = &mut self.state.particles;
        p.clear_ghosts();
        self.pipeline.work.lists_stale = true;
        let removed: Vec<usize> = (0..p.n_fluid)
            .filter(|&i| gone.contains(&p.id[i]))
            .collect();
        p.remove(&removed);
        self.pipeline.work.evaluated = false;
        removed.len()
    }

    /// Recomputes ghosts, lists and fields at the current positions, if anything made them
    /// stale (an insertion, a removal, a changed set point).
    pub fn refresh_if_stale(&mut self) {
        if !self.pipeline.work.evaluated {
            self.pipeline.refresh(&mut self.state);
        }
    }

    /// Hands the controller's set points to the passes; when one that a pass reads changed,
    /// the state's evaluation is redone before the next step.
    pub fn set_set_points(&mut self, set_points: SetPoints) {
        let old = &self.pipeline.set_points;
        let heaters = set_points.heater_temperature != old.heater_temperature;
        let inlets = set_points.inlet != old.inlet;
        // Outlet pressures are read by an evaluation pass.
        let outlets = set_points.outlet != old.outlet;
        let holds_pressure = self.openings().is_some_and(Openings::holds_pressure);
        if (heaters && self.reads_heaters())
            || (inlets && self.reads_inlets())
            || (outlets && holds_pressure)
        {
            self.pipeline.work.evaluated = false;
        }
        if let Some(thermal) = &mut self.pipeline.modules.thermal {
            thermal.set_zone_temperatures(&set_points.heater_temperature);
        }
        self.pipeline.set_points = set_points;
    }

    /// The set points the passes read.
    pub fn set_points(&self) -> &SetPoints {
        &self.pipeline.set_points
    }

    /// True when some pass of this scene acts on the heater set points.
    pub fn reads_heaters(&self) -> bool {
        self.passes().iter().any(|p| p.reads_heaters())
    }

    /// True when some pass of this scene acts on the inlet set points.
    pub fn reads_inlets(&self) -> bool {
        self.openings()
            .is_some_and(|o| !o.config().inlets.is_empty())
    }

    /// The inlets and outlets with their running state, when the scene has any.
    pub fn openings(&self) -> Option<&Openings> {
        self.pipeline.modules.openings.as_ref()
    }

    /// What the openings did in the last step.
    pub fn last_openings(&self) -> OpeningsReport {
        self.pipeline.last_openings
    }

    /// The openings' running state (for checkpoints; `None` in a closed box).
    pub fn openings_state(&self) -> Option<&OpeningsState> {
        self.openings().map(Openings::state)
    }

    /// Sets the clock to `time` after a step that was shortened to end there, removing the
    /// round-off of `t + (time - t)`.
    pub fn land_on(&mut self, time: f64) {
        let clock = &mut self.state.clock;
        debug_assert!((clock.time - time).abs() <= 1e-9 * time.abs().max(1.0));
        clock.time = time;
    }

    /// Global diagnostics of the current state (sums in a fixed order: thread-independent).
    pub fn diagnostics(&self) -> Diagnostics {
        let p = &self.state.particles;
        let n = p.n_fluid;
        const CHUNK: usize = 4096;
        let chunk_sums: Vec<(f64, f64, f64, f64)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut ke, mut vmax, mut err, mut m) = (0.0, 0.0f64, 0.0f64, 0.0);
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let mass = p.mass[i] as f64;
                    let v = p.vel[i].length() as f64;
                    ke += 0.5 * mass * v * v;
                    vmax = vmax.max(v);
                    if p.kind[i] != ParticleKind::Buffer {
                        err = err.max(self.pipeline.density_error(p, i) as f64);
                    }
                    m += mass;
                }
                (ke, vmax, err, m)
            })
            .collect();
        let clock = &self.state.clock;
        let mut d = Diagnostics {
            time: clock.time,
            dt: clock.last_dt,
            step: clock.step,
            kinetic_energy: 0.0,
            max_speed: 0.0,
            max_density_error: 0.0,
            total_mass: 0.0,
            particles: n,
        };
        for (ke, vmax, err, m) in chunk_sums {
            d.kinetic_energy += ke;
            d.max_speed = d.max_speed.max(vmax);
            d.max_density_error = d.max_density_error.max(err);
            d.total_mass += m;
        }
        d
    }

    /// Thermal energy and solid mass now, when the scene has heat.
    pub fn heat_diagnostics(&self) -> Option<HeatDiagnostics> {
        let thermal = self.thermal()?;
        let p = &self.state.particles;
        let solid_mass = thermal.solid_mass(p);
        let initial = thermal.initial_solid_mass();
        Some(HeatDiagnostics {
            thermal_energy: thermal.thermal_energy(p),
            melted_mass: thermal.melted_mass(p),
            solid_mass,
            solid_fraction: if initial > 0.0 {
                solid_mass / initial
            } else {
                f64::NAN
            },
        })
    }

    /// Bytes held by all per-particle storage and neighbour lists (capacities).
    pub fn heap_bytes(&self) -> usize {
        self.state.particles.heap_bytes() + self.pipeline.heap_bytes() + self.scheme.heap_bytes()
    }
}

/// The stepper of a scheme, with empty scratch: each scheme's one line of registration.
fn integrator(scheme: Scheme) -> Box<dyn TimeScheme> {
    match scheme {
        Scheme::PredictorCorrector => Box::<predictor_corrector::PredictorCorrector>::default(),
        Scheme::DualTime => Box::new(dual_time::DualTime),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::{PI, Vec2};
    use crate::scene::Scene;

    fn coarse_droplet(cfl: Real) -> Solver {
        coarse_droplet_stepped_by(cfl, Scheme::default())
    }

    fn coarse_droplet_stepped_by(cfl: Real, scheme: Scheme) -> Solver {
        let overrides = ["numerics.dx=0.04".to_string()];
        let scene = Scene::load("config/scenes/square_droplet.toml".as_ref(), &overrides).unwrap();
        let mut built = scene.build().unwrap();
        built.config.cfl = cfl;
        built.config.substep_cfl = cfl;
        built.config.scheme = scheme;
        Solver::new(built.config, built.particles)
    }

    /// Real pairs within the support at `pos` that `list` (built earlier) does not hold.
    fn missing_pairs(list: &NeighbourList, pos: &[Vec2], support: Real) -> usize {
        let n = pos.len();
        (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i && (pos[i] - pos[j]).length() < support)
                    .filter(|&j| !list.of(i).contains(&(j as u32)))
                    .count()
            })
            .sum()
    }

    #[test]
    fn lists_are_rebuilt_when_particles_outrun_the_skin() {
        // Rows in the middle moving left and right in turn at CFL 2: in half a
        // predictor–corrector step neighbours close in by more than the skin, and the lists
        // of the step's start miss pairs. The shear is violent by design (it compresses a
        // particle by 31 % with Wendland C2 at h = 1.6 Δx): the health check's bound is
        // lifted, since the lists are what is tested. (The dual-criteria scheme's sub-steps
        // rebuild them by the same check: `keeping_the_lists_changes_no_bit`.)
        let pc = Scheme::PredictorCorrector;
        let mut solver = coarse_droplet_stepped_by(2.0, pc);
        solver.pipeline.cfg.max_density_error = 1.0;
        let n = solver.state.particles.n_fluid;
        let speed = 10.0 * solver.pipeline.max_sound_speed;
        for i in 0..n {
            let x = solver.state.particles.pos[i];
            if x.min_element() > 0.25 && x.max_element() < 0.75 {
                let row = (x.y / 0.04).floor() as i64;
                solver.state.particles.vel[i] =
                    Vec2::new(if row % 2 == 0 { speed } else { -speed }, 0.0);
            }
        }
        solver.pipeline.refresh(&mut solver.state);
        let dt = solver.stable_time_step() as Real;
        let half: Vec<Vec2> = (0..n)
            .map(|i| {
                let v = solver.state.particles.vel[i] + solver.pipeline.work.acc[i] * (0.5 * dt);
                solver.state.particles.pos[i] + v * (0.5 * dt)
            })
            .collect();
        let support = solver.pipeline.cfg.kernel.support();
        let missed = missing_pairs(solver.neighbours(), &half, support);
        assert!(missed > 0, "the test needs a step that outruns the skin");
        solver.step(None).unwrap();
        assert_eq!(solver.counters().skin_rebuilds, 1);
        // At the shipped CFL the skin holds and nothing is rebuilt.
        let mut calm = coarse_droplet_stepped_by(0.25, pc);
        for _ in 0..5 {
            calm.step(None).unwrap();
        }
        assert_eq!(calm.counters().skin_rebuilds, 0);
        assert_eq!(
            calm.counters().list_builds,
            1,
            "the first lists hold for five calm steps"
        );
    }

    fn solver_of(scene: &str, overrides: &[&str]) -> Solver {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let scene = Scene::load(scene.as_ref(), &overrides).unwrap();
        let built = scene.build().unwrap();
        Solver::new(built.config, built.particles)
    }

    /// Runs two solvers from `make`, one as it is and one that builds its lists at every
    /// step, `steps` steps each; asserts that their states are the same bit for bit while
    /// the first built fewer lists, and returns it.
    fn same_with_lists_kept(make: impl Fn() -> Solver, steps: usize) -> Solver {
        let (mut kept, mut rebuilt) = (make(), make());
        rebuilt.rebuild_lists_every_step();
        for _ in 0..steps {
            kept.step(None).unwrap();
            rebuilt.step(None).unwrap();
        }
        let bits = |s: &Solver| {
            let p = &s.state.particles;
            let n = p.n_real();
            let v2 = |v: &[Vec2]| -> Vec<u64> {
                v[..n]
                    .iter()
                    .flat_map(|x| [x.x.to_bits(), x.y.to_bits()])
                    .collect()
            };
            let r = |v: &[Real]| -> Vec<u64> { v[..n].iter().map(|x| x.to_bits()).collect() };
            (
                v2(&p.pos),
                v2(&p.vel),
                r(&p.number_density),
                r(&p.pressure),
                s.time(),
            )
        };
        assert!(
            bits(&kept) == bits(&rebuilt),
            "the kept lists changed the state"
        );
        let (k, r) = (kept.counters().list_builds, rebuilt.counters().list_builds);
        assert!(k < r, "{k} builds with the lists kept, {r} without");
        kept
    }

    /// Under the default scheme. Regression: with inlets and outlets it caught the stream's
    /// images taken by position, which a build between two passes of the openings changed
    /// (an inlet's buffer lost a tenth of its number density; `OpenSegment`).
    #[test]
    fn keeping_the_lists_changes_no_bit() {
        // Walls by mirror ghosts and surface tension.
        same_with_lists_kept(|| coarse_droplet(0.25), 30);
        // Periodic sides with the whole fluid carried across one of them: wrapped particles
        // have moved a domain's length since the lists were built.
        let overrides = ["numerics.dx=0.0004", "numerics.reorder_interval=0"];
        let pushed = || {
            let mut s = solver_of("config/scenes/bubble_set_coarse.toml", &overrides);
            let push = Vec2::new(0.1 * s.pipeline.max_sound_speed, 0.0);
            let n = s.state.particles.n_fluid;
            s.state.particles.vel[..n]
                .iter_mut()
                .for_each(|v| *v += push);
            s.pipeline.refresh(&mut s.state);
            s
        };
        let x0 = pushed().state.particles.pos.clone();
        let moved = same_with_lists_kept(pushed, 60);
        let n = moved.state.particles.n_fluid;
        let wrapped = (0..n)
            .filter(|&i| moved.state.particles.pos[i].x < x0[i].x)
            .count();
        assert!(wrapped > 0, "no particle crossed the periodic side");
        // Inlets and outlets: particles created and removed.
        same_with_lists_kept(|| solver_of("config/scenes/separator_small.toml", &[]), 40);
    }

    #[test]
    fn a_step_of_no_length_is_refused() {
        let mut solver = coarse_droplet(0.25);
        for bad in [0.0, -1e-3, f64::NAN] {
            let e = solver.step(Some(bad)).unwrap_err();
            assert!(matches!(e, SimError::BadTimeStep { .. }), "{e}");
        }
        assert_eq!(solver.step_count(), 0);
    }

    /// The gas's mean vertical velocity.
    fn gas_rise_velocity(s: &Solver) -> f64 {
        let gas = s
            .pipeline
            .cfg
            .phases
            .iter()
            .position(|ph| ph.name == "gas")
            .unwrap() as u8;
        let p = &s.state.particles;
        let (sum, count) = (0..p.n_fluid)
            .filter(|&i| p.phase[i] == gas)
            .fold((0.0, 0), |(sum, k), i| (sum + p.vel[i].y as f64, k + 1));
        sum / count as f64
    }

    /// The dual-criteria scheme takes advection steps longer than the acoustic limit, each of
    /// whole acoustic sub-steps, and the capillary limit takes the pair's mean density.
    #[test]
    fn the_dual_time_scheme_steps_at_the_flow_and_counts_its_substeps() {
        let scene = "config/scenes/hysing2.toml";
        let overrides = ["numerics.dx=0.04", "numerics.scheme=predictor_corrector"];
        let mut s = solver_of(scene, &overrides[..1]);
        let h = s.pipeline.cfg.kernel.h();
        let capillary = s
            .time_step_limits()
            .into_iter()
            .find(|l| l.name == "surface_tension");
        let expected = 0.5 * (0.5 * (1000.0 + 1.0) * h * h * h / (2.0 * PI * 1.96)).sqrt();
        assert!((capillary.unwrap().dt - expected).abs() < 1e-12 * expected);
        let mut substeps_before = 0;
        for _ in 0..5 {
            let acoustic = s
                .pipeline
                .acoustic_limit_at(
                    s.pipeline.cfg.substep_cfl,
                    s.pipeline.flow_speed(&s.state.particles),
                )
                .dt as f64;
            let report = s.step(None).unwrap();
            assert_ne!(report.limited_by, "acoustic");
            let taken = s.counters().substeps - substeps_before;
            substeps_before = s.counters().substeps;
            assert!(
                report.dt > 5.0 * acoustic,
                "{} against {acoustic}",
                report.dt
            );
            assert_eq!(
                taken,
                (report.dt / acoustic).ceil() as u64,
                "whole sub-steps"
            );
        }
        assert_eq!(s.counters().steps, 5);
        // The predictor–corrector steps at the acoustic limit and takes no sub-steps.
        let mut pc = solver_of(scene, &overrides);
        assert_eq!(pc.step(None).unwrap().limited_by, "acoustic");
        assert_eq!(pc.counters().substeps, 0);
    }

    /// Hysing's case 1, coarse, to t = 0.3 (the bubble accelerating): the dual-criteria
    /// scheme's rise velocity within 3 % of the predictor–corrector's, in a fifth of its
    /// steps or fewer.
    #[test]
    fn the_dual_time_scheme_follows_the_predictor_corrector() {
        let run = |scheme: &str| {
            let scheme = format!("numerics.scheme={scheme}");
            let mut s = solver_of("config/scenes/hysing1.toml", &["numerics.dx=0.04", &scheme]);
            while s.time() < 0.3 - 1e-12 {
                s.step(Some(0.3 - s.time())).unwrap();
            }
            (gas_rise_velocity(&s), s.counters().clone())
        };
        let (pc, pc_counters) = run("predictor_corrector");
        let (dual, dual_counters) = run("dual_time");
        assert!(pc > 0.05, "the bubble rises ({pc})");
        assert!(
            (dual / pc - 1.0).abs() < 0.03,
            "dual time {dual} against {pc}"
        );
        assert!(
            dual_counters.steps * 5 <= pc_counters.steps,
            "{dual_counters:?}"
        );
        assert!(dual_counters.substeps > dual_counters.steps);
    }
}
