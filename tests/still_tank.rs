//! A closed tank of still water at water's viscosity (μ = 0.001) stays still under gravity.
//! Two things made it move, measured on this tank (docs/validation.md, 2026-12-17): a
//! pressure gradient that sees a negative pressure under the lid (the default transport-
//! velocity placement leaves `P_b` out of it, and the hydrostatic start gives the top
//! `P_b − ρ g H / 2`) turns the rows under the lid tensile, and mirror ghosts that copy
//! their source's pressure leave those rows half a row short of support.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::{Scene, Simulation};

/// Water 32 mm deep and 20 mm wide in a no-slip box, Δx = 0.4 mm (4000 particles), at rest
/// on the hydrostatic start; `overrides` on top.
fn tank(overrides: &[&str]) -> Simulation {
    let text = r#"
name = "still_tank"
[domain]
min = [0.0, 0.0]
max = [0.02, 0.032]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "no_slip"
top = "no_slip"
[phase.water]
density = 1000.0
viscosity = 0.001
[phase.oil]
density = 800.0
viscosity = 0.005
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.02, 0.032] }
[characteristic]
velocity = 0.1
length = 0.032
radius = 0.002
[gravity]
acceleration = [0.0, -9.81]
[surface_tension]
coefficient = 0.01
[repulsion]
coefficient = 0.02
[numerics]
dx = 0.0004
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = 0.03
output_interval = 0.005
"#;
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Simulation::new(Scene::parse(text, "still_tank.toml", &overrides).unwrap()).unwrap()
}

/// The largest particle speed over outputs every 5 ms up to 30 ms (about three acoustic
/// periods of the column), or the error that stopped the run.
fn largest_speed(sim: &mut Simulation) -> Result<f64, String> {
    let mut largest: f64 = 0.0;
    for k in 1..=6 {
        sim.advance_to(0.005 * k as f64)
            .map_err(|e| e.to_string())?;
        let p = sim.solver().particles();
        let v = (0..p.n_fluid)
            .map(|i| p.vel[i].length() as f64)
            .fold(0.0, f64::max);
        largest = largest.max(v);
    }
    Ok(largest)
}

/// The column's free acoustic ringing would be about g H / c = 0.05 m/s here; the tank with
/// a positive gradient pressure and hydrostatic ghosts stays below 1 % of it (measured
/// 1.0e-4 m/s), with copied ghosts below 2 % (measured 9.4e-4 m/s). With the default
/// placement the rows under the lid go tensile (measured 0.05 m/s by 30 ms): the test keeps
/// that too, so that a change to the default shows here.
#[test]
fn a_still_tank_of_water_stays_still() {
    let positive = ["eos.background_pressure=300", "eos.background_in=momentum"];
    let with = |extra: &[&'static str]| {
        let mut all: Vec<&str> = positive.to_vec();
        all.extend_from_slice(extra);
        largest_speed(&mut tank(&all))
    };
    let hydrostatic = with(&["gravity.hydrostatic_ghosts=true"]).unwrap();
    assert!(hydrostatic < 5e-4, "hydrostatic ghosts: {hydrostatic} m/s");
    let copied = with(&[]).unwrap();
    assert!(
        copied < 1e-3 * 2.0 && copied > hydrostatic,
        "copied ghosts: {copied} m/s"
    );
    let tensile = largest_speed(&mut tank(&[])).unwrap();
    assert!(tensile > 0.01, "default placement: {tensile} m/s");
}

/// Regression: the shipped oil droplet (paper 5.1) stopped at t = 0.040 at R/Δx 5 (a water
/// particle left through the lid) before its scene put `P_b` in the gradient and the head in
/// the ghosts. At R/Δx 5 it now rises through t = 0.06, one droplet, without a stop
/// (measured 2026-12-17: it runs to its end time, 0.3 s, centroid 6.0 → 22.4 mm).
#[test]
fn the_oil_droplet_rises_past_where_it_used_to_stop() {
    let scene = Scene::load(
        "config/scenes/oil_droplet.toml".as_ref(),
        &["numerics.dx=0.0004".into(), "numerics.end_time=0.06".into()],
    )
    .unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let start = sim.bodies()[0].centroid.y as f64;
    sim.advance_to(0.06).unwrap();
    let bodies = sim.bodies();
    assert_eq!(bodies.len(), 1);
    let risen = bodies[0].centroid.y as f64 - start;
    assert!(risen > 0.001, "rose {risen} m");
}

/// Regression: water 30 mm deep under gas (40 kg/m³, ratio 25) in a 60 × 40 mm box with
/// free-slip mirror sides and hydrostatic ghosts (580 particles). A water particle at the
/// interface crossed the right side at t = 0.295 s and stopped the run. A particle that
/// crosses a mirror side is now reflected back (measured: one, by t = 0.4 s, the fastest
/// particle below 0.13 m/s); the run summary counts them. The crossing itself hangs on the
/// trajectory, so the test asserts the run, not the count (`tests` in `sph::boundary`
/// check the reflection).
#[test]
fn a_particle_that_crosses_a_mirror_side_is_turned_back() {
    let text = r#"
name = "water_under_gas"
[domain]
min = [0.0, 0.0]
max = [0.06, 0.04]
[boundary]
left = "free_slip"
right = "free_slip"
bottom = "free_slip"
top = "free_slip"
[phase.water]
density = 1000.0
viscosity = 0.005
[phase.gas]
density = 40.0
viscosity = 0.0005
eos_exponent = 1.4
[[body]]
phase = "gas"
rectangle = { min = [0.0, 0.0], max = [0.06, 0.04] }
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.06, 0.03] }
[characteristic]
velocity = 0.3
length = 0.03
radius = 0.003
[eos]
background_pressure = 1000.0
background_in = "momentum"
[gravity]
acceleration = [0.0, -9.81]
hydrostatic_ghosts = true
[surface_tension]
model = "csf"
coefficient = 0.07
[repulsion]
coefficient = 0.02
[numerics]
dx = 0.002
h_over_dx = 1.4
kernel = "gaussian"
cfl = 0.25
end_time = 0.4
output_interval = 0.1
"#;
    let mut sim = Simulation::new(Scene::parse(text, "water_under_gas", &[]).unwrap()).unwrap();
    // Outputs every 10 ms, as `bubbly run` took them when the crossing was measured (the
    // step lengths land on them, and the crossing depends on the trajectory).
    for k in 1..=40 {
        sim.advance_to(0.01 * k as f64).unwrap();
    }
    let reflected = sim.solver().counters().mirror_reflections;
    assert!(reflected <= 10, "{reflected} reflections");
    let speed = sim.diagnostics().max_speed;
    assert!(speed < 0.2, "max speed {speed} m/s");
}
