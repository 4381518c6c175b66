//! The physics modules, one file per method. Each is switched by the scene; one that is off
//! has no pass and no storage.

pub(crate) mod correction;
pub mod density;
pub mod enthalpy;
pub mod heat;
pub mod momentum;
pub mod openings;
pub mod pressure_gradient;
pub mod repulsion;
pub mod shifting;
pub mod surface_tension;
pub mod viscosity;
pub mod walls;

/// Shared set-up of the modules' unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::real::Vec2;
    use crate::sph::{kernel::Kernel, neighbours::NeighbourList, particles::Particles};

    /// Neighbour lists of particles inside `[-3, 3]²`, and their number densities.
    pub fn neighbours_and_density(p: &mut Particles, kernel: &Kernel) -> NeighbourList {
        let mut nl = NeighbourList::default();
        let (lo, hi) = (Vec2::splat(-3.0), Vec2::splat(3.0));
        nl.build(&p.pos, p.n_fluid, kernel.support(), lo, hi);
        super::density::number_density(&p.pos, &mut nl, kernel, &mut p.number_density);
        nl
    }
}
