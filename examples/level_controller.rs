//! Level control on the separator over Zenoh: the controller grants a lockstep node one
//! control period (0.05 s) at a time, reads the oil–water interface level from
//! `/bubbly/metrics` at the end of each period and sets the water outlet valve's opening on
//! `/bubbly/outlet` (the PI law in examples/common/level_law.rs) to hold the level where it
//! started. At t = 1 s it steps the feed from 0.2 to 0.25 m/s on `/bubbly/inflow`: the
//! disturbance. The scene is config/scenes/separator_small.toml (2080 particles):
//!
//! ```text
//! terminal 1:  cargo run --release -- run config/scenes/separator_small.toml \
//!                  --node config/node_lockstep.toml
//! terminal 2:  cargo run --release --example level_controller [-- SET_POINT_M]
//! ```
//! Loopback only: the controller listens nowhere and connects to the node's default endpoint
//! tcp/127.0.0.1:7447. The node stops at its end time (3 s; `--set numerics.end_time=…`
//! shortens it), or a minute after the controller's last grant. `examples/level_in_process.rs`
//! runs the same loop without the node, and reads the valve and feed from the scene file;
//! this one takes them as the shipped scene declares them (below).

#[path = "common/level_law.rs"]
mod level_law;
#[path = "common/zenoh_link.rs"]
mod zenoh_link;

use bubbly::cosim::TopicKind;
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{InflowCommand, OutletCommand, SolverStatus};
use level_law::LevelLaw;
use std::time::Instant;
use zenoh_link::Lockstep;

const PERIODS_PER_SECOND: f64 = 20.0; // the node's default metrics rate
const VALVE: &str = "water";
const FEED: &str = "feed";
// As config/scenes/separator_small.toml declares them.
const OPENING: f64 = 0.75; // the valve's opening at the start
const MAX_FLOW_RATE: f64 = 0.004; // m²/s at full opening
const WIDTH: f64 = 0.11; // m of water surface before the weir
const FEED_FRACTIONS: [f64; 3] = [0.15, 0.75, 0.1]; // oil, water, gas
const DROPLET_DIAMETER: f64 = 0.006; // m
/// The disturbance: the feed's velocity from this time on.
const STEP_AT: f64 = 1.0;
const STEPPED_VELOCITY: f64 = 0.25;
/// How fast the loop is to close the error, in s.
const TIME_CONSTANT: f64 = 0.5;

fn main() -> anyhow::Result<()> {
    let set_point: Option<f64> = std::env::args().nth(1).map(|a| a.parse()).transpose()?;
    let mut node = Lockstep::connect(*b"bubbly-lvl-ctrl1")?;
    let (outlet, inflow) = (
        node.publisher(TopicKind::Outlet)?,
        node.publisher(TopicKind::Inflow)?,
    );
    let period = 1.0 / PERIODS_PER_SECOND;
    let mut law: Option<LevelLaw> = None;
    println!("{}", level_law::log_header());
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
        let law = law.get_or_insert_with(|| {
            let target = set_point.unwrap_or(m.water_level);
            LevelLaw::tuned(target, period, OPENING, WIDTH, MAX_FLOW_RATE, TIME_CONSTANT)
        });
        let opening = law.update(m.water_level);
        let water_out = m
            .outlets
            .iter()
            .find(|o| o.name == VALVE)
            .map_or(f64::NAN, |o| o.mass.iter().sum());
        let row = level_law::log_row(
            until,
            law,
            m.water_level,
            opening,
            water_out / until,
            m.oil_layer_thickness,
        );
        println!("{row}");
        if reached.health == SolverStatus::HEALTH_FINISHED {
            break;
        }
        // Zero stamps: each applies at once, while the node waits at t = until.
        let valve = OutletCommand {
            outlet: VALVE.into(),
            mode: OutletCommand::OPENING,
            value: opening,
            ..Default::default()
        };
        node.command(TopicKind::Outlet, &outlet, valve.to_cdr(), until)?;
        if (until - STEP_AT).abs() < 1e-9 {
            let [oil, water, gas] = FEED_FRACTIONS;
            let feed = InflowCommand {
                inlet: FEED.into(),
                velocity: STEPPED_VELOCITY,
                oil_fraction: oil,
                water_fraction: water,
                gas_fraction: gas,
                droplet_diameter: DROPLET_DIAMETER,
                ..Default::default()
            };
            node.command(TopicKind::Inflow, &inflow, feed.to_cdr(), until)?;
            println!("feed stepped to {STEPPED_VELOCITY} m/s");
        }
    }
    println!("{:.1} s wall clock", started.elapsed().as_secs_f64());
    Ok(())
}
