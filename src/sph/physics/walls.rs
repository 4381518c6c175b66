//! Fixed wall particles with the generalised wall boundary condition of Adami, Hu & Adams
//! (2012): each wall particle takes the pressure extrapolated from the fluid around it,
//! with the body-force term, `P_w = (Σ_f P_f W_wf + g · Σ_f ρ_f (r_w - r_f) W_wf) / Σ_f W_wf`,
//! the density its phase's EOS gives that pressure, and the velocity the fluid sees:
//! `2 v_w - v̄` for no-slip, `v̄` for free-slip, `v̄ = Σ_f v_f W_wf / Σ_f W_wf`. The fluid
//! then treats wall particles as ordinary neighbours in every sum.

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
}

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
    /// pressure never falls below the background, so walls do not pull the fluid).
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
                let (mut sw, mut sp, mut srho, mut sv) = (0.0, 0.0, Vec2::ZERO, Vec2::ZERO);
                for &j in nl.of(a) {
                    let j = j as usize;
                    if j >= n {
                        continue; // walls and ghosts
                    }
                    let r = p.pos[a] - p.pos[j];
                    let w = kernel.w(r.length());
                    sw += w;
                    sp += p.pressure[j] * w;
                    srho += p.density(j) * r * w;
                    sv += p.vel[j] * w;
                }
                let tait = &eos[p.phase[a] as usize];
                let (pressure, mean_velocity) = if sw > 0.0 {
                    ((sp + gravity.dot(srho)) / sw, sv / sw)
                } else {
                    (tait.background(), Vec2::ZERO)
                };
                let pressure = pressure.max(tait.background());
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
