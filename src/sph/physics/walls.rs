//! Fixed wall particles with the generalised wall boundary condition of Adami, Hu & Adams
//! (2012): each wall particle takes the pressure extrapolated from the fluid around it,
//! with the body-force term, `P_w = (Σ_f P_f W_wf + g · Σ_f ρ_f (r_w - r_f) W_wf) / Σ_f W_wf`,
//! the density its phase's EOS gives that pressure, and the velocity the fluid sees:
//! `2 v_w - v̄` for no-slip, `v̄` for free-slip, `v̄ = Σ_f v_f W_wf / Σ_f W_wf`. The fluid
//! then treats wall particles as ordinary neighbours in every sum.
//!
//! A wall particle extrapolates from the fluid on its own side only. Inside a plate thinner
//! than two kernel supports (a weir, a baffle) a particle would otherwise average the two
//! sides' pressures and velocities, and the fluid on one side would feel the other's head.
//! Each wall particle faces the nearest open lattice space (`facing`, set at build from the
//! lattice); fluid more than 120° away from that direction is behind the wall and not summed.
//!
//! Where two fluids meet a wall (a contact line) each wall particle also shows each phase a
//! pressure of its own, extrapolated from that phase's fluid only ([`PressureSeen`]).
//!
//! A wall may instead take its pressure from its own number density (`pressure = "summed"`,
//! the dynamic boundary of Crespo, Gómez-Gesteira & Dalrymple 2007): `P_w = P(m_w σ_w)`,
//! `σ_w = Σ_j W_wj` over every neighbour. The extrapolated pressure is not a function of the
//! particles' positions alone, so the wall's push can do net work on the fluid over a cycle
//! of sound: under oil with gas above, it fed a mode of the oil layer that grew from
//! 0.09 m/s at t = 0.2 to 3.1 m/s at 0.3 (`tests/walls.rs`). A summed wall is a fixed particle of the
//! Hamiltonian: it returns over a cycle what it took, and the same layer stays at rest.

use crate::real::{Real, Vec2};
use crate::sph::eos::Tait;
use crate::sph::fields::GhostMap;
use crate::sph::{kernel::Kernel, neighbours::NeighbourList, particles::Particles};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The walls' own settings, one entry per wall particle (in wall order). Solid particles
/// come after the walls in the fixed range and have no entry: they are no-slip at rest.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Walls {
    /// Prescribed velocity of the wall surface (the particles hold still).
    pub velocity: Vec<Vec2>,
    /// True for no-slip, false for free-slip.
    pub no_slip: Vec<bool>,
    /// How each particle's pressure is found (empty: every one extrapolated).
    pub pressure: Vec<WallPressure>,
    /// Unit direction towards the open space the particle borders, or zero where it borders
    /// none or open space lies evenly around it (then every fluid neighbour counts).
    pub facing: Vec<Vec2>,
}

/// Where a wall particle's pressure comes from (`pressure` of a `[[wall]]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallPressure {
    /// Extrapolated from the fluid on its side with the body-force head (Adami, Hu & Adams
    /// 2012): hydrostatic to the wall's face, but it can feed sound where a liquid under a
    /// gas meets the wall.
    #[default]
    Extrapolated,
    /// Its phase's EOS at its own number density, summed over every neighbour (a dynamic
    /// boundary): conservative, with the head carried by the fluid's compression by the wall.
    Summed,
}

/// Fluid whose direction from a wall particle makes a cosine below this with the particle's
/// facing lies behind the wall (120°: a plate's corner sees both faces it joins).
const BEHIND_COS: Real = -0.5;

impl Walls {
    /// Number of wall particles described.
    pub fn len(&self) -> usize {
        self.velocity.len()
    }

    /// True when there is no wall particle.
    pub fn is_empty(&self) -> bool {
        self.velocity.is_empty()
    }

    /// Sets pressure, number density and velocity of every wall particle from the fluid
    /// pressures and velocities of this evaluation (real fluid neighbours only; the wall's
    /// pressure never falls below zero, so walls do not pull the fluid).
    ///
    /// The floor is zero, not the background `P_b`: in a closed box the mean pressure is
    /// `P_b`, so the upper half lies below it, and walls floored at `P_b` pushed harder
    /// than the fluid there. In a gas box lined with walls that fed a motion that grew from
    /// 0.04 to 0.3 m/s in 0.4 s (regression test `tests/walls.rs`).
    pub fn update(
        &self,
        p: &mut Particles,
        nl: &NeighbourList,
        kernel: &Kernel,
        eos: &[Tait],
        gravity: Vec2,
        by_phase: Option<&mut PressureSeen>,
    ) {
        let (n, n_real) = (p.n_fluid, p.n_real());
        debug_assert!(n_real - n >= self.len(), "solids follow the walls");
        let state: Vec<(Real, Real, Vec2)> = (n..n_real)
            .into_par_iter()
            .map(|a| {
                let tait = &eos[p.phase[a] as usize];
                let fluid = self.extrapolate_facing(p, nl, kernel, gravity, a, None);
                let (pressure, mean_velocity) = match fluid {
                    Some(fluid) => (fluid.pressure, fluid.velocity),
                    None => (tait.background(), Vec2::ZERO),
                };
                let k = a - n;
                let (pressure, sigma) = match self.pressure_of(k) {
                    WallPressure::Extrapolated => {
                        let pressure = pressure.max(0.0);
                        (pressure, tait.density(pressure) / p.mass[a])
                    }
                    WallPressure::Summed => {
                        let sigma = summed_number_density(p, nl, kernel, a);
                        (tait.pressure(p.mass[a] * sigma).max(0.0), sigma)
                    }
                };
                // Solids (after the walls) are no-slip and at rest.
                let (no_slip, velocity) = match self.no_slip.get(k) {
                    Some(&no_slip) => (no_slip, self.velocity[k]),
                    None => (true, Vec2::ZERO),
                };
                let vel = if no_slip {
                    2.0 * velocity - mean_velocity
                } else {
                    mean_velocity
                };
                (pressure, sigma, vel)
            })
            .collect();
        for (k, (pressure, sigma, vel)) in state.into_iter().enumerate() {
            p.pressure[n + k] = pressure;
            p.number_density[n + k] = sigma;
            p.vel[n + k] = vel;
        }
        let Some(seen) = by_phase else { return };
        seen.first = n;
        let q = &*p;
        for (k, column) in seen.columns.iter_mut().enumerate() {
            column.clear();
            column.resize(n_real - n, 0.0);
            column.par_iter_mut().enumerate().for_each(|(r, shown)| {
                let a = n + r;
                if self.pressure_of(r) == WallPressure::Summed {
                    *shown = q.pressure[a]; // one pressure, every phase
                    return;
                }
                // A phase that is not around the particle takes the mixed value (no
                // neighbour of that phase reads it).
                let own = self.extrapolate_facing(q, nl, kernel, gravity, a, Some(k as u8));
                *shown = own.map_or(q.pressure[a], |f| f.pressure.max(0.0));
            });
        }
    }

    /// How fixed particle `k` (counted from the first wall) finds its pressure; solids, after
    /// the walls, extrapolate.
    /// True when some wall particle sums its pressure.
    pub fn any_summed(&self) -> bool {
        self.pressure.contains(&WallPressure::Summed)
    }

    /// Weighs the summed walls at the start: each takes the mass at which its EOS, at its
    /// number density now, gives the pressure extrapolated to it from the fluid on its side
    /// (its phase's background where none is near). The fluid's pressures must be this
    /// evaluation's. The mass is fixed from then on, so the wall stays conservative; it
    /// starts carrying the head the fluid beside it has (a hydrostatic start stays at
    /// rest), where a wall at its rest mass would push with the background pressure only.
    pub fn weigh_summed(
        &self,
        p: &mut Particles,
        nl: &NeighbourList,
        kernel: &Kernel,
        eos: &[Tait],
        gravity: Vec2,
    ) {
        let n = p.n_fluid;
        let masses: Vec<(usize, Real)> = (0..self.len())
            .into_par_iter()
            .filter(|&k| self.pressure_of(k) == WallPressure::Summed)
            .map(|k| {
                let a = n + k;
                let tait = &eos[p.phase[a] as usize];
                let pressure = self
                    .extrapolate_facing(p, nl, kernel, gravity, a, None)
                    .map_or(tait.background(), |f| f.pressure.max(0.0));
                let sigma = summed_number_density(p, nl, kernel, a);
                (a, tait.density(pressure) / sigma)
            })
            .collect();
        for (a, mass) in masses {
            p.mass[a] = mass;
        }
    }

    fn pressure_of(&self, k: usize) -> WallPressure {
        self.pressure.get(k).copied().unwrap_or_default()
    }

    /// [`extrapolate`] for fixed particle `a` from the fluid on its own side (of `phase`
    /// only, if given).
    fn extrapolate_facing(
        &self,
        p: &Particles,
        nl: &NeighbourList,
        kernel: &Kernel,
        gravity: Vec2,
        a: usize,
        phase: Option<u8>,
    ) -> Option<Extrapolated> {
        let facing = self
            .facing
            .get(a - p.n_fluid)
            .copied()
            .unwrap_or(Vec2::ZERO);
        // r points from the fluid to the wall: behind when r follows the facing.
        let counts = |j: usize, r: Vec2, distance: Real| {
            phase.is_none_or(|k| p.phase[j] == k) && -r.dot(facing) >= BEHIND_COS * distance
        };
        extrapolate(p, nl, kernel, gravity, a, counts)
    }
}

/// The pressure each fixed particle, and each ghost, shows a fluid neighbour of each phase,
/// for the pressure gradient (with two or more phases and wall particles).
///
/// A wall particle's one pressure is the mean of its fluid neighbours' extrapolations, each
/// with its own density's head. Where oil and gas meet a wall, oil below and gas above a
/// wall particle predict pressures that differ by `(ρ_oil - ρ_gas) g Δy`, and their mean is
/// wrong for both: by a few pascals over a support, a force of the order of gravity on the
/// oil and twenty times it on the gas, at any resolution. So each phase sees the wall as
/// the continuation of its own fluid. A particle that sees one phase shows it exactly its
/// one pressure; ghosts of fluid particles show their pressure to every phase.
#[derive(Clone, Debug, Default)]
pub struct PressureSeen {
    /// Rest density of each phase (the head a mirror ghost of a wall particle adds).
    rest_density: Vec<Real>,
    /// The first particle with a row: the first fixed one.
    first: usize,
    /// Per phase `k`, entry `j - first`: what particle `j` shows phase `k` (one column per
    /// phase, so that a fluid particle reads one slice for all its neighbours).
    columns: Vec<Vec<Real>>,
}

impl PressureSeen {
    /// One column per phase (of these rest densities), filled by [`Walls::update`] and
    /// [`Self::refresh_ghosts`].
    pub fn new(rest_density: Vec<Real>) -> Self {
        PressureSeen {
            columns: vec![Vec::new(); rest_density.len()],
            rest_density,
            first: usize::MAX,
        }
    }

    /// The first particle that has an entry (walls, solids and ghosts follow the fluid).
    #[inline]
    pub fn first(&self) -> usize {
        self.first
    }

    /// What the particles from [`Self::first`] on show a neighbour of `phase`.
    #[inline]
    pub fn shown_to(&self, phase: u8) -> &[Real] {
        &self.columns[phase as usize]
    }

    /// The pressure non-fluid particle `j` shows a neighbour of `phase`.
    #[cfg(test)]
    fn get(&self, j: usize, phase: u8) -> Real {
        self.columns[phase as usize][j - self.first]
    }

    /// The ghosts' entries, after their pressures were refreshed. A ghost of a fluid
    /// particle shows its pressure. A ghost of a fixed particle shows what its source
    /// shows, plus, with `hydrostatic` ghosts, the head of each phase's own rest density
    /// between them across the sides (the ghost's one pressure has the head of the
    /// wall particle's density, a water density over the gas under a lid).
    pub fn refresh_ghosts(&mut self, p: &Particles, maps: &[GhostMap], hydrostatic: Option<Vec2>) {
        let (n, n_real) = (self.first, p.n_real());
        for column in &mut self.columns {
            column.resize(p.len() - n, 0.0);
        }
        for (k, m) in maps.iter().enumerate() {
            let (g, s) = (n_real + k, m.source as usize);
            if s < n {
                for column in &mut self.columns {
                    column[g - n] = p.pressure[g];
                }
                continue;
            }
            let head = hydrostatic.map_or(0.0, |gravity| {
                gravity.dot(m.across_sides(p.pos[g] - p.pos[s]))
            });
            for (column, &rho) in self.columns.iter_mut().zip(&self.rest_density) {
                column[g - n] = column[s - n] + rho * head;
            }
        }
    }
}

/// `σ_a = Σ_j W_aj` of fixed particle `a` over every neighbour (fluid, walls, ghosts), self
/// included, as the fluid's own number density is summed.
fn summed_number_density(p: &Particles, nl: &NeighbourList, kernel: &Kernel, a: usize) -> Real {
    nl.of(a).iter().fold(kernel.w(0.0), |sum, &j| {
        sum + kernel.w((p.pos[a] - p.pos[j as usize]).length())
    })
}

/// The fluid state extrapolated to a wall or buffer particle.
pub struct Extrapolated {
    /// Pressure at `a`.
    pub pressure: Real,
    /// Mean fluid velocity around `a`.
    pub velocity: Vec2,
}

/// What particle `a` takes from the real fluid around it (the fluid run's particles that
/// `counts(j, r_a − r_j, |r_a − r_j|)` admits), after Adami, Hu & Adams (2012): the
/// kernel-weighted pressure with the body-force head, `(Σ P_f W + g · Σ ρ_f (r_a − r_f) W) /
/// Σ W`, and the mean velocity; `None` where no such fluid is within the support.
pub fn extrapolate(
    p: &Particles,
    nl: &NeighbourList,
    kernel: &Kernel,
    gravity: Vec2,
    a: usize,
    counts: impl Fn(usize, Vec2, Real) -> bool,
) -> Option<Extrapolated> {
    let (mut sw, mut sp, mut srho, mut sv) = (0.0, 0.0, Vec2::ZERO, Vec2::ZERO);
    for &j in nl.of(a) {
        let j = j as usize;
        if j >= p.n_fluid {
            continue; // walls and ghosts
        }
        let r = p.pos[a] - p.pos[j];
        let distance = r.length();
        if !counts(j, r, distance) {
            continue;
        }
        let w = kernel.w(distance);
        sw += w;
        sp += p.pressure[j] * w;
        srho += p.density(j) * r * w;
        sv += p.vel[j] * w;
    }
    (sw > 0.0).then(|| Extrapolated {
        pressure: (sp + gravity.dot(srho)) / sw,
        velocity: sv / sw,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::KernelKind;

    const DX: Real = 0.002;
    const G: Real = -9.81;
    /// Oil below y = 0, gas above, one pressure at the interface.
    const RHO: [Real; 2] = [850.0, 40.0];
    const P0: Real = 1000.0;

    /// Hydrostatic oil under gas right of x = 0, a wall of four columns left of it; the
    /// walls updated with per-phase rows.
    fn contact_line() -> (Particles, PressureSeen) {
        contact_line_with(WallPressure::Extrapolated)
    }

    /// [`contact_line`] with walls whose pressure is found as `pressure` says.
    fn contact_line_with(pressure: WallPressure) -> (Particles, PressureSeen) {
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * DX);
        let site = |a: i32, b: i32| Vec2::new((a as Real + 0.5) * DX, (b as Real + 0.5) * DX);
        let fluid: Vec<Vec2> = (0..12)
            .flat_map(|a| (-10..10).map(move |b| site(a, b)))
            .collect();
        let phase: Vec<u8> = fluid.iter().map(|x| u8::from(x.y > 0.0)).collect();
        let mass = [RHO[0] * DX * DX, RHO[1] * DX * DX];
        let mut p = Particles::new(fluid, phase, &mass);
        let wall: Vec<Vec2> = (-4..0)
            .flat_map(|a| (-10..10).map(move |b| site(a, b)))
            .collect();
        p.add_walls(&wall, 0, mass[0]);
        let hydrostatic = |k: usize, y: Real| P0 + RHO[k] * G * y;
        for i in 0..p.n_fluid {
            p.pressure[i] = hydrostatic(p.phase[i] as usize, p.pos[i].y);
            p.number_density[i] = 1.0 / (DX * DX); // density = rest density
        }
        let mut nl = NeighbourList::default();
        let (lo, hi) = (Vec2::splat(-1.0), Vec2::splat(1.0));
        nl.build(&p.pos, p.n_real(), kernel.support(), lo, hi);
        let n_wall = p.n_wall;
        let walls = Walls {
            velocity: vec![Vec2::ZERO; n_wall],
            no_slip: vec![true; n_wall],
            pressure: vec![pressure; n_wall],
            facing: vec![Vec2::X; n_wall],
        };
        let eos: Vec<Tait> = RHO.iter().map(|&r| Tait::new(r, 7.0, 10.0, 0.0)).collect();
        let mut seen = PressureSeen::new(RHO.to_vec());
        walls.update(
            &mut p,
            &nl,
            &kernel,
            &eos,
            Vec2::new(0.0, G),
            Some(&mut seen),
        );
        (p, seen)
    }

    /// Each phase sees the wall as its own fluid's continuation (exact for a linear
    /// pressure), where the one mixed pressure is several pascals off for both.
    #[test]
    fn each_phase_sees_its_own_hydrostatic_continuation() {
        let (p, seen) = contact_line();
        let (mut worst_own, mut worst_mixed) = (0.0 as Real, 0.0 as Real);
        let support = Kernel::new(KernelKind::Gaussian, 1.4 * DX).support();
        for w in p.n_fluid..p.n_real() {
            let near = |i: usize| (p.pos[i] - p.pos[w]).length() < support;
            for (k, rho) in RHO.iter().enumerate() {
                if !(0..p.n_fluid).any(|i| p.phase[i] == k as u8 && near(i)) {
                    continue; // no neighbour of this phase reads the row
                }
                let want = P0 + rho * G * p.pos[w].y;
                worst_own = worst_own.max((seen.get(w, k as u8) - want).abs());
                worst_mixed = worst_mixed.max((p.pressure[w] - want).abs());
            }
        }
        assert!(worst_own < 1e-9, "per phase {worst_own} Pa");
        assert!(worst_mixed > 1.0, "mixed {worst_mixed} Pa");
        // Far from the interface a wall particle sees one phase: its rows are its pressure.
        let far = (p.n_fluid..p.n_real())
            .find(|&w| p.pos[w].y < -8.0 * DX)
            .unwrap();
        assert_eq!(seen.get(far, 0), p.pressure[far]);
        assert_eq!(seen.get(far, 1), p.pressure[far]);
    }

    /// A summed wall's pressure is its phase's EOS at its own number density, summed over
    /// every particle within the support (fluid and walls), and every phase sees that one
    /// pressure: it depends on the positions alone, whatever the fluid's pressure says.
    #[test]
    fn a_summed_wall_takes_its_pressure_from_its_own_number_density() {
        let (p, seen) = contact_line_with(WallPressure::Summed);
        let kernel = Kernel::new(KernelKind::Gaussian, 1.4 * DX);
        let tait = Tait::new(RHO[0], 7.0, 10.0, 0.0);
        for w in p.n_fluid..p.n_real() {
            let sigma: Real = (0..p.n_real())
                .map(|j| kernel.w((p.pos[w] - p.pos[j]).length()))
                .sum();
            assert!((p.number_density[w] - sigma).abs() < 1e-9 * sigma);
            let want = tait.pressure(p.mass[w] * sigma).max(0.0);
            assert!(
                (p.pressure[w] - want).abs() < 1e-9,
                "{} vs {want}",
                p.pressure[w]
            );
            for k in 0..RHO.len() {
                assert_eq!(seen.get(w, k as u8), p.pressure[w]);
            }
        }
        // On the lattice at rest density, away from the lattice's own edges, a summed wall
        // shows about the EOS at rest: the fluid's head is carried by its compression, not
        // extrapolated.
        let inner = (p.n_fluid..p.n_real())
            .find(|&w| p.pos[w].y.abs() < DX && p.pos[w].x > -DX)
            .unwrap();
        let stiffness = 10.0 * 10.0 * RHO[0] / 7.0; // c0² ρ0 / γ of `tait`
        assert!((p.pressure[inner] - tait.pressure(RHO[0])).abs() < 0.05 * stiffness);
    }
}
