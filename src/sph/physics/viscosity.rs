//! Type-2 viscosity (Eq 18) with the harmonic mean of the two viscosities.

use crate::real::{Real, Vec2};

/// Regularisation `ε` of `r² + (εh)²`.
pub const EPSILON: Real = 0.01;

/// How the viscosity of a pair of different phases is formed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InterfaceAverage {
    /// `2 μ_a μ_b / (μ_a + μ_b)` (PHYSICS.md Eq 18, Hu & Adams): shear-stress continuity.
    #[default]
    Harmonic,
    /// `(μ_a + μ_b) / 2`.
    Arithmetic,
}

/// The pair viscosity `μ_ab` for every pair of phases.
#[derive(Clone, Debug)]
pub struct PairViscosity {
    n: usize,
    table: Vec<Real>,
}

impl PairViscosity {
    /// Table from the phases' dynamic viscosities.
    pub fn new(mu: &[Real], average: InterfaceAverage) -> Self {
        let n = mu.len();
        let mut table = vec![0.0; n * n];
        for a in 0..n {
            for b in 0..n {
                let s = mu[a] + mu[b];
                table[a * n + b] = match average {
                    _ if s <= 0.0 => 0.0,
                    InterfaceAverage::Harmonic => 2.0 * mu[a] * mu[b] / s,
                    InterfaceAverage::Arithmetic => 0.5 * s,
                };
            }
        }
        PairViscosity { n, table }
    }

    /// `μ_ab`.
    #[inline]
    pub fn get(&self, a: u8, b: u8) -> Real {
        self.table[a as usize * self.n + b as usize]
    }
}

/// Viscous force on `i` from `j`: `μ_ij (V_i² + V_j²) (r_ij·∇_i W_ij)/(r² + (εh)²) v_ij`.
/// Since `r_ij·∇_i W_ij < 0` it damps relative motion; antisymmetric in `i, j`.
#[inline]
pub fn pair_force(
    mu_ij: Real,
    vol2_sum: Real,
    rij: Vec2,
    grad: Vec2,
    r2_reg: Real,
    vij: Vec2,
) -> Vec2 {
    (mu_ij * vol2_sum * rij.dot(grad) / r2_reg) * vij
}
