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

/// [`number_density`] for one kernel shape and factor storage, chosen at compile time.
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
        for (&j, factor) in neighbours.iter().zip(factors.iter_mut()) {
            let (w, f) = S::w_and_factor(kernel, (pi - pos[j as usize]).length_squared());
            sum += w;
            *factor = F::store(f * scale);
        }
        *sigma = sum;
    });
}
