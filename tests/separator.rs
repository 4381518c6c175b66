//! The separator metrics on `/bubbly/metrics`, read on a constructed vessel at rest whose
//! answers are known, and the `[separator]` table's errors by key.

use bubbly::cosim::convert::{FlowMark, separator_metrics, separator_metrics_with};
use bubbly::real::Vec2;
use bubbly::{Scene, Simulation};

/// A still vessel 100 × 60 mm at Δx 1 mm: water to 20 mm, oil to 32 mm, gas above, and an
/// oil droplet 10 × 4 mm in the water; a pressure outlet in the top, a valve in the
/// bottom; `[separator]` reads x 0..60 mm.
const VESSEL: &str = r#"
name = "vessel"
[domain]
min = [0.0, 0.0]
max = [0.1, 0.06]
[boundary]
left = "no_slip"
right = "no_slip"
bottom = "no_slip"
top = "no_slip"
[phase.water]
density = 1000.0
viscosity = 0.005
[phase.oil]
density = 850.0
viscosity = 0.01
[phase.gas]
density = 40.0
viscosity = 0.0005
eos_exponent = 1.4
[[body]]
phase = "gas"
rectangle = { min = [0.0, 0.0], max = [0.1, 0.06] }
[[body]]
phase = "oil"
rectangle = { min = [0.0, 0.0], max = [0.1, 0.032] }
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.1, 0.02] }
[[body]]
phase = "oil"
rectangle = { min = [0.01, 0.004], max = [0.02, 0.008] }
[outlet.vent]
side = "top"
range = [0.08, 0.09]
pressure = 0.0
[outlet.water]
side = "bottom"
range = [0.08, 0.09]
max_flow_rate = 0.001
opening = 0.0
[bodies]
phases = ["oil"]
[separator]
phases = { oil = "oil", water = "water", gas = "gas" }
section = [0.0, 0.06]
oil_outlet = "vent"
water_outlet = "water"
[characteristic]
velocity = 0.1
length = 0.06
[numerics]
dx = 0.001
h_over_dx = 1.4
kernel = "gaussian"
end_time = 0.01
output_interval = 0.005
"#;

#[test]
fn a_still_vessel_reads_its_levels_layers_and_droplets() {
    let sim = Simulation::new(Scene::parse(VESSEL, "vessel", &[]).unwrap()).unwrap();
    let (m, _) = separator_metrics(&sim, &sim.bodies(), "map", None);
    // Particle areas are 1/n: at the rest lattice n Δx² is 1 within a few parts in a
    // thousand, less by the walls and the free surface.
    let mm = |x: f64| x * 1e3;
    eprintln!(
        "water {:.3} mm, liquid {:.3} mm, oil in water {:.4}, droplets {} d32 {:.3} mm",
        mm(m.water_level),
        mm(m.liquid_level),
        m.oil_in_water,
        m.oil_droplet_count,
        mm(m.oil_droplet_d32)
    );
    // Water: 60 × 20 mm less the droplet's 40 mm², over 60 mm: 19.33 mm.
    assert!((m.water_level - 0.019333).abs() < 2e-4, "{}", m.water_level);
    assert!((m.liquid_level - 0.032).abs() < 3e-4, "{}", m.liquid_level);
    assert!((m.oil_layer_thickness - (0.032 - 0.019333)).abs() < 3e-4);
    // The layers are cut in strips of 10 Δx at their own levels: in the droplet's strip
    // (x 10 to 20 mm) the water stands to 16 mm, in the five others to 20. Below: 16 rows
    // of 10 with the droplet's 40, and 20 rows of 10 five times.
    assert!(
        (m.oil_in_water - 40.0 / 1160.0).abs() < 2e-3,
        "{}",
        m.oil_in_water
    );
    // Between the levels: in the droplet's strip the rows at 16.5 to 31.5 mm, the four
    // up to 19.5 water; elsewhere 12 rows of oil.
    assert!(
        (m.water_in_oil - 40.0 / 760.0).abs() < 2e-3,
        "{}",
        m.water_in_oil
    );
    assert!(m.gas_holdup.abs() < 1e-12, "{}", m.gas_holdup);
    // One oil droplet of 40 mm² (7.1 mm across; its contour cuts the rectangle's corners:
    // 6.8 measured) and the oil layer, which spans the width and is no closed body.
    assert_eq!(m.oil_droplet_count, 1);
    assert!((m.oil_droplet_d32 - (4.0 * 40e-6 / std::f64::consts::PI).sqrt()).abs() < 5e-4);
    assert_eq!((m.water_droplet_count, m.gas_bubble_count), (0, 0));
    // Nothing has come in or left yet, and there is no previous message for the flows.
    assert!(m.separation_efficiency.is_nan() && m.residence_time.is_nan());
    assert_eq!(m.phases, ["gas", "oil", "water"]);
    assert!(m.mass_flow_in.is_empty() && m.mass_flow_out.iter().all(|f| f.is_nan()));
}

/// The outlets' cuts, flows and the residence time from known flows: the previous message's
/// mark half a second back, with the vent (the oil outlet) having let out 0.17 kg/m of oil
/// (2e-4 m²) and 0.05 kg/m of water (5e-5 m²) and the water valve 0.017 kg/m of oil (2e-5
/// m²) and 0.3 kg/m of water (3e-4 m²) since. Gas flows count in no cut or residence.
#[test]
fn known_outflows_give_their_cuts_and_the_residence_time() {
    let sim = Simulation::new(Scene::parse(VESSEL, "vessel", &[]).unwrap()).unwrap();
    assert_eq!(sim.phase_names(), ["gas", "oil", "water"]);
    // Nothing has left yet: the mark now is all zeros; the one before is what had left
    // less what left since.
    let before = FlowMark {
        time: sim.time() - 0.5,
        inlets: Vec::new(),
        outlets: vec![vec![-0.004, -0.17, -0.05], vec![0.0, -0.017, -0.3]],
        outlets_fed: Vec::new(),
    };
    let (m, _) = separator_metrics(&sim, &sim.bodies(), "map", Some(&before));
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b.abs().max(1.0);
    assert!(
        close(m.mass_flow_out[1], 2.0 * (0.17 + 0.017)),
        "{:?}",
        m.mass_flow_out
    );
    assert!(
        close(m.mass_flow_out[2], 2.0 * (0.05 + 0.3)),
        "{:?}",
        m.mass_flow_out
    );
    assert!(close(m.mass_flow_out[0], 0.008), "{:?}", m.mass_flow_out);
    // A cut is of the liquid: the vent's 1e-4 m² of gas does not count.
    assert!(
        close(m.oil_outlet_water_cut, 5e-5 / (2e-4 + 5e-5)),
        "{}",
        m.oil_outlet_water_cut
    );
    assert!(
        close(m.water_outlet_oil_cut, 2e-5 / (2e-5 + 3e-4)),
        "{}",
        m.water_outlet_oil_cut
    );
    // Liquid out at 2 (2e-4 + 5e-5 + 2e-5 + 3e-4) m²/s; held: the 32 mm liquid level times
    // the 60 mm section.
    let held = m.liquid_level * 0.06;
    assert!((m.liquid_level - 0.032).abs() < 3e-4, "{}", m.liquid_level);
    let out = 2.0 * (2e-4 + 5e-5 + 2e-5 + 3e-4);
    assert!(close(m.residence_time, held / out), "{}", m.residence_time);
    // No inlet: no oil came in, so no efficiency.
    assert!(m.separation_efficiency.is_nan());
}

/// The separation efficiency from known masses: two feeds on the vessel's left had let in
/// 0.2 and 0.14 kg/m of oil, the vent (the oil outlet) had let out 0.17, of which 0.12 had
/// come in through the feeds (the rest is oil the vessel held at the start), and the water
/// valve 0.017. It is the share of the oil that came in since the start that left through
/// the oil outlet, whatever the previous message.
#[test]
fn known_inflows_and_outflows_give_the_separation_efficiency() {
    let feeds = r#"
[inlet.upper]
side = "left"
range = [0.022, 0.03]
max_velocity = 0.05
[inlet.lower]
side = "left"
range = [0.004, 0.012]
max_velocity = 0.05
"#;
    let text = VESSEL.replace("[outlet.vent]", &format!("{feeds}\n[outlet.vent]"));
    let sim = Simulation::new(Scene::parse(&text, "vessel", &[]).unwrap()).unwrap();
    assert_eq!(sim.phase_names(), ["gas", "oil", "water"]);
    // Inlets and outlets in name order: lower, upper; vent, water.
    let mark = FlowMark {
        time: sim.time(),
        inlets: vec![vec![0.0, 0.14, 0.5], vec![0.01, 0.2, 0.4]],
        outlets: vec![vec![0.004, 0.17, 0.05], vec![0.0, 0.017, 0.3]],
        outlets_fed: vec![vec![0.004, 0.12, 0.05], vec![0.0, 0.017, 0.3]],
    };
    let efficiency = |before: Option<&FlowMark>| {
        let (m, _) = separator_metrics_with(&sim, &sim.bodies(), "map", mark.clone(), before);
        m.separation_efficiency
    };
    let known = 0.12 / (0.2 + 0.14);
    assert!(
        (efficiency(None) - known).abs() < 1e-12,
        "{}",
        efficiency(None)
    );
    let before = FlowMark {
        time: sim.time() - 0.5,
        inlets: vec![vec![0.0, 0.1, 0.3], vec![0.0, 0.1, 0.3]],
        outlets: vec![vec![0.0, 0.1, 0.0], vec![0.0, 0.0, 0.1]],
        outlets_fed: vec![vec![0.0, 0.05, 0.0], vec![0.0, 0.0, 0.1]],
    };
    assert!((efficiency(Some(&before)) - known).abs() < 1e-12);
    // Before any oil has come in there is no share to give.
    let (m, _) = separator_metrics(&sim, &sim.bodies(), "map", None);
    assert!(
        m.separation_efficiency.is_nan(),
        "{}",
        m.separation_efficiency
    );
}

#[test]
fn a_scene_without_separator_reads_nan() {
    let text = VESSEL.split("[separator]").next().unwrap().to_string()
        + VESSEL.split("water_outlet = \"water\"").nth(1).unwrap();
    let sim = Simulation::new(Scene::parse(&text, "vessel", &[]).unwrap()).unwrap();
    let (m, _) = separator_metrics(&sim, &sim.bodies(), "map", None);
    assert!(m.water_level.is_nan() && m.gas_holdup.is_nan() && m.residence_time.is_nan());
    assert_eq!(m.oil_droplet_count, 0);
}

#[test]
fn bad_separator_entries_name_their_keys() {
    for (from, to, key) in [
        (
            "oil = \"oil\", water",
            "oil = \"tar\", water",
            "separator.phases.oil",
        ),
        (
            "section = [0.0, 0.06]",
            "section = [0.0, 0.2]",
            "separator.section",
        ),
        (
            "section = [0.0, 0.06]",
            "section = [0.05, 0.01]",
            "separator.section",
        ),
        (
            "oil_outlet = \"vent\"",
            "oil_outlet = \"weir\"",
            "separator.oil_outlet",
        ),
        (
            "water_outlet = \"water\"",
            "water_outlet = \"drain\"",
            "separator.water_outlet",
        ),
        (
            "phases = { oil = \"oil\", water = \"water\", gas = \"gas\" }\nsection",
            "phases = {}\nsection",
            "separator.phases",
        ),
    ] {
        let bad = VESSEL.replace(from, to);
        assert_ne!(bad, VESSEL, "{from}");
        let e = Scene::parse(&bad, "vessel", &[]).unwrap_err().to_string();
        assert!(e.contains(key), "{to}: {e}");
    }
}

/// The feed's buffer zone holds droplets and bubbles as they come in, and the ghosts beyond
/// its side continue them: neither is a body. Every body of the small separator at the start
/// and after 0.02 s lies in the domain and holds no buffer particle (the buffer's ghosts
/// made mirror-image droplets at x = −7 to −1 mm, a new id at every output).
#[test]
fn the_feeds_buffer_makes_no_bodies() {
    let scene = Scene::load("config/scenes/separator_small.toml".as_ref(), &[]).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    for t in [0.0, 0.02] {
        sim.advance_to(t).unwrap();
        let p = sim.solver().particles();
        let buffer: std::collections::HashSet<u32> = (0..p.n_fluid)
            .filter(|&i| p.kind[i] == bubbly::sph::fields::ParticleKind::Buffer)
            .map(|i| p.id[i])
            .collect();
        assert!(!buffer.is_empty());
        let (lo, hi) = (
            sim.solver().config().boundaries.lo,
            sim.solver().config().boundaries.hi,
        );
        let bodies = sim.bodies();
        assert!(!bodies.is_empty());
        for b in &bodies {
            assert!(
                b.centroid.cmpge(lo).all() && b.centroid.cmple(hi).all(),
                "t = {t}: a body at {:?}",
                b.centroid
            );
            assert!(b.particles.iter().all(|id| !buffer.contains(id)), "t = {t}");
            let within = |q: &&Vec2| q.cmpge(lo - 1e-9).all() && q.cmple(hi + 1e-9).all();
            assert!(
                b.polygon.iter().all(|q| within(&q)),
                "t = {t}: {:?}",
                b.polygon
            );
        }
    }
}

/// The small separator's oil outlet lets out the oil its bucket holds from the start at
/// once, while the oil of the feed needs at least 0.13 m / 0.2 m/s = 0.65 s to reach it: at
/// t = 0.05 s its separation efficiency is 0, known (it read 0.57 when the bucket's oil
/// counted), though the outlet has let out oil and the feed has let some in.
#[test]
fn the_separation_efficiency_counts_only_the_oil_that_came_in() {
    let scene = Scene::load("config/scenes/separator_small.toml".as_ref(), &[]).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    sim.advance_to(0.05).unwrap();
    let (m, _) = separator_metrics(&sim, &sim.bodies(), "map", None);
    let oil = sim.phase_index("oil").unwrap() as usize;
    let outlet = m.outlets.iter().find(|o| o.name == "oil").unwrap();
    let feed_oil: f64 = m.inlets.iter().map(|i| i.mass[oil]).sum();
    assert!(outlet.mass[oil] > 0.0 && feed_oil > 0.0, "{outlet:?}");
    assert_eq!(outlet.fed_mass[oil], 0.0);
    assert_eq!(m.separation_efficiency, 0.0);
    // The feed's delivered fractions are over the run so far (no command changed them).
    let feed = &m.inlets[0];
    assert!(
        (feed.delivered_window - sim.time()).abs() < 1e-9,
        "{feed:?}"
    );
    let sum =
        feed.delivered_oil_fraction + feed.delivered_water_fraction + feed.delivered_gas_fraction;
    assert!((sum - 1.0).abs() < 1e-12, "{feed:?}");
}
