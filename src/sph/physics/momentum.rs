//! The momentum pass (Eq 17): pressure gradient, viscosity, interface repulsion, surface
//! tension and gravity summed into each fluid particle's acceleration in one neighbour loop.

use super::{pressure_gradient, repulsion, surface_tension::SurfaceTension, viscosity};
use crate::real::{Real, Vec2};
use crate::sph::{kernel::Kernel, neighbours::NeighbourList, particles::Particles};
use rayon::prelude::*;

/// The momentum terms the scene switched on (pressure is always on).
#[derive(Clone, Debug)]
pub struct MomentumTerms {
    /// Type-2 viscosity with pairwise viscosities; `None` when every phase is inviscid.
    pub viscosity: Option<viscosity::PairViscosity>,
    /// Repulsion coefficient ζ; `None` when off.
    pub repulsion: Option<Real>,
    /// Body acceleration; zero when gravity is off.
    pub gravity: Vec2,
}

/// Writes `a_i` for every fluid particle into `acc`.
pub fn accelerations(
    p: &Particles,
    nl: &NeighbourList,
    kernel: &Kernel,
    phase_mass: &[Real],
    terms: &MomentumTerms,
    surface_tension: Option<&SurfaceTension>,
    acc: &mut [Vec2],
) {
    let support2 = kernel.support() * kernel.support();
    let eps_h2 = (viscosity::EPSILON * kernel.h()).powi(2);
    acc.par_iter_mut().enumerate().for_each(|(i, a)| {
        let pi = p.pos[i];
        let vi = p.vel[i];
        let ph_i = p.phase[i];
        let vol_i = 1.0 / p.number_density[i];
        let vol2_i = vol_i * vol_i;
        let pv2_i = p.pressure[i] * vol2_i;
        let mut force = Vec2::ZERO;
        for &j in nl.of(i) {
            let j = j as usize;
            let rij = pi - p.pos[j];
            let r2 = rij.length_squared();
            if r2 >= support2 {
                continue;
            }
            let r = r2.sqrt();
            let grad = rij * (kernel.dw(r) / r);
            let vol_j = 1.0 / p.number_density[j];
            let vol2_j = vol_j * vol_j;
            let pv2_j = p.pressure[j] * vol2_j;
            force += pressure_gradient::pair_force(pv2_i, pv2_j, grad);
            if let Some(mu) = &terms.viscosity {
                let mu_ij = mu.get(ph_i, p.phase[j]);
                force += viscosity::pair_force(mu_ij, vol2_i + vol2_j, rij, grad, r2 + eps_h2, vi - p.vel[j]);
            }
            if let Some(zeta) = terms.repulsion {
                if p.phase[j] != ph_i {
                    force += repulsion::pair_force(zeta, pv2_i.abs(), pv2_j.abs(), grad);
                }
            }
        }
        let mut total = force / phase_mass[p.phase[i] as usize] + terms.gravity;
        if let Some(st) = surface_tension {
            total += st.acceleration(i, phase_mass[p.phase[i] as usize] * p.number_density[i]);
        }
        *a = total;
    });
}
