//! The predictor–corrector (Eqs 40–41): every term at every step of the tightest limit, the
//! acoustic one included.
//!
//! One step: predictor (half step) with the accelerations of the state at its start, an
//! evaluation of the pass list at the half step
//! (`density → EOS → ghost state → [normals → curvature] → momentum → [transpose shear]`),
//! `[shifting] [transport-velocity displacement]`, the corrector; the solver then evaluates
//! the new state, the next step's start: two evaluations a step.

use super::config::TimeStepLimit;
use super::passes::Stage;
use super::pipeline::{ForceSplit, Pipeline, hold_buffers};
use super::scheme::TimeScheme;
use crate::real::{Real, Vec2};
use crate::sph::fields::resize_exact;
use crate::sph::particles::Particles;
use crate::sph::physics::pressure_gradient;
use rayon::prelude::*;
use std::time::Instant;

/// The predictor–corrector, with the positions and velocities of the step's start.
#[derive(Default)]
pub(super) struct PredictorCorrector {
    pos0: Vec<Vec2>,
    vel0: Vec<Vec2>,
}

impl PredictorCorrector {
    /// Runs `update(i, x, v, (x0, v0, a))` over the fluid run: its position and velocity
    /// now, and at the step's start with the acceleration there.
    fn from_start(
        &self,
        p: &mut Particles,
        acc: &[Vec2],
        update: impl Fn(usize, &mut Vec2, &mut Vec2, (Vec2, Vec2, Vec2)) + Sync,
    ) {
        let n = p.n_fluid;
        let start = (&self.pos0[..], &self.vel0[..], acc);
        (&mut p.pos[..n], &mut p.vel[..n], start)
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (x, v, (x0, v0, a)))| update(i, x, v, (*x0, *v0, *a)));
    }
}

impl TimeScheme for PredictorCorrector {
    fn force_split(&self) -> ForceSplit {
        ForceSplit::All
    }

    fn flow_limit(&self, pipeline: &Pipeline, u: Real) -> TimeStepLimit {
        pipeline.acoustic_limit_at(pipeline.cfg.cfl, u)
    }

    fn advance(&mut self, pl: &mut Pipeline, p: &mut Particles, dt_r: Real) -> u64 {
        let n = p.n_fluid;
        // Predictor: half step.
        let started = Instant::now();
        resize_exact(&mut self.pos0, n, Vec2::ZERO);
        self.pos0.copy_from_slice(&p.pos[..n]);
        resize_exact(&mut self.vel0, n, Vec2::ZERO);
        self.vel0.copy_from_slice(&p.vel[..n]);
        let half = 0.5 * dt_r;
        self.from_start(p, &pl.work.acc, |_, x, v, (x0, v0, a)| {
            *v = v0 + a * half;
            *x = x0 + *v * half;
        });
        if let Some(thermal) = &mut pl.modules.thermal {
            thermal.begin_step(p);
            thermal.advance(p, half);
        }
        pl.counters.add(Stage::Integrate, started);
        pl.work.evaluated = false;
        pl.follow_moved_particles(p);

        // Corrector: a^{n+1/2} at the half step.
        pl.evaluate(p);
        if let Some(shifting) = &mut pl.cfg.shifting {
            let started = Instant::now();
            shifting.compute(p, &pl.work.neighbours, &pl.cfg.kernel, dt_r);
            pl.counters.add(Stage::Shifting, started);
        }
        if let (Some(background), Some(transport)) =
            (pl.cfg.transport_background, &mut pl.work.transport)
        {
            let started = Instant::now();
            let neighbours = &pl.work.neighbours;
            pressure_gradient::background_displacement(p, neighbours, background, dt_r, transport);
            pl.counters.add(Stage::TransportVelocity, started);
        }
        if pl.modules.openings.is_some() {
            // Buffers move at their prescribed velocity only.
            let kind = &p.kind[..n];
            if let Some(shifting) = &mut pl.cfg.shifting {
                hold_buffers(kind, &mut shifting.displacement);
            }
            if let Some(transport) = &mut pl.work.transport {
                hold_buffers(kind, transport);
            }
        }
        let started = Instant::now();
        let shift = pl.cfg.shifting.as_ref().map(|s| &s.displacement[..]);
        let transport = pl.work.transport.as_deref();
        self.from_start(p, &pl.work.acc, |i, x, v, (x0, v0, a)| {
            *v = v0 + a * dt_r;
            *x = x0
                + (v0 + *v) * half
                + shift.map_or(Vec2::ZERO, |s| s[i])
                + transport.map_or(Vec2::ZERO, |t| t[i]);
        });
        pl.cfg.boundaries.wrap_periodic(&mut p.pos[..n]);
        if let Some(thermal) = &pl.modules.thermal {
            thermal.advance(p, dt_r);
        }
        pl.counters.add(Stage::Integrate, started);
        0
    }

    fn heap_bytes(&self) -> usize {
        (self.pos0.capacity() + self.vel0.capacity()) * size_of::<Vec2>()
    }
}
