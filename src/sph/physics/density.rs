//! Number-density summation over all phases (Eq 15): `σ_i = Σ_j W_ij`, self included.

use crate::real::{Real, Vec2};
use crate::sph::{kernel::Kernel, neighbours::NeighbourList};
use rayon::prelude::*;

/// Fills `out[i] = σ_i` for the fluid particles (ghosts are copied from their sources later).
pub fn number_density(pos: &[Vec2], nl: &NeighbourList, kernel: &Kernel, out: &mut [Real]) {
    let w0 = kernel.w(0.0);
    out.par_iter_mut().enumerate().for_each(|(i, sigma)| {
        let pi = pos[i];
        let mut sum = w0;
        for &j in nl.of(i) {
            sum += kernel.w((pi - pos[j as usize]).length());
        }
        *sigma = sum;
    });
}
