//! Particle storage as structure of arrays, fluid particles first, then this step's ghosts.

use crate::real::{Real, Vec2};

/// Per-phase constants the passes look up by a particle's phase index.
#[derive(Clone, Debug)]
pub struct PhaseProps {
    /// Name from the scene (for messages and outputs).
    pub name: String,
    /// Rest density ρ0.
    pub rest_density: Real,
    /// Dynamic viscosity μ.
    pub viscosity: Real,
    /// EOS exponent γ.
    pub gamma: Real,
    /// Artificial sound speed c0.
    pub sound_speed: Real,
    /// Particle mass `ρ0 Δx²`.
    pub mass: Real,
}

/// The particle state. Indices `0..n_fluid` are fluid particles (they move and own a stable
/// `id`); indices `n_fluid..len()` are ghosts (mirror or periodic images) rebuilt every step.
/// Fields that only a module needs live with that module, not here.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Number of fluid particles; the rest are ghosts.
    pub n_fluid: usize,
    /// Stable particle IDs (fluid only): they survive reordering and, later, inflow/outflow.
    pub id: Vec<u32>,
    /// Phase index into the phase table.
    pub phase: Vec<u8>,
    /// Position.
    pub pos: Vec<Vec2>,
    /// Velocity.
    pub vel: Vec<Vec2>,
    /// Number density `σ_i = Σ_j W_ij` (volume is `1/σ_i`, density `m_i σ_i`).
    pub number_density: Vec<Real>,
    /// Pressure from the EOS.
    pub pressure: Vec<Real>,
}

impl Particles {
    /// Fluid particles at the given positions and phases, at rest.
    pub fn new(pos: Vec<Vec2>, phase: Vec<u8>) -> Self {
        let n = pos.len();
        assert_eq!(n, phase.len());
        Particles {
            n_fluid: n,
            id: (0..n as u32).collect(),
            phase,
            vel: vec![Vec2::ZERO; n],
            number_density: vec![0.0; n],
            pressure: vec![0.0; n],
            pos,
        }
    }

    /// Total count, ghosts included.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles at all.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Drops all ghosts, keeping capacity for the next step's.
    pub fn clear_ghosts(&mut self) {
        let n = self.n_fluid;
        self.phase.truncate(n);
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.number_density.truncate(n);
        self.pressure.truncate(n);
    }

    /// Appends a ghost of fluid particle `source` at `pos` with velocity `vel`.
    pub fn push_ghost(&mut self, source: usize, pos: Vec2, vel: Vec2) {
        self.phase.push(self.phase[source]);
        self.pos.push(pos);
        self.vel.push(vel);
        self.number_density.push(self.number_density[source]);
        self.pressure.push(self.pressure[source]);
    }

    /// Reorders the fluid particles so that new index `k` holds old particle `order[k]`
    /// (ghosts must have been cleared). `scratch` avoids allocating per call.
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        assert_eq!(self.len(), self.n_fluid, "permute with ghosts present");
        permute_into(&mut self.id, order, &mut scratch.u32s);
        permute_into(&mut self.phase, order, &mut scratch.u8s);
        permute_into(&mut self.pos, order, &mut scratch.vecs);
        permute_into(&mut self.vel, order, &mut scratch.vecs);
        permute_into(&mut self.number_density, order, &mut scratch.reals);
        permute_into(&mut self.pressure, order, &mut scratch.reals);
    }

    /// Bytes held by these arrays (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.id.capacity() * 4
            + self.phase.capacity()
            + (self.pos.capacity() + self.vel.capacity()) * size_of::<Vec2>()
            + (self.number_density.capacity() + self.pressure.capacity()) * size_of::<Real>()
    }
}

/// Reusable buffers for [`Particles::permute`].
#[derive(Default, Debug, Clone)]
pub struct PermuteScratch {
    u32s: Vec<u32>,
    u8s: Vec<u8>,
    vecs: Vec<Vec2>,
    reals: Vec<Real>,
}

fn permute_into<T: Copy>(data: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&k| data[k as usize]));
    std::mem::swap(data, scratch);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_keeps_ids_with_their_state() {
        let pos = (0..5).map(|k| Vec2::new(k as Real, 0.0)).collect();
        let mut p = Particles::new(pos, vec![0, 1, 0, 1, 0]);
        p.permute(&[4, 2, 0, 3, 1], &mut PermuteScratch::default());
        assert_eq!(p.id, vec![4, 2, 0, 3, 1]);
        for k in 0..5 {
            assert_eq!(p.pos[k].x, p.id[k] as Real);
            assert_eq!(p.phase[k], [0, 1, 0, 1, 0][p.id[k] as usize]);
        }
    }
}
