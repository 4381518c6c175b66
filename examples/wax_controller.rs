//! A closed loop on the heat over Zenoh: the controller grants a lockstep node one control
//! period (0.05 s of simulated time) at a time, reads the melted mass, the solid fraction and
//! the `pipe_wall` zone from `/bubbly/metrics` at the end of each period, and raises the
//! zone's set point (`/bubbly/heater`, stamped for that moment, ramping at 50 K/s) while the
//! wax melts slower than it must to be gone by the target time (the law is in
//! examples/common/wax_law.rs). Once the solid fraction is at most 0.05 it sets the wall back
//! to 320 K and stops. The scene is config/scenes/paraffin_deposit.toml, coarse (Δx 0.2 mm,
//! 740 particles), run to 4.5 s at most:
//!
//! ```text
//! terminal 1:  cargo run --release -- run config/scenes/paraffin_deposit.toml \
//!                  --set numerics.dx=0.0002 --set numerics.end_time=4.5 \
//!                  --node config/node_lockstep.toml
//! terminal 2:  cargo run --release --example wax_controller [-- TARGET_S]   # default 3.5
//! ```
//! On 2 cores that loop took 15 minutes (the deposit went at t = 3.4 s, the wall at 412.5 K
//! at most); with `--set numerics.end_time=0.6` the node stops after 12 periods, in about
//! 3.5 minutes. Loopback only: the controller listens nowhere and connects to the node's
//! default endpoint tcp/127.0.0.1:7447 (the node's Zenoh listens there only; its DDS
//! transport, not needed here, binds its UDP ports on 0.0.0.0 although its networks are
//! 127.0.0.1 only: `[ros2] enabled = false` in the node settings leaves it out). The node
//! stops at its end time, or a minute after the controller's last grant (`lockstep_timeout_s`
//! in config/node_lockstep.toml); Ctrl-C stops it at once. `examples/wax_in_process.rs` runs
//! the same loop without the node.

#[path = "common/wax_law.rs"]
mod wax_law;
#[path = "common/zenoh_link.rs"]
mod zenoh_link;

use bubbly::cosim::TopicKind;
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{Header, HeaterCommand, SolverStatus, Time};
use std::time::Instant;
use wax_law::{WaxAction, WaxLaw, WaxSample};
use zenoh_link::Lockstep;

const PERIODS_PER_SECOND: f64 = 20.0; // the node's default metrics rate
const ZONE: &str = "pipe_wall";
const TARGET_S: f64 = 3.5;
// The zone as config/scenes/paraffin_deposit.toml declares it.
const BASE: f64 = 320.0; // K, at the start
const MAX: f64 = 420.0; // K, max_temperature
const RAMP: f64 = 50.0; // K/s, max_ramp_rate

fn main() -> anyhow::Result<()> {
    let target = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => TARGET_S,
    };
    let mut node = Lockstep::connect(*b"bubbly-wax-ctrl1")?;
    let heater = node.publisher(TopicKind::Heater)?;
    let mut law = WaxLaw::new(target, 1.0 / PERIODS_PER_SECOND, BASE, MAX, RAMP);
    println!("target {target} s");
    println!("{}", wax_law::log_header());
    let started = Instant::now();
    for k in 1.. {
        // k / 20 rather than k × 0.05: the grant is then the double nearest to the decimal.
        let until = k as f64 / PERIODS_PER_SECOND;
        let (reached, there) = node.grant(until)?;
        if !there {
            println!("the node finished at t = {} s", reached.sim_time);
            break;
        }
        let m = node.latest.clone().expect("metrics at the grant");
        let zone = m
            .heaters
            .iter()
            .find(|h| h.name == ZONE)
            .ok_or_else(|| anyhow::anyhow!("the metrics have no heater zone {ZONE}"))?;
        let sample = WaxSample {
            time: until,
            melted_mass: m.melted_mass,
            solid_mass: m.solid_mass,
            solid_fraction: m.solid_fraction,
            zone_temperature: zone.temperature,
        };
        let action = law.update(&sample);
        let row = wax_law::log_row(&sample, zone.set_point, zone.heat_flow, action);
        println!("{row}");
        if reached.health == SolverStatus::HEALTH_FINISHED {
            match action {
                WaxAction::Done(_) => println!("{}", law.removed(until)),
                _ => println!("the node reached its end time with the deposit still there"),
            }
            break;
        }
        let command = HeaterCommand {
            header: Header {
                stamp: Time::from_seconds(until),
                frame_id: String::new(),
            },
            zone: ZONE.into(),
            temperature: action.set_point(),
            ramp_rate: law.ramp_rate,
        };
        // Before the next grant, wait for the node to confirm the command (it applies at
        // once: the node waits at t = until).
        node.command(TopicKind::Heater, &heater, command.to_cdr(), until)?;
        if let WaxAction::Done(_) = action {
            println!("{}", law.removed(until));
            break;
        }
    }
    println!("{:.1} s wall clock", started.elapsed().as_secs_f64());
    Ok(())
}
