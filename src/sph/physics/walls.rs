//! Fixed wall particles with the generalised wall boundary condition of Adami, Hu & Adams
//! (2012): each wall particle takes the pressure extrapolated from the fluid around it,
//! with the body-force term, `P_w = (Σ_f P_f W_wf + g · Σ_f ρ_f (r_w - r_f) W_wf) / Σ_f W_wf`,
//! the density its phase's EOS gives that pressure, and the velocity the fluid sees:
//! `2 v_w - v̄` for no-slip, `v̄` for free-slip, `v̄ = Σ_f v_f W_wf / Σ_f W_wf`. The fluid
//! then treats wall particles as ordinary neighbours in every sum.
//!
//! A wall particle extrapolates from the fluid on its own side only. Inside a plate thinner
//! than two kernel supports (a weir, a baffle) a particle would otherwise average the two
//! sides' pressures and velocities, and the fluid on one side would feel the other's head.
//! Each wall particle faces the nearest open lattice space (`facing`, set at build from the
//! lattice); fluid more than 120° away from that direction is behind the wall and not summed.

use crate::real::{Real, Vec2};
use crate::sph::eos::Tait;
use crate::sph::{kernel::Kernel, neighbours::NeighbourList, particles::Particles};
use rayon::prelude::*;

/// The walls' own settings, one entry per wall particle (in wall order). Solid particles
/// come after the walls in the fixed range and have no entry: they are no-slip at rest.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Walls {
    /// Prescribed velocity of the wall surface (the particles hold still).
    pub velocity: Vec<Vec2>,
    /// True for no-slip, false for free-slip.
    pub no_slip: Vec<bool>,
    /// Unit direction towards the open space the particle borders, or zero where it borders
    /// none or open space lies evenly around it (then every fluid neighbour counts).
    pub facing: Vec<Vec2>,
}

/// Fluid whose direction from a wall particle makes a cosine below this with the particle's
/// facing lies behind the wall (120°: a plate's corner sees both faces it joins).
const BEHIND_COS: Real = -0.5;

impl Walls {
    /// Number of wall particles described.
    pub fn len(&self) -> usize {
        self.velocity.len()
    }

    /// True when there is no wall particle.
    pub fn is_empty(&self) -> bool {
        self.velocity.is_empty()
    }

    /// Sets pressure, number density and velocity of every wall particle from the fluid
    /// pressures and velocities of this evaluation (real fluid neighbours only; the wall's
    /// pressure never falls below zero, so walls do not pull the fluid).
    ///
    /// The floor is zero, not the background `P_b`: in a closed box the mean pressure is
    /// `P_b`, so the upper half lies below it, and walls floored at `P_b` pushed harder
    /// than the fluid there. In a gas box lined with walls that fed a motion that grew from
    /// 0.04 to 0.3 m/s in 0.4 s (regression test `tests/walls.rs`).
    pub fn update(
        &self,
        p: &mut Particles,
        nl: &NeighbourList,
        kernel: &Kernel,
        eos: &[Tait],
        gravity: Vec2,
    ) {
        let (n, n_real) = (p.n_fluid, p.n_real());
        debug_assert!(n_real - n >= self.len(), "solids follow the walls");
        let state: Vec<(Real, Real, Vec2)> = (n..n_real)
            .into_par_iter()
            .map(|a| {
                let facing = self.facing.get(a - n).copied().unwrap_or(Vec2::ZERO);
                // r points from the fluid to the wall: behind when r follows the facing.
                let seen =
                    |_: usize, r: Vec2, distance: Real| -r.dot(facing) >= BEHIND_COS * distance;
                let tait = &eos[p.phase[a] as usize];
                let (pressure, mean_velocity) = match extrapolate(p, nl, kernel, gravity, a, seen) {
                    Some(fluid) => (fluid.pressure, fluid.velocity),
                    None => (tait.background(), Vec2::ZERO),
                };
                let pressure = pressure.max(0.0);
                // Solids (after the walls) are no-slip and at rest.
                let k = a - n;
                let (no_slip, velocity) = match self.no_slip.get(k) {
                    Some(&no_slip) => (no_slip, self.velocity[k]),
                    None => (true, Vec2::ZERO),
                };
                let vel = if no_slip {
                    2.0 * velocity - mean_velocity
                } else {
                    mean_velocity
                };
                (pressure, tait.density(pressure) / p.mass[a], vel)
            })
            .collect();
        for (k, (pressure, sigma, vel)) in state.into_iter().enumerate() {
            p.pressure[n + k] = pressure;
            p.number_density[n + k] = sigma;
            p.vel[n + k] = vel;
        }
    }
}

/// The fluid state extrapolated to a wall or buffer particle.
pub struct Extrapolated {
    /// Pressure at `a`.
    pub pressure: Real,
    /// Mean fluid velocity around `a`.
    pub velocity: Vec2,
}

/// What particle `a` takes from the real fluid around it (the fluid run's particles that
/// `counts(j, r_a − r_j, |r_a − r_j|)` admits), after Adami, Hu & Adams (2012): the
/// kernel-weighted pressure with the body-force head, `(Σ P_f W + g · Σ ρ_f (r_a − r_f) W) /
/// Σ W`, and the mean velocity; `None` where no such fluid is within the support.
pub fn extrapolate(
    p: &Particles,
    nl: &NeighbourList,
    kernel: &Kernel,
    gravity: Vec2,
    a: usize,
    counts: impl Fn(usize, Vec2, Real) -> bool,
) -> Option<Extrapolated> {
    let (mut sw, mut sp, mut srho, mut sv) = (0.0, 0.0, Vec2::ZERO, Vec2::ZERO);
    for &j in nl.of(a) {
        let j = j as usize;
        if j >= p.n_fluid {
            continue; // walls and ghosts
        }
        let r = p.pos[a] - p.pos[j];
        let distance = r.length();
        if !counts(j, r, distance) {
            continue;
        }
        let w = kernel.w(distance);
        sw += w;
        sp += p.pressure[j] * w;
        srho += p.density(j) * r * w;
        sv += p.vel[j] * w;
    }
    (sw > 0.0).then(|| Extrapolated {
        pressure: (sp + gravity.dot(srho)) / sw,
        velocity: sv / sw,
    })
}
