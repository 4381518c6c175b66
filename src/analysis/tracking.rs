//! Bodies over time: each bubble or droplet keeps an id from frame to frame, matched by the
//! stable ids of the particles it holds, and merging and splitting are reported as events.
//!
//! A body of the new frame descends from the bodies of the last frame (of its phase) with
//! which it shares at least [`MIN_SHARE`] of the particles of the smaller of the two: so a
//! merge is seen whatever the sizes, as a split is. It takes the oldest id among them (ids only
//! grow, so the smallest). Where several new bodies would take one id (a breakup), the one
//! holding most of that parent's particles keeps it and the others get new ids. A body with
//! two or more parents is a coalescence; a parent with two or more children a breakup. A body
//! without a parent (the first frame, an inflow) gets a new id. Ids are never reused.
//!
//! A body that is not seen in a frame (its contour lost for a moment: the separator's oil
//! layer, spilling over the weir into the bucket's oil, went missing for one output and came
//! back under a new id) is remembered for [`MISSING_FRAMES`] frames and may be a parent
//! again within them.

use super::bodies::Body;
use std::collections::HashMap;

/// The share of the smaller body's particles a parent and a child must have in common:
/// below it, a few particles swapped at a contact are not a descent.
pub const MIN_SHARE: f64 = 0.05;

/// For how many frames a body that was not seen is remembered as a parent.
pub const MISSING_FRAMES: u32 = 2;

/// What happened between two frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Two or more bodies became one.
    Coalescence,
    /// One body became two or more.
    Breakup,
}

impl EventKind {
    /// Its name in messages and logs (`coalescence`, `breakup`).
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Coalescence => "coalescence",
            EventKind::Breakup => "breakup",
        }
    }
}

/// A coalescence or breakup, at the frame where it was first seen.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyEvent {
    /// Sim time of the frame.
    pub time: f64,
    /// Which.
    pub kind: EventKind,
    /// Phase index.
    pub phase: u8,
    /// Ids before (the merging bodies, or the one that split), ascending.
    pub before: Vec<u32>,
    /// Ids after (the merged body, or the pieces), ascending.
    pub after: Vec<u32>,
}

/// The bodies of the last frame, by id, with their particles.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tracker {
    next_id: u32,
    /// `(id, phase, particle ids ascending)` of the last frame, then of the bodies missing
    /// from it (the last `missing.len()` entries).
    last: Vec<(u32, u8, Vec<u32>)>,
    /// For each missing body at the end of `last`, the frames it has been missing.
    #[serde(default)]
    missing: Vec<u32>,
}

impl Tracker {
    /// The ids of the bodies of a new frame at `time` (in their order), and the events since
    /// the last frame.
    pub fn update(&mut self, time: f64, bodies: &[Body]) -> (Vec<u32>, Vec<BodyEvent>) {
        // Which last-frame body holds each particle (a body seen in the last frame before
        // a missing one: they come first, and later entries of the map win).
        let owner: HashMap<u32, usize> = self
            .last
            .iter()
            .enumerate()
            .rev()
            .flat_map(|(k, (_, _, particles))| particles.iter().map(move |&id| (id, k)))
            .collect();
        // Each new body's parents: last-frame bodies of its phase holding enough of it, with
        // how many of its particles each holds.
        let parents: Vec<Vec<(usize, usize)>> = bodies
            .iter()
            .map(|b| {
                let mut held: HashMap<usize, usize> = HashMap::new();
                for id in &b.particles {
                    if let Some(&k) = owner.get(id)
                        && self.last[k].1 == b.phase
                    {
                        *held.entry(k).or_default() += 1;
                    }
                }
                // The share of the smaller of the two, so that a small droplet merging into a
                // large one is a parent as surely as a satellite pinching off is a child.
                let mut list: Vec<(usize, usize)> = held
                    .into_iter()
                    .filter(|&(k, n)| {
                        let smaller = b.particles.len().min(self.last[k].2.len());
                        n as f64 >= (MIN_SHARE * smaller as f64).max(1.0)
                    })
                    .collect();
                list.sort_unstable();
                list
            })
            .collect();
        // The oldest parent's id goes to the child holding most of that parent.
        let mut heir: HashMap<usize, (usize, usize)> = HashMap::new(); // parent -> (held, child)
        for (child, list) in parents.iter().enumerate() {
            let Some(&(oldest, held)) = list.iter().min_by_key(|(k, _)| self.last[*k].0) else {
                continue;
            };
            let entry = heir.entry(oldest).or_insert((held, child));
            if held > entry.0 {
                *entry = (held, child);
            }
        }
        let mut ids: Vec<Option<u32>> = vec![None; bodies.len()];
        for (&parent, &(_, child)) in &heir {
            ids[child] = Some(self.last[parent].0);
        }
        let ids: Vec<u32> = ids
            .into_iter()
            .map(|id| {
                id.unwrap_or_else(|| {
                    self.next_id += 1;
                    self.next_id
                })
            })
            .collect();
        let mut events = Vec::new();
        for (child, list) in parents.iter().enumerate() {
            if list.len() >= 2 {
                let mut before: Vec<u32> = list.iter().map(|(k, _)| self.last[*k].0).collect();
                before.sort_unstable();
                events.push(BodyEvent {
                    time,
                    kind: EventKind::Coalescence,
                    phase: bodies[child].phase,
                    before,
                    after: vec![ids[child]],
                });
            }
        }
        for (parent, (id, phase, _)) in self.last.iter().enumerate() {
            let mut after: Vec<u32> = (0..bodies.len())
                .filter(|&c| parents[c].iter().any(|(k, _)| *k == parent))
                .map(|c| ids[c])
                .collect();
            if after.len() >= 2 {
                after.sort_unstable();
                events.push(BodyEvent {
                    time,
                    kind: EventKind::Breakup,
                    phase: *phase,
                    before: vec![*id],
                    after,
                });
            }
        }
        // Those with no child now are missing, for a while.
        let seen = self.last.len() - self.missing.len();
        let frames_missing = |k: usize| if k < seen { 0 } else { self.missing[k - seen] };
        let childless: Vec<(usize, u32)> = (0..self.last.len())
            .filter(|&k| !parents.iter().flatten().any(|(p, _)| *p == k))
            .map(|k| (k, frames_missing(k) + 1))
            .filter(|&(_, frames)| frames <= MISSING_FRAMES)
            .collect();
        let mut last: Vec<(u32, u8, Vec<u32>)> = bodies
            .iter()
            .zip(&ids)
            .map(|(b, &id)| (id, b.phase, b.particles.clone()))
            .collect();
        last.extend(childless.iter().map(|&(k, _)| self.last[k].clone()));
        self.missing = childless.iter().map(|&(_, frames)| frames).collect();
        self.last = last;
        (ids, events)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Vec2;

    fn body(phase: u8, particles: std::ops::Range<u32>) -> Body {
        Body {
            phase,
            polygon: Vec::new(),
            area: particles.len() as f64,
            centroid: Vec2::ZERO,
            velocity: Vec2::ZERO,
            perimeter: 1.0,
            particles: particles.collect(),
        }
    }

    #[test]
    fn ids_persist_while_bodies_move() {
        let mut t = Tracker::default();
        let (first, events) = t.update(0.0, &[body(1, 0..100), body(1, 100..150)]);
        assert_eq!((first, events.len()), (vec![1, 2], 0));
        // Order changes and a few particles drift from one to the other: the ids follow.
        let (next, events) = t.update(0.1, &[body(1, 98..150), body(1, 0..98)]);
        assert_eq!((next, events.len()), (vec![2, 1], 0));
    }

    #[test]
    fn merging_bodies_keep_the_older_id_in_one_coalescence() {
        let mut t = Tracker::default();
        t.update(0.0, &[body(1, 0..100), body(1, 100..150)]);
        let (merged, events) = t.update(0.1, &[body(1, 0..150)]);
        assert_eq!(merged, vec![1]);
        assert_eq!(
            events,
            vec![BodyEvent {
                time: 0.1,
                kind: EventKind::Coalescence,
                phase: 1,
                before: vec![1, 2],
                after: vec![1],
            }]
        );
        // The smaller body had come first: it is the older, its id survives.
        let mut t = Tracker::default();
        t.update(0.0, &[body(1, 100..150)]);
        t.update(0.1, &[body(1, 100..150), body(1, 0..100)]);
        let (merged, _) = t.update(0.2, &[body(1, 0..150)]);
        assert_eq!(merged, vec![1]);
    }

    #[test]
    fn a_splitting_body_gives_one_breakup_and_two_ids_never_reused() {
        let mut t = Tracker::default();
        t.update(0.0, &[body(1, 0..150)]);
        let (pieces, events) = t.update(0.1, &[body(1, 0..50), body(1, 50..150)]);
        // The larger piece keeps the id.
        assert_eq!(pieces, vec![2, 1]);
        assert_eq!(events.len(), 1);
        assert_eq!(
            (events[0].kind, &events[0].before, &events[0].after),
            (EventKind::Breakup, &vec![1], &vec![1, 2])
        );
        // A body that vanishes takes its id with it; a new one gets a fresh id.
        let (_, _) = t.update(0.2, &[body(1, 50..150)]);
        let (fresh, _) = t.update(0.3, &[body(1, 50..150), body(1, 200..260)]);
        assert_eq!(fresh, vec![1, 3]);
    }

    /// Regression: a droplet under 5 % of the body it merged into vanished with no event,
    /// while the same droplet pinching off was a breakup. Both are events now.
    #[test]
    fn a_small_droplet_merging_is_a_coalescence_as_its_pinching_off_is_a_breakup() {
        let mut t = Tracker::default();
        t.update(0.0, &[body(1, 0..1000), body(1, 1000..1020)]);
        let (merged, events) = t.update(0.1, &[body(1, 0..1020)]);
        assert_eq!(merged, vec![1]);
        assert_eq!(events.len(), 1, "{events:?}");
        assert_eq!(
            (events[0].kind, &events[0].before),
            (EventKind::Coalescence, &vec![1, 2])
        );
        let (pieces, events) = t.update(0.2, &[body(1, 0..1000), body(1, 1000..1020)]);
        assert_eq!(pieces, vec![1, 3]);
        assert_eq!(events.len(), 1, "{events:?}");
        assert_eq!(events[0].kind, EventKind::Breakup);
    }

    /// Regression: the separator's oil layer went missing from the contours for one output
    /// and came back under a new id. A body unseen for up to two frames keeps its id.
    #[test]
    fn a_body_missing_for_a_frame_or_two_keeps_its_id() {
        let mut t = Tracker::default();
        t.update(0.0, &[body(1, 0..100), body(1, 100..150)]);
        let (ids, _) = t.update(0.1, &[body(1, 100..150)]);
        assert_eq!(ids, vec![2]);
        let (ids, events) = t.update(0.2, &[body(1, 100..150), body(1, 0..100)]);
        assert_eq!((ids, events.len()), (vec![2, 1], 0));
        // Missing for two frames, then back: still 1; for three, it is gone.
        t.update(0.3, &[]);
        t.update(0.4, &[]);
        let (ids, _) = t.update(0.5, &[body(1, 0..100)]);
        assert_eq!(ids, vec![1]);
        for k in 0..3 {
            t.update(0.6 + 0.1 * k as f64, &[]);
        }
        let (ids, _) = t.update(0.9, &[body(1, 0..100)]);
        assert_eq!(ids, vec![3]);
    }

    #[test]
    fn phases_do_not_descend_from_each_other() {
        let mut t = Tracker::default();
        t.update(0.0, &[body(1, 0..100)]);
        let (next, events) = t.update(0.1, &[body(2, 0..100)]);
        assert_eq!((next, events.len()), (vec![2], 0));
    }
}
