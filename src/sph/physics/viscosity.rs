//! Pairwise viscosity: the paper's type 2 (Eq 18, a Laplacian of velocity) or type 1 (Eq 19
//! with `ξ = 2(d + 2)`, a central force that is the divergence of the full viscous stress).
//!
//! Inside one phase both give `μ∇²v` for incompressible flow. They differ where `μ` jumps:
//! a sum of pair terms with a pair viscosity `μ_ij` is the divergence of a stress, and for
//! type 2 that stress is `μ∇v`, which drops the `∇μ·(∇v)ᵀ` part of `∇·(μ(∇v + ∇vᵀ))` at an
//! interface (the shear from the tangential variation of the normal velocity). Type 1's stress
//! is `μ(∇v + ∇vᵀ + (∇·v)I)`: the right one plus a bulk term that vanishes as `∇·v → 0`.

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

/// Which discrete operator forms the viscous force.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViscousForm {
    /// `stress` where the phases' viscosities differ, `laplacian` where they are all equal
    /// (there `∇μ = 0`, the two agree, and the Laplacian form allows a 3× longer viscous step).
    #[default]
    Auto,
    /// Type 2 (Eq 18, Morris): `μ_ij (V_i² + V_j²) (r_ij·∇W)/(r² + (εh)²) v_ij`.
    Laplacian,
    /// Type 1 (Eq 19, ξ = 2(d + 2)): `ξ/2 μ_ij (V_i² + V_j²) (v_ij·r_ij)/(r² + (εh)²) ∇W`.
    /// With type 2, the Hysing bubble (μ 10:1) rises 3.5 % too fast and deforms 3.5 % too much
    /// at every resolution (12.5 to 50), because the interface misses its `∇μ·(∇v)ᵀ` shear;
    /// with type 1 both are within 0.5 % at R/Δx = 25.
    Stress,
}

impl ViscousForm {
    /// `Auto` resolved for phases of viscosities `mu`.
    pub fn resolve(self, mu: &[Real]) -> Self {
        let all_equal = mu.windows(2).all(|w| w[0] == w[1]);
        match self {
            ViscousForm::Auto if all_equal => ViscousForm::Laplacian,
            ViscousForm::Auto => ViscousForm::Stress,
            chosen => chosen,
        }
    }
}

/// `ξ = 2(d + 2)` of the type-1 form: makes it `μ∇²v + 2μ∇(∇·v)` inside a phase.
const STRESS_XI: Real = 2.0 * (2.0 + 2.0);

/// The pair viscosity `μ_ab` for every pair of phases, and the operator that uses it.
#[derive(Clone, Debug)]
pub struct PairViscosity {
    n: usize,
    table: Vec<Real>,
    form: ViscousForm,
}

impl PairViscosity {
    /// Table from the phases' dynamic viscosities.
    pub fn new(mu: &[Real], average: InterfaceAverage, form: ViscousForm) -> Self {
        let form = form.resolve(mu);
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
        PairViscosity { n, table, form }
    }

    /// `μ_ab`.
    #[inline]
    pub fn get(&self, a: u8, b: u8) -> Real {
        self.table[a as usize * self.n + b as usize]
    }

    /// The operator in use (never `Auto`).
    pub fn form(&self) -> ViscousForm {
        self.form
    }

    /// Scales the viscous step limit `0.125 ρh²/μ`. Under the stress form compressive modes
    /// decay at `3μk²` (`μ∇²v + 2μ∇(∇·v)`) instead of `μk²`, so its stable step is a third:
    /// without it the PySPH square droplet (viscous-step bound) blows up within 61 steps
    /// with Wendland C2 and within 1785 with the cubic spline.
    pub fn step_factor(&self) -> Real {
        match self.form {
            ViscousForm::Stress => 1.0 / 3.0,
            _ => 1.0,
        }
    }

    /// Viscous force on `i` from `j` (antisymmetric in `i, j`); `vol2_sum = V_i² + V_j²`,
    /// `r2_reg = r² + (εh)²`. Since `r_ij·∇_i W_ij < 0` it damps relative motion.
    #[inline]
    pub fn pair_force(
        &self,
        mu_ij: Real,
        vol2_sum: Real,
        rij: Vec2,
        grad: Vec2,
        r2_reg: Real,
        vij: Vec2,
    ) -> Vec2 {
        match self.form {
            ViscousForm::Laplacian | ViscousForm::Auto => {
                (mu_ij * vol2_sum * rij.dot(grad) / r2_reg) * vij
            }
            ViscousForm::Stress => {
                (0.5 * STRESS_XI * mu_ij * vol2_sum * vij.dot(rij) / r2_reg) * grad
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_takes_the_stress_form_only_where_viscosities_differ() {
        let table =
            |mu: &[Real]| PairViscosity::new(mu, InterfaceAverage::Harmonic, ViscousForm::Auto);
        assert_eq!(table(&[0.2, 0.2]).form(), ViscousForm::Laplacian);
        assert_eq!(table(&[10.0, 1.0]).form(), ViscousForm::Stress);
        assert_eq!(table(&[10.0, 1.0]).step_factor(), 1.0 / 3.0);
        let chosen =
            PairViscosity::new(&[0.2, 0.2], InterfaceAverage::Harmonic, ViscousForm::Stress);
        assert_eq!(chosen.form(), ViscousForm::Stress);
    }
}
