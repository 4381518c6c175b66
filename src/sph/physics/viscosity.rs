//! Viscosity: the paper's type 2 (Eq 18, a Laplacian of velocity), optionally with the
//! interface term it lacks, or type 1 (Eq 19 with `ξ = 2(d + 2)`, a central force that is the
//! divergence of the full viscous stress).
//!
//! Inside one phase both give `μ∇²v` for incompressible flow. They differ where `μ` jumps:
//! a sum of pair terms with a pair viscosity `μ_ij` is the divergence of a stress, and for
//! type 2 that stress is `μ∇v`, which drops the `∇μ·(∇v)ᵀ` part of `∇·(μ(∇v + ∇vᵀ))` at an
//! interface (the shear from the tangential variation of the normal velocity). Type 1's stress
//! is `μ(∇v + ∇vᵀ + (∇·v)I)`: the right one plus a bulk term that vanishes as `∇·v → 0`.

use crate::real::{Real, Vec2};
use crate::sph::fields::resize_exact;
use crate::sph::neighbours::NeighbourList;
use crate::sph::particles::{Particles, PhaseProps};
use crate::sph::phase_matrix::PhaseMatrix;
use crate::sph::physics::correction::velocity_gradient;
use rayon::prelude::*;

/// Regularisation `ε` of `r² + (εh)²`.
pub const EPSILON: Real = 0.01;

/// How the viscosity of a pair of different phases is formed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InterfaceAverage {
    /// `2 μ_a μ_b / (μ_a + μ_b)` (docs/method.md Eq 18, Hu & Adams): shear-stress continuity.
    #[default]
    Harmonic,
    /// `(μ_a + μ_b) / 2`.
    Arithmetic,
}

/// Which discrete operator forms the viscous force.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViscousForm {
    /// `laplacian_with_transpose` where the phases' viscosities differ, `laplacian` where they
    /// are all equal (there `∇μ = 0` and the transpose term vanishes: no pass, no storage).
    #[default]
    Auto,
    /// Type 2 (Eq 18, Morris): `μ_ij (V_i² + V_j²) (r_ij·∇W)/(r² + (εh)²) v_ij`.
    Laplacian,
    /// Type 2 for `∇·(μ∇v)` plus the missing `∇μ·(∇v)ᵀ`, evaluated only where a neighbour has
    /// another viscosity, from the kernel-smoothed `∇μ` and the corrected velocity gradient.
    /// Exact in the bulk like type 2 and right at the interface like type 1, for one more
    /// pass over the interface particles; not momentum-conserving to round-off at the jump.
    /// With type 2 alone the Hysing bubble (μ 10:1) rises 3.5 % too fast and deforms 3.5 %
    /// too much at every resolution (12.5 to 50); with the transpose term both are within
    /// 0.4 % at R/Δx = 25.
    LaplacianWithTranspose,
    /// Type 1 (Eq 19, ξ = 2(d + 2)): `ξ/2 μ_ij (V_i² + V_j²) (v_ij·r_ij)/(r² + (εh)²) ∇W`.
    /// Right at the interface, but it over-damps the bulk by 3–6 % (Taylor–Green test) and
    /// needs a third of the viscous step.
    Stress,
}

impl ViscousForm {
    /// `Auto` resolved for phases of viscosities `mu`.
    pub fn resolve(self, mu: &[Real]) -> Self {
        let all_equal = mu.windows(2).all(|w| w[0] == w[1]);
        match self {
            ViscousForm::Auto if all_equal => ViscousForm::Laplacian,
            ViscousForm::Auto => ViscousForm::LaplacianWithTranspose,
            chosen => chosen,
        }
    }
}

/// `ξ = 2(d + 2)` of the type-1 form: makes it `μ∇²v + 2μ∇(∇·v)` inside a phase.
const STRESS_XI: Real = 2.0 * (2.0 + 2.0);

/// The pair viscosity `μ_ab` for every pair of phases, and the operator that uses it.
#[derive(Clone, Debug)]
pub struct PairViscosity {
    table: PhaseMatrix,
    form: ViscousForm,
}

impl PairViscosity {
    /// Table from the phases' dynamic viscosities.
    pub fn new(mu: &[Real], average: InterfaceAverage, form: ViscousForm) -> Self {
        let form = form.resolve(mu);
        let table = PhaseMatrix::from_fn(mu.len(), |a, b| {
            let s = mu[a] + mu[b];
            match average {
                _ if s <= 0.0 => 0.0,
                InterfaceAverage::Harmonic => 2.0 * mu[a] * mu[b] / s,
                InterfaceAverage::Arithmetic => 0.5 * s,
            }
        });
        PairViscosity { table, form }
    }

    /// `μ_ab`.
    #[inline]
    pub fn get(&self, a: u8, b: u8) -> Real {
        self.table.get(a, b)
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
            ViscousForm::Laplacian | ViscousForm::LaplacianWithTranspose | ViscousForm::Auto => {
                (mu_ij * vol2_sum * rij.dot(grad) / r2_reg) * vij
            }
            ViscousForm::Stress => {
                (0.5 * STRESS_XI * mu_ij * vol2_sum * vij.dot(rij) / r2_reg) * grad
            }
        }
    }
}

/// The `∇μ·(∇v)ᵀ` force per volume of [`ViscousForm::LaplacianWithTranspose`]: zero except
/// on particles with a neighbour of another viscosity.
///
/// `∇μ` is a delta at the interface, so the term is an interface force, and the kernel
/// shares it out between the particles on both sides. It is shared as the colour function
/// shares surface tension (Eq 22): particle `i` of phase `a` takes the weight
/// `2ρ0_a / (ρ0_a + ρ0_b)` of its pairs with phase `b`, which keeps the total force of a
/// planar interface and puts it on the heavy side. An even share accelerates the light side
/// by `Δμ / ρ_light`: at a density ratio of 1000 and a viscosity ratio of 100 (Hysing's test
/// case 2) the gas then takes the liquid's shear with no viscous damping of its own to
/// match, and its velocity noise grows a hundredfold in 0.03 s. Where the rest densities are
/// equal the weight is 1.
#[derive(Clone, Debug)]
pub struct TransposeShear {
    /// Viscosity of each phase.
    mu: Vec<Real>,
    /// `2ρ0_a / (ρ0_a + ρ0_b)` for phases `a` (row) and `b`.
    share: Vec<Real>,
    /// Force per volume on each fluid particle.
    pub force: Vec<Vec2>,
}

impl TransposeShear {
    /// The term for phases of viscosities `mu` and rest densities `rest_density`.
    pub fn new(mu: Vec<Real>, rest_density: &[Real]) -> Self {
        assert_eq!(
            mu.len(),
            rest_density.len(),
            "one viscosity and density per phase"
        );
        let share = rest_density
            .iter()
            .flat_map(|&a| rest_density.iter().map(move |&b| 2.0 * a / (a + b)))
            .collect();
        TransposeShear {
            mu,
            share,
            force: Vec::new(),
        }
    }

    /// The term for the phases of a scene.
    pub fn for_phases(phases: &[PhaseProps]) -> Self {
        let rest_density: Vec<Real> = phases.iter().map(|p| p.rest_density).collect();
        TransposeShear::new(phases.iter().map(|p| p.viscosity).collect(), &rest_density)
    }

    /// Computes the force from the current positions and velocities (ghosts included).
    pub fn compute(&mut self, p: &Particles, nl: &NeighbourList) {
        let (mu, share) = (&self.mu[..], &self.share[..]);
        let n_phases = mu.len();
        resize_exact(&mut self.force, p.n_fluid, Vec2::ZERO);
        self.force.par_iter_mut().enumerate().for_each(|(i, f)| {
            let ph_i = p.phase[i] as usize;
            let mu_i = mu[ph_i];
            let nbrs = nl.of(i);
            if nbrs
                .iter()
                .all(|&j| mu[p.phase[j as usize] as usize] == mu_i)
            {
                *f = Vec2::ZERO;
                return;
            }
            let pi = p.pos[i];
            let share_i = &share[ph_i * n_phases..(ph_i + 1) * n_phases];
            let mut grad_mu = Vec2::ZERO;
            for (j, factor) in nl.pairs(i) {
                let ph_j = p.phase[j] as usize;
                let rij = pi - p.pos[j];
                let grad = rij * (factor / p.number_density[j]); // V_j ∇_i W_ij
                grad_mu += (share_i[ph_j] * (mu[ph_j] - mu_i)) * grad;
            }
            // Rows: derivative direction; columns: velocity component (D_ab = ∂_a v_b).
            let d = velocity_gradient(p, nl, i);
            // f_b = Σ_a ∂_a μ ∂_b v_a.
            *f = d * grad_mu;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_adds_the_transpose_term_only_where_viscosities_differ() {
        let table =
            |mu: &[Real]| PairViscosity::new(mu, InterfaceAverage::Harmonic, ViscousForm::Auto);
        assert_eq!(table(&[0.2, 0.2]).form(), ViscousForm::Laplacian);
        let differing = table(&[10.0, 1.0]);
        assert_eq!(differing.form(), ViscousForm::LaplacianWithTranspose);
        assert_eq!(differing.step_factor(), 1.0);
        let chosen =
            PairViscosity::new(&[0.2, 0.2], InterfaceAverage::Harmonic, ViscousForm::Stress);
        assert_eq!(chosen.form(), ViscousForm::Stress);
        assert_eq!(chosen.step_factor(), 1.0 / 3.0);
    }
}
