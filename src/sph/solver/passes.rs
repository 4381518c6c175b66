//! What a step is made of, by name: the evaluation passes (each reads and writes named
//! particle fields at the current positions, in the order the scene's modules gave them),
//! the step stages a scheme runs around them, and the time counters of both.

use std::time::{Duration, Instant};

/// The evaluation passes, in the order an evaluation runs them: each computes fields or
/// accelerations from the current positions and velocities ([`super::Solver::passes`] lists
/// the scene's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// Number density `σ_i = Σ_j W_ij` (Eq 3).
    NumberDensity,
    /// Pressure from the Tait EOS.
    Eos,
    /// Inlets and outlets: buffers' pressures, held or extrapolated with the head.
    BufferPressure,
    /// Wall particles' pressure, density and velocity from the fluid around them.
    WallState,
    /// EOS state copied to the ghosts.
    GhostState,
    /// Heat: temperature, liquid fraction and conductivity from the enthalpy; walls, sides
    /// and heater zones' ghosts from what holds them.
    Temperature,
    /// Surface tension: colour gradient and normals.
    Normals,
    /// Surface tension: curvature.
    Curvature,
    /// The fused momentum loop: pressure, viscosity, repulsion, surface tension, gravity
    /// (with the dual-criteria scheme, surface tension and gravity, held).
    Momentum,
    /// The dual-criteria scheme: pressure, repulsion and viscosity, at every acoustic
    /// sub-step (not in the evaluation's list: the scheme adds it to its sub-steps').
    AcousticForce,
    /// The `∇μ·(∇v)ᵀ` viscous interface term.
    TransposeShear,
    /// Heat: Boussinesq buoyancy `-β (T - T_ref) g`.
    Buoyancy,
    /// Heat: the enthalpy rate by conduction.
    Conduction,
}

impl Pass {
    /// Every pass, in the evaluation's order.
    pub const ALL: [Pass; 13] = [
        Pass::NumberDensity,
        Pass::Eos,
        Pass::BufferPressure,
        Pass::WallState,
        Pass::GhostState,
        Pass::Temperature,
        Pass::Normals,
        Pass::Curvature,
        Pass::Momentum,
        Pass::AcousticForce,
        Pass::TransposeShear,
        Pass::Buoyancy,
        Pass::Conduction,
    ];

    /// True when the pass reads the heater set points.
    pub fn reads_heaters(self) -> bool {
        self == Pass::Temperature
    }

    /// True for the passes a dual-criteria sub-step takes again: what sound carries, up to
    /// the pressure seen by walls and ghosts.
    pub fn is_acoustic(self) -> bool {
        matches!(
            self,
            Pass::NumberDensity
                | Pass::Eos
                | Pass::BufferPressure
                | Pass::WallState
                | Pass::GhostState
        )
    }

    /// Name in summaries and benchmarks.
    pub fn name(self) -> &'static str {
        match self {
            Pass::NumberDensity => "number_density",
            Pass::Eos => "eos",
            Pass::BufferPressure => "buffer_pressure",
            Pass::WallState => "wall_state",
            Pass::GhostState => "ghost_state",
            Pass::Temperature => "temperature",
            Pass::Normals => "normals",
            Pass::Curvature => "curvature",
            Pass::Momentum => "momentum",
            Pass::AcousticForce => "acoustic_force",
            Pass::TransposeShear => "transpose_shear",
            Pass::Buoyancy => "buoyancy",
            Pass::Conduction => "conduction",
        }
    }
}

/// The stages of a step around the evaluations: what moves particles, changes the particle
/// set or checks it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Reorder by cell, ghosts and neighbour lists.
    Neighbours,
    /// Inlets and outlets: buffers held, particles created and removed.
    Openings,
    /// Heat: solid particles that have fully melted become fluid.
    Melting,
    /// Particle shifting.
    Shifting,
    /// The background pressure's transport-velocity displacement.
    TransportVelocity,
    /// The scheme's updates of positions, velocities and enthalpies.
    Integrate,
    /// Health checks of the new state.
    Health,
}

impl Stage {
    /// Every stage.
    pub const ALL: [Stage; 7] = [
        Stage::Neighbours,
        Stage::Openings,
        Stage::Melting,
        Stage::Shifting,
        Stage::TransportVelocity,
        Stage::Integrate,
        Stage::Health,
    ];

    /// Name in summaries and benchmarks.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Neighbours => "neighbours",
            Stage::Openings => "openings",
            Stage::Melting => "melting",
            Stage::Shifting => "shifting",
            Stage::TransportVelocity => "transport_velocity",
            Stage::Integrate => "integrate",
            Stage::Health => "health",
        }
    }
}

/// What a time counter counts: a pass or a stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Timed {
    /// An evaluation pass.
    Pass(Pass),
    /// A step stage.
    Stage(Stage),
}

impl Timed {
    /// Name in summaries and benchmarks.
    pub fn name(self) -> &'static str {
        match self {
            Timed::Pass(p) => p.name(),
            Timed::Stage(s) => s.name(),
        }
    }

    fn index(self) -> usize {
        match self {
            Timed::Stage(s) => s as usize,
            Timed::Pass(p) => Stage::ALL.len() + p as usize,
        }
    }

    fn all() -> impl Iterator<Item = Timed> {
        let stages = Stage::ALL.into_iter().map(Timed::Stage);
        stages.chain(Pass::ALL.into_iter().map(Timed::Pass))
    }
}

impl From<Pass> for Timed {
    fn from(p: Pass) -> Self {
        Timed::Pass(p)
    }
}

impl From<Stage> for Timed {
    fn from(s: Stage) -> Self {
        Timed::Stage(s)
    }
}

/// Time spent in each pass and stage, and how often the neighbour lists were built (in the
/// spirit of rapier's counters). Wall-clock time: for shares and profiles, not for results.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counters {
    /// Steps counted (advection steps with the dual-criteria scheme).
    pub steps: u64,
    /// The dual-criteria scheme's acoustic sub-steps (0 with the predictor–corrector).
    pub substeps: u64,
    /// Neighbour-list builds (when particles outran the skin, the particle set changed or
    /// the cell order was due).
    pub list_builds: u64,
    /// Rebuilds within a step because particles moved further than the skin allows.
    pub skin_rebuilds: u64,
    /// Evaluations of the pass list (two per step with the predictor–corrector, one with
    /// the dual-criteria scheme; one more when a change of particles or set points made the
    /// state stale).
    pub evaluations: u64,
    /// Fluid particles turned back at a mirror side they had crossed.
    pub mirror_reflections: u64,
    time: [Duration; Stage::ALL.len() + Pass::ALL.len()],
}

impl Counters {
    /// Time spent in a pass or stage.
    pub fn time(&self, of: impl Into<Timed>) -> Duration {
        self.time[of.into().index()]
    }

    /// Time of every pass and stage that ran, with its share of the total, largest first.
    pub fn shares(&self) -> Vec<(Timed, Duration, f64)> {
        let total: f64 = self.time.iter().map(Duration::as_secs_f64).sum();
        let mut shares: Vec<_> = Timed::all()
            .map(|p| (p, self.time(p)))
            .filter(|(_, t)| !t.is_zero())
            .map(|(p, t)| (p, t, t.as_secs_f64() / total.max(f64::MIN_POSITIVE)))
            .collect();
        shares.sort_by(|a, b| b.2.total_cmp(&a.2));
        shares
    }

    /// One line: each pass's and stage's share of the step time, largest first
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

    /// Adds the time since `since` to a pass's or stage's counter.
    pub(super) fn add(&mut self, to: impl Into<Timed>, since: Instant) {
        self.time[to.into().index()] += since.elapsed();
    }
}
