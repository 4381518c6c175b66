//! Bubbles and droplets on real particle states: their measures, and ids and events over
//! frames (the tracker's rules are unit-tested in `src/analysis/tracking.rs`).

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::analysis::tracking::{EventKind, Tracker};
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{BodyEvent, Contours};
use bubbly::{Scene, Simulation};
use std::process::Command;

/// Two droplets of `inner` in `outer`, their edges `gap` apart (overlapping where it is
/// negative: one droplet with a neck), moving at `speed` towards each other (apart where it
/// is negative); R/Δx 20.
fn two_droplets(gap: f64, speed: f64) -> Scene {
    Scene::parse(&two_droplets_text(gap, speed), "two_droplets.toml", &[]).unwrap()
}

fn two_droplets_text(gap: f64, speed: f64) -> String {
    let (r, dx) = (0.1, 0.005);
    let x = 0.5 * gap + r;
    format!(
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
velocity = [{back}, 0.0]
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
        back = -speed,
    )
}

/// A disc at R/Δx 20: its contour's area within 1 % of πR², circularity within 2 % of 1
/// (measured 2026-12-16: +0.34 %, 0.9939).
#[test]
fn a_disc_measures_its_area_and_circularity() {
    let sim = Simulation::new(two_droplets(0.2, 0.0)).unwrap();
    let bodies = sim.bodies();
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
    let (first, _) = tracker.update(0.0, &sim.bodies());
    assert_eq!(first.len(), 2);
    let older = *first.iter().min().unwrap();
    let mut events = Vec::new();
    let mut last = first;
    for k in 1..=15 {
        let t = 0.01 * k as f64;
        sim.advance_to(t).unwrap();
        let (tracked, new) = tracker.update(t, &sim.bodies());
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

/// `bubbly run` publishes the coalescence of the colliding droplets on `/bubbly/events` and
/// records it: one `BodyEvent`, stamped at the contour output where two contours become one,
/// naming the ids those contours carry, on a channel whose QoS keeps the last 1000.
#[test]
fn a_coalescence_is_published_and_recorded_with_the_contour_ids() {
    let dir = std::env::temp_dir().join(format!("bubbly-events-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("two_droplets.toml");
    std::fs::write(&scene, two_droplets_text(0.02, 0.5)).unwrap();
    let mcap = dir.join("events.mcap");
    let run = Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .arg("run")
        .arg(&scene)
        .args(["--offline", "--set", "numerics.end_time=0.1", "--out"])
        .arg(&mcap)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let bytes = std::fs::read(&mcap).unwrap();
    let (mut contours, mut events) = (Vec::new(), Vec::new());
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/bubbly/contours" => contours.push(Contours::from_cdr(&m.data).unwrap()),
            "/bubbly/events" => {
                let qos = &m.channel.metadata["offered_qos_profiles"];
                assert!(qos.contains("depth: 1000") && qos.contains("reliability: 1"));
                events.push(BodyEvent::from_cdr(&m.data).unwrap());
            }
            _ => {}
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let ids: Vec<Vec<u32>> = contours
        .iter()
        .map(|c| {
            let mut ids: Vec<u32> = c.contours.iter().map(|c| c.id).collect();
            ids.sort_unstable();
            ids
        })
        .collect();
    assert_eq!(events.len(), 1, "{events:?}");
    let e = &events[0];
    assert_eq!(
        (e.kind.as_str(), e.phase.as_str()),
        ("coalescence", "inner")
    );
    let at = contours
        .iter()
        .position(|c| c.header.stamp == e.header.stamp)
        .expect("the event's stamp is a contour output's");
    assert!(at >= 1);
    assert_eq!(e.before, ids[at - 1], "the two droplets before");
    assert_eq!(e.after, ids[at], "the merged one");
    assert_eq!(e.after, [ids[0][0]], "keeps the older id");
}
