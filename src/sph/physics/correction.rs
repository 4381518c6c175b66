//! The kernel-gradient correction of Eq 27, shared by the modules that need gradients exact
//! for linear fields (surface tension's colour gradient and curvature, the viscous transpose
//! term): `L_i = M_i⁻¹` with `M_i = Σ_j V_j ∇_i W_ij ⊗ (r_j - r_i)`.

use crate::real::{Mat2, Real, Vec2};
use crate::sph::{neighbours::NeighbourList, particles::Particles};

/// Below this `|det|` the correction matrix is considered singular and the identity is used.
pub(crate) const SINGULAR_DET: Real = 1e-3;

/// `a ⊗ b` (`(a ⊗ b) v = a (b · v)`).
#[inline]
pub(crate) fn outer(a: Vec2, b: Vec2) -> Mat2 {
    Mat2::from_cols(a * b.x, a * b.y)
}

/// `M⁻¹`, or the identity where `M` is near-singular (few neighbours).
#[inline]
pub(crate) fn invert_or_identity(m: Mat2) -> Mat2 {
    let det = m.determinant();
    if det.is_finite() && det.abs() > SINGULAR_DET {
        m.inverse()
    } else {
        Mat2::IDENTITY
    }
}

/// The corrected velocity gradient of particle `i`, `D_ab = ∂_a v_b` (column `b` holds the
/// gradient of `v_b`): `L_i Σ_j V_j ∇_i W_ij ⊗ (v_j - v_i)`, exact for a linear velocity
/// field wherever the neighbourhood's moment matrix is invertible.
pub(crate) fn velocity_gradient(p: &Particles, nl: &NeighbourList, i: usize) -> Mat2 {
    let (pi, vi) = (p.pos[i], p.vel[i]);
    let (mut g, mut m) = (Mat2::ZERO, Mat2::ZERO);
    for (j, factor) in nl.pairs(i) {
        if factor == 0.0 {
            continue;
        }
        let rij = pi - p.pos[j];
        let grad = rij * (factor / p.number_density[j]); // V_j ∇_i W_ij
        g += outer(grad, p.vel[j] - vi);
        m += outer(grad, -rij);
    }
    invert_or_identity(m) * g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::{Kernel, KernelKind};
    use crate::sph::physics::test_support::neighbours_and_density;

    /// On jittered particles, out to the cloud's ragged edge, the production gradient of a
    /// linear velocity field is exact, where the plain kernel sum is not.
    #[test]
    fn the_corrected_velocity_gradient_is_exact_for_a_linear_field() {
        let dx = 0.1;
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * dx);
        let mut pos = Vec::new();
        for a in -10..10 {
            for b in -10..10 {
                let k = (a * 20 + b) as Real;
                let jitter = Vec2::new((k * 0.618).fract() - 0.5, (k * 0.414).fract() - 0.5);
                pos.push(Vec2::new(a as Real, b as Real) * dx + 0.3 * dx * jitter);
            }
        }
        let n = pos.len();
        let mut p = Particles::new(pos, vec![0; n], &[1.0]);
        // v = (3x - 2y + 1, 0.5x + 4y): D = [[3, 0.5], [-2, 4]] (rows: ∂x, ∂y).
        p.vel = p
            .pos
            .iter()
            .map(|x| Vec2::new(3.0 * x.x - 2.0 * x.y + 1.0, 0.5 * x.x + 4.0 * x.y))
            .collect();
        let nl = neighbours_and_density(&mut p, &kernel);
        let exact = Mat2::from_cols(Vec2::new(3.0, -2.0), Vec2::new(0.5, 4.0));
        let mut plain_worst: Real = 0.0;
        for i in 0..n {
            let d = velocity_gradient(&p, &nl, i);
            assert!(
                (d - exact).abs().to_cols_array().iter().all(|e| *e < 1e-9),
                "particle {i} at {}: {d}",
                p.pos[i]
            );
            // The uncorrected sum, for contrast: wrong at the edge.
            let mut plain = Mat2::ZERO;
            for (j, factor) in nl.pairs(i) {
                let grad = (p.pos[i] - p.pos[j]) * (factor / p.number_density[j]);
                plain += outer(grad, p.vel[j] - p.vel[i]);
            }
            plain_worst = plain_worst.max((plain - exact).abs().to_cols_array()[0]);
        }
        assert!(
            plain_worst > 0.5,
            "the plain sum is off at the edge: {plain_worst}"
        );
    }
}
