//! A value per pair of phases, `x_ab = x_ba`: the pair viscosity, the surface tension
//! coefficients σ^ab, the repulsion coefficients ζ^ab.

use crate::real::Real;

/// Symmetric table over the phase indices (the diagonal is the value within one phase).
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseMatrix {
    phases: usize,
    table: Vec<Real>,
}

impl PhaseMatrix {
    /// `f(a, b)` for `a <= b`, mirrored.
    pub fn from_fn(phases: usize, f: impl Fn(usize, usize) -> Real) -> Self {
        let mut table = vec![0.0; phases * phases];
        for a in 0..phases {
            for b in a..phases {
                let v = f(a, b);
                table[a * phases + b] = v;
                table[b * phases + a] = v;
            }
        }
        PhaseMatrix { phases, table }
    }

    /// `value` between any two different phases, 0 within one.
    pub fn between(phases: usize, value: Real) -> Self {
        Self::from_fn(phases, |a, b| if a == b { 0.0 } else { value })
    }

    /// `x_ab`.
    #[inline]
    pub fn get(&self, a: u8, b: u8) -> Real {
        self.table[a as usize * self.phases + b as usize]
    }

    /// Number of phases.
    pub fn phases(&self) -> usize {
        self.phases
    }

    /// The largest entry.
    pub fn max(&self) -> Real {
        self.table.iter().copied().fold(0.0, Real::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_phase_matrix_is_symmetric() {
        let m = PhaseMatrix::from_fn(3, |a, b| (10 * a + b) as Real);
        assert_eq!(m.get(0, 2), 2.0);
        assert_eq!(m.get(2, 0), 2.0);
        assert_eq!(m.get(1, 1), 11.0);
        let between = PhaseMatrix::between(3, 0.5);
        assert_eq!((between.get(1, 1), between.get(1, 2)), (0.0, 0.5));
        assert_eq!(m.max(), 22.0);
    }
}
