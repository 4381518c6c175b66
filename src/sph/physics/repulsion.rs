//! Interface repulsion (Eq 35, corrected): only between particles of different phases,
//! `m_i a_i = -ζ Σ_{j other} (|P_i| V_i² + |P_j| V_j²) ∇_i W_ij`, which pushes them apart.

use crate::real::{Real, Vec2};

/// Repulsive force on `i` from a particle `j` of another phase, given `|P| V²` of both.
#[inline]
pub fn pair_force(zeta: Real, apv2_i: Real, apv2_j: Real, grad: Vec2) -> Vec2 {
    -zeta * (apv2_i + apv2_j) * grad
}
