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
    let eps_h2 = (viscosity::EPSILON * kernel.h()).powi(2);
    acc.par_iter_mut().enumerate().for_each(|(i, a)| {
        let pi = p.pos[i];
        let vi = p.vel[i];
        let ph_i = p.phase[i];
        let vol_i = 1.0 / p.number_density[i];
        let vol2_i = vol_i * vol_i;
        let pv2_i = p.pressure[i] * vol2_i;
        let mut force = Vec2::ZERO;
        for (&j, &factor) in nl.of(i).iter().zip(nl.factors(i)) {
            if factor == 0.0 {
                continue; // beyond the support
            }
            let j = j as usize;
            let rij = pi - p.pos[j];
            let grad = rij * factor;
            let vol_j = 1.0 / p.number_density[j];
            let vol2_j = vol_j * vol_j;
            let pv2_j = p.pressure[j] * vol2_j;
            force += pressure_gradient::pair_force(pv2_i, pv2_j, grad);
            if let Some(mu) = &terms.viscosity {
                let mu_ij = mu.get(ph_i, p.phase[j]);
                force += viscosity::pair_force(
                    mu_ij,
                    vol2_i + vol2_j,
                    rij,
                    grad,
                    rij.length_squared() + eps_h2,
                    vi - p.vel[j],
                );
            }
            if let Some(zeta) = terms.repulsion
                && p.phase[j] != ph_i
            {
                force += repulsion::pair_force(zeta, pv2_i.abs(), pv2_j.abs(), grad);
            }
        }
        let mut total = force / phase_mass[p.phase[i] as usize] + terms.gravity;
        if let Some(st) = surface_tension {
            total += st.acceleration(i, phase_mass[p.phase[i] as usize] * p.number_density[i]);
        }
        *a = total;
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::KernelKind;
    use crate::sph::physics::density::number_density;

    /// A lattice with phase 0 on the left (x < 0) and phase 1 on the right: the extra
    /// acceleration repulsion adds to the particles next to the interface points away from it.
    #[test]
    fn repulsion_pushes_the_phases_apart() {
        let dx = 0.1;
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * dx);
        let (mut pos, mut phase) = (Vec::new(), Vec::new());
        for a in -10..10 {
            for b in -10..10 {
                pos.push(Vec2::new((a as Real + 0.5) * dx, (b as Real + 0.5) * dx));
                phase.push(u8::from(a >= 0));
            }
        }
        let mut p = Particles::new(pos, phase);
        let mut nl = NeighbourList::default();
        nl.build(
            &p.pos,
            p.n_fluid,
            kernel.support(),
            Vec2::splat(-2.0),
            Vec2::splat(2.0),
        );
        let mut sigma = vec![0.0; p.n_fluid];
        number_density(&p.pos, &mut nl, &kernel, &mut sigma);
        p.number_density = sigma;
        p.pressure = vec![50.0; p.n_fluid];
        let mass = [dx * dx * 1000.0, dx * dx * 100.0];
        let accel = |repulsion| {
            let terms = MomentumTerms {
                viscosity: None,
                repulsion,
                gravity: Vec2::ZERO,
            };
            let mut acc = vec![Vec2::ZERO; p.n_fluid];
            accelerations(&p, &nl, &kernel, &mass, &terms, None, &mut acc);
            acc
        };
        let (with, without) = (accel(Some(0.05)), accel(None));
        let mut checked = 0;
        for i in 0..p.n_fluid {
            let x = p.pos[i];
            if x.y.abs() < 0.5 && x.x.abs() < 0.2 {
                let extra = with[i] - without[i];
                // Left phase pushed left (-x), right phase pushed right (+x).
                assert!(extra.x * x.x > 0.0, "particle at {x}: extra {extra}");
                checked += 1;
            }
        }
        assert!(checked >= 10);
    }
}
