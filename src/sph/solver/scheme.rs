//! A time scheme orders the pipeline's passes and stages into the motion of one step. Each
//! scheme is one file (`predictor_corrector.rs`, `dual_time.rs`) and one arm of the solver's
//! `integrator`; it holds only its own scratch and is handed the pipeline and the
//! particles.

use super::config::TimeStepLimit;
use super::pipeline::{ForceSplit, Pipeline};
use crate::real::Real;
use crate::sph::particles::Particles;

/// One way of advancing the state by a step.
pub(super) trait TimeScheme: Send + Sync {
    /// Which momentum terms the evaluation between steps takes.
    fn force_split(&self) -> ForceSplit;

    /// The flow's bound on the step at flow speed `u` (the fixed limits are added to it).
    fn flow_limit(&self, pipeline: &Pipeline, u: Real) -> TimeStepLimit;

    /// Positions, velocities and enthalpies of one step of `dt` from the evaluated state at
    /// its start; returns the acoustic sub-steps it took (0 for a scheme without them). The
    /// solver then passes the openings, checks the new state and evaluates it.
    fn advance(&mut self, pipeline: &mut Pipeline, particles: &mut Particles, dt: Real) -> u64;

    /// Bytes of the scheme's own scratch (capacities).
    fn heap_bytes(&self) -> usize;
}
