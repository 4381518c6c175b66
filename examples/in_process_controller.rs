//! The same control loop as `zenoh_controller`, linked in-process: no transport, the node's
//! messages and commands go through the Rust API. The controller advances the simulation one
//! period at a time, reads the metrics the node emits, and schedules a heater command for the
//! exact start of the next period. Run with `cargo run --release --example in_process_controller`.

use bubbly::cosim::{CoSim, NodeConfig, PacingMode, StepOutcome, TopicKind};
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{SeparatorMetrics, StepRequest};
use bubbly::{Command, Scene, Simulation};

fn main() -> anyhow::Result<()> {
    // The coarse Hysing bubble over a heated bottom (its zone `bottom_wall` ramps at up to
    // 10 K/s): 5000 particles, about a minute for 1 s of simulated time.
    let scene = Scene::load(
        "config/scenes/heated_bubble.toml".as_ref(),
        &["numerics.dx=0.02".into()],
    )?;
    let mut config = NodeConfig::default();
    config.pacing.mode = PacingMode::Lockstep;
    let mut node = CoSim::new(Simulation::new(scene)?, config);
    node.start();
    let (periods_per_second, set_point, gain) = (20.0, 0.15, 200.0);
    println!("{:>6} {:>10} {:>10}", "t", "rise m/s", "heater K");
    for k in 1..=20 {
        let until = k as f64 / periods_per_second;
        // The step grant and the outputs are the node's messages, as on the wire.
        node.receive(
            TopicKind::StepRequest,
            &StepRequest {
                until,
                ..Default::default()
            }
            .to_cdr(),
        );
        while node.step()? == StepOutcome::Stepped {}
        let metrics = node
            .drain()
            .rfind(|m| m.topic == TopicKind::Metrics)
            .map(|m| SeparatorMetrics::from_cdr(&m.cdr))
            .transpose()?;
        let rise = metrics.map_or(f64::NAN, |m| m.max_rise_velocity);
        let temperature = (293.15 + gain * (set_point - rise)).clamp(273.15, 373.15);
        let command = Command::Heater {
            zone: "bottom_wall".into(),
            temperature,
            ramp_rate: 0.0,
        };
        node.schedule(Some(until), command)
            .map_err(anyhow::Error::msg)?;
        println!("{until:>6.2} {rise:>10.4} {temperature:>10.2}");
    }
    Ok(())
}
