//! The embedding API: a scene's solver with a clock that can land on given times.

use crate::analysis::bodies::{Body, bodies_of_phases, dispersed_phases};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::command::{Command, CommandError, Controls};
use crate::export::ExportFrame;
use crate::scene::{Scene, SceneError};
use crate::sph::health::SimError;
use crate::sph::particles::NewParticle;
use crate::sph::solver::{Diagnostics, HeatDiagnostics, InsertError, Solver, StepReport};
use thiserror::Error;

/// Errors of building or running a simulation.
#[derive(Debug, Error)]
pub enum SimulationError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The run stopped on a bad state.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A checkpoint could not be written or used.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
}

/// A running simulation of one scene.
pub struct Simulation {
    scene: Scene,
    solver: Solver,
    phase_names: Vec<String>,
    controls: Controls,
}

impl Simulation {
    /// Builds the solver and initial particles from a validated scene.
    pub fn new(scene: Scene) -> Result<Self, SceneError> {
        let built = scene.build()?;
        let solver = Solver::new(built.config, built.particles);
        Ok(Simulation {
            controls: Controls::from_scene(&scene),
            scene,
            solver,
            phase_names: built.phase_names,
        })
    }

    /// Goes on from a checkpoint written by [`Simulation::checkpoint`] for the same scene
    /// (its end time may differ): the run continues bit-identically to one never stopped.
    pub fn resume(
        scene: Scene,
        checkpoint: &Checkpoint,
        path: &std::path::Path,
    ) -> Result<Self, SimulationError> {
        checkpoint.check_scene(&scene.checkpoint_text(), path)?;
        let end = scene.numerics.end_time;
        if checkpoint.time() > end + Self::round_off(end) {
            return Err(CheckpointError::Invalid {
                path: path.to_path_buf(),
                reason: format!(
                    "it is at t = {}, past this run's end time {end}",
                    checkpoint.time()
                ),
            }
            .into());
        }
        let mut sim = Simulation::new(scene)?;
        sim.controls = checkpoint.controls().clone();
        // The restored state is evaluated with the saved set points (heater zones' walls).
        sim.solver.set_set_points(sim.controls.set_points());
        sim.solver
            .restore(&checkpoint.state, checkpoint.clock(), checkpoint.openings())
            .map_err(|e| CheckpointError::Invalid {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?;
        Ok(sim)
    }

    /// The state now, with the caller's own `extra` state, for [`Simulation::resume`].
    pub fn checkpoint(&self, extra: toml::Value) -> Checkpoint {
        Checkpoint::new(
            self.scene.checkpoint_text(),
            self.solver.clock(),
            &self.controls,
            self.solver.particles(),
            self.solver.openings_state(),
            extra,
        )
    }

    /// The scene this simulation runs.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Phase names by phase index.
    pub fn phase_names(&self) -> &[String] {
        &self.phase_names
    }

    /// The phases whose bodies are the bubbles and droplets: the scene's `bodies.phases`,
    /// else every phase but the most numerous.
    pub fn body_phases(&self) -> Vec<u8> {
        match &self.scene.bodies {
            Some(b) => b
                .phases
                .iter()
                .filter_map(|n| self.phase_index(n))
                .collect(),
            None => dispersed_phases(&self.solver, self.phase_names.len()),
        }
    }

    /// The bubbles and droplets now, largest first.
    pub fn bodies(&self) -> Vec<Body> {
        bodies_of_phases(&self.solver, &self.body_phases())
    }

    /// Index of the phase called `name`.
    pub fn phase_index(&self, name: &str) -> Option<u8> {
        self.phase_names
            .iter()
            .position(|n| n == name)
            .map(|k| k as u8)
    }

    /// The solver (state, configuration, module fields).
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// Simulation time.
    pub fn time(&self) -> f64 {
        self.solver.time()
    }

    /// Number of fluid particles.
    pub fn particle_count(&self) -> usize {
        self.solver.particles().n_fluid
    }

    /// One step of the stable length.
    pub fn step(&mut self) -> Result<StepReport, SimError> {
        self.solver.set_set_points(self.controls.set_points());
        let report = self.solver.step(None)?;
        self.controls.advance(report.dt);
        Ok(report)
    }

    /// Adds particles between steps, each with a fresh id (never one used before); fields,
    /// ghosts and lists are recomputed before anything reads them.
    pub fn insert(&mut self, new: &[NewParticle]) -> Result<(), InsertError> {
        self.solver.insert(new)?;
        self.solver.refresh_if_stale();
        Ok(())
    }

    /// Removes the particles with the given ids between steps; returns how many there were.
    pub fn remove(&mut self, ids: &[u32]) -> usize {
        let removed = self.solver.remove(ids);
        self.solver.refresh_if_stale();
        removed
    }

    /// Heater and inlet set points.
    pub fn controls(&self) -> &Controls {
        &self.controls
    }

    /// Checks a command against the scene without applying it.
    pub fn check(&self, command: &Command) -> Result<(), CommandError> {
        Controls::check(&self.scene, command)
    }

    /// `None` when some pass of this scene acts on what `command` sets; otherwise why the
    /// command, though valid, moves nothing here.
    pub fn no_effect_reason(&self, command: &Command) -> Option<String> {
        match command {
            Command::Inflow { inlet, .. } if !self.solver.reads_inlets() => Some(format!(
                "no inflow module in this scene acts on inlet \"{inlet}\""
            )),
            _ => None,
        }
    }

    /// Applies a command now, or rejects it (the state is then unchanged).
    pub fn apply(&mut self, command: Command) -> Result<(), CommandError> {
        self.check(&command)?;
        self.controls.apply(&self.scene, command);
        Ok(())
    }

    /// Steps until exactly `time`, shortening the last step to land on it. A time before now
    /// is an error (the clock never goes back).
    pub fn advance_to(&mut self, time: f64) -> Result<(), SimError> {
        self.check_ahead(time)?;
        while time - self.solver.time() > Self::round_off(time) {
            self.step_toward(time)?;
        }
        self.solver.land_on(time);
        Ok(())
    }

    /// One step of the stable length, or shorter to land exactly on `target`, which must be
    /// ahead of now.
    pub fn step_toward(&mut self, target: f64) -> Result<StepReport, SimError> {
        self.check_ahead(target)?;
        let remaining = target - self.solver.time();
        self.solver.set_set_points(self.controls.set_points());
        let mut report = self.solver.step(Some(remaining))?;
        self.controls.advance(report.dt);
        if (target - self.solver.time()).abs() <= Self::round_off(target) {
            self.solver.land_on(target);
            report.time = target;
        }
        Ok(report)
    }

    /// Errors when `target` lies before now (beyond round-off) or is not finite.
    fn check_ahead(&self, target: f64) -> Result<(), SimError> {
        let now = self.solver.time();
        if target.is_finite() && target >= now - Self::round_off(target) {
            return Ok(());
        }
        Err(SimError::TargetInPast {
            step: self.solver.step_count(),
            time: now,
            target,
        })
    }

    /// A remainder below this is round-off, not a step.
    fn round_off(time: f64) -> f64 {
        1e-12 * time.abs().max(1.0)
    }

    /// The output times of a run: every `interval` up to `end`, the last one exactly `end`.
    /// Each is `k × interval` rounded to 12 significant digits, so that a time is the same
    /// number whatever the end (`3 × 0.1` is 0.30000000000000004, but a run that ends at 0.3
    /// and one continued past it must land on the same time).
    pub fn output_times(end: f64, interval: f64) -> impl Iterator<Item = f64> {
        let count = (end / interval - 1e-9).ceil().max(1.0) as usize;
        (1..=count).map(move |k| {
            let t: f64 = format!("{:.11e}", k as f64 * interval)
                .parse()
                .expect("a formatted float parses");
            t.min(end)
        })
    }

    /// The exported columns (clouds, frames) of the real particles at indices `select`.
    pub fn export(&self, select: &[u32]) -> ExportFrame {
        ExportFrame {
            step: self.solver.step_count(),
            time: self.time(),
            columns: self.solver.particles().export(select),
        }
    }

    /// The indices of the particles clouds and frames show: the fluid ones and the solids
    /// (a wax deposit is what a user watches go), not the walls.
    pub fn shown_particles(&self) -> Vec<u32> {
        let p = self.solver.particles();
        (0..p.n_real() as u32)
            .filter(|&i| p.kind[i as usize] != crate::sph::fields::ParticleKind::Wall)
            .collect()
    }

    /// The exported columns of every particle clouds and frames show (fluid and solid).
    pub fn export_all(&self) -> ExportFrame {
        self.export(&self.shown_particles())
    }

    /// Global diagnostics of the current state.
    pub fn diagnostics(&self) -> Diagnostics {
        self.solver.diagnostics()
    }

    /// The thermal diagnostics, when the scene has heat.
    pub fn heat_diagnostics(&self) -> Option<HeatDiagnostics> {
        self.solver.heat_diagnostics()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_times_end_exactly_at_the_end() {
        let t: Vec<f64> = Simulation::output_times(1.0, 0.3).collect();
        assert_eq!(t.len(), 4);
        assert_eq!(*t.last().unwrap(), 1.0);
        let t: Vec<f64> = Simulation::output_times(3.0, 0.01).collect();
        assert_eq!(t.len(), 300);
        assert_eq!(*t.last().unwrap(), 3.0);
        assert_eq!(t[34], 0.35); // 35 × 0.01 is 0.35000000000000003
        let t: Vec<f64> = Simulation::output_times(0.4, 0.1).collect();
        assert_eq!(t, [0.1, 0.2, 0.3, 0.4]);
    }
}
