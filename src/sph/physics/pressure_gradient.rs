//! Hu–Adams pressure gradient (Eq 17): `m_i a_i = -Σ_j (P_i V_i² + P_j V_j²) ∇_i W_ij`.

use crate::real::{Real, Vec2};
use crate::sph::fields::resize_exact;
use crate::sph::{neighbours::NeighbourList, particles::Particles};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which forces feel the background pressure `P_b` (`[eos] background_in`; the scene's
/// default is `TransportVelocity`, see `EosSpec::placement`).
///
/// A uniform pressure has no gradient, but its Hu–Adams sum `-P_b Σ_j (V_i² + V_j²) ∇_i W_ij`
/// vanishes only on a perfectly ordered set of particles. Elsewhere it pushes particles
/// towards order, which keeps the gas free of the tensile instability but also damps the flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundIn {
    /// The pressure gradient and the repulsion's `|P|` (the paper, Eqs 17 and 35). In the
    /// pressure gradient `P_b` damps the flow: Hysing's test case 1 at R/Δx 25 rises 5.9 %
    /// too slowly at t = 3 with it, 3.3 % with `TransportVelocity`.
    Momentum,
    /// Only the repulsion's `|P|`: the pressure gradient uses `P - P_b`. Nothing orders
    /// the particles at an interface then; the square droplet's jump is off by 23 % at
    /// R/Δx 12.5.
    RepulsionOnly,
    /// The repulsion's `|P|` and the advection, as a transport velocity (after Adami, Hu &
    /// Adams 2013, without their extra stress): the pressure gradient uses `P - P_b`, and
    /// each step moves particle `i` by `dt² a_b,i`, the acceleration `P_b` would have given
    /// it ([`background_displacement`]). It orders the particles without damping the flow.
    /// Being `dt²` per step, its ordering per unit time scales with the step length (the CFL
    /// number), as in Adami's scheme.
    TransportVelocity,
}

impl BackgroundIn {
    /// Whether the pressure gradient leaves `P_b` out.
    pub fn out_of_gradient(self) -> bool {
        self != BackgroundIn::Momentum
    }
}

/// Force on `i` from `j`, given `P V²` of both and `∇_i W_ij`. Antisymmetric in `i, j`.
#[inline]
pub fn pair_force(pv2_i: Real, pv2_j: Real, grad: Vec2) -> Vec2 {
    -(pv2_i + pv2_j) * grad
}

/// The transport-velocity displacement of a step of length `dt`:
/// `δr_i = dt² a_b,i`, `a_b,i = -(P_b / m_i) Σ_j (V_i² + V_j²) ∇_i W_ij` over every neighbour,
/// whatever its phase (one-sided sums would push particles into the other phase).
pub fn background_displacement(
    p: &Particles,
    nl: &NeighbourList,
    background: Real,
    dt: Real,
    out: &mut Vec<Vec2>,
) {
    let n = p.n_fluid;
    resize_exact(out, n, Vec2::ZERO);
    out.par_iter_mut().enumerate().for_each(|(i, dr)| {
        let vol_i = 1.0 / p.number_density[i];
        let mut sum = Vec2::ZERO;
        for (j, factor) in nl.pairs(i) {
            if factor == 0.0 {
                continue; // beyond the support
            }
            let vol_j = 1.0 / p.number_density[j];
            sum -= (vol_i * vol_i + vol_j * vol_j) * (p.pos[i] - p.pos[j]) * factor;
        }
        *dr = sum;
    });
    sums_to_displacements(p, background, (dt, dt), out);
}

/// Turns each particle's background sum `-Σ_j (V_i² + V_j²) ∇_i W_ij` (as
/// [`background_displacement`] takes it, or a pair loop that takes it on the way) into its
/// displacement `dt dt_ref (P_b / m_i) sum`, in place: `dt_ref` is `dt` at the
/// predictor–corrector's step, and that scheme's stable step for a dual-criteria sub-step
/// `dt`, so that the push per unit time does not grow with the sub-step.
pub fn sums_to_displacements(
    p: &Particles,
    background: Real,
    (dt, dt_ref): (Real, Real),
    sums: &mut [Vec2],
) {
    let mass = &p.mass[..sums.len()];
    sums.par_iter_mut()
        .zip(mass)
        .for_each(|(dr, &m)| *dr = *dr * (background / m) * dt * dt_ref);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::{Kernel, KernelKind};
    use crate::sph::physics::test_support::neighbours_and_density;

    /// On a square lattice the transport displacement of the centre particle is zero; pushed
    /// off its site, the displacement moves it back towards the site, by `dt² P_b / m` times a
    /// sum that depends on the positions only.
    #[test]
    fn the_transport_displacement_restores_order() {
        let dx = 0.1;
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * dx);
        let lattice: Vec<Vec2> = (-10..=10)
            .flat_map(|a| (-10..=10).map(move |b| (a, b)))
            .map(|(a, b)| Vec2::new(a as Real * dx, b as Real * dx))
            .collect();
        let centre = lattice.iter().position(|x| *x == Vec2::ZERO).unwrap();
        let displacement_of_centre = |offset: Vec2, background: Real, dt: Real| {
            let mut pos = lattice.clone();
            pos[centre] += offset;
            let mut p = Particles::new(pos, vec![0; lattice.len()], &[dx * dx * 1000.0]);
            let nl = neighbours_and_density(&mut p, &kernel);
            let mut dr = Vec::new();
            background_displacement(&p, &nl, background, dt, &mut dr);
            dr[centre]
        };
        let offset = Vec2::new(0.2, 0.1) * dx;
        let back = displacement_of_centre(offset, 100.0, 1e-3);
        assert!(
            back.dot(offset) < -0.9 * back.length() * offset.length(),
            "{back}"
        );
        let ordered = displacement_of_centre(Vec2::ZERO, 100.0, 1e-3);
        assert!(ordered.length() < 1e-9 * back.length(), "{ordered}");
        // δr = dt² P_b a / m: linear in P_b, quadratic in dt.
        let scaled = displacement_of_centre(offset, 200.0, 2e-3);
        assert!(
            (scaled - 8.0 * back).length() < 1e-9 * back.length(),
            "{scaled} {back}"
        );
    }
}
