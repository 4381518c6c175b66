//! A closed-loop controller that drives a running bubbly node over Zenoh, FMI-style: it
//! grants the node one control period at a time (lockstep), reads the bubble metrics the
//! node publishes at the end of each period, and sets the bottom heater by a proportional law
//! on the bubble's rise velocity, stamped to apply exactly at the start of the next period.
//!
//! ```text
//! terminal 1:  cargo run --release -- run config/scenes/heated_bubble.toml --set numerics.dx=0.02 \
//!                  --node config/node_lockstep.toml
//! terminal 2:  cargo run --release --example zenoh_controller
//! ```
//! Loopback only: it connects to the node's default endpoint tcp/127.0.0.1:7447.
//! (The heater holds a set point today; the thermal module will make it act on the flow.)

#[path = "common/zenoh_link.rs"]
mod zenoh_link;

use bubbly::cosim::TopicKind;
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{
    Header, HeaterCommand, SeparatorMetrics, SolverStatus, StepRequest, Time,
};
use std::time::{Duration, Instant};
use zenoh_link::{NodeLink, Sender};

const PERIODS_PER_SECOND: f64 = 20.0;
const PERIODS: usize = 20;
const RISE_SET_POINT: f64 = 0.15; // m/s
const GAIN: f64 = 200.0; // K per m/s of error
const BASE: f64 = 293.15; // K

fn main() -> anyhow::Result<()> {
    let link = NodeLink::connect()?;
    let (status, metrics) = (
        link.subscribe(TopicKind::Status)?,
        link.subscribe(TopicKind::Metrics)?,
    );
    let (step, heater) = (
        link.publisher(TopicKind::StepRequest)?,
        link.publisher(TopicKind::Heater)?,
    );
    let mut sender = Sender::new(*b"bubbly-example-1");

    println!(
        "{:>6} {:>10} {:>12} {:>10}",
        "t", "rise m/s", "heater K", "status"
    );
    let mut latest: Option<SeparatorMetrics> = None;
    for k in 1..=PERIODS {
        // k / 20 rather than k × 0.05: the grant is then the double nearest to the decimal.
        let until = k as f64 / PERIODS_PER_SECOND;
        let request = StepRequest {
            header: Header::default(),
            until,
        }
        .to_cdr();
        // Resend until the node reports the granted time: the first request may go out
        // before the node's subscriber is known here.
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut last_sent = Instant::now() - Duration::from_secs(1);
        let reached = loop {
            if last_sent.elapsed() > Duration::from_millis(500) {
                sender.send(&step, request.clone())?;
                last_sent = Instant::now();
            }
            while let Ok(Some(s)) = metrics.try_recv() {
                latest = Some(SeparatorMetrics::from_cdr(&s.payload().to_bytes())?);
            }
            if let Ok(Some(s)) = status.try_recv() {
                let s = SolverStatus::from_cdr(&s.payload().to_bytes())?;
                if s.health == SolverStatus::HEALTH_FAILED {
                    anyhow::bail!("the node failed: {}", s.health_detail);
                }
                if s.sim_time >= until - 1e-9 {
                    break s;
                }
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "no answer from the node for 60 s"
            );
            std::thread::sleep(Duration::from_millis(1));
        };
        let rise = latest.as_ref().map_or(f64::NAN, |m| m.max_rise_velocity);
        let error = if rise.is_finite() {
            RISE_SET_POINT - rise
        } else {
            0.0
        };
        let temperature = (BASE + GAIN * error).clamp(273.15, 373.15);
        let command = HeaterCommand {
            header: Header {
                stamp: Time::from_seconds(until),
                frame_id: String::new(),
            },
            zone: "bottom_wall".into(),
            temperature,
            ramp_rate: 0.0,
        };
        sender.send(&heater, command.to_cdr())?;
        println!(
            "{until:>6.2} {rise:>10.4} {temperature:>12.2} {:>10}",
            reached.last_command_detail
        );
        if reached.health == SolverStatus::HEALTH_FINISHED {
            break;
        }
    }
    Ok(())
}
