//! The solver: the pass list the scene assembled, and a step of one of its schemes, each in
//! a file of its own: the dual-criteria scheme's advection step (`dual_time.rs`, the
//! default) or the predictor–corrector step (`predictor_corrector.rs`, Eqs 40–41).
//!
//! Either step starts from a state evaluated at its own positions and ends with the openings,
//! the mirror sides, the health checks and, at the new positions, the reorder by cell (every
//! few steps), ghosts and neighbour lists, and the evaluation of the new state. That last
//! evaluation is the next step's first one, so every field published, analysed or saved
//! between steps belongs to the time of the positions, at no extra cost.

use crate::real::{PI, Real, Vec2};
use crate::sph::boundary::{Boundaries, OpenSegment};
use crate::sph::eos::Tait;
use crate::sph::fields::ParticleKind;
use crate::sph::fields::{GhostMap, resize_exact};
use crate::sph::health::SimError;
use crate::sph::kernel::Kernel;
use crate::sph::neighbours::{FactorPrecision, Grid, NeighbourList, cell_order};
use crate::sph::particles::{NewParticle, Particles, PhaseProps, SavedState, StateMismatch};
use crate::sph::physics::density;
use crate::sph::physics::heat::{Thermal, ThermalConfig};
use crate::sph::physics::momentum::{self, MomentumTerms};
use crate::sph::physics::openings::{
    FluidAround, Openings, OpeningsConfig, OpeningsReport, OpeningsState,
};
use crate::sph::physics::shifting::Shifting;
use crate::sph::physics::surface_tension::{SurfaceTension, SurfaceTensionParams};
use crate::sph::physics::viscosity::{TransposeShear, ViscousForm};
use crate::sph::physics::walls::{PressureSeen, Walls};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

mod dual_time;
mod predictor_corrector;
use dual_time::ADVECTION_CFL;

/// Neighbour lists reach this fraction of the support beyond it, so that lists built at one
/// step still hold every pair within the support while no particle has moved more than half
/// of it since (checked at every half and whole step; the lists, ghosts and cell order are
/// kept until then). Every pass sees a pair beyond the support as exactly nothing, and each
/// list is in index order, so when the lists were built never changes a result.
const SKIN: Real = 0.08;

/// How a step advances the state (`numerics.scheme`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// The predictor–corrector (Eqs 40–41): every term at every step, the step the tightest
    /// limit, the acoustic one included.
    PredictorCorrector,
    /// Dual-criteria time stepping (after Zhang, Rezavand & Hu 2020, `dual_time.rs`): an
    /// advection step bounded by the flow (velocity, viscosity, surface tension, gravity,
    /// diffusion) evaluates every term once and holds the slow ones; acoustic sub-steps
    /// inside it take number density, pressure, repulsion, viscosity and the transport
    /// displacement again. The default: every validation case within a few tenths of a
    /// point of the predictor–corrector, in half its time or less (docs/validation.md).
    #[default]
    DualTime,
}

/// Everything the solver needs, resolved from a scene.
#[derive(Clone, Debug)]
pub struct SolverConfig {
    /// Smoothing kernel.
    pub kernel: Kernel,
    /// How the per-pair kernel-gradient factors are stored.
    pub pair_factors: FactorPrecision,
    /// Initial particle spacing Δx.
    pub dx: Real,
    /// Phase constants, indexed by `Particles::phase`.
    pub phases: Vec<PhaseProps>,
    /// One EOS per phase.
    pub eos: Vec<Tait>,
    /// Domain sides.
    pub boundaries: Boundaries,
    /// Momentum terms (viscosity, repulsion, gravity).
    pub momentum: MomentumTerms,
    /// Surface tension; `None` when the module is off.
    pub surface_tension: Option<SurfaceTensionParams>,
    /// Shifting module; `None` when off.
    pub shifting: Option<Shifting>,
    /// `P_b` when it moves the particles as a transport velocity; `None` otherwise.
    pub transport_background: Option<Real>,
    /// How a step advances the state.
    pub scheme: Scheme,
    /// CFL number of the acoustic limit: the predictor–corrector's step, and the step the
    /// transport-velocity displacement is measured against.
    pub cfl: Real,
    /// CFL number of the dual-criteria scheme's acoustic sub-steps.
    pub substep_cfl: Real,
    /// Characteristic velocity `U_max` (floor of the velocity in the CFL limit).
    pub characteristic_velocity: Real,
    /// Wall particles' settings (empty without `[[wall]]`).
    pub walls: Walls,
    /// The thermal module (conduction, heater zones, melting, buoyancy); `None` when off:
    /// then there is no temperature column and no thermal pass.
    pub heat: Option<ThermalConfig>,
    /// Stop when `|ρ/ρ0 - 1|` exceeds this.
    pub max_density_error: Real,
    /// Reorder particles by cell every this many steps (0: never).
    pub reorder_interval: u64,
    /// Inlets and outlets; `None` in a closed box.
    pub openings: Option<OpeningsConfig>,
}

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

/// The controller's set points as the passes read them, in the scene's heater-zone and
/// inlet name order (the embedding layer keeps the commands and ramps that move them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SetPoints {
    /// Heater zone temperatures in K.
    pub heater_temperature: Vec<f64>,
    /// Inlet states.
    pub inlet: Vec<InletSetPoint>,
    /// Outlet states.
    pub outlet: Vec<OutletSetPoint>,
}

/// One inlet's set point.
pub use crate::sph::physics::openings::InflowSetPoint as InletSetPoint;
/// One outlet's set point.
pub use crate::sph::physics::openings::OutletSetPoint;

/// One bound on the time step, named after the module that imposes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeStepLimit {
    /// `"acoustic"` (CFL on sound and flow speed), `"advection"` (on the flow speed alone,
    /// the dual-criteria scheme's step), `"gravity"`, `"surface_tension"`, `"viscosity"`,
    /// `"diffusion"`.
    pub name: &'static str,
    /// The largest step it allows.
    pub dt: Real,
}

/// The named stages of a step, each with its own time counter. The evaluation passes run in
/// the order the scene's modules gave them ([`Solver::passes`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// Reorder by cell, ghosts and neighbour lists.
    Neighbours,
    /// Number density `σ_i = Σ_j W_ij` (Eq 3).
    NumberDensity,
    /// Pressure from the Tait EOS.
    Eos,
    /// Wall particles' pressure, density and velocity from the fluid around them.
    WallState,
    /// EOS state copied to the ghosts.
    GhostState,
    /// Surface tension: colour gradient and normals.
    Normals,
    /// Surface tension: curvature.
    Curvature,
    /// The fused momentum loop: pressure, viscosity, repulsion, surface tension, gravity
    /// (with the dual-criteria scheme, surface tension and gravity, held).
    Momentum,
    /// The dual-criteria scheme: pressure, repulsion and viscosity, at every acoustic
    /// sub-step.
    AcousticForce,
    /// The `∇μ·(∇v)ᵀ` viscous interface term.
    TransposeShear,
    /// Heat: temperature, liquid fraction and conductivity from the enthalpy; walls, sides
    /// and heater zones' ghosts from what holds them.
    Temperature,
    /// Heat: Boussinesq buoyancy `-β (T - T_ref) g`.
    Buoyancy,
    /// Heat: the enthalpy rate by conduction.
    Conduction,
    /// Inlets and outlets: buffers' pressures, held or extrapolated with the head.
    BufferPressure,
    /// Inlets and outlets: buffers held, particles created and removed.
    Openings,
    /// Heat: solid particles that have fully melted become fluid.
    Melting,
    /// Particle shifting.
    Shifting,
    /// The background pressure's transport-velocity displacement.
    TransportVelocity,
    /// Predictor and corrector updates.
    Integrate,
    /// Health checks of the new state.
    Health,
}

impl Pass {
    /// True when the pass reads the heater set points.
    pub fn reads_heaters(self) -> bool {
        self == Pass::Temperature
    }

    /// Every stage, in counter order.
    pub const ALL: [Pass; 20] = [
        Pass::Neighbours,
        Pass::NumberDensity,
        Pass::Eos,
        Pass::WallState,
        Pass::GhostState,
        Pass::Normals,
        Pass::Curvature,
        Pass::Momentum,
        Pass::AcousticForce,
        Pass::TransposeShear,
        Pass::Temperature,
        Pass::Buoyancy,
        Pass::Conduction,
        Pass::BufferPressure,
        Pass::Openings,
        Pass::Melting,
        Pass::Shifting,
        Pass::TransportVelocity,
        Pass::Integrate,
        Pass::Health,
    ];

    /// Name in summaries and benchmarks.
    pub fn name(self) -> &'static str {
        match self {
            Pass::Neighbours => "neighbours",
            Pass::NumberDensity => "number_density",
            Pass::Eos => "eos",
            Pass::WallState => "wall_state",
            Pass::GhostState => "ghost_state",
            Pass::Normals => "normals",
            Pass::Curvature => "curvature",
            Pass::Momentum => "momentum",
            Pass::AcousticForce => "acoustic_force",
            Pass::TransposeShear => "transpose_shear",
            Pass::Temperature => "temperature",
            Pass::Buoyancy => "buoyancy",
            Pass::Conduction => "conduction",
            Pass::BufferPressure => "buffer_pressure",
            Pass::Openings => "openings",
            Pass::Melting => "melting",
            Pass::Shifting => "shifting",
            Pass::TransportVelocity => "transport_velocity",
            Pass::Integrate => "integrate",
            Pass::Health => "health",
        }
    }
}

/// Where a run stands: with the particles, all a checkpoint needs of the solver.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    /// Simulation time.
    pub time: f64,
    /// Steps taken (advection steps with the dual-criteria scheme).
    pub step: u64,
    /// The last step's length.
    pub last_dt: f64,
    /// The dual-criteria scheme's acoustic sub-steps taken (0 with the predictor–corrector).
    pub substeps: u64,
}

/// Time spent in each stage, and how often the neighbour lists were built (in the spirit of
/// rapier's counters). Wall-clock time: for shares and profiles, not for results.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counters {
    /// Steps counted (advection steps with the dual-criteria scheme).
    pub steps: u64,
    /// The dual-criteria scheme's acoustic sub-steps (0 with the predictor–corrector).
    pub substeps: u64,
    /// Neighbour-list builds (when particles outran the skin, the particle set changed or
    /// the cell order was due).
    pub list_builds: u64,
    /// Rebuilds at the half step because particles moved further than the skin allows.
    pub skin_rebuilds: u64,
    /// Evaluations of the pass list (two per step: at the half step and at the new
    /// positions; one more when a change of particles or set points made the state stale).
    pub evaluations: u64,
    /// Fluid particles turned back at a mirror side they had crossed.
    pub mirror_reflections: u64,
    time: [Duration; Pass::ALL.len()],
}

impl Counters {
    /// Time spent in `pass`.
    pub fn time(&self, pass: Pass) -> Duration {
        self.time[pass as usize]
    }

    /// Time of every stage that ran, with its share of the total, largest first.
    pub fn shares(&self) -> Vec<(Pass, Duration, f64)> {
        let total: f64 = self.time.iter().map(Duration::as_secs_f64).sum();
        let mut shares: Vec<_> = Pass::ALL
            .iter()
            .map(|&p| (p, self.time(p)))
            .filter(|(_, t)| !t.is_zero())
            .map(|(p, t)| (p, t, t.as_secs_f64() / total.max(f64::MIN_POSITIVE)))
            .collect();
        shares.sort_by(|a, b| b.2.total_cmp(&a.2));
        shares
    }

    /// One line: each stage's share of the step time, largest first
    /// (`momentum 41.2 %, neighbours 22.0 %, ...`), and the skin rebuilds if any.
    pub fn summary(&self) -> String {
        let mut line: Vec<String> = self
            .shares()
            .iter()
            .map(|(p, _, share)| format!("{} {:.1} %", p.name(), 100.0 * share))
            .collect();
        if self.substeps > 0 {
            let per_step = self.substeps as f64 / self.steps.max(1) as f64;
            line.push(format!(
                "{} acoustic sub-steps in {} advection steps ({per_step:.1} a step)",
                self.substeps, self.steps
            ));
        }
        if self.skin_rebuilds > 0 {
            line.push(format!("{} skin rebuilds", self.skin_rebuilds));
        }
        if self.mirror_reflections > 0 {
            let n = self.mirror_reflections;
            line.push(format!("{n} particles reflected at mirror sides"));
        }
        line.join(", ")
    }

    fn add(&mut self, pass: Pass, since: Instant) {
        self.time[pass as usize] += since.elapsed();
    }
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

/// The two-phase WCSPH solver.
pub struct Solver {
    cfg: SolverConfig,
    particles: Particles,
    neighbours: NeighbourList,
    ghost_maps: Vec<GhostMap>,
    /// The evaluation passes, in order, as the scene's modules gave them.
    passes: Vec<Pass>,
    surface_tension: Option<SurfaceTension>,
    /// What walls and ghosts show each phase, with wall particles and two or more phases.
    walls_by_phase: Option<PressureSeen>,
    /// The `∇μ·(∇v)ᵀ` term, when the viscous form asks for it.
    transpose: Option<TransposeShear>,
    /// The thermal module, when the scene has heat.
    thermal: Option<Thermal>,
    /// This step's transport-velocity displacement, when `P_b` acts through the advection.
    transport: Option<Vec<Vec2>>,
    acc: Vec<Vec2>,
    /// The fluid run's positions when the lists were last built.
    list_pos: Vec<Vec2>,
    /// True when the particle set changed since the lists were built (inserted, removed,
    /// melted, created or removed at an opening): they must be built again.
    lists_stale: bool,
    /// Build the lists at every refresh (to show that keeping them changes nothing).
    always_rebuild: bool,
    pos0: Vec<Vec2>,
    vel0: Vec<Vec2>,
    order: Vec<u32>,
    order_counts: Vec<u32>,
    time: f64,
    step: u64,
    /// Acoustic sub-steps since the run started (resumed runs included, as `step`).
    substeps: u64,
    last_dt: f64,
    last_limit: &'static str,
    /// The limits that do not depend on the state.
    fixed_limits: Vec<TimeStepLimit>,
    max_sound_speed: Real,
    /// True while the fields, ghosts and lists belong to the current positions (the last
    /// evaluation is then the next step's first).
    evaluated: bool,
    set_points: SetPoints,
    counters: Counters,
    /// Inlets and outlets with their running state, when the scene has any.
    openings: Option<Openings>,
    /// The dual-criteria scheme's pressure, repulsion and viscous accelerations of the fluid
    /// run at the last acoustic sub-step; `None` with the predictor–corrector.
    acoustic_acc: Option<Vec<Vec2>>,
    /// The openings' segments, where the sides' ghosts continue the stream.
    open_segments: Vec<OpenSegment>,
    last_openings: OpeningsReport,
}

impl Solver {
    /// A solver over the given initial particles.
    pub fn new(mut cfg: SolverConfig, mut particles: Particles) -> Self {
        let surface_tension = cfg
            .surface_tension
            .as_ref()
            .map(|s| SurfaceTension::new(&s.sigma, cfg.kernel.h(), s.curvature, &mut particles));
        let max_sound_speed = cfg
            .phases
            .iter()
            .map(|p| p.sound_speed)
            .fold(0.0, Real::max);
        let transpose = cfg
            .momentum
            .viscosity
            .as_ref()
            .filter(|v| v.form() == ViscousForm::LaplacianWithTranspose)
            .map(|_| TransposeShear::for_phases(&cfg.phases));
        let transport = cfg.transport_background.map(|_| Vec::new());
        assert!(
            cfg.walls.len() <= particles.n_wall,
            "one wall setting per wall particle (solids follow the walls)"
        );
        let (boundaries, h) = (cfg.boundaries, cfg.kernel.h());
        let thermal = cfg
            .heat
            .as_mut()
            .map(|heat| Thermal::new(heat, boundaries, h, &mut particles));
        let fixed_limits = fixed_time_step_limits(&cfg, thermal.as_ref());
        let mut openings = cfg.openings.clone().map(Openings::new);
        let open_segments = cfg
            .openings
            .as_ref()
            .map_or_else(Vec::new, OpeningsConfig::open_segments);
        if let Some(o) = &mut openings {
            o.claim_initial_buffers(&mut particles);
        }
        let walls_by_phase = (particles.n_wall > 0 && cfg.phases.len() > 1)
            .then(|| PressureSeen::new(cfg.phases.iter().map(|ph| ph.rest_density).collect()));
        let mut passes = vec![Pass::NumberDensity, Pass::Eos];
        if openings.is_some() {
            passes.push(Pass::BufferPressure);
        }
        if particles.n_wall > 0 {
            passes.push(Pass::WallState);
        }
        passes.push(Pass::GhostState);
        if thermal.is_some() {
            passes.push(Pass::Temperature);
        }
        if surface_tension.is_some() {
            passes.extend([Pass::Normals, Pass::Curvature]);
        }
        passes.push(Pass::Momentum);
        if transpose.is_some() {
            passes.push(Pass::TransposeShear);
        }
        if let Some(heat) = &cfg.heat {
            if heat.buoyant() && cfg.momentum.gravity != Vec2::ZERO {
                passes.push(Pass::Buoyancy);
            }
            passes.push(Pass::Conduction);
        }
        let acoustic_acc = (cfg.scheme == Scheme::DualTime).then(Vec::new);
        let mut set_points = SetPoints::default();
        if let Some(o) = &openings {
            (set_points.inlet, set_points.outlet) = o.initial_set_points();
        }
        let pair_factors = cfg.pair_factors;
        let mut solver = Solver {
            cfg,
            particles,
            neighbours: NeighbourList::with_precision(pair_factors),
            ghost_maps: Vec::new(),
            passes,
            surface_tension,
            walls_by_phase,
            transpose,
            thermal,
            transport,
            acc: Vec::new(),
            list_pos: Vec::new(),
            lists_stale: true,
            always_rebuild: false,
            pos0: Vec::new(),
            vel0: Vec::new(),
            order: Vec::new(),
            order_counts: Vec::new(),
            time: 0.0,
            step: 0,
            substeps: 0,
            last_dt: 0.0,
            last_limit: "",
            fixed_limits,
            max_sound_speed,
            evaluated: false,
            set_points,
            counters: Counters::default(),
            open_segments,
            openings,
            acoustic_acc,
            last_openings: OpeningsReport::default(),
        };
        // Initial pressures, so the first outputs and dt are meaningful.
        solver.refresh();
        if solver.cfg.walls.any_summed() {
            let p = &mut solver.particles;
            let cfg = &solver.cfg;
            let gravity = cfg.momentum.gravity;
            cfg.walls
                .weigh_summed(p, &solver.neighbours, &cfg.kernel, &cfg.eos, gravity);
            solver.evaluate();
        }
        solver
    }

    /// Builds the neighbour lists again at every step instead of keeping them while the
    /// skin allows: the results are the same bit for bit (tested), only slower.
    pub fn rebuild_lists_every_step(&mut self) {
        self.always_rebuild = true;
    }

    /// Configuration in use.
    pub fn config(&self) -> &SolverConfig {
        &self.cfg
    }

    /// Particle state (real particles first, then the current ghosts).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The evaluation passes, in the order they run.
    pub fn passes(&self) -> &[Pass] {
        &self.passes
    }

    /// Time per stage and neighbour-list builds so far.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The surface-tension module, when it is on (its fields are in the particles).
    pub fn surface_tension(&self) -> Option<&SurfaceTension> {
        self.surface_tension.as_ref()
    }

    /// The thermal module, when the scene has heat (its fields are in the particles).
    pub fn thermal(&self) -> Option<&Thermal> {
        self.thermal.as_ref()
    }

    /// Heat flow from each heater zone into the fluid and solids now, in W per metre of
    /// depth (empty without heat).
    pub fn zone_heat_flows(&self) -> Vec<f64> {
        self.thermal.as_ref().map_or_else(Vec::new, |t| {
            t.zone_heat_flows(&self.particles, &self.neighbours)
        })
    }

    /// Per heater zone, `[wall, fluid]` temperatures measured from the particles (see
    /// [`Thermal::zone_measured_temperatures`]; empty without heat).
    pub fn zone_measured_temperatures(&self) -> Vec<[f64; 2]> {
        self.thermal.as_ref().map_or_else(Vec::new, |t| {
            t.zone_measured_temperatures(&self.particles, &self.neighbours, &self.ghost_maps)
        })
    }

    /// Current neighbour lists (for analysis that wants to reuse them).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Simulation time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Acoustic sub-steps since the run started, resumed runs included (0 with the
    /// predictor–corrector).
    pub fn substep_count(&self) -> u64 {
        self.substeps
    }

    /// The limit that set the last step's length (`""` before the first step).
    pub fn last_limit(&self) -> &'static str {
        self.last_limit
    }

    /// Density `ρ_i = m_i σ_i` of particle `i`.
    pub fn density(&self, i: usize) -> Real {
        self.particles.density(i)
    }

    /// Every bound on the next step: the flow's CFL limit of the current state (acoustic,
    /// or with the dual-criteria scheme the advection limit), then the fixed ones.
    pub fn time_step_limits(&self) -> Vec<TimeStepLimit> {
        let u = self.flow_speed();
        let flow = match self.cfg.scheme {
            Scheme::PredictorCorrector => self.acoustic_limit(u),
            Scheme::DualTime => TimeStepLimit {
                name: "advection",
                dt: ADVECTION_CFL * self.cfg.kernel.h() / u,
            },
        };
        std::iter::once(flow)
            .chain(self.fixed_limits.iter().copied())
            .collect()
    }

    /// The acoustic CFL limit at flow speed `u` (at `numerics.cfl`).
    fn acoustic_limit(&self, u: Real) -> TimeStepLimit {
        self.acoustic_limit_at(self.cfg.cfl, u)
    }

    /// The predictor–corrector's stable step at flow speed `u`: the tightest of the acoustic
    /// limit at `numerics.cfl` and the fixed ones.
    fn predictor_corrector_step(&self, u: Real) -> Real {
        let limits = self.fixed_limits.iter().map(|l| l.dt);
        limits.fold(self.acoustic_limit(u).dt, Real::min)
    }

    /// The acoustic limit at CFL number `cfl` and flow speed `u`.
    fn acoustic_limit_at(&self, cfl: Real, u: Real) -> TimeStepLimit {
        TimeStepLimit {
            name: "acoustic",
            dt: cfl * self.cfg.kernel.h() / (self.max_sound_speed + u),
        }
    }

    /// The flow speed of the CFL limits: the fastest particle, at least `U_max`.
    fn flow_speed(&self) -> Real {
        self.cfg.characteristic_velocity.max(self.max_speed())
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

    fn max_speed(&self) -> Real {
        self.particles.vel[..self.particles.n_fluid]
            .par_iter()
            .map(|v| v.length())
            .reduce(|| 0.0, Real::max)
    }

    /// Advances by the stable step, or by `max_dt` if that is shorter (to land on a time).
    /// A `max_dt` that is not positive is an error.
    pub fn step(&mut self, max_dt: Option<f64>) -> Result<StepReport, SimError> {
        let (mut dt, mut limited_by) = self.tightest_limit();
        if let Some(m) = max_dt {
            if m.is_nan() || m <= 0.0 {
                return Err(SimError::BadTimeStep {
                    step: self.step,
                    time: self.time,
                    dt: m,
                });
            }
            if m < dt {
                (dt, limited_by) = (m, "target");
            }
        }
        let dt_r = dt as Real;
        if !self.evaluated {
            self.refresh(); // a^n at (r^n, v^n)
        }
        match self.cfg.scheme {
            Scheme::PredictorCorrector => self.predict_and_correct(dt_r),
            Scheme::DualTime => self.advect_in_acoustic_substeps(dt_r),
        }

        self.time += dt;
        self.step += 1;
        self.last_dt = dt;
        self.last_limit = limited_by;
        self.counters.steps += 1;
        self.pass_openings(dt);
        self.reflect_at_mirrors();
        self.check_kinematics()?;
        self.melt();
        self.refresh();
        self.check_fields()?;
        Ok(StepReport {
            dt,
            time: self.time,
            step: self.step,
            limited_by,
        })
    }

    /// Inflow and outflow of the step just taken: particles created at inlets, removed at
    /// outlets, and buffers that change sides (before the domain check and the rebuild).
    fn pass_openings(&mut self, dt: f64) {
        let Some(openings) = &mut self.openings else {
            return;
        };
        let started = Instant::now();
        let before = self.particles.n_fluid;
        let (inflow, outflow) =
            openings.ramped(&self.set_points.inlet, &self.set_points.outlet, self.time);
        let report = openings.advance(&mut self.particles, &inflow, &outflow, dt);
        if report.created + report.removed > 0 {
            self.lists_stale = true;
        }
        if report.created > 0
            && let Some(thermal) = &self.thermal
        {
            // They arrive at the reference temperature (an inlet temperature comes later).
            let n = self.particles.n_fluid;
            let t = thermal.config().reference_temperature;
            thermal.set_temperature(&mut self.particles, n - report.created..n, t);
        }
        debug_assert_eq!(
            self.particles.n_fluid,
            before + report.created - report.removed
        );
        self.last_openings = report;
        self.counters.add(Pass::Openings, started);
    }

    /// Turns back fluid particles that crossed a mirror side within the kernel's reach
    /// (after the openings took those leaving through an outlet).
    fn reflect_at_mirrors(&mut self) {
        let started = Instant::now();
        let n = self.particles.n_fluid;
        let p = &mut self.particles;
        let reflected = self.cfg.boundaries.reflect_at_mirrors(
            &mut p.pos[..n],
            &mut p.vel[..n],
            self.cfg.kernel.h(),
        );
        if reflected > 0 {
            if self.counters.mirror_reflections == 0 {
                tracing::warn!(
                    "t = {:.6} s: a particle crossed a mirror side and was reflected back \
                     (counted in the run summary)",
                    self.time
                );
            }
            self.counters.mirror_reflections += reflected as u64;
        }
        self.counters.add(Pass::Integrate, started);
    }

    /// Solid particles that have fully melted join the fluid (before the lists are rebuilt
    /// on the new layout).
    fn melt(&mut self) {
        let Some(thermal) = &self.thermal else { return };
        if !thermal.config().melts() {
            return;
        }
        let started = Instant::now();
        let melted = thermal.melted(&self.particles);
        if !melted.is_empty() {
            self.particles.clear_ghosts();
            self.lists_stale = true;
            self.particles.melt(&melted);
            tracing::debug!(
                "t = {:.6} s: {} solid particles melted",
                self.time,
                melted.len()
            );
        }
        self.counters.add(Pass::Melting, started);
    }

    /// True while the lists and ghosts are of the current particle set: nothing was inserted,
    /// removed or melted since they were built, and nothing cleared the ghosts (an opening
    /// does when a particle changes kind).
    fn lists_fit(&self) -> bool {
        let p = &self.particles;
        !self.lists_stale
            && p.len() == p.n_real() + self.ghost_maps.len()
            && self.list_pos.len() == p.n_fluid
            && self.neighbours.n_query() == p.n_real()
    }

    /// True when two particles may have closed by more than the skin since the lists were
    /// built (each moved at most the largest displacement; a particle brought back across a
    /// periodic side moved by the domain's length).
    fn skin_exceeded(&self) -> bool {
        let n = self.particles.n_fluid;
        debug_assert_eq!(self.list_pos.len(), n, "the lists are of this particle set");
        let largest = (&self.particles.pos[..n], &self.list_pos[..])
            .into_par_iter()
            .map(|(x, x0)| (*x - *x0).length())
            .reduce(|| 0.0, Real::max);
        2.0 * largest > SKIN * self.cfg.kernel.support()
    }

    /// With the particles, all a checkpoint needs of the solver.
    pub fn clock(&self) -> Clock {
        Clock {
            time: self.time,
            step: self.step,
            last_dt: self.last_dt,
            substeps: self.substeps,
        }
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
        let mut particles = self.particles.clone();
        particles.restore_state(saved)?;
        // The walls come first in the fixed range, then the solids that have not melted.
        let fixed = &particles.kind[particles.n_fluid..particles.n_real()];
        let walls = self.cfg.walls.len();
        if fixed.len() < walls
            || fixed[..walls].iter().any(|&k| k != ParticleKind::Wall)
            || fixed[walls..].iter().any(|&k| k != ParticleKind::Solid)
        {
            return Err(StateMismatch::Walls {
                saved: fixed.iter().filter(|&&k| k == ParticleKind::Wall).count(),
                scene: walls,
            });
        }
        if let Some(&bad) = particles
            .phase
            .iter()
            .find(|&&ph| ph as usize >= self.cfg.phases.len())
        {
            return Err(StateMismatch::Phase {
                index: bad,
                phases: self.cfg.phases.len(),
            });
        }
        if let Some(o) = &mut self.openings {
            let saved = openings.ok_or(StateMismatch::Openings)?;
            let same = saved.inlets.len() == o.config().inlets.len()
                && saved.outlets.len() == o.config().outlets.len();
            if !same {
                return Err(StateMismatch::Openings);
            }
            o.restore(saved.clone());
        }
        self.particles = particles;
        (self.time, self.step, self.last_dt) = (clock.time, clock.step, clock.last_dt);
        self.substeps = clock.substeps;
        self.build_lists(false);
        self.evaluate();
        self.evaluated = true;
        Ok(())
    }

    /// Appends real particles between steps (each gets a fresh id). The fields, ghosts and
    /// lists are recomputed before the next step or on [`Solver::refresh`].
    pub fn insert(&mut self, new: &[NewParticle]) -> Result<(), InsertError> {
        if let Some(bad) = new.iter().find(|p| {
            p.phase as usize >= self.cfg.phases.len()
                || !self.cfg.boundaries.contains(p.pos)
                || !p.kind.participation().accelerates
        }) {
            return Err(InsertError {
                kind: bad.kind.name(),
                phase: bad.phase,
                position: [bad.pos.x as f64, bad.pos.y as f64],
            });
        }
        self.particles.clear_ghosts();
        self.lists_stale = true;
        let first = self.particles.insert(new);
        if let Some(thermal) = &self.thermal {
            // They arrive at the reference temperature (inflow sets its own later).
            let t = thermal.config().reference_temperature;
            thermal.set_temperature(&mut self.particles, first..first + new.len(), t);
        }
        self.evaluated = false;
        Ok(())
    }

    /// Removes the real particles with the given ids between steps (ids not present are
    /// ignored; returns how many were removed). Their ids are never given out again.
    pub fn remove(&mut self, ids: &[u32]) -> usize {
        let gone: std::collections::HashSet<u32> = ids.iter().copied().collect();
        self.particles.clear_ghosts();
        self.lists_stale = true;
        let removed: Vec<usize> = (0..self.particles.n_fluid)
            .filter(|&i| gone.contains(&self.particles.id[i]))
            .collect();
        self.particles.remove(&removed);
        self.evaluated = false;
        removed.len()
    }

    /// Recomputes ghosts, lists and fields at the current positions, if anything made them
    /// stale (an insertion, a removal, a changed set point).
    pub fn refresh_if_stale(&mut self) {
        if !self.evaluated {
            self.refresh();
        }
    }

    /// Hands the controller's set points to the passes; when one that a pass reads changed,
    /// the state's evaluation is redone before the next step.
    pub fn set_set_points(&mut self, set_points: SetPoints) {
        let heaters = set_points.heater_temperature != self.set_points.heater_temperature;
        let inlets = set_points.inlet != self.set_points.inlet;
        // Outlet pressures are read by an evaluation pass.
        let outlets = set_points.outlet != self.set_points.outlet;
        if (heaters && self.reads_heaters())
            || (inlets && self.reads_inlets())
            || (outlets && self.openings.as_ref().is_some_and(Openings::holds_pressure))
        {
            self.evaluated = false;
        }
        if let Some(thermal) = &mut self.thermal {
            thermal.set_zone_temperatures(&set_points.heater_temperature);
        }
        self.set_points = set_points;
    }

    /// The set points the passes read.
    pub fn set_points(&self) -> &SetPoints {
        &self.set_points
    }

    /// True when some pass of this scene acts on the heater set points.
    pub fn reads_heaters(&self) -> bool {
        self.passes.iter().any(|p| p.reads_heaters())
    }

    /// True when some pass of this scene acts on the inlet set points.
    pub fn reads_inlets(&self) -> bool {
        self.openings
            .as_ref()
            .is_some_and(|o| !o.config().inlets.is_empty())
    }

    /// The inlets and outlets with their running state, when the scene has any.
    pub fn openings(&self) -> Option<&Openings> {
        self.openings.as_ref()
    }

    /// What the openings did in the last step.
    pub fn last_openings(&self) -> OpeningsReport {
        self.last_openings
    }

    /// The openings' running state (for checkpoints; `None` in a closed box).
    pub fn openings_state(&self) -> Option<&OpeningsState> {
        self.openings.as_ref().map(Openings::state)
    }

    /// Sets the clock to `time` after a step that was shortened to end there, removing the
    /// round-off of `t + (time - t)`.
    pub fn land_on(&mut self, time: f64) {
        debug_assert!((self.time - time).abs() <= 1e-9 * time.abs().max(1.0));
        self.time = time;
    }

    /// Reorder (when due), ghosts and lists when they must be built again, and one
    /// evaluation at the current positions. The reorder's steps are fixed (every
    /// `reorder_interval`), so a run resumed from a checkpoint reorders where it did.
    fn refresh(&mut self) {
        let due =
            self.cfg.reorder_interval > 0 && self.step.is_multiple_of(self.cfg.reorder_interval);
        if due || !self.lists_fit() || self.always_rebuild || self.skin_exceeded() {
            self.build_lists(due);
        } else {
            let started = Instant::now();
            self.particles.refresh_ghosts(&self.ghost_maps);
            self.counters.add(Pass::Neighbours, started);
        }
        self.evaluate();
        self.evaluated = true;
    }

    /// Reorders (when asked), makes ghosts and builds neighbour lists.
    fn build_lists(&mut self, reorder: bool) {
        let started = Instant::now();
        let support = self.cfg.kernel.support();
        let reach = support * (1.0 + SKIN);
        let b = self.cfg.boundaries;
        let margin = Vec2::splat(reach);
        if reorder {
            self.particles.clear_ghosts();
            let grid = Grid::new(b.lo - margin, b.hi + margin, reach);
            cell_order(
                &self.particles.pos[..self.particles.n_fluid],
                &grid,
                &mut self.order,
                &mut self.order_counts,
            );
            self.particles.permute(&self.order);
        }
        b.make_ghosts(
            &mut self.particles,
            reach,
            &self.open_segments,
            &mut self.ghost_maps,
        );
        let n = self.particles.n_fluid;
        let queries = self.particles.n_real(); // walls need their fluid neighbours too
        self.neighbours.build(
            &self.particles.pos,
            queries,
            reach,
            b.lo - margin,
            b.hi + margin,
        );
        resize_exact(&mut self.acc, n, Vec2::ZERO);
        resize_exact(&mut self.list_pos, n, Vec2::ZERO);
        self.list_pos.copy_from_slice(&self.particles.pos[..n]);
        self.lists_stale = false;
        self.counters.list_builds += 1;
        self.counters.add(Pass::Neighbours, started);
    }

    /// One evaluation of the pass list at the current positions and velocities.
    fn evaluate(&mut self) {
        self.counters.evaluations += 1;
        for k in 0..self.passes.len() {
            let pass = self.passes[k];
            let started = Instant::now();
            self.run(pass);
            self.counters.add(pass, started);
        }
        if self.openings.is_some() {
            let started = Instant::now();
            let p = &self.particles;
            hold_buffers(&p.kind[..p.n_fluid], &mut self.acc);
            self.counters.add(Pass::Openings, started);
        }
    }

    /// Runs one evaluation pass.
    fn run(&mut self, pass: Pass) {
        let n = self.particles.n_fluid;
        let p = &mut self.particles;
        match pass {
            Pass::NumberDensity => density::number_density(
                &p.pos,
                &mut self.neighbours,
                &self.cfg.kernel,
                &mut p.number_density[..p.n_fluid + p.n_wall],
            ),
            Pass::WallState => self.cfg.walls.update(
                p,
                &self.neighbours,
                &self.cfg.kernel,
                &self.cfg.eos,
                self.cfg.momentum.gravity,
                self.walls_by_phase.as_mut(),
            ),
            Pass::Eos => {
                let eos = &self.cfg.eos;
                (
                    &mut p.pressure[..n],
                    &p.number_density[..n],
                    &p.phase[..n],
                    &p.mass[..n],
                )
                    .into_par_iter()
                    .for_each(|(pressure, sigma, phase, mass)| {
                        *pressure = eos[*phase as usize].pressure(mass * sigma);
                    });
            }
            Pass::GhostState => {
                let m = &self.cfg.momentum;
                let hydrostatic = m.hydrostatic_ghosts.then_some(m.gravity);
                p.refresh_ghost_eos(&self.ghost_maps, hydrostatic);
                if p.n_wall > 0 {
                    // Walls' velocities were just set: their ghosts follow.
                    p.refresh_ghost_kinematics(&self.ghost_maps);
                }
                if let Some(seen) = &mut self.walls_by_phase {
                    seen.refresh_ghosts(p, &self.ghost_maps, hydrostatic);
                }
            }
            Pass::Normals => {
                let st = self
                    .surface_tension
                    .as_mut()
                    .expect("normals need the module");
                st.compute_normals(p, &self.neighbours, &self.ghost_maps);
            }
            Pass::Curvature => {
                let st = self
                    .surface_tension
                    .as_ref()
                    .expect("curvature needs the module");
                st.compute_curvature(p, &self.neighbours);
            }
            Pass::Momentum if self.acoustic_acc.is_some() => momentum::slow_accelerations(
                p,
                &self.neighbours,
                &self.cfg.kernel,
                &self.cfg.momentum,
                self.surface_tension.as_ref().map(|st| st.force(p)),
                &mut self.acc,
            ),
            Pass::Momentum => momentum::accelerations(
                p,
                &self.neighbours,
                &self.cfg.kernel,
                &self.cfg.momentum,
                self.surface_tension.as_ref().map(|st| st.force(p)),
                self.walls_by_phase.as_ref(),
                &mut self.acc,
            ),
            Pass::AcousticForce => {
                let acoustic = self
                    .acoustic_acc
                    .as_mut()
                    .expect("the dual-criteria scheme");
                resize_exact(acoustic, n, Vec2::ZERO);
                let ordering = self.transport.as_mut().map(|sums| {
                    resize_exact(sums, n, Vec2::ZERO);
                    &mut sums[..]
                });
                momentum::acoustic_accelerations(
                    p,
                    &self.neighbours,
                    &self.cfg.kernel,
                    &self.cfg.momentum,
                    self.walls_by_phase.as_ref(),
                    acoustic,
                    ordering,
                );
                if self.openings.is_some() {
                    hold_buffers(&p.kind[..n], acoustic);
                }
            }
            Pass::TransposeShear => {
                let transpose = self.transpose.as_mut().expect("the term is on");
                transpose.compute(p, &self.neighbours);
                (&mut self.acc[..], &transpose.force[..])
                    .into_par_iter()
                    .zip((&p.number_density[..n], &p.mass[..n]))
                    .for_each(|((a, f), (sigma, mass))| *a += *f / (mass * sigma));
            }
            Pass::Temperature => {
                let thermal = self.thermal.as_mut().expect("the module is on");
                thermal.update_temperatures(p, &self.ghost_maps);
            }
            Pass::Buoyancy => {
                let thermal = self.thermal.as_ref().expect("the module is on");
                thermal.add_buoyancy(p, self.cfg.momentum.gravity, &mut self.acc);
            }
            Pass::Conduction => {
                let thermal = self.thermal.as_mut().expect("the module is on");
                thermal.conduct(p, &self.neighbours);
            }
            Pass::BufferPressure => {
                let openings = self.openings.as_ref().expect("openings are on");
                let fluid = FluidAround {
                    neighbours: &self.neighbours,
                    kernel: &self.cfg.kernel,
                };
                openings.set_buffer_pressure(p, &fluid, &self.set_points.outlet);
            }
            Pass::Neighbours
            | Pass::Openings
            | Pass::Melting
            | Pass::Shifting
            | Pass::TransportVelocity
            | Pass::Integrate
            | Pass::Health => {
                unreachable!("{} is a step stage, not an evaluation pass", pass.name())
            }
        }
    }

    /// Positions and velocities finite and inside the domain (before lists are built on
    /// them).
    fn check_kinematics(&mut self) -> Result<(), SimError> {
        let started = Instant::now();
        let p = &self.particles;
        let boundaries = &self.cfg.boundaries;
        let bad = (0..p.n_fluid).into_par_iter().find_first(|&i| {
            !p.pos[i].is_finite() || !p.vel[i].is_finite() || !boundaries.contains(p.pos[i])
        });
        self.counters.add(Pass::Health, started);
        let Some(i) = bad else { return Ok(()) };
        let (step, time, id) = (self.step, self.time, p.id[i]);
        let (x, v) = (p.pos[i], p.vel[i]);
        Err(if !x.is_finite() {
            self.non_finite(i, "position", format!("{x}"))
        } else if !v.is_finite() {
            self.non_finite(i, "velocity", format!("{v}"))
        } else {
            SimError::LeftDomain {
                step,
                time,
                id,
                x: x.x as f64,
                y: x.y as f64,
            }
        })
    }

    /// Density and pressure of the new state finite, density within its bound.
    fn check_fields(&mut self) -> Result<(), SimError> {
        let started = Instant::now();
        let p = &self.particles;
        let bound = self.cfg.max_density_error;
        // Buffers are not bounded: an outlet's last rows close on their own mirror images.
        let bad = (0..p.n_fluid).into_par_iter().find_first(|&i| {
            !p.number_density[i].is_finite()
                || !p.pressure[i].is_finite()
                || (self.density_error(i) > bound && p.kind[i] != ParticleKind::Buffer)
        });
        self.counters.add(Pass::Health, started);
        let Some(i) = bad else { return Ok(()) };
        let (step, time, id) = (self.step, self.time, p.id[i]);
        Err(if !p.number_density[i].is_finite() {
            self.non_finite(i, "density", format!("{}", p.number_density[i]))
        } else if !p.pressure[i].is_finite() {
            self.non_finite(i, "pressure", format!("{}", p.pressure[i]))
        } else {
            let phase = self.cfg.phases[p.phase[i] as usize].name.clone();
            SimError::DensityError {
                step,
                time,
                id,
                phase,
                error: self.density_error(i) as f64,
                bound: bound as f64,
            }
        })
    }

    /// The error for particle `i`'s non-finite `quantity`.
    fn non_finite(&self, i: usize, quantity: &'static str, value: String) -> SimError {
        SimError::NonFinite {
            step: self.step,
            time: self.time,
            id: self.particles.id[i],
            quantity,
            value,
        }
    }

    fn density_error(&self, i: usize) -> Real {
        let ph = &self.cfg.phases[self.particles.phase[i] as usize];
        (self.density(i) / ph.rest_density - 1.0).abs()
    }

    /// Global diagnostics of the current state (sums in a fixed order: thread-independent).
    pub fn diagnostics(&self) -> Diagnostics {
        let p = &self.particles;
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
                        err = err.max(self.density_error(i) as f64);
                    }
                    m += mass;
                }
                (ke, vmax, err, m)
            })
            .collect();
        let mut d = Diagnostics {
            time: self.time,
            dt: self.last_dt,
            step: self.step,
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
        let thermal = self.thermal.as_ref()?;
        let solid_mass = thermal.solid_mass(&self.particles);
        let initial = thermal.initial_solid_mass();
        Some(HeatDiagnostics {
            thermal_energy: thermal.thermal_energy(&self.particles),
            melted_mass: thermal.melted_mass(&self.particles),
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
        let work = |v: &Vec<Vec2>| v.capacity() * size_of::<Vec2>();
        self.particles.heap_bytes()
            + self.neighbours.heap_bytes()
            + work(&self.acc)
            + work(&self.list_pos)
            + work(&self.pos0)
            + work(&self.vel0)
            + self.ghost_maps.capacity() * size_of::<GhostMap>()
            + self.surface_tension.as_ref().map_or(0, |s| s.heap_bytes())
            + self.transpose.as_ref().map_or(0, |t| work(&t.force))
            + self.thermal.as_ref().map_or(0, Thermal::heap_bytes)
            + self.transport.as_ref().map_or(0, work)
            + self
                .cfg
                .shifting
                .as_ref()
                .map_or(0, |s| work(&s.displacement))
            + (self.order.capacity() + self.order_counts.capacity()) * 4
            + self.acoustic_acc.as_ref().map_or(0, work)
    }
}

/// Zeroes `values` (an acceleration or a displacement per fluid-run particle) of the buffer
/// particles, which move at their opening's prescribed velocity only.
fn hold_buffers(kind: &[ParticleKind], values: &mut [Vec2]) {
    (kind, values).into_par_iter().for_each(|(k, v)| {
        if *k == ParticleKind::Buffer {
            *v = Vec2::ZERO;
        }
    });
}

/// The step limits that do not depend on the state, one per module that imposes one:
/// gravity, surface tension, viscosity and heat diffusion (the tightest over the phases).
fn fixed_time_step_limits(cfg: &SolverConfig, thermal: Option<&Thermal>) -> Vec<TimeStepLimit> {
    let h = cfg.kernel.h();
    let mut limits = Vec::new();
    let g = cfg.momentum.gravity.length();
    if g > 0.0 {
        limits.push(TimeStepLimit {
            name: "gravity",
            dt: 0.25 * (h / g).sqrt(),
        });
    }
    if let Some(SurfaceTensionParams { sigma, .. }) = &cfg.surface_tension {
        // The capillary wave of each interface, with the mean density of its two phases
        // (Brackbill, Kothe & Zemach 1992); the tightest sets it.
        let rho: Vec<Real> = cfg.phases.iter().map(|p| p.rest_density).collect();
        let dt = (0..rho.len())
            .flat_map(|a| (a..rho.len()).map(move |b| (a, b)))
            .map(|(a, b)| (0.5 * (rho[a] + rho[b]), sigma.get(a as u8, b as u8)))
            .filter(|&(_, sigma)| sigma > 0.0)
            .map(|(rho, sigma)| 0.5 * (rho * h * h * h / (2.0 * PI * sigma)).sqrt())
            .fold(Real::INFINITY, Real::min);
        if dt.is_finite() {
            limits.push(TimeStepLimit {
                name: "surface_tension",
                dt,
            });
        }
    }
    if let Some(viscosity) = &cfg.momentum.viscosity {
        let dt = cfg
            .phases
            .iter()
            .filter(|p| p.viscosity > 0.0)
            .map(|p| viscosity.step_factor() * (0.125 * p.rest_density * h * h / p.viscosity))
            .fold(Real::INFINITY, Real::min);
        if dt.is_finite() {
            limits.push(TimeStepLimit {
                name: "viscosity",
                dt,
            });
        }
    }
    if let Some(thermal) = thermal {
        // The diffusion number α dt / h² ≤ 0.125, as for viscosity.
        let rho: Vec<Real> = cfg.phases.iter().map(|p| p.rest_density).collect();
        let dt = 0.125 * h * h * thermal.min_diffusion_time_factor(&rho);
        if dt.is_finite() {
            limits.push(TimeStepLimit {
                name: "diffusion",
                dt,
            });
        }
    }
    limits
}

#[cfg(test)]
mod tests {
    use super::*;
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
        solver.cfg.max_density_error = 1.0;
        let n = solver.particles.n_fluid;
        let speed = 10.0 * solver.max_sound_speed;
        for i in 0..n {
            let x = solver.particles.pos[i];
            if x.min_element() > 0.25 && x.max_element() < 0.75 {
                let row = (x.y / 0.04).floor() as i64;
                solver.particles.vel[i] = Vec2::new(if row % 2 == 0 { speed } else { -speed }, 0.0);
            }
        }
        solver.refresh();
        let dt = solver.stable_time_step() as Real;
        let half: Vec<Vec2> = (0..n)
            .map(|i| {
                let v = solver.particles.vel[i] + solver.acc[i] * (0.5 * dt);
                solver.particles.pos[i] + v * (0.5 * dt)
            })
            .collect();
        let support = solver.cfg.kernel.support();
        let missed = missing_pairs(&solver.neighbours, &half, support);
        assert!(missed > 0, "the test needs a step that outruns the skin");
        solver.step(None).unwrap();
        assert_eq!(solver.counters.skin_rebuilds, 1);
        // At the shipped CFL the skin holds and nothing is rebuilt.
        let mut calm = coarse_droplet_stepped_by(0.25, pc);
        for _ in 0..5 {
            calm.step(None).unwrap();
        }
        assert_eq!(calm.counters.skin_rebuilds, 0);
        assert_eq!(
            calm.counters.list_builds, 1,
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
            let p = &s.particles;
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
                s.time,
            )
        };
        assert!(
            bits(&kept) == bits(&rebuilt),
            "the kept lists changed the state"
        );
        let (k, r) = (kept.counters.list_builds, rebuilt.counters.list_builds);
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
            let push = Vec2::new(0.1 * s.max_sound_speed, 0.0);
            let n = s.particles.n_fluid;
            s.particles.vel[..n].iter_mut().for_each(|v| *v += push);
            s.refresh();
            s
        };
        let x0 = pushed().particles.pos.clone();
        let moved = same_with_lists_kept(pushed, 60);
        let n = moved.particles.n_fluid;
        let wrapped = (0..n)
            .filter(|&i| moved.particles.pos[i].x < x0[i].x)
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
        let gas = s.cfg.phases.iter().position(|ph| ph.name == "gas").unwrap() as u8;
        let p = &s.particles;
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
        let h = s.cfg.kernel.h();
        let capillary = s
            .time_step_limits()
            .into_iter()
            .find(|l| l.name == "surface_tension");
        let expected = 0.5 * (0.5 * (1000.0 + 1.0) * h * h * h / (2.0 * PI * 1.96)).sqrt();
        assert!((capillary.unwrap().dt - expected).abs() < 1e-12 * expected);
        let mut substeps_before = 0;
        for _ in 0..5 {
            let acoustic = s.acoustic_limit_at(s.cfg.substep_cfl, s.flow_speed()).dt as f64;
            let report = s.step(None).unwrap();
            assert_ne!(report.limited_by, "acoustic");
            let taken = s.counters.substeps - substeps_before;
            substeps_before = s.counters.substeps;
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
        assert_eq!(s.counters.steps, 5);
        // The predictor–corrector steps at the acoustic limit and takes no sub-steps.
        let mut pc = solver_of(scene, &overrides);
        assert_eq!(pc.step(None).unwrap().limited_by, "acoustic");
        assert_eq!(pc.counters.substeps, 0);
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
            (gas_rise_velocity(&s), s.counters.clone())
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
