//! The state a checkpoint holds.

use crate::sph::particles::Particles;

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

/// The state a checkpoint holds: the particles' state columns and the clock (the openings'
/// running state, which a checkpoint holds too, stays with the openings module).
pub(crate) struct State {
    pub(crate) particles: Particles,
    pub(crate) clock: Clock,
}
