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

/// One droplet of `inner` in `outer`, centre `centre`, radius 0.1 m, both at `velocity`, in the
/// 0.8 × 0.4 m box with `sides` (left/right) and free-slip bottom and top, Δx `dx`.
fn one_droplet(sides: &str, centre: [f64; 2], velocity: f64, dx: f64) -> Scene {
    let text = two_droplets_text(0.2, 0.0)
        .replace(
            "left = \"free_slip\"\nright = \"free_slip\"",
            &format!("left = \"{sides}\"\nright = \"{sides}\""),
        )
        .replace("dx = 0.005", &format!("dx = {dx}"))
        .replace(
            "max = [0.8, 0.4] }\n",
            &format!("max = [0.8, 0.4] }}\nvelocity = [{velocity}, 0.0]\n"),
        );
    // Keep the first droplet only, where it is asked for.
    let first = text.find("[[body]]\nphase = \"inner\"").unwrap();
    let second = text[first + 1..].find("[[body]]").unwrap() + first + 1;
    let end = text[second..].find("[characteristic]").unwrap() + second;
    let droplet = format!(
        "[[body]]\nphase = \"inner\"\ncircle = {{ center = [{}, {}], radius = 0.1 }}\nvelocity = [{velocity}, 0.0]\n",
        centre[0], centre[1]
    );
    let text = format!("{}{droplet}{}", &text[..first], &text[end..]);
    Scene::parse(&text, "one_droplet.toml", &[]).unwrap()
}

/// A droplet touching a free-slip side is one body of its own area (it measured 1.9–2.4
/// times its area when its mirror image beyond the side was part of it); one cut in half by
/// the side is half a disc, closed along the side.
#[test]
fn a_droplet_at_a_mirror_side_is_measured_without_its_image() {
    let disc = std::f64::consts::PI * 0.01;
    for (x, share) in [(0.1, 1.0), (0.0, 0.5)] {
        let sim = Simulation::new(one_droplet("free_slip", [x, 0.2], 0.0, 0.005)).unwrap();
        let bodies = sim.bodies();
        assert_eq!(bodies.len(), 1, "{bodies:?}");
        let area = bodies[0].area as f64 / (share * disc);
        assert!(
            (area - 1.0).abs() < 0.02,
            "x = {x}: area over its share {area}"
        );
        assert!(bodies[0].centroid.x as f64 >= 0.0);
    }
}

/// A droplet across a periodic side is one body with its whole area and its centroid in the
/// domain; carried across the side it keeps its id and makes no events (it made 4 breakups
/// and 4 coalescences when the ghosts beyond the side were bodies of their own).
#[test]
fn a_droplet_across_a_periodic_side_is_one_body() {
    let disc = std::f64::consts::PI * 0.01;
    // A body is laid inside the domain only: centred on the side, half a disc.
    let sim = Simulation::new(one_droplet("periodic", [0.0, 0.2], 0.0, 0.005)).unwrap();
    let bodies = sim.bodies();
    assert_eq!(bodies.len(), 1, "{bodies:?}");
    assert!(
        (bodies[0].area as f64 / (0.5 * disc) - 1.0).abs() < 0.02,
        "{}",
        bodies[0].area
    );
    let cx = bodies[0].centroid.x as f64;
    assert!((0.0..0.1).contains(&cx), "centroid at x = {cx}");

    let mut sim = Simulation::new(one_droplet("periodic", [0.6, 0.2], 2.0, 0.01)).unwrap();
    let mut tracker = Tracker::default();
    let start = sim.bodies();
    let (first, _) = tracker.update(0.0, &start);
    assert_eq!(first.len(), 1);
    let (mut crossed, mut last_area) = (false, None::<f64>);
    for k in 1..=12 {
        let t = 0.01 * k as f64;
        sim.advance_to(t).unwrap();
        let bodies = sim.bodies();
        let (tracked, events) = tracker.update(t, &bodies);
        assert_eq!(tracked, first, "t = {t}: {bodies:?}");
        assert!(events.is_empty(), "t = {t}: {events:?}");
        // Measured: 0.972 to 0.987 of the start's (the coarse disc rings), 0.978, 0.980 and
        // 0.983 at the outputs across the side; from output to output at most 1.0 % after the
        // first (the start's lattice settling: 2.8 %).
        let area = bodies[0].area / start[0].area;
        assert!(
            (area - 1.0).abs() < 0.04,
            "t = {t}: area over the start's {area}"
        );
        if let Some(last) = last_area {
            let step = bodies[0].area as f64 / last;
            assert!(
                (step - 1.0).abs() < 0.02,
                "t = {t}: area over the last output's {step}"
            );
        }
        last_area = Some(bodies[0].area as f64);
        crossed |= bodies[0].centroid.x < 0.3;
    }
    assert!(crossed, "the droplet crossed the side");
}
