//! Boundaries as ghost particles: mirror images across walls (free- or no-slip, Eq 42),
//! periodic images, and the stream continued beyond an opening, rebuilt with the neighbour
//! lists for the particles within reach of a side.

use crate::real::{Real, Vec2};
use crate::sph::fields::GhostMap;
use crate::sph::fields::ParticleKind;
use crate::sph::particles::Particles;
use serde::{Deserialize, Serialize};

/// What a side of the rectangular domain does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SideKind {
    /// Mirror wall, ghost velocity `-v` (wall at rest).
    NoSlip,
    /// Mirror wall, ghost keeps the tangential velocity and reverses the normal one.
    FreeSlip,
    /// The opposite side continues the domain.
    Periodic,
}

/// The four sides of the domain, `[x_lo, x_hi, y_lo, y_hi]` as `[left, right, bottom, top]`.
#[derive(Clone, Copy, Debug)]
pub struct Boundaries {
    /// Lower-left corner of the domain.
    pub lo: Vec2,
    /// Upper-right corner of the domain.
    pub hi: Vec2,
    /// `[left, right, bottom, top]`.
    pub sides: [SideKind; 4],
}

/// A stretch of a side where fluid flows through (an inlet's or outlet's segment): no
/// mirror there. Its ghosts continue the zone's stream beyond the side: the zone's inner
/// rows, shifted out by the zone's `depth` (a whole number of rows), keep their velocity.
/// Only buffer particles are continued, so the images change only when the openings
/// change a particle's kind (which builds the lists again), not with when the lists
/// were built: an inlet's buffer that has moved past the zone's depth keeps its image,
/// inside the zone, where it stands for the buffer the inlet creates there next. (Taken
/// by position, a build between two passes of the openings dropped that image: under the
/// dual-criteria scheme, whose openings act once an advection step, the buffer beside it
/// lost a tenth of its number density.)
/// The fluid beside the zone and the zone's back rows then see a full, regular support
/// whatever point of its one-Δx cycle the buffer is at. A mirror leaves a gap between the
/// back row and its image that opens and closes with each Δx of flow, and the background
/// pressure pushes the fluid beside it in (measured: gas at an inlet's ends drawn in at
/// 0.9 m/s, docs/validation.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenSegment {
    /// The side, `0..4` as `[left, right, bottom, top]`.
    pub side: usize,
    /// Start along the side in m.
    pub from: Real,
    /// End along the side in m.
    pub to: Real,
    /// Depth of the zone in m.
    pub depth: Real,
}

/// One axis' image of a coordinate.
#[derive(Clone, Copy, PartialEq)]
struct AxisImage {
    sign: Real,
    offset: Real,
    no_slip: bool,
    /// Beyond a side (mirrored or continued through an opening), not a periodic shift.
    beyond: bool,
}

impl Boundaries {
    /// True when the side pair of `axis` (0 = x, 1 = y) is periodic.
    pub fn periodic(&self, axis: usize) -> bool {
        self.sides[2 * axis] == SideKind::Periodic
    }

    /// Domain extent along each axis.
    pub fn size(&self) -> Vec2 {
        self.hi - self.lo
    }

    /// Images along `axis` of position `p` (at most two): across each side within `margin`,
    /// or, on an open segment, a `buffer` particle of the zone's inner rows (or past them)
    /// continued beyond the side.
    fn axis_images(
        &self,
        axis: usize,
        (p, buffer): (Vec2, bool),
        margin: Real,
        open: &[OpenSegment],
        out: &mut [Option<AxisImage>; 2],
    ) {
        let (lo, hi) = (self.lo[axis], self.hi[axis]);
        let len = hi - lo;
        let image = |side: SideKind, wall: Real, shift: Real| match side {
            SideKind::Periodic => AxisImage {
                sign: 1.0,
                offset: shift,
                no_slip: false,
                beyond: false,
            },
            SideKind::FreeSlip => AxisImage {
                sign: -1.0,
                offset: 2.0 * wall,
                no_slip: false,
                beyond: true,
            },
            SideKind::NoSlip => AxisImage {
                sign: -1.0,
                offset: 2.0 * wall,
                no_slip: true,
                beyond: true,
            },
        };
        let along = p[1 - axis];
        // (slot, side, distance inward, outward unit along the axis, wall, periodic shift)
        let sides = [
            (0, 2 * axis, p[axis] - lo, -1.0, lo, len),
            (1, 2 * axis + 1, hi - p[axis], 1.0, hi, -len),
        ];
        *out = [None, None];
        for (slot, side, s, outward, wall, shift) in sides {
            let open_here = open
                .iter()
                .find(|o| o.side == side && along >= o.from && along <= o.to);
            out[slot] = match open_here {
                // A buffer past the depth by up to the margin: an inlet's, moved on
                // since the openings last acted (the far side's zone lies further).
                Some(o) => (buffer && (o.depth - margin..=o.depth + margin).contains(&s))
                    .then_some(AxisImage {
                        sign: 1.0,
                        offset: outward * o.depth,
                        no_slip: false,
                        beyond: true,
                    }),
                None => (s < margin).then(|| image(self.sides[side], wall, shift)),
            };
        }
    }

    /// Replaces the ghosts in `particles` with the images of every real particle within
    /// `margin` of a side (and those that continue the `open` segments' streams), recording
    /// how each derives from its source in `maps`.
    pub fn make_ghosts(
        &self,
        particles: &mut Particles,
        margin: Real,
        open: &[OpenSegment],
        maps: &mut Vec<GhostMap>,
    ) {
        let n = particles.n_real();
        let (pos, kind) = (&particles.pos[..n], &particles.kind[..n]);
        self.ghost_maps(pos, kind, margin, open, maps);
        particles.make_ghosts(maps);
    }

    /// The images of every position within `margin` of a side.
    fn ghost_maps(
        &self,
        pos: &[Vec2],
        kind: &[ParticleKind],
        margin: Real,
        open: &[OpenSegment],
        maps: &mut Vec<GhostMap>,
    ) {
        maps.clear();
        let (mut ix, mut iy) = ([None; 2], [None; 2]);
        let identity = AxisImage {
            sign: 1.0,
            offset: 0.0,
            no_slip: false,
            beyond: false,
        };
        for (i, (&p, &k)) in pos.iter().zip(kind).enumerate() {
            let source = (p, k == ParticleKind::Buffer);
            self.axis_images(0, source, margin, open, &mut ix);
            self.axis_images(1, source, margin, open, &mut iy);
            if ix == [None, None] && iy == [None, None] {
                continue;
            }
            for ax in [Some(identity), ix[0], ix[1]].into_iter().flatten() {
                for ay in [Some(identity), iy[0], iy[1]].into_iter().flatten() {
                    let mirrored_x = ax.sign < 0.0;
                    let mirrored_y = ay.sign < 0.0;
                    if ax.offset == 0.0 && ay.offset == 0.0 && !mirrored_x && !mirrored_y {
                        continue; // the particle itself
                    }
                    let sign = Vec2::new(ax.sign, ay.sign);
                    // No-slip: ghost velocity -v whichever wall; free-slip flips normals only.
                    let vel_sign = if ax.no_slip || ay.no_slip {
                        Vec2::splat(-1.0)
                    } else {
                        sign
                    };
                    let beyond = |a: AxisImage| if a.beyond { 1.0 } else { 0.0 };
                    maps.push(GhostMap::new(
                        i as u32,
                        sign,
                        Vec2::new(ax.offset, ay.offset),
                        vel_sign,
                        Vec2::new(beyond(ax), beyond(ay)),
                    ));
                }
            }
        }
    }

    /// Brings fluid particles that crossed a periodic side back in.
    pub fn wrap_periodic(&self, pos: &mut [Vec2]) {
        let size = self.size();
        for axis in 0..2 {
            if !self.periodic(axis) {
                continue;
            }
            for p in pos.iter_mut() {
                if p[axis] < self.lo[axis] {
                    p[axis] += size[axis];
                } else if p[axis] >= self.hi[axis] {
                    p[axis] -= size[axis];
                }
            }
        }
    }

    /// Reflects fluid particles that crossed a mirror side by at most `reach` back inside
    /// (position mirrored across the side, normal velocity reversed) and returns how many.
    ///
    /// A mirror ghost pushes its source with `∇W` at twice the distance to the side, which
    /// vanishes as the particle reaches it: a fast particle can cross. A wall would turn it
    /// back, so the side does. Further out than `reach` is a blow-up, left to the health
    /// check.
    pub fn reflect_at_mirrors(&self, pos: &mut [Vec2], vel: &mut [Vec2], reach: Real) -> usize {
        let mut reflected = 0;
        for axis in 0..2 {
            if self.periodic(axis) {
                continue;
            }
            let (lo, hi) = (self.lo[axis], self.hi[axis]);
            for (x, v) in pos.iter_mut().zip(vel.iter_mut()) {
                let side = if x[axis] < lo && lo - x[axis] <= reach {
                    lo
                } else if x[axis] > hi && x[axis] - hi <= reach {
                    hi
                } else {
                    continue;
                };
                x[axis] = 2.0 * side - x[axis];
                v[axis] = -v[axis];
                reflected += 1;
            }
        }
        reflected
    }

    /// The sides (`0..4` as `[left, right, bottom, top]`) that ghost `map` is mirrored
    /// across: at most one per axis (two at a corner).
    pub fn mirror_sides(&self, map: &GhostMap) -> [Option<usize>; 2] {
        let mut sides = [None; 2];
        for (axis, (mirrored, offset)) in map.mirrored().into_iter().enumerate() {
            if mirrored {
                // A mirror across x = w has offset 2w.
                let high =
                    (offset - 2.0 * self.hi[axis]).abs() < (offset - 2.0 * self.lo[axis]).abs();
                sides[axis] = Some(2 * axis + high as usize);
            }
        }
        sides
    }

    /// True when `p` lies inside the domain (walls exclusive of nothing: on the wall counts).
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.lo.x && p.x <= self.hi.x && p.y >= self.lo.y && p.y <= self.hi.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::neighbours::NeighbourList;
    use rand::{RngExt, SeedableRng};

    fn random_particles(n: usize, size: Vec2, seed: u64) -> Particles {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let pos = (0..n)
            .map(|_| Vec2::new(rng.random_range(0.0..size.x), rng.random_range(0.0..size.y)))
            .collect();
        let mut p = Particles::new(pos, vec![0; n], &[1.0]);
        for (k, v) in p.vel.iter_mut().enumerate() {
            *v = Vec2::new(k as Real, -(k as Real));
        }
        p
    }

    #[test]
    fn periodic_neighbours_equal_minimal_image_brute_force() {
        let size = Vec2::new(1.0, 0.6);
        let b = Boundaries {
            lo: Vec2::ZERO,
            hi: size,
            sides: [SideKind::Periodic; 4],
        };
        let mut p = random_particles(1500, size, 3);
        let radius = 0.09;
        let mut maps = Vec::new();
        b.make_ghosts(&mut p, radius, &[], &mut maps);
        let mut nl = NeighbourList::default();
        let m = Vec2::splat(radius);
        nl.build(&p.pos, p.n_fluid, radius, b.lo - m, b.hi + m);
        for i in 0..p.n_fluid {
            let source = |j: u32| {
                let j = j as usize;
                if j < p.n_fluid {
                    j
                } else {
                    maps[j - p.n_fluid].source as usize
                }
            };
            let mut got: Vec<usize> = nl.of(i).iter().map(|&j| source(j)).collect();
            got.sort();
            let mut want: Vec<usize> = (0..p.n_fluid)
                .filter(|&j| {
                    let mut d = p.pos[i] - p.pos[j];
                    d -= size * (d / size).round();
                    j != i && d.length() < radius
                })
                .collect();
            want.sort();
            assert_eq!(got, want, "particle {i}");
        }
    }

    /// A particle just past a mirror side comes back mirrored with its normal velocity
    /// reversed; one past a periodic side or beyond the reach is left alone.
    #[test]
    fn particles_past_a_mirror_side_are_reflected() {
        let b = Boundaries {
            lo: Vec2::ZERO,
            hi: Vec2::ONE,
            sides: [
                SideKind::Periodic,
                SideKind::Periodic,
                SideKind::FreeSlip,
                SideKind::NoSlip,
            ],
        };
        let mut pos = vec![
            Vec2::new(0.5, -0.01),
            Vec2::new(0.5, 1.02),
            Vec2::new(-0.01, 0.5),
            Vec2::new(0.5, -0.5),
        ];
        let mut vel = vec![Vec2::new(0.1, -0.2); 4];
        assert_eq!(b.reflect_at_mirrors(&mut pos, &mut vel, 0.1), 2);
        assert!((pos[0] - Vec2::new(0.5, 0.01)).length() < 1e-12);
        assert!((pos[1] - Vec2::new(0.5, 0.98)).length() < 1e-12);
        assert_eq!(vel[0], Vec2::new(0.1, 0.2));
        assert_eq!(vel[1], Vec2::new(0.1, 0.2));
        assert_eq!(pos[2], Vec2::new(-0.01, 0.5)); // periodic: wrapped elsewhere
        assert_eq!(pos[3], Vec2::new(0.5, -0.5)); // too far: the health check's
        assert_eq!(vel[3], Vec2::new(0.1, -0.2));
    }

    #[test]
    fn mirror_ghosts_reflect_position_and_velocity() {
        let b = Boundaries {
            lo: Vec2::ZERO,
            hi: Vec2::ONE,
            sides: [
                SideKind::FreeSlip,
                SideKind::FreeSlip,
                SideKind::NoSlip,
                SideKind::NoSlip,
            ],
        };
        let mut p = Particles::new(
            vec![Vec2::new(0.05, 0.5), Vec2::new(0.5, 0.97)],
            vec![0, 0],
            &[1.0],
        );
        p.vel = vec![Vec2::new(1.0, 2.0), Vec2::new(3.0, 4.0)];
        let mut maps = Vec::new();
        b.make_ghosts(&mut p, 0.1, &[], &mut maps);
        assert_eq!(maps.len(), 2);
        assert_eq!(p.pos[2], Vec2::new(-0.05, 0.5));
        assert_eq!(p.vel[2], Vec2::new(-1.0, 2.0)); // free slip: normal reversed
        assert!((p.pos[3] - Vec2::new(0.5, 1.03)).length() < 1e-12);
        assert_eq!(p.vel[3], Vec2::new(-3.0, -4.0)); // no slip: both reversed
    }
}
