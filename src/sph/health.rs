//! Run-stopping checks: non-finite state, particles leaving the domain, density blow-up.

use thiserror::Error;

/// A state the solver refuses to carry on from. Each names the step, the particle (by its
/// stable ID) and the quantity.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A NaN or infinity appeared.
    #[error("step {step} (t = {time:.6}): particle {id} has non-finite {quantity} ({value})")]
    NonFinite {
        /// Step number at which it was detected.
        step: u64,
        /// Simulation time.
        time: f64,
        /// Stable particle ID.
        id: u32,
        /// Which quantity.
        quantity: &'static str,
        /// Its value, as printed.
        value: String,
    },
    /// A particle crossed a wall.
    #[error("step {step} (t = {time:.6}): particle {id} left the domain at ({x:.6}, {y:.6})")]
    LeftDomain {
        /// Step number.
        step: u64,
        /// Simulation time.
        time: f64,
        /// Stable particle ID.
        id: u32,
        /// Position.
        x: f64,
        /// Position.
        y: f64,
    },
    /// A target time before the current one (the clock never goes back), or not finite.
    #[error("step {step} (t = {time:.6}): asked to advance to t = {target}, which is not ahead")]
    TargetInPast {
        /// Steps taken so far.
        step: u64,
        /// Simulation time.
        time: f64,
        /// The time asked for.
        target: f64,
    },
    /// A step of zero or negative length was asked for (a target time not ahead).
    #[error(
        "step {step} (t = {time:.6}): a step of length {dt} was asked for; it must be positive"
    )]
    BadTimeStep {
        /// Steps taken so far.
        step: u64,
        /// Simulation time.
        time: f64,
        /// The length asked for.
        dt: f64,
    },
    /// Density strayed too far from rest: the weakly-compressible assumption broke down.
    #[error(
        "step {step} (t = {time:.6}): particle {id} (phase {phase}) has density error {error:.3e}, beyond the bound {bound:.3e} (numerics.max_density_error)"
    )]
    DensityError {
        /// Step number.
        step: u64,
        /// Simulation time.
        time: f64,
        /// Stable particle ID.
        id: u32,
        /// Phase name.
        phase: String,
        /// `|ρ/ρ0 - 1|`.
        error: f64,
        /// The configured bound.
        bound: f64,
    },
}
