//! The predictor–corrector (Eqs 40–41): every term at every step of the tightest limit, the
//! acoustic one included.
//!
//! One step: predictor (half step) with the accelerations of the state at its start, an
//! evaluation of the pass list at the half step
//! (`density → EOS → ghost state → [normals → curvature] → momentum → [transpose shear]`),
//! `[shifting] [transport-velocity displacement]`, the corrector; the caller then evaluates
//! the new state, the next step's start: two evaluations a step.

use super::{Pass, Solver, hold_buffers};
use crate::real::{Real, Vec2};
use crate::sph::fields::resize_exact;
use crate::sph::physics::pressure_gradient;
use rayon::prelude::*;
use std::time::Instant;

impl Solver {
    /// The predictor–corrector's positions, velocities and enthalpies of a step of `dt_r`,
    /// from the evaluated state at its start.
    pub(super) fn predict_and_correct(&mut self, dt_r: Real) {
        let n = self.particles.n_fluid;
        // Predictor: half step.
        let started = Instant::now();
        resize_exact(&mut self.pos0, n, Vec2::ZERO);
        self.pos0.copy_from_slice(&self.particles.pos[..n]);
        resize_exact(&mut self.vel0, n, Vec2::ZERO);
        self.vel0.copy_from_slice(&self.particles.vel[..n]);
        let half = 0.5 * dt_r;
        let (pos, vel) = (&mut self.particles.pos[..n], &mut self.particles.vel[..n]);
        (pos, vel, &self.pos0[..], &self.vel0[..], &self.acc[..])
            .into_par_iter()
            .for_each(|(x, v, x0, v0, a)| {
                *v = *v0 + *a * half;
                *x = *x0 + *v * half;
            });
        if let Some(thermal) = &mut self.thermal {
            thermal.begin_step(&self.particles);
            thermal.advance(&mut self.particles, half);
        }
        self.counters.add(Pass::Integrate, started);
        self.evaluated = false;
        if self.skin_exceeded() {
            self.counters.skin_rebuilds += 1;
            self.build_lists(false);
        } else {
            self.particles.refresh_ghost_kinematics(&self.ghost_maps);
        }

        // Corrector: a^{n+1/2} at the half step.
        self.evaluate();
        if let Some(shifting) = &mut self.cfg.shifting {
            let started = Instant::now();
            shifting.compute(&self.particles, &self.neighbours, &self.cfg.kernel, dt_r);
            self.counters.add(Pass::Shifting, started);
        }
        if let (Some(background), Some(transport)) =
            (self.cfg.transport_background, &mut self.transport)
        {
            let started = Instant::now();
            pressure_gradient::background_displacement(
                &self.particles,
                &self.neighbours,
                background,
                dt_r,
                transport,
            );
            self.counters.add(Pass::TransportVelocity, started);
        }
        if self.openings.is_some() {
            // Buffers move at their prescribed velocity only.
            let kind = &self.particles.kind[..n];
            if let Some(shifting) = &mut self.cfg.shifting {
                hold_buffers(kind, &mut shifting.displacement);
            }
            if let Some(transport) = &mut self.transport {
                hold_buffers(kind, transport);
            }
        }
        let started = Instant::now();
        let shift = self.cfg.shifting.as_ref().map(|s| &s.displacement[..]);
        let transport = self.transport.as_deref();
        let (pos, vel) = (&mut self.particles.pos[..n], &mut self.particles.vel[..n]);
        (pos, vel, &self.pos0[..], &self.vel0[..], &self.acc[..])
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (x, v, x0, v0, a))| {
                *v = *v0 + *a * dt_r;
                *x = *x0
                    + (*v0 + *v) * half
                    + shift.map_or(Vec2::ZERO, |s| s[i])
                    + transport.map_or(Vec2::ZERO, |t| t[i]);
            });
        self.cfg
            .boundaries
            .wrap_periodic(&mut self.particles.pos[..n]);
        if let Some(thermal) = &self.thermal {
            thermal.advance(&mut self.particles, dt_r);
        }
        self.counters.add(Pass::Integrate, started);
    }
}
