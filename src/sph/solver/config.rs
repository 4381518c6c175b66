//! What the solver is made from: the configuration resolved from a scene, the scheme's
//! choice, the set points the passes read, and the bounds on the step.

use crate::real::Real;
use crate::sph::boundary::Boundaries;
use crate::sph::eos::Tait;
use crate::sph::kernel::Kernel;
use crate::sph::neighbours::FactorPrecision;
use crate::sph::particles::PhaseProps;
use crate::sph::physics::heat::ThermalConfig;
use crate::sph::physics::momentum::MomentumTerms;
use crate::sph::physics::openings::OpeningsConfig;
use crate::sph::physics::shifting::Shifting;
use crate::sph::physics::surface_tension::SurfaceTensionParams;
use crate::sph::physics::walls::Walls;
use serde::{Deserialize, Serialize};

/// Neighbour lists reach this fraction of the support beyond it, so that lists built at one
/// step still hold every pair within the support while no particle has moved more than half
/// of it since (checked at every half and whole step; the lists, ghosts and cell order are
/// kept until then). Every pass sees a pair beyond the support as exactly nothing, and each
/// list is in index order, so when the lists were built never changes a result.
pub(super) const SKIN: Real = 0.08;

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
