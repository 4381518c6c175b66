//! Hu–Adams pressure gradient (Eq 17): `m_i a_i = -Σ_j (P_i V_i² + P_j V_j²) ∇_i W_ij`.

use crate::real::{Real, Vec2};
use serde::{Deserialize, Serialize};

/// Which forces feel the background pressure `P_b` (`[eos] background_in`).
///
/// A uniform pressure has no gradient, but its Hu–Adams sum `-P_b Σ_j (V_i² + V_j²) ∇_i W_ij`
/// vanishes only on a perfectly ordered set of particles. Elsewhere it pushes particles
/// towards order, which keeps the gas free of the tensile instability but also damps the flow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundIn {
    /// The pressure gradient and the repulsion's `|P|` (the paper, Eqs 17 and 35).
    #[default]
    Momentum,
    /// Only the repulsion's `|P|`: the pressure gradient uses `P - P_b`.
    RepulsionOnly,
}

/// Force on `i` from `j`, given `P V²` of both and `∇_i W_ij`. Antisymmetric in `i, j`.
#[inline]
pub fn pair_force(pv2_i: Real, pv2_j: Real, grad: Vec2) -> Vec2 {
    -(pv2_i + pv2_j) * grad
}
