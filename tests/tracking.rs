//! Bubbles and droplets on real particle states: their measures, and ids and events over
//! frames (the tracker's rules are unit-tested in `src/analysis/tracking.rs`).

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::analysis::bodies::dispersed_bodies;
use bubbly::analysis::tracking::{EventKind, Tracker};
use bubbly::{Scene, Simulation};

/// Two droplets of `inner` in `outer`, their edges `gap` apart, moving at `speed` towards
/// each other; R/Δx 20.
fn two_droplets(gap: f64, speed: f64) -> Scene {
    let (r, dx) = (0.1, 0.005);
    let x = 0.5 * gap + r;
    let text = format!(
        r#"
name = "two_droplets"
[domain]
min = [0.0, 0.0]
max = [0.8, 0.4]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "free_slip"
top = "free_slip"
[phase.outer]
density = 1.0
viscosity = 0.05
[phase.inner]
density = 1.0
viscosity = 0.05
[[body]]
phase = "outer"
rectangle = {{ min = [0.0, 0.0], max = [0.8, 0.4] }}
[[body]]
phase = "inner"
circle = {{ center = [{left}, 0.2], radius = {r} }}
velocity = [{speed}, 0.0]
[[body]]
phase = "inner"
circle = {{ center = [{right}, 0.2], radius = {r} }}
velocity = [-{speed}, 0.0]
[characteristic]
velocity = 1.0
radius = {r}
[eos]
sound_speed = 20.0
background_pressure = 20.0
[surface_tension]
coefficient = 1.0
[repulsion]
coefficient = 0.02
[numerics]
dx = {dx}
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = 0.2
output_interval = 0.01
"#,
        left = 0.4 - x,
        right = 0.4 + x,
    );
    Scene::parse(&text, "two_droplets.toml", &[]).unwrap()
}

/// A disc at R/Δx 20: its contour's area within 1 % of πR², circularity within 2 % of 1
/// (measured 2026-12-16: +0.34 %, 0.9939).
#[test]
fn a_disc_measures_its_area_and_circularity() {
    let sim = Simulation::new(two_droplets(0.2, 0.0)).unwrap();
    let bodies = dispersed_bodies(sim.solver(), 2);
    assert_eq!(bodies.len(), 2, "{bodies:?}");
    for b in &bodies {
        let area = b.area as f64 / (std::f64::consts::PI * 0.01);
        let circularity = b.circularity() as f64;
        assert!((area - 1.0).abs() < 0.01, "area over πR² {area}");
        assert!(
            (circularity - 1.0).abs() < 0.02,
            "circularity {circularity}"
        );
    }
}

/// Two droplets driven into each other merge: one coalescence event, and the merged droplet
/// keeps the older id (measured 2026-12-16: they merge by t = 0.02).
#[test]
fn colliding_droplets_coalesce_into_the_older_id() {
    let mut sim = Simulation::new(two_droplets(0.02, 0.5)).unwrap();
    let mut tracker = Tracker::default();
    let (first, _) = tracker.update(0.0, &dispersed_bodies(sim.solver(), 2));
    assert_eq!(first.len(), 2);
    let older = *first.iter().min().unwrap();
    let mut events = Vec::new();
    let mut last = first;
    for k in 1..=15 {
        let t = 0.01 * k as f64;
        sim.advance_to(t).unwrap();
        let (tracked, new) = tracker.update(t, &dispersed_bodies(sim.solver(), 2));
        events.extend(new);
        last = tracked;
    }
    assert_eq!(last.len(), 1, "{} bodies at the end", last.len());
    assert_eq!(last[0], older);
    let merges: Vec<_> = events
        .iter()
        .filter(|e| e.kind == EventKind::Coalescence)
        .collect();
    assert_eq!(merges.len(), 1, "{events:?}");
    assert_eq!(merges[0].after, vec![older]);
    assert_eq!(merges[0].before.len(), 2);
}
