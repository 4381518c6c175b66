//! The level control loop (examples/level_in_process.rs, examples/level_controller.rs): the
//! examples' law, acting on the water outlet valve, brings the oil–water interface level
//! toward its set point against a step in the inflow, in-process and through a lockstep
//! node alike; the valve held still lets the level rise.

#[path = "../examples/common/level_law.rs"]
mod level_law;

use bubbly::command::{OUTLET_OPENING, PhaseFractions};
use bubbly::cosim::convert::separator_metrics;
use bubbly::cosim::{CoSim, NodeConfig, PacingMode, StepOutcome, TopicKind};
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{InflowCommand, OutletCommand, SeparatorMetrics, StepRequest};
use bubbly::{Command, Scene, Simulation};
use level_law::LevelLaw;

/// A tank 60 × 50 mm at Δx 2 mm (750 particles): water to 20 mm, oil to 30 mm, gas above;
/// water flows in through the left side below the interface, out through a valve in the
/// bottom (half open: it passes the inflow at 0.1 m/s), and the gas through a vent at P_b.
const TANK: &str = r#"
name = "level_tank"
[domain]
min = [0.0, 0.0]
max = [0.06, 0.05]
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
rectangle = { min = [0.0, 0.0], max = [0.06, 0.05] }
[[body]]
phase = "oil"
rectangle = { min = [0.0, 0.0], max = [0.06, 0.03] }
[[body]]
phase = "water"
rectangle = { min = [0.0, 0.0], max = [0.06, 0.02] }
[inlet.feed]
side = "left"
range = [0.006, 0.016]
velocity = 0.1
max_velocity = 0.2
phases = { oil = "oil", water = "water", gas = "gas" }
[outlet.water]
side = "bottom"
range = [0.024, 0.056]
max_flow_rate = 0.002
opening = 0.5
[outlet.vent]
side = "top"
range = [0.036, 0.052]
pressure = 1000.0
[separator]
phases = { oil = "oil", water = "water", gas = "gas" }
section = [0.012, 0.06]
oil_outlet = "vent"
water_outlet = "water"
[characteristic]
velocity = 0.2
length = 0.03
radius = 0.005
[eos]
background_pressure = 1000.0
background_in = "momentum"
[gravity]
hydrostatic_ghosts = true
acceleration = [0.0, -9.81]
[surface_tension]
model = "csf"
[surface_tension.pairs]
water.oil = 0.03
water.gas = 0.07
oil.gas = 0.025
[numerics]
dx = 0.002
h_over_dx = 1.4
kernel = "gaussian"
end_time = 0.3
output_interval = 0.05
"#;

const END: f64 = 0.3;
const PERIOD: f64 = 0.02;
/// The disturbance: the inflow steps from 0.1 to 0.15 m/s at t = 0 (a level rise of
/// 8 mm/s with the valve held).
const INFLOW: f64 = 0.15;
/// The level is to go 2 mm below where it starts.
const LOWER_BY: f64 = 0.002;

fn scene() -> Scene {
    Scene::parse(TANK, "level_tank", &[]).unwrap()
}

fn law(start_level: f64) -> LevelLaw {
    // The water surface is the section's 48 mm; the valve passes 0.002 m²/s at full opening.
    LevelLaw::tuned(start_level - LOWER_BY, PERIOD, 0.5, 0.048, 0.002, 0.1)
}

fn inflow_step() -> Command {
    Command::Inflow {
        inlet: "feed".into(),
        velocity: INFLOW,
        fractions: PhaseFractions {
            oil: 0.0,
            water: 1.0,
            gas: 0.0,
        },
        droplet_diameter: 0.0,
    }
}

fn level(sim: &Simulation) -> f64 {
    separator_metrics(sim, &sim.bodies(), "map", None)
        .0
        .water_level
}

/// The level at the end of each period, in-process; the valve follows the law when `law` is
/// given and stays as it is otherwise.
fn in_process(mut law: Option<&mut LevelLaw>) -> Vec<f64> {
    let mut sim = Simulation::new(scene()).unwrap();
    sim.apply(inflow_step()).unwrap();
    let mut levels = vec![level(&sim)];
    for k in 1..=(END / PERIOD).round() as usize {
        sim.advance_to(k as f64 * PERIOD).unwrap();
        let now = level(&sim);
        levels.push(now);
        if let Some(law) = law.as_deref_mut() {
            let opening = law.update(now);
            sim.apply(Command::Outlet {
                outlet: "water".into(),
                mode: OUTLET_OPENING,
                value: opening,
            })
            .unwrap();
        }
    }
    levels
}

/// The same loop through a lockstep node: grant a period, read `/bubbly/metrics`, send the
/// opening on `/bubbly/outlet`.
fn through_the_node(law: &mut LevelLaw) -> Vec<f64> {
    let mut config = NodeConfig::default();
    config.pacing.mode = PacingMode::Lockstep;
    // Every output at the control period: the node then ends its steps where advance_to
    // does (it shortens a step to land on each output time).
    let rate = 1.0 / PERIOD;
    config.rates = bubbly::contract::config::Rates {
        particles: 0.0,
        contours: 0.0,
        metrics: rate,
        status: rate,
        clock: rate,
    };
    let mut node = CoSim::new(Simulation::new(scene()).unwrap(), config);
    node.start();
    let step = InflowCommand {
        inlet: "feed".into(),
        velocity: INFLOW,
        water_fraction: 1.0,
        ..Default::default()
    };
    node.receive(TopicKind::Inflow, &step.to_cdr());
    let mut levels = vec![level(node.simulation())];
    for k in 1..=(END / PERIOD).round() as usize {
        let until = k as f64 * PERIOD;
        let grant = StepRequest {
            until,
            ..Default::default()
        };
        node.receive(TopicKind::StepRequest, &grant.to_cdr());
        while node.step().unwrap() == StepOutcome::Stepped {}
        let m = node
            .drain()
            .filter(|m| m.topic == TopicKind::Metrics)
            .map(|m| SeparatorMetrics::from_cdr(&m.cdr).unwrap())
            .next_back()
            .expect("metrics at the grant");
        assert!((m.header.stamp.seconds() - until).abs() < 1e-9);
        levels.push(m.water_level);
        let command = OutletCommand {
            outlet: "water".into(),
            mode: OutletCommand::OPENING,
            value: law.update(m.water_level),
            ..Default::default()
        };
        node.receive(TopicKind::Outlet, &command.to_cdr());
    }
    levels
}

#[test]
fn the_level_law_brings_the_interface_toward_its_set_point_after_an_inflow_step() {
    let held = in_process(None);
    let start = held[0];
    let mut law_a = law(start);
    let controlled = in_process(Some(&mut law_a));
    let mut law_b = law(start);
    let node = through_the_node(&mut law_b);
    let mm = |v: &[f64]| {
        v.iter()
            .map(|l| format!("{:.2}", l * 1e3))
            .collect::<Vec<_>>()
    };
    eprintln!("held:       {:?}", mm(&held));
    eprintln!("controlled: {:?}", mm(&controlled));
    eprintln!("node:       {:?}", mm(&node));
    let set_point = start - LOWER_BY;
    let (held_end, controlled_end) = (*held.last().unwrap(), *controlled.last().unwrap());
    // With the valve held the inflow step raises the level (8 mm/s: 2.4 mm by t = 0.3).
    assert!(held_end > start + 0.001, "held: {start} to {held_end}");
    // The law closes more than half of the 2 mm to its set point against it.
    assert!(
        (controlled_end - set_point).abs() < 0.5 * LOWER_BY,
        "controlled: from {start} to {controlled_end}, set point {set_point}"
    );
    // The node runs the same loop: its grants end where advance_to ends and its commands
    // apply between the same steps.
    assert_eq!(
        node, controlled,
        "the loop through the node differs from in-process"
    );
}
