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
//! 3. the solver then evaluates every term at the new positions, which is the next step's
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

use super::config::TimeStepLimit;
use super::passes::{Pass, Stage};
use super::pipeline::{ForceSplit, Pipeline, hold_buffers};
use super::scheme::TimeScheme;
use crate::real::Real;
use crate::sph::particles::Particles;
use crate::sph::physics::pressure_gradient;
use rayon::prelude::*;
use std::time::Instant;

/// The advection step's CFL number on the flow speed, `dt ≤ 0.25 h / U` (Zhang et al.'s).
const ADVECTION_CFL: Real = 0.25;

/// The dual-criteria scheme (it keeps no scratch of its own: the acoustic force's
/// accelerations are the pipeline's).
pub(super) struct DualTime;

impl TimeScheme for DualTime {
    fn force_split(&self) -> ForceSplit {
        ForceSplit::SlowOnly
    }

    fn flow_limit(&self, pipeline: &Pipeline, u: Real) -> TimeStepLimit {
        TimeStepLimit {
            name: "advection",
            dt: ADVECTION_CFL * pipeline.cfg.kernel.h() / u,
        }
    }

    fn advance(&mut self, pl: &mut Pipeline, p: &mut Particles, dt: Real) -> u64 {
        let n = p.n_fluid;
        let u = pl.flow_speed(p);
        let substeps = (dt / pl.acoustic_limit_at(pl.cfg.substep_cfl, u).dt)
            .ceil()
            .max(1.0);
        let h = dt / substeps;
        let substeps = substeps as u64;
        // The transport displacement pushes as it would at the predictor–corrector's stable
        // step: `h²` a sub-step would push harder per unit time the longer the sub-step
        // (hysing1's maximum rise velocity 0.6 points higher at a sub-step CFL of 0.4).
        let transport_step = pl.predictor_corrector_step(u);

        // What the predictor–corrector also takes once a step, from the state at the start.
        if let Some(thermal) = &mut pl.modules.thermal {
            let started = Instant::now();
            thermal.begin_step(p);
            thermal.advance(p, dt);
            pl.counters.add(Stage::Integrate, started);
        }
        pl.work.evaluated = false;

        // The passes of every sub-step: the evaluation's up to the pressure's ghosts (in its
        // order), then the acoustic force.
        let acoustic = pl.passes.iter().copied().filter(|p| p.is_acoustic());
        let passes: Vec<Pass> = acoustic.chain([Pass::AcousticForce]).collect();
        for _ in 0..substeps {
            drift(pl, p, h, false);
            for &pass in &passes {
                pl.run_timed(pass, p);
            }
            transport_displacement(pl, p, (h, transport_step));
            shifting_displacement(pl, p, h);
            let started = Instant::now();
            let (slow, fast) = (&pl.work.acc[..], &pl.work.acoustic_acc[..]);
            (&mut p.vel[..n], slow, fast)
                .into_par_iter()
                .for_each(|(v, slow, fast)| *v += (*slow + *fast) * h);
            pl.counters.add(Stage::Integrate, started);
            drift(pl, p, h, true);
        }
        pl.counters.substeps += substeps;

        let started = Instant::now();
        pl.cfg.boundaries.wrap_periodic(&mut p.pos[..n]);
        pl.counters.add(Stage::Integrate, started);
        substeps
    }

    fn heap_bytes(&self) -> usize {
        0
    }
}

/// The transport-velocity displacement of a sub-step of `h`, `h h_ref a_b` with `h_ref`
/// the predictor–corrector's step, at its half step (as the predictor–corrector takes it at
/// its step), from the background sums the acoustic force took.
fn transport_displacement(pl: &mut Pipeline, p: &Particles, (h, h_ref): (Real, Real)) {
    let (Some(background), Some(transport)) = (pl.cfg.transport_background, &mut pl.work.transport)
    else {
        return;
    };
    let started = Instant::now();
    pressure_gradient::sums_to_displacements(p, background, (h, h_ref), transport);
    if pl.modules.openings.is_some() {
        hold_buffers(&p.kind[..p.n_fluid], transport);
    }
    pl.counters.add(Stage::TransportVelocity, started);
}

/// The shifting displacement of a sub-step of `h` at its half step, from the positions
/// there. Taken once from the advection step's start and spread over its sub-steps, it
/// pushed a particle that had come close to another away open-loop, 35 times the acoustic
/// step's push at once: the heated cavity lost a particle through its wall at t = 2.03 s
/// (docs/validation.md).
fn shifting_displacement(pl: &mut Pipeline, p: &Particles, h: Real) {
    let Some(shifting) = &mut pl.cfg.shifting else {
        return;
    };
    let started = Instant::now();
    shifting.compute(p, &pl.work.neighbours, &pl.cfg.kernel, h);
    if pl.modules.openings.is_some() {
        hold_buffers(&p.kind[..p.n_fluid], &mut shifting.displacement);
    }
    pl.counters.add(Stage::Shifting, started);
}

/// Half a sub-step's drift, `r += v h/2` for the fluid run; when `displaced`, plus the
/// sub-step's transport and shifting displacements. The ghosts move with their sources, or
/// the lists are built again when particles outran the skin.
fn drift(pl: &mut Pipeline, p: &mut Particles, h: Real, displaced: bool) {
    let started = Instant::now();
    let n = p.n_fluid;
    let half = 0.5 * h;
    let (transport, shift) = if displaced {
        (
            pl.work.transport.as_deref(),
            pl.cfg.shifting.as_ref().map(|s| &s.displacement[..]),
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
    pl.counters.add(Stage::Integrate, started);
    pl.follow_moved_particles(p);
}
