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
}

impl Shifting {
    /// Computes the displacements for a step of length `dt` from the current positions.
    pub fn compute(&mut self, p: &Particles, nl: &NeighbourList, kernel: &Kernel, dt: Real) {
        let n = p.n_fluid;
        resize_exact(&mut self.displacement, n, Vec2::ZERO);
        let scale = self.coefficient * self.velocity * dt;
        let support = kernel.support();
        let same_phase = self.neighbours == ShiftNeighbours::SamePhase;
        self.displacement
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, dr)| {
                let pi = p.pos[i];
                let (mut sum_e, mut sum_r, mut count) = (Vec2::ZERO, 0.0, 0u32);
                for &j in nl.of(i) {
                    let j = j as usize;
                    if same_phase && p.phase[j] != p.phase[i] {
                        continue;
                    }
                    let rij = pi - p.pos[j];
                    let r = rij.length();
                    if r >= support || r == 0.0 {
                        continue;
                    }
                    sum_e += rij / (r * r * r);
                    sum_r += r;
                    count += 1;
                }
                *dr = if count > 0 {
                    let mean_r = sum_r / count as Real;
                    scale * mean_r * mean_r * sum_e
                } else {
                    Vec2::ZERO
                };
            });
    }
}
