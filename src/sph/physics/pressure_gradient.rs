//! Hu–Adams pressure gradient (Eq 17): `m_i a_i = -Σ_j (P_i V_i² + P_j V_j²) ∇_i W_ij`.

use crate::real::{Real, Vec2};

/// Force on `i` from `j`, given `P V²` of both and `∇_i W_ij`. Antisymmetric in `i, j`.
#[inline]
pub fn pair_force(pv2_i: Real, pv2_j: Real, grad: Vec2) -> Vec2 {
    -(pv2_i + pv2_j) * grad
}
