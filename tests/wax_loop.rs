//! The closed loop on the heat (examples/wax_controller.rs, examples/wax_in_process.rs): a
//! hotter pipe wall melts more of the paraffin deposit, as the node's metrics report it, and
//! the examples' control law decides as documented.

#[path = "../examples/common/wax_law.rs"]
mod wax_law;

use bubbly::cosim::{CoSim, NodeConfig, PacingMode, StepOutcome, TopicKind};
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{Header, HeaterCommand, SeparatorMetrics, StepRequest};
use bubbly::{Scene, Simulation};
use wax_law::{WaxAction, WaxLaw, WaxSample};

/// One metrics period, 3050 steps: each run takes about 8 s on 2 cores (the scene costs
/// about 2.6 ms a step at Δx 0.2 mm there), so two runs to 0.15 s would take 40 s.
const END: f64 = 0.05;

/// The coarse paraffin deposit (800 particles), its zone's ramp limit lifted, with
/// `pipe_wall` commanded to `set_point` K (a jump) at t = 0, run in lockstep to `END`: the last metrics.
fn run(set_point: f64) -> SeparatorMetrics {
    let scene = Scene::load(
        "config/scenes/paraffin_deposit.toml".as_ref(),
        &[
            "numerics.dx=0.0002".into(),
            format!("numerics.end_time={END}"),
            // A zone without a ramp limit, so that the command's ramp 0 jumps.
            "heater.pipe_wall.max_ramp_rate=inf".into(),
        ],
    )
    .unwrap();
    let mut config = NodeConfig::default();
    config.pacing.mode = PacingMode::Lockstep;
    let mut node = CoSim::new(Simulation::new(scene).unwrap(), config);
    node.start();
    let command = HeaterCommand {
        header: Header::default(), // a zero stamp: at once
        zone: "pipe_wall".into(),
        temperature: set_point,
        ramp_rate: 0.0,
    };
    node.receive(TopicKind::Heater, &command.to_cdr());
    node.receive(
        TopicKind::StepRequest,
        &StepRequest {
            until: END,
            ..Default::default()
        }
        .to_cdr(),
    );
    while node.step().unwrap() == StepOutcome::Stepped {}
    assert_eq!(node.simulation().time(), END);
    let last = node
        .drain()
        .filter(|m| m.topic == TopicKind::Metrics)
        .map(|m| SeparatorMetrics::from_cdr(&m.cdr).unwrap())
        .next_back()
        .unwrap();
    assert!((last.header.stamp.seconds() - END).abs() < 1e-9);
    last
}

#[test]
fn a_hotter_pipe_wall_melts_more_wax_and_draws_more_heat() {
    // Measured at t = 0.05 s (kg/m of melted wax of the 2.16e-3 kg/m deposit; heat flow of
    // the zone in W/m): 350 K 2.54e-6 and 660, 400 K 6.96e-5 (3.2 % of the deposit) and 1805;
    // for the record 340 K melts nothing yet (0.0, 438 W/m), 360 K 1.54e-5 (889 W/m). At
    // 340 K and 400 K by 0.1 s: 9.6e-6 and 1.76e-4; by 0.15 s: 2.8e-5 and 2.9e-4. The
    // asserted margins (10× and 5e-5 kg/m) leave room below the measured 27× and 6.7e-5.
    let (low, high) = (run(350.0), run(400.0));
    let zone = |m: &SeparatorMetrics| m.heaters.iter().find(|h| h.name == "pipe_wall").cloned();
    let (zl, zh) = (zone(&low).unwrap(), zone(&high).unwrap());
    assert_eq!((zl.set_point, zh.set_point), (350.0, 400.0));
    assert_eq!((zl.temperature, zh.temperature), (350.0, 400.0));
    // Measured from the particles: the wall midway between the fluid and its images holds
    // the zone's temperature; the wax and water within a kernel support of it, which began
    // at 320 K, are warmer the hotter the wall and still below it (measured 321.71 K under
    // 350 K, 323.72 K under 400 K: four rows deep, most of them barely warmed yet).
    for z in [&zl, &zh] {
        assert!((z.wall_temperature - z.temperature).abs() < 1e-9, "{z:?}");
        assert!(
            z.fluid_temperature > 320.0 && z.fluid_temperature < z.temperature,
            "{z:?}"
        );
    }
    assert!(
        zh.fluid_temperature > zl.fluid_temperature + 1.0,
        "{zl:?} {zh:?}"
    );
    assert!(low.melted_mass >= 0.0, "{}", low.melted_mass);
    // No particle has melted through yet: the smooth melted mass tells the runs apart.
    assert_eq!((low.solid_fraction, high.solid_fraction), (1.0, 1.0));
    assert!(
        high.melted_mass > 10.0 * low.melted_mass && high.melted_mass > low.melted_mass + 5e-5,
        "melted at 400 K {} kg/m, at 340 K {} kg/m",
        high.melted_mass,
        low.melted_mass
    );
    assert!(
        zh.heat_flow > zl.heat_flow,
        "heat flow at 400 K {} W/m, at 340 K {} W/m",
        zh.heat_flow,
        zl.heat_flow
    );
}

fn sample(time: f64, melted_mass: f64, solid_fraction: f64, zone_temperature: f64) -> WaxSample {
    // A deposit of 1 kg/m.
    WaxSample {
        time,
        melted_mass,
        solid_mass: solid_fraction,
        solid_fraction,
        zone_temperature,
    }
}

#[test]
fn the_wax_law_raises_while_too_slow_holds_while_ramping_or_fast_enough_and_resets_when_done() {
    // Target 1 s, periods of 0.1 s, 320 K up to 340 K at 50 K/s: steps of 5 K.
    let mut law = WaxLaw::new(1.0, 0.1, 320.0, 340.0, 50.0);
    assert_eq!((law.step, law.ramp_rate, law.margin), (5.0, 50.0, 1.5));
    // Nothing known yet: raise.
    assert_eq!(
        law.update(&sample(0.1, 0.0, 1.0, 320.0)),
        WaxAction::Raise(325.0)
    );
    // 0.85 kg/m left to melt (to a solid fraction of 0.05) in 0.8 s needs 1.06 kg/m/s; the
    // last period's 1 kg/m/s is too slow, but the zone is still on its way to 325 K: hold.
    let ramping = sample(0.2, 0.1, 0.9, 322.0);
    assert!((law.needed_rate(&ramping) - 0.85 / 0.8).abs() < 1e-12);
    assert_eq!(law.update(&ramping), WaxAction::Hold(325.0));
    // Caught up (within 0.5 K) and too slow: raise.
    assert_eq!(
        law.update(&sample(0.3, 0.15, 0.9, 324.6)),
        WaxAction::Raise(330.0)
    );
    // 3 kg/m/s is more than 1.5 × the 0.83 needed: hold.
    assert_eq!(
        law.update(&sample(0.4, 0.45, 0.8, 330.0)),
        WaxAction::Hold(330.0)
    );
    // 1 kg/m/s is more than the 0.8 needed, but not 1.5 times as much: raise.
    assert_eq!(
        law.update(&sample(0.5, 0.55, 0.7, 330.0)),
        WaxAction::Raise(335.0)
    );
    // Up to the maximum, and no further.
    assert_eq!(
        law.update(&sample(0.6, 0.65, 0.6, 335.0)),
        WaxAction::Raise(340.0)
    );
    assert_eq!(
        law.update(&sample(0.7, 0.7, 0.5, 340.0)),
        WaxAction::Hold(340.0)
    );
    // Past the target the needed rate is infinite.
    assert_eq!(
        law.needed_rate(&sample(1.1, 0.9, 0.1, 340.0)),
        f64::INFINITY
    );
    // Removed at a solid fraction of 0.05 (3 of 60 particles): back to the base.
    assert_eq!(
        law.update(&sample(0.8, 0.97, 3.0 / 60.0, 340.0)),
        WaxAction::Done(320.0)
    );
    assert_eq!(law.set_point(), 320.0);
}

/// A command's ramp of 0 (the ROS message's default) ramps at the zone's limit: the shipped
/// deposit's 50 K/s zone, commanded from 320 K to 400 K, is at 320.5 K after 0.01 s, not
/// at 400 K.
#[test]
fn a_ramp_of_zero_keeps_the_zones_ramp_limit() {
    let scene = Scene::load(
        "config/scenes/paraffin_deposit.toml".as_ref(),
        &["numerics.dx=0.0002".into()],
    )
    .unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    sim.apply(bubbly::Command::Heater {
        zone: "pipe_wall".into(),
        temperature: 400.0,
        ramp_rate: 0.0,
    })
    .unwrap();
    let zone = |sim: &Simulation| sim.controls().heaters["pipe_wall"];
    assert_eq!(
        (zone(&sim).ramp_rate, zone(&sim).temperature),
        (50.0, 320.0)
    );
    sim.advance_to(0.01).unwrap();
    assert!(
        (zone(&sim).temperature - 320.5).abs() < 1e-9,
        "{:?}",
        zone(&sim)
    );
}
