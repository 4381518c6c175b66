//! Number-density summation over all phases (Eq 15): `σ_i = Σ_j W_ij`, self included.

use crate::real::{Real, Vec2};
use crate::sph::kernel::{Kernel, Shape, with_shape};
use crate::sph::neighbours::{Factor, FactorPrecision, NeighbourList};

/// Fills `out[i] = σ_i` for the fluid particles (ghosts are copied from their sources later)
/// and, on the way, each pair's kernel-gradient factor for the later passes of the stage
/// (times the kernel's [`gradient_scale`](Kernel::gradient_scale)).
pub fn number_density(pos: &[Vec2], nl: &mut NeighbourList, kernel: &Kernel, out: &mut [Real]) {
    match nl.precision() {
        FactorPrecision::F64 => with_shape!(kernel, S => sum::<S, f64>(pos, nl, kernel, out)),
        FactorPrecision::F32 => with_shape!(kernel, S => sum::<S, f32>(pos, nl, kernel, out)),
    }
}

/// Pairs per batch of the density loop: their distances are gathered first, then the kernel
/// of all of them evaluated in one loop of fixed length, whose square roots the compiler
/// takes two at a time (`sqrtpd`), then summed in list order (hysing2 at R/Δx 25: 3–5 %
/// faster than a pair at a time, docs/validation.md).
const BATCH: usize = 8;

/// [`number_density`] for one kernel shape and factor storage, chosen at compile time. The
/// same operations in the same order as a pair at a time: the sums are the same bits.
fn sum<S: Shape, F: Factor>(
    pos: &[Vec2],
    nl: &mut NeighbourList,
    kernel: &Kernel,
    out: &mut [Real],
) {
    let w0 = S::w(kernel, 0.0);
    let scale = kernel.gradient_scale();
    nl.for_each_filling_factors(out, |i, neighbours, sigma, factors: &mut [F]| {
        let pi = pos[i];
        let mut sum = w0;
        for (batch, stored) in neighbours.chunks(BATCH).zip(factors.chunks_mut(BATCH)) {
            // A short last batch leaves its tail at r² = 0: evaluated, never read.
            let mut r2 = [0.0; BATCH];
            for (r2, &j) in r2.iter_mut().zip(batch) {
                *r2 = (pi - pos[j as usize]).length_squared();
            }
            let (mut w, mut f) = ([0.0; BATCH], [0.0; BATCH]);
            for k in 0..BATCH {
                (w[k], f[k]) = S::w_and_factor(kernel, r2[k]);
            }
            for (k, stored) in stored.iter_mut().enumerate() {
                sum += w[k];
                *stored = F::store(f[k] * scale);
            }
        }
        *sigma = sum;
    });
}
