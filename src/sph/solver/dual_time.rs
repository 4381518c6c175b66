//! Dual-criteria time stepping (after Zhang, Rezavand & Hu 2020): an advection step,
//! bounded by the flow (velocity, viscosity, surface tension, gravity, diffusion), takes the
//! slow terms once (surface tension with its normals and curvature, gravity, the transpose
//! term, buoyancy, conduction and shifting) and holds them, while acoustic sub-steps inside
//! it advance what sound carries, with what damps and orders it: number density, pressure,
//! repulsion, the pair viscosity, the transport-velocity displacement, and the velocity
//! they drive.
//!
//! An advection step of `dt` from the evaluated state at its start (`acc` then holds the
//! slow accelerations):
//!
//! 1. enthalpy from that state (the predictor–corrector also takes it once a step);
//! 2. `k = ⌈dt / dt_acoustic⌉` sub-steps of `h = dt / k` (the acoustic limit at
//!    `numerics.substep_cfl`), each symmetric (drift, kick,
//!    drift): `r += v h/2`; number density by summation, EOS, walls and ghosts, and the
//!    pressure, repulsion and viscous forces and the transport-velocity displacement
//!    `h h_pc a_b` (`h_pc` the predictor–corrector's stable step) and the shifting
//!    displacement (its step `h`) at the half step; `v += (a_slow + a_acoustic) h`;
//!    `r += v h/2 + h h_pc a_b + δr_shift`;
//! 3. the caller then evaluates every term at the new positions, which is the next step's
//!    start.
//!
//! Second order in the sub-steps; the slow terms are held over the advection step (first
//! order in it, as in SPHinXsys).
//!
//! What was tried and measured (docs/validation.md): the kernel gradients of the step's
//! start held through its sub-steps, with the number density carried by its rate, as
//! SPHinXsys does, blew up. The pressure force then cannot see the particles move within an
//! advection step, and that stiffness (a pressure `P` pushes a displaced particle back at a
//! rate near `√(P/ρ)/Δx`) is explicit at the advection step: Hysing's case 1 at R/Δx 12.5
//! blew up within 0.4 s at 20–30 sub-steps a step, sooner with `P_b` in the gradient. With
//! the viscosity held as well, the gas rang undamped between advection steps.
//! The transport displacement once an advection step moved the bubble 42 % too fast; the
//! shifting one added at the advection step's end stopped the heated cavity at t = 36.5 s
//! (density error 0.26).

use super::{Pass, Solver, hold_buffers};
use crate::real::Real;
use crate::sph::physics::pressure_gradient;
use rayon::prelude::*;
use std::time::Instant;

/// The advection step's CFL number on the flow speed, `dt ≤ 0.25 h / U` (Zhang et al.'s).
pub(super) const ADVECTION_CFL: Real = 0.25;

impl Solver {
    /// The passes of every sub-step: the evaluation's up to the pressure's ghosts (in its
    /// order), then the acoustic force.
    fn acoustic_passes(&self) -> Vec<Pass> {
        let every_substep = |p: &&Pass| {
            matches!(
                p,
                Pass::NumberDensity
                    | Pass::Eos
                    | Pass::BufferPressure
                    | Pass::WallState
                    | Pass::GhostState
            )
        };
        let mut passes: Vec<Pass> = self.passes.iter().filter(every_substep).copied().collect();
        passes.push(Pass::AcousticForce);
        passes
    }

    /// Positions, velocities and enthalpies of one advection step of `dt`, from the
    /// evaluated state at its start.
    pub(super) fn advect_in_acoustic_substeps(&mut self, dt: Real) {
        let n = self.particles.n_fluid;
        let u = self.flow_speed();
        let substeps = (dt / self.acoustic_limit_at(self.cfg.substep_cfl, u).dt)
            .ceil()
            .max(1.0);
        let h = dt / substeps;
        let substeps = substeps as u64;
        // The transport displacement pushes as it would at the predictor–corrector's stable
        // step: `h²` a sub-step would push harder per unit time the longer the sub-step
        // (hysing1's maximum rise velocity 0.6 points higher at a sub-step CFL of 0.4).
        let transport_step = self.predictor_corrector_step(u);

        // What the predictor–corrector also takes once a step, from the state at the start.
        if let Some(thermal) = &mut self.thermal {
            let started = Instant::now();
            thermal.begin_step(&self.particles);
            thermal.advance(&mut self.particles, dt);
            self.counters.add(Pass::Integrate, started);
        }
        self.evaluated = false;

        let passes = self.acoustic_passes();
        for _ in 0..substeps {
            self.drift(h, false);
            for &pass in &passes {
                let started = Instant::now();
                self.run(pass);
                self.counters.add(pass, started);
            }
            self.transport_displacement((h, transport_step));
            self.shifting_displacement(h);
            let started = Instant::now();
            let fast = self
                .acoustic_acc
                .as_ref()
                .expect("the dual-criteria scheme");
            (&mut self.particles.vel[..n], &self.acc[..], &fast[..])
                .into_par_iter()
                .for_each(|(v, slow, fast)| *v += (*slow + *fast) * h);
            self.counters.add(Pass::Integrate, started);
            self.drift(h, true);
        }
        self.counters.substeps += substeps;
        self.substeps += substeps;

        let started = Instant::now();
        self.cfg
            .boundaries
            .wrap_periodic(&mut self.particles.pos[..n]);
        self.counters.add(Pass::Integrate, started);
    }

    /// The transport-velocity displacement of a sub-step of `h`, `h h_ref a_b` with `h_ref`
    /// the predictor–corrector's step, at its half step (as the predictor–corrector takes
    /// it at its step), from the background sums the acoustic force took.
    fn transport_displacement(&mut self, (h, h_ref): (Real, Real)) {
        let (Some(background), Some(transport)) =
            (self.cfg.transport_background, &mut self.transport)
        else {
            return;
        };
        let started = Instant::now();
        let p = &self.particles;
        pressure_gradient::sums_to_displacements(p, background, (h, h_ref), transport);
        if self.openings.is_some() {
            hold_buffers(&p.kind[..p.n_fluid], transport);
        }
        self.counters.add(Pass::TransportVelocity, started);
    }

    /// The shifting displacement of a sub-step of `h` at its half step, from the positions
    /// there. Taken once from the advection step's start and spread over its sub-steps, it
    /// pushed a particle that had come close to another away open-loop, 35 times the
    /// acoustic step's push at once: the heated cavity lost a particle through its wall at
    /// t = 2.03 s (docs/validation.md).
    fn shifting_displacement(&mut self, h: Real) {
        let Some(shifting) = &mut self.cfg.shifting else {
            return;
        };
        let started = Instant::now();
        let p = &self.particles;
        shifting.compute(p, &self.neighbours, &self.cfg.kernel, h);
        if self.openings.is_some() {
            hold_buffers(&p.kind[..p.n_fluid], &mut shifting.displacement);
        }
        self.counters.add(Pass::Shifting, started);
    }

    /// Half a sub-step's drift, `r += v h/2` for the fluid run; when `displaced`, plus the
    /// sub-step's transport and shifting displacements. The ghosts move with their sources,
    /// or the lists are built again when particles outran the skin.
    fn drift(&mut self, h: Real, displaced: bool) {
        let started = Instant::now();
        let n = self.particles.n_fluid;
        let half = 0.5 * h;
        let p = &mut self.particles;
        let (transport, shift) = if displaced {
            (
                self.transport.as_deref(),
                self.cfg.shifting.as_ref().map(|s| &s.displacement[..]),
            )
        } else {
            (None, None)
        };
        (&mut p.pos[..n], &p.vel[..n])
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (x, v))| {
                let mut dr = *v * half;
                if let Some(t) = transport {
                    dr += t[i];
                }
                if let Some(s) = shift {
                    dr += s[i];
                }
                *x += dr;
            });
        self.counters.add(Pass::Integrate, started);
        if self.skin_exceeded() {
            self.counters.skin_rebuilds += 1;
            self.build_lists(false);
        } else {
            let started = Instant::now();
            self.particles.refresh_ghost_kinematics(&self.ghost_maps);
            self.counters.add(Pass::Neighbours, started);
        }
    }
}
