//! The wax loop of `wax_controller`, linked in-process: no node, no transport. The controller
//! advances a `Simulation` of config/scenes/paraffin_deposit.toml one control period (0.05 s)
//! at a time, reads the melted mass, the solid fraction and the `pipe_wall` zone, and raises
//! the zone's set point (the law in examples/common/wax_law.rs) until the deposit is gone,
//! which it should be by the target time. Coarse by default (Δx 0.2 mm, 740 particles) and
//! run to at most 4.5 s:
//!
//! ```text
//! cargo run --release --example wax_in_process                 # target 3.5 s
//! cargo run --release --example wax_in_process -- 3 numerics.end_time=5
//! ```
//! The first argument is the target time in s; the others are scene overrides (`--set`'s
//! KEY=VALUE, after the defaults above; `numerics.dx=0.0001` runs the scene at its own
//! resolution, 4× the particles). It stops once the deposit is removed or at the end time.
//! On 2 cores the coarse loop took 16 minutes (220 555 steps, 4.5 ms each): it removed the
//! deposit at t = 3.45 s with the wall at 410 K at most.

#[path = "common/wax_law.rs"]
mod wax_law;

use bubbly::{Command, Scene, Simulation};
use std::time::Instant;
use wax_law::{WaxAction, WaxLaw, WaxSample};

const PERIODS_PER_SECOND: f64 = 20.0;
const ZONE: &str = "pipe_wall";
const TARGET_S: f64 = 3.5;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let target = match args.next() {
        Some(a) => a.parse()?,
        None => TARGET_S,
    };
    let mut overrides = vec![
        "numerics.dx=0.0002".to_string(),
        "numerics.end_time=4.5".to_string(),
    ];
    overrides.extend(args);
    let scene = Scene::load("config/scenes/paraffin_deposit.toml".as_ref(), &overrides)?;
    let spec = scene.heater[ZONE].clone();
    let end = scene.numerics.end_time;
    let mut sim = Simulation::new(scene)?;
    let zone_index = sim
        .controls()
        .heaters
        .keys()
        .position(|name| name == ZONE)
        .expect("the scene has the zone");
    let mut law = WaxLaw::new(
        target,
        1.0 / PERIODS_PER_SECOND,
        spec.temperature,
        spec.max_temperature,
        spec.max_ramp_rate,
    );
    println!(
        "{} particles, target {target} s, end {end} s",
        sim.particle_count()
    );
    println!("{}", wax_law::log_header());
    let started = Instant::now();
    for k in 1.. {
        // k / 20 rather than k × 0.05: the time is then the double nearest to the decimal.
        let until = k as f64 / PERIODS_PER_SECOND;
        if until > end + 1e-9 {
            println!("the end time came with the deposit still there");
            break;
        }
        sim.advance_to(until)?;
        let heat = sim.heat_diagnostics().expect("the scene has heat");
        let zone = sim.controls().heaters[ZONE];
        let flow = sim.solver().zone_heat_flows()[zone_index];
        let sample = WaxSample {
            time: until,
            melted_mass: heat.melted_mass,
            solid_mass: heat.solid_mass,
            solid_fraction: heat.solid_fraction,
            zone_temperature: zone.temperature,
        };
        let action = law.update(&sample);
        // Applied now, between steps: the next period runs under it.
        sim.apply(Command::Heater {
            zone: ZONE.into(),
            temperature: action.set_point(),
            ramp_rate: law.ramp_rate,
        })?;
        println!("{}", wax_law::log_row(&sample, zone.target, flow, action));
        if let WaxAction::Done(_) = action {
            println!("{}", law.removed(until));
            break;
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
