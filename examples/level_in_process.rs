//! Level control on the separator, linked in-process: no node, no transport. The controller
//! advances a `Simulation` of config/scenes/separator_small.toml one control period (0.05 s)
//! at a time, reads the oil–water interface level from the separator metrics and sets the
//! water outlet valve's opening (the PI law in examples/common/level_law.rs) to hold the
//! level where it started. At t = 1 s the feed steps from 0.2 to 0.25 m/s: the disturbance.
//!
//! ```text
//! cargo run --release --example level_in_process                    # to t = 3 s
//! cargo run --release --example level_in_process -- 0.019 numerics.end_time=2
//! ```
//! The first argument is the set point in m (default: the level at t = 0); the others are
//! scene overrides (`--set`'s KEY=VALUE). `examples/level_controller.rs` runs the same loop
//! against a lockstep node over Zenoh; tests/level_loop.rs runs a short one on a small tank.

#[path = "common/level_law.rs"]
mod level_law;

use bubbly::command::OUTLET_OPENING;
use bubbly::cosim::convert::separator_metrics;
use bubbly::{Command, Scene, Simulation};
use level_law::LevelLaw;
use std::time::Instant;

const SCENE: &str = "config/scenes/separator_small.toml";
const PERIODS_PER_SECOND: f64 = 20.0;
const VALVE: &str = "water";
const FEED: &str = "feed";
/// The disturbance: the feed's velocity from this time on.
const STEP_AT: f64 = 1.0;
const STEPPED_VELOCITY: f64 = 0.25;
/// How fast the loop is to close the error, in s.
const TIME_CONSTANT: f64 = 0.5;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let set_point: Option<f64> = args.next().map(|a| a.parse()).transpose()?;
    let overrides: Vec<String> = args.collect();
    let scene = Scene::load(SCENE.as_ref(), &overrides)?;
    let end = scene.numerics.end_time;
    let valve = scene.outlet[VALVE].clone();
    let feed = scene.inlet[FEED].clone();
    let max_flow_rate = valve.max_flow_rate.expect("the water outlet is a valve");
    // The water surface the valve drains: the vessel before the weir, where the settling
    // section ends.
    let section = scene.separator.as_ref().and_then(|s| s.section);
    let width = section.map_or(scene.domain.max[0], |s| s[1]) - scene.domain.min[0];
    let mut sim = Simulation::new(scene)?;
    let read = |sim: &Simulation| separator_metrics(sim, &sim.bodies(), "map", None).0;
    let start = read(&sim);
    let mut law = LevelLaw::tuned(
        set_point.unwrap_or(start.water_level),
        1.0 / PERIODS_PER_SECOND,
        valve.opening,
        width,
        max_flow_rate,
        TIME_CONSTANT,
    );
    println!(
        "{} particles, set point {:.2} mm, gain {:.1} per m, reset {:.1} s, end {end} s",
        sim.particle_count(),
        law.set_point * 1e3,
        law.gain,
        law.reset_time
    );
    println!("{}", level_law::log_header());
    let started = Instant::now();
    let mut stepped = false;
    for k in 1.. {
        // k / 20 rather than k × 0.05: the time is then the double nearest to the decimal.
        let until = k as f64 / PERIODS_PER_SECOND;
        if until > end + 1e-9 {
            break;
        }
        sim.advance_to(until)?;
        let m = read(&sim);
        let opening = law.update(m.water_level);
        sim.apply(Command::Outlet {
            outlet: VALVE.into(),
            mode: OUTLET_OPENING,
            value: opening,
        })?;
        let water_out = m
            .outlets
            .iter()
            .find(|o| o.name == VALVE)
            .map_or(f64::NAN, |o| o.mass.iter().sum());
        println!(
            "{}",
            level_law::log_row(
                until,
                &law,
                m.water_level,
                opening,
                water_out / until,
                m.oil_layer_thickness
            )
        );
        if !stepped && until >= STEP_AT - 1e-9 {
            stepped = true;
            let f = sim.controls().inlets[FEED].fractions;
            sim.apply(Command::Inflow {
                inlet: FEED.into(),
                velocity: STEPPED_VELOCITY,
                fractions: f,
                droplet_diameter: feed.droplet_diameter,
            })?;
            println!("feed stepped to {STEPPED_VELOCITY} m/s");
        }
    }
    println!(
        "{:.1} s wall clock for {} s simulated ({} steps)",
        started.elapsed().as_secs_f64(),
        sim.time(),
        sim.diagnostics().step
    );
    Ok(())
}
