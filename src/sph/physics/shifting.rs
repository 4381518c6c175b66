//! Particle shifting (Xu-type): `δr_i = C U_max dt R_i`, `R_i = Σ_j (r̄_i² / r²) e_ij`.
//!
//! Shifting across an interface mixes the phases, so by default only same-phase neighbours
//! push (`neighbours = "same_phase"`); `"all"` uses every neighbour.

use crate::real::{Real, Vec2};
use crate::sph::fields::resize_exact;
use crate::sph::{kernel::Kernel, neighbours::NeighbourList, particles::Particles};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which neighbours take part in the shifting sum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShiftNeighbours {
    /// Only neighbours of the particle's own phase: the interface is not smeared.
    SamePhase,
    /// Every neighbour, whatever its phase.
    All,
}

/// The shifting module's parameters and its displacement buffer.
#[derive(Clone, Debug)]
pub struct Shifting {
    /// Coefficient `C`.
    pub coefficient: Real,
    /// Characteristic velocity `U_max`.
    pub velocity: Real,
    /// Neighbour selection.
    pub neighbours: ShiftNeighbours,
    /// This step's displacement of each fluid particle.
    pub displacement: Vec<Vec2>,
    /// Each fluid particle's sums, when a fused loop took them
    /// ([`acoustic_accelerations`](super::momentum::acoustic_accelerations)).
    pub sums: Vec<ShiftSum>,
}

/// One particle's shifting sum: `R_i / r̄_i²` and the mean distance `r̄_i` of the pairs that
/// push (0 when none does).
#[derive(Clone, Copy, Debug, Default)]
pub struct ShiftSum {
    mean_r: Real,
    sum: Vec2,
}

/// The pairs that push a particle, as the shifting sum takes them one at a time in list order.
#[derive(Clone, Copy, Debug, Default)]
pub struct ShiftPairs {
    support: Real,
    same_phase: bool,
    sum_e: Vec2,
    sum_r: Real,
    count: u32,
}

impl ShiftPairs {
    /// Adds the pair of separation `rij` whose neighbour has phase `phase_j` to the sums of
    /// a particle of phase `phase_i`. The pair is always evaluated and adds +0 when it does not
    /// push (another phase, beyond the support, or coincident): no jump, the same sums.
    #[inline(always)]
    pub fn add(&mut self, rij: Vec2, phase_i: u8, phase_j: u8) {
        let r = rij.length();
        let e = rij / (r * r * r);
        let pushes = (!self.same_phase | (phase_j == phase_i)) & (r < self.support) & (r != 0.0);
        self.sum_e += if pushes { e } else { Vec2::ZERO };
        self.sum_r += if pushes { r } else { 0.0 };
        self.count += pushes as u32;
    }

    /// The particle's sum.
    #[inline]
    pub fn sum(self) -> ShiftSum {
        let mean_r = if self.count > 0 {
            self.sum_r / self.count as Real
        } else {
            0.0
        };
        ShiftSum {
            mean_r,
            sum: self.sum_e,
        }
    }
}

impl ShiftSum {
    /// `δr_i = scale r̄_i² R_i` (0 when no pair pushed).
    #[inline]
    fn displacement(self, scale: Real) -> Vec2 {
        scale * self.mean_r * self.mean_r * self.sum
    }
}

impl Shifting {
    /// An empty set of sums for one particle.
    pub fn pairs(&self, kernel: &Kernel) -> ShiftPairs {
        ShiftPairs {
            support: kernel.support(),
            same_phase: self.neighbours == ShiftNeighbours::SamePhase,
            sum_e: Vec2::ZERO,
            sum_r: 0.0,
            count: 0,
        }
    }

    /// Computes the displacements for a step of length `dt` from the current positions.
    pub fn compute(&mut self, p: &Particles, nl: &NeighbourList, kernel: &Kernel, dt: Real) {
        let n = p.n_fluid;
        resize_exact(&mut self.displacement, n, Vec2::ZERO);
        let scale = self.coefficient * self.velocity * dt;
        let empty = self.pairs(kernel);
        self.displacement
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, dr)| {
                let (pi, phase_i) = (p.pos[i], p.phase[i]);
                let mut pairs = empty;
                for &j in nl.of(i) {
                    pairs.add(pi - p.pos[j as usize], phase_i, p.phase[j as usize]);
                }
                *dr = pairs.sum().displacement(scale);
            });
    }

    /// The displacements for a step of length `dt` from the sums a fused loop took.
    pub fn displace_by_sums(&mut self, dt: Real) {
        resize_exact(&mut self.displacement, self.sums.len(), Vec2::ZERO);
        let scale = self.coefficient * self.velocity * dt;
        (&mut self.displacement[..], &self.sums[..])
            .into_par_iter()
            .for_each(|(dr, sum)| *dr = sum.displacement(scale));
    }
}
