//! The node without transports, as a control loop that links the solver in-process uses it:
//! lockstep grants, commands stamped for exact times, rejections, output rates.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::cosim::{CoSim, Direction, Message, NodeConfig, StepOutcome, TopicKind};
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::*;
use bubbly::{Scene, Simulation};

/// Every allocation counted against the thread that makes it, for
/// [`a_replay_streams_its_recording`]: what a thread holds, and its peak since it was last
/// reset. Per thread, so that the tests running beside it do not count.
struct PerThreadCount;

thread_local! {
    static HELD: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
    static PEAK: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
}

fn count(bytes: isize) {
    // (`try_with`: a thread's last frees come after its locals are gone.)
    let _ = HELD.try_with(|held| {
        held.set(held.get() + bytes);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(held.get())));
    });
}

unsafe impl std::alloc::GlobalAlloc for PerThreadCount {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        count(layout.size() as isize);
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        count(-(layout.size() as isize));
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, size: usize) -> *mut u8 {
        count(size as isize - layout.size() as isize);
        unsafe { std::alloc::System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static ALLOCATOR: PerThreadCount = PerThreadCount;

/// A coarse Hysing bubble over a heated bottom (800 particles) under `node_toml`.
fn node(node_toml: &str, end_time: f64) -> CoSim {
    node_of("heated_bubble", node_toml, end_time)
}

/// Scene `config/scenes/NAME.toml` at Δx 0.05 under `node_toml`.
fn node_of(name: &str, node_toml: &str, end_time: f64) -> CoSim {
    node_set(name, node_toml, end_time, &[])
}

/// [`node_of`] with more scene overrides.
fn node_set(name: &str, node_toml: &str, end_time: f64, set: &[&str]) -> CoSim {
    let mut overrides = vec![
        "numerics.dx=0.05".to_string(),
        format!("numerics.end_time={end_time}"),
    ];
    overrides.extend(set.iter().map(|s| s.to_string()));
    let file = format!("config/scenes/{name}.toml");
    let scene = Scene::load(file.as_ref(), &overrides).unwrap();
    let config = NodeConfig::parse(node_toml, "test").unwrap();
    CoSim::new(Simulation::new(scene).unwrap(), config)
}

/// The channel scene (an inlet "feed" for water only, a pressure outlet "drain", 1600
/// particles) to `end_time`, under `node_toml`.
fn channel_node_with(node_toml: &str, end_time: f64) -> CoSim {
    let overrides = [format!("numerics.end_time={end_time}")];
    let scene = Scene::load("config/scenes/channel.toml".as_ref(), &overrides).unwrap();
    let config = NodeConfig::parse(node_toml, "test").unwrap();
    CoSim::new(Simulation::new(scene).unwrap(), config)
}

fn channel_node(end_time: f64) -> CoSim {
    channel_node_with("", end_time)
}

fn outlet(name: &str, mode: u8, value: f64) -> Vec<u8> {
    OutletCommand {
        outlet: name.into(),
        mode,
        value,
        ..Default::default()
    }
    .to_cdr()
}

fn stamped(t: f64) -> Header {
    Header {
        stamp: Time::from_seconds(t),
        frame_id: String::new(),
    }
}

fn heater(t: f64, zone: &str, temperature: f64) -> Vec<u8> {
    heater_ramp(t, zone, temperature, 0.0)
}

fn heater_ramp(t: f64, zone: &str, temperature: f64, ramp_rate: f64) -> Vec<u8> {
    HeaterCommand {
        header: stamped(t),
        zone: zone.into(),
        temperature,
        ramp_rate,
    }
    .to_cdr()
}

fn statuses(messages: &[Message]) -> Vec<SolverStatus> {
    messages
        .iter()
        .filter(|m| m.topic == TopicKind::Status)
        .map(|m| SolverStatus::from_cdr(&m.cdr).unwrap())
        .collect()
}

#[test]
fn lockstep_advances_exactly_to_each_grant_and_waits() {
    let mut n = node("[pacing]\nmode = \"lockstep\"\n", 1.0);
    n.start();
    assert_eq!(
        n.step().unwrap(),
        StepOutcome::Waiting,
        "nothing granted yet"
    );
    let mut log: Vec<Message> = n.drain().collect();
    for until in [0.0123, 0.05, 0.0501] {
        n.receive(
            TopicKind::StepRequest,
            &StepRequest {
                header: stamped(0.0),
                until,
            }
            .to_cdr(),
        );
        while n.step().unwrap() == StepOutcome::Stepped {}
        assert_eq!(n.simulation().time(), until, "lands exactly on the grant");
        log.extend(n.drain());
        let last = statuses(&log).pop().unwrap();
        assert_eq!(
            last.sim_time, until,
            "a status at the granted time tells the controller"
        );
    }
    // A grant that is not finite is rejected and changes nothing.
    n.receive(
        TopicKind::StepRequest,
        &StepRequest {
            header: stamped(0.0),
            until: f64::NAN,
        }
        .to_cdr(),
    );
    assert_eq!(n.step().unwrap(), StepOutcome::Waiting);
    let rejected: Vec<Message> = n
        .drain()
        .filter(|m| m.direction == Direction::Rejected)
        .collect();
    assert_eq!(rejected.len(), 1);
}

#[test]
fn stamped_command_applies_at_exactly_its_time() {
    let mut n = node("[rates]\nparticles = 0.0\ncontours = 0.0\n", 0.05);
    n.start();
    n.receive(TopicKind::Heater, &heater(0.0137, "bottom_wall", 330.0));
    let mut times = Vec::new();
    let mut applied_at = None;
    while n.step().unwrap() == StepOutcome::Stepped {
        times.push(n.simulation().time());
        for s in statuses(&n.drain().collect::<Vec<_>>()) {
            if s.last_command_detail.starts_with("applied") {
                applied_at.get_or_insert(s.sim_time);
                assert!(s.last_command_accepted);
                assert_eq!(s.last_command_topic, "/bubbly/heater");
            }
        }
        let target = n.simulation().controls().heaters["bottom_wall"].target;
        assert_eq!(target == 330.0, n.simulation().time() >= 0.0137);
    }
    assert!(times.contains(&0.0137), "a step ends exactly at the stamp");
    assert_eq!(applied_at, Some(0.0137));
    assert_eq!(*times.last().unwrap(), 0.05);
}

#[test]
fn bad_commands_are_rejected_with_a_reason_and_the_run_goes_on() {
    let mut n = node("", 0.02);
    n.start();
    n.step().unwrap();
    n.drain().for_each(drop);
    let now = n.simulation().time();
    let cases: [(TopicKind, Vec<u8>, &str); 7] = [
        (
            TopicKind::Heater,
            heater(0.0, "roof", 300.0),
            "unknown heater zone \"roof\"",
        ),
        (
            TopicKind::Heater,
            heater_ramp(0.0, "bottom_wall", 300.0, -1.0),
            "ramp_rate = -1",
        ),
        (
            TopicKind::Heater,
            heater_ramp(0.0, "bottom_wall", 300.0, 20.0),
            "ramp_rate = 20 is invalid: must lie in [0, 10]",
        ),
        (
            TopicKind::Heater,
            heater(0.0, "bottom_wall", f64::NAN),
            "temperature = NaN",
        ),
        (
            TopicKind::Heater,
            heater(0.0, "bottom_wall", 1000.0),
            "must lie in [273.15, 373.15]",
        ),
        (
            TopicKind::Heater,
            heater(now / 2.0, "bottom_wall", 300.0),
            "already at",
        ),
        (
            TopicKind::Heater,
            heater(0.5, "bottom_wall", 300.0),
            "after the run's end",
        ),
    ];
    expect_rejections(&mut n, cases);
    while n.step().unwrap() == StepOutcome::Stepped {}
    assert_eq!(n.simulation().time(), 0.02);

    // Inflow commands, on a scene with an inlet (water only).
    let mut n = channel_node(0.02);
    n.start();
    n.step().unwrap();
    n.drain().for_each(drop);
    let inflow = |velocity: f64, gas: f64, diameter: f64| {
        InflowCommand {
            inlet: "feed".into(),
            velocity,
            oil_fraction: 0.0,
            water_fraction: 1.0 - gas,
            gas_fraction: gas,
            droplet_diameter: diameter,
            ..Default::default()
        }
        .to_cdr()
    };
    let cases: [(TopicKind, Vec<u8>, &str); 5] = [
        (
            TopicKind::Inflow,
            inflow(0.01, 0.0, -1.0),
            "droplet_diameter = -1",
        ),
        (
            TopicKind::Inflow,
            inflow(0.01, 1.5, 0.001),
            "water_fraction = -0.5",
        ),
        (
            TopicKind::Inflow,
            inflow(0.01, 0.3, 0.001),
            "inlet feed names no phase for it",
        ),
        (
            TopicKind::Inflow,
            inflow(0.5, 0.0, 0.001),
            "velocity = 0.5 is invalid: must lie in [0, 0.012]",
        ),
        (TopicKind::Inflow, vec![0, 1, 0, 0, 7], "CDR"),
    ];
    expect_rejections(&mut n, cases);
    n.receive(TopicKind::Inflow, &inflow(0.011, 0.0, 0.002));
    let status = statuses(&n.drain().collect::<Vec<_>>()).pop().unwrap();
    assert!(
        status.last_command_accepted,
        "{}",
        status.last_command_detail
    );
    assert_eq!(n.simulation().controls().inlets["feed"].velocity, 0.011);

    // Outlet commands: "drain" is a pressure outlet.
    let cases: [(TopicKind, Vec<u8>, &str); 5] = [
        (
            TopicKind::Outlet,
            outlet("weir", OutletCommand::PRESSURE, 0.0),
            "unknown outlet \"weir\"",
        ),
        (
            TopicKind::Outlet,
            outlet("drain", OutletCommand::OPENING, 0.5),
            "is a pressure outlet: mode must be 2 (PRESSURE)",
        ),
        (
            TopicKind::Outlet,
            outlet("drain", 7, 0.5),
            "takes mode 0 (OPENING), 1 (FLOW_RATE) or 2 (PRESSURE)",
        ),
        (
            TopicKind::Outlet,
            outlet("drain", OutletCommand::PRESSURE, f64::NAN),
            "value (pressure) = NaN",
        ),
        (TopicKind::Outlet, vec![0, 1, 0, 0, 7], "CDR"),
    ];
    expect_rejections(&mut n, cases);
    n.receive(
        TopicKind::Outlet,
        &outlet("drain", OutletCommand::PRESSURE, 0.5),
    );
    let status = statuses(&n.drain().collect::<Vec<_>>()).pop().unwrap();
    assert!(
        status.last_command_accepted,
        "{}",
        status.last_command_detail
    );
    assert_eq!(n.simulation().controls().outlets["drain"].pressure, 0.5);
    while n.step().unwrap() == StepOutcome::Stepped {}
    assert_eq!(n.simulation().time(), 0.02);
}

#[test]
fn the_metrics_carry_each_inlet_and_outlet_with_its_mass_flows() {
    // The channel carries ρ U H = 0.1 kg/s per metre in; the plug start carries the same out
    // at once.
    let rates = "[rates]\nparticles = 0.0\ncontours = 0.0\nmetrics = 10.0\n";
    let mut n = channel_node_with(rates, 0.5);
    n.start();
    let mut metrics = Vec::new();
    loop {
        for m in n.drain().filter(|m| m.topic == TopicKind::Metrics) {
            metrics.push(SeparatorMetrics::from_cdr(&m.cdr).unwrap());
        }
        if n.step().unwrap() != StepOutcome::Stepped {
            break;
        }
    }
    for m in n.drain().filter(|m| m.topic == TopicKind::Metrics) {
        metrics.push(SeparatorMetrics::from_cdr(&m.cdr).unwrap());
    }
    assert_eq!(metrics.len(), 6, "t = 0, 0.1, ..., 0.5");
    let first = &metrics[0];
    assert!(
        first.inlets[0].mass_flow[0].is_nan(),
        "no flow before a base"
    );
    let last = metrics.last().unwrap();
    let (inlet, outlet) = (&last.inlets[0], &last.outlets[0]);
    assert_eq!(
        (inlet.name.as_str(), outlet.name.as_str()),
        ("feed", "drain")
    );
    assert_eq!(inlet.phases, ["water"]);
    assert_eq!((inlet.velocity, inlet.water_fraction), (0.01, 1.0));
    assert_eq!(outlet.control, "pressure");
    assert!(outlet.opening.is_nan() && outlet.pressure == 0.0);
    // Whole rows come in (20 particles of 2.5e-4 kg/m each): the flow over 0.1 s is within
    // a row of the steady 0.1 kg/s/m.
    assert!(
        (inlet.mass_flow[0] - 0.1).abs() <= 0.005 / 0.1 + 1e-9,
        "{:?}",
        inlet.mass_flow
    );
    assert!(
        (outlet.mass_flow[0] - 0.1).abs() < 0.1 * 0.2,
        "{:?}",
        outlet.mass_flow
    );
    assert!(
        (inlet.mass[0] - 0.05).abs() <= 0.005 + 1e-9,
        "{:?}",
        inlet.mass
    );
}

/// Each case's message is rejected (or undecodable, for "CDR"), kept as received, and the
/// status says why.
fn expect_rejections<const N: usize>(n: &mut CoSim, cases: [(TopicKind, Vec<u8>, &str); N]) {
    for (topic, cdr, reason) in cases {
        n.receive(topic, &cdr);
        let out: Vec<Message> = n.drain().collect();
        let expected = if reason == "CDR" {
            Direction::Undecodable
        } else {
            Direction::Rejected
        };
        assert_eq!(out[0].direction, expected);
        assert_eq!(out[0].cdr, cdr, "the rejected message is kept as received");
        let status = statuses(&out).pop().unwrap();
        assert!(!status.last_command_accepted);
        assert!(
            status.last_command_detail.contains(reason),
            "{}",
            status.last_command_detail
        );
    }
}

#[test]
fn a_heater_command_for_a_scene_without_heat_is_rejected_and_recorded_so() {
    let mut n = node_of("hysing1", "", 0.02);
    n.start();
    n.drain().for_each(drop);
    let cdr = heater(0.0, "bottom_wall", 300.0);
    n.receive(TopicKind::Heater, &cdr);
    let out: Vec<Message> = n.drain().collect();
    assert_eq!(out[0].direction, Direction::Rejected);
    assert_eq!(out[0].cdr, cdr);
    let status = statuses(&out).pop().unwrap();
    assert!(!status.last_command_accepted);
    assert!(
        status
            .last_command_detail
            .contains("this scene has no [heat]"),
        "{}",
        status.last_command_detail
    );
}

#[test]
fn a_heater_command_heats_the_water_and_the_metrics_report_its_zone() {
    // The bottom zone, its ramp limit lifted, jumps from 293.15 K to 360 K at t = 0 (the
    // message's ramp 0 is the zone's limit): heat flows into the water and the bottom row
    // warms; the metrics carry the zone by name.
    let rates = "[rates]\nparticles = 0.0\ncontours = 0.0\nmetrics = 100.0\n";
    let lifted = "heater.bottom_wall.max_ramp_rate=inf";
    let mut n = node_set("heated_bubble", rates, 0.05, &[lifted]);
    n.start();
    n.receive(TopicKind::Heater, &heater(0.0, "bottom_wall", 360.0));
    let mut metrics = Vec::new();
    while n.step().unwrap() == StepOutcome::Stepped {
        for m in n.drain().filter(|m| m.topic == TopicKind::Metrics) {
            metrics.push(SeparatorMetrics::from_cdr(&m.cdr).unwrap());
        }
    }
    let last = metrics.last().expect("metrics were published");
    assert_eq!(last.heaters.len(), 1);
    let zone = &last.heaters[0];
    assert_eq!(zone.name, "bottom_wall");
    assert_eq!((zone.set_point, zone.temperature), (360.0, 360.0));
    assert!(
        zone.heat_flow > 0.0,
        "heat flows into the water: {}",
        zone.heat_flow
    );
    assert!(last.thermal_energy > metrics[0].thermal_energy);
    assert!(last.solid_fraction.is_nan(), "no solids in this scene");
    let sim = n.simulation();
    let p = sim.solver().particles();
    let t = sim.solver().thermal().unwrap().temperatures(p);
    let warmest = (0..p.n_fluid).map(|i| t[i]).fold(0.0, f64::max);
    // Water conducts slowly: in 0.05 s the bottom row gains about 2e-4 K.
    assert!(warmest > 293.15 + 1e-4, "the bottom row warmed: {warmest}");
}

#[test]
fn outputs_follow_their_rates_in_simulation_time() {
    let rates =
        "[rates]\nparticles = 20.0\ncontours = 10.0\nmetrics = 40.0\nstatus = 0.0\nclock = 100.0\n";
    let mut n = node(rates, 0.1);
    n.start();
    let mut out: Vec<Message> = n.drain().collect();
    while n.step().unwrap() == StepOutcome::Stepped {
        out.extend(n.drain());
    }
    let times = |kind| -> Vec<f64> {
        out.iter()
            .filter(|m| m.topic == kind)
            .map(|m| (m.time * 1e9).round() / 1e9)
            .collect()
    };
    assert_eq!(times(TopicKind::Particles), [0.0, 0.05, 0.1]);
    assert_eq!(times(TopicKind::Contours), [0.0, 0.1]);
    assert_eq!(times(TopicKind::Markers), [0.0, 0.1]);
    assert_eq!(times(TopicKind::Metrics).len(), 5);
    assert_eq!(times(TopicKind::Clock).len(), 11);
    // Only the final status (the end reached), as the status rate is 0.
    assert_eq!(times(TopicKind::Status), [0.1]);
    let cloud = PointCloud2::from_cdr(
        &out.iter()
            .find(|m| m.topic == TopicKind::Particles)
            .unwrap()
            .cdr,
    )
    .unwrap();
    assert_eq!(cloud.width as usize, n.simulation().particle_count());
    let contours = Contours::from_cdr(
        &out.iter()
            .find(|m| m.topic == TopicKind::Contours)
            .unwrap()
            .cdr,
    )
    .unwrap();
    assert_eq!(contours.contours.len(), 1, "one bubble");
    let c = &contours.contours[0];
    assert_eq!(c.phase, "gas");
    assert!(
        (c.equivalent_diameter - 0.5).abs() < 0.05,
        "{}",
        c.equivalent_diameter
    );
    assert!(
        (c.centroid.y - 0.5).abs() < 0.02 && c.circularity > 0.95,
        "{c:?}"
    );
}

#[test]
fn two_bubbles_give_two_contours_with_their_own_centroids() {
    // R/Δx = 8: 8000 particles.
    let scene = Scene::load(
        "config/scenes/two_bubbles_eccentric.toml".as_ref(),
        &["numerics.dx=0.000125".into()],
    )
    .unwrap();
    let n = CoSim::new(Simulation::new(scene).unwrap(), NodeConfig::default());
    let bodies = n.bodies();
    assert_eq!(bodies.len(), 2);
    let mut centres: Vec<(f64, f64)> = bodies
        .iter()
        .map(|b| (b.centroid.x as f64, b.centroid.y as f64))
        .collect();
    centres.sort_by(|a, b| a.1.total_cmp(&b.1));
    for ((x, y), (x0, y0)) in centres.iter().zip([(0.0047, 0.003), (0.005, 0.008)]) {
        assert!(
            (x - x0).abs() < 1e-4 && (y - y0).abs() < 1e-4,
            "({x}, {y}) vs ({x0}, {y0})"
        );
    }
    for b in &bodies {
        let d = b.equivalent_diameter() as f64;
        assert!((d / 0.002 - 1.0).abs() < 0.05, "equivalent diameter {d}");
    }
}

/// Each bubble keeps its contour id from output to output (the ids follow the bodies'
/// particles, not their size order).
#[test]
fn contours_keep_their_ids_from_output_to_output() {
    // R/Δx = 8 to t = 0.002, contours every 0.001 s (about a minute).
    let scene = Scene::load(
        "config/scenes/two_bubbles_eccentric.toml".as_ref(),
        &[
            "numerics.dx=0.000125".into(),
            "numerics.end_time=0.002".into(),
        ],
    )
    .unwrap();
    let rates =
        "[rates]\nparticles = 0.0\ncontours = 1000.0\nmetrics = 0.0\nstatus = 0.0\nclock = 0.0\n";
    let config = NodeConfig::parse(rates, "test").unwrap();
    let mut n = CoSim::new(Simulation::new(scene).unwrap(), config);
    n.start();
    let mut out: Vec<Message> = n.drain().collect();
    while n.step().unwrap() == StepOutcome::Stepped {
        out.extend(n.drain());
    }
    // (id, centroid height) of each bubble, per output.
    let frames: Vec<Vec<(u32, f64)>> = out
        .iter()
        .filter(|m| m.topic == TopicKind::Contours)
        .map(|m| {
            let c = Contours::from_cdr(&m.cdr).unwrap();
            let mut ids: Vec<(u32, f64)> =
                c.contours.iter().map(|c| (c.id, c.centroid.y)).collect();
            ids.sort_by(|a, b| a.1.total_cmp(&b.1));
            ids
        })
        .collect();
    assert!(frames.len() >= 3, "{} contour outputs", frames.len());
    let mut first: Vec<u32> = frames[0].iter().map(|(id, _)| *id).collect();
    first.sort_unstable();
    // Tracker ids start at 1 (size ranks started at 0).
    assert_eq!(first, [1, 2]);
    let first: Vec<u32> = frames[0].iter().map(|(id, _)| *id).collect();
    for frame in &frames {
        let ids: Vec<u32> = frame.iter().map(|(id, _)| *id).collect();
        assert_eq!(ids, first, "the lower and the upper bubble keep their ids");
    }
}

/// Two nodes on one host, each under its own namespace, both publish frames: the iceoryx2
/// service follows the namespace. A third under a namespace already taken is refused at
/// start with the setting to change.
#[cfg(feature = "shm")]
#[test]
fn two_nodes_under_their_own_namespaces_both_publish_frames() {
    use bubbly::cosim::runtime::Runtime;
    let pid = std::process::id();
    let only_shm = |namespace: &str| {
        format!(
            "[node]\nnamespace = \"{namespace}\"\n[ros2]\nenabled = false\n[zenoh]\nenabled = false\n[record]\nenabled = false\n[rates]\nparticles = 100\n"
        )
    };
    let (first, second) = (format!("/two_a_{pid}"), format!("/two_b_{pid}"));
    let a = Runtime::new(node(&only_shm(&first), 0.05), None, &[]).unwrap();
    let b = Runtime::new(node(&only_shm(&second), 0.05), None, &[]).unwrap();
    let taken = Runtime::new(node(&only_shm(&first), 0.05), None, &[])
        .err()
        .expect("a second publisher on the same service is refused")
        .to_string();
    assert!(
        taken.contains(&format!("two_a_{pid}/particles"))
            && taken.contains("node.namespace")
            && taken.contains("shm.service"),
        "{taken}"
    );
    for runtime in [a, b] {
        let summary = runtime.run(&mut |_| {}).unwrap();
        assert!(summary.frames >= 5, "{summary:?}");
        assert_eq!(summary.transport_errors, 0, "{summary:?}");
    }
}

/// Node settings with every transport off (a recording only).
const OFFLINE: &str = "[ros2]\nenabled = false\n[zenoh]\nenabled = false\n[shm]\nenabled = false\n[foxglove]\nenabled = false\n";

/// Records the coarse heated bubble to t = 0.1 with three inputs: at t = 0 a heater command
/// stamped for t = 0.05 and one for a zone the scene lacks (rejected), at t = 0.03 an outlet
/// command (rejected: the scene has no outlet). Returns the recording.
fn record_with_commands(dir: &std::path::Path) -> std::path::PathBuf {
    use bubbly::cosim::runtime::Runtime;
    let path = dir.join("run.mcap");
    let cosim = node(OFFLINE, 0.1);
    let scene = toml::to_string(cosim.simulation().scene()).unwrap();
    let config = toml::to_string(cosim.config()).unwrap();
    let attachments = [
        ("scene.toml", scene.as_str()),
        ("node.toml", config.as_str()),
    ];
    let mut runtime = Runtime::new(cosim, Some(&path), &attachments).unwrap();
    runtime.inject(0.0, TopicKind::Heater, heater(0.05, "bottom_wall", 330.0));
    runtime.inject(0.0, TopicKind::Heater, heater(0.0, "nowhere", 330.0));
    runtime.inject(
        0.03,
        TopicKind::Outlet,
        outlet("drain", bubbly::command::OUTLET_OPENING, 0.5),
    );
    runtime.run(&mut |_| {}).unwrap();
    path
}

/// A recording replays message for message, at one thread and at two, its rejections
/// rejected again; `until` stops it early; a recording cut short (a killed run) replays to
/// its break; and a changed scene is caught at its first difference, by field.
#[test]
fn a_recording_replays_identically_and_a_changed_run_diverges() {
    use bubbly::cosim::replay::{Recording, replay};
    let dir = std::env::temp_dir().join(format!("bubbly-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = record_with_commands(&dir);
    let recording = Recording::read(&path).unwrap();
    let (messages, received) = recording.counts();
    assert_eq!(received, 3, "three inputs recorded");
    assert!(messages > 20, "{messages}");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let report = pool.install(|| replay(&recording, true, None));
        assert_eq!(report.divergence, None, "{threads} threads");
        assert_eq!((report.messages, report.commands), (messages, 3));
        assert!((report.time - 0.1).abs() < 1e-12, "{}", report.time);
    }
    let early = replay(&recording, true, Some(0.05));
    assert_eq!(early.divergence, None);
    assert!(
        early.messages < messages && early.time <= 0.05 + 1e-12,
        "{early:?}"
    );

    // Cut in the middle, as a killed run leaves it: what is there replays.
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let partial = Recording::read(&cut).unwrap();
    assert!(partial.truncated && partial.counts().0 < messages);
    let report = replay(&partial, true, None);
    assert_eq!(report.divergence, None);
    assert_eq!(report.messages, partial.counts().0);

    // Another sub-step CFL number: the first status after the start counts other acoustic
    // sub-steps (the advection steps do not depend on it; measured: 30 against the recorded
    // 24 at t = 0.03, where the outlet command came).
    let mut changed = Recording::read(&path).unwrap();
    changed.scene.numerics.substep_cfl = 0.4;
    let report = replay(&changed, true, None);
    let d = report.divergence.expect("a changed scene differs");
    assert!(
        d.topic.ends_with("status") && d.field == "acoustic_substeps" && d.time > 0.0,
        "{d:?}"
    );
    assert_ne!(d.recorded, d.replayed);
    std::fs::remove_dir_all(&dir).ok();
}

/// A replay reads its recording as it goes: comparing a recording of 200 full particle
/// clouds (2500 particles each, a cloud every 1e-3 s), the replaying thread holds at its
/// peak less than a quarter of the messages' bytes (when the recording was read whole
/// first, it held all of them).
#[test]
fn a_replay_streams_its_recording() {
    use bubbly::cosim::replay::{Recording, replay};
    use bubbly::cosim::runtime::Runtime;
    let dir = std::env::temp_dir().join(format!("bubbly-stream-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("clouds.mcap");
    let node_toml = format!("{OFFLINE}[rates]\nparticles = 1000.0\n[particles]\nmax_points = 0\n");
    let overrides = [
        "numerics.dx=0.04".to_string(),
        "numerics.end_time=0.2".to_string(),
    ];
    let scene = Scene::load("config/scenes/square_droplet.toml".as_ref(), &overrides).unwrap();
    let config = NodeConfig::parse(&node_toml, "test").unwrap();
    let attachments = [
        ("scene.toml", toml::to_string(&scene).unwrap()),
        ("node.toml", toml::to_string(&config).unwrap()),
    ];
    let attachments = attachments
        .each_ref()
        .map(|(name, text)| (*name, text.as_str()));
    let cosim = CoSim::new(Simulation::new(scene).unwrap(), config);
    Runtime::new(cosim, Some(&path), &attachments)
        .unwrap()
        .run(&mut |_| {})
        .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let clouds: Vec<usize> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/bubbly/particles")
        .map(|m| m.data.len())
        .collect();
    drop(bytes);
    assert!(clouds.len() >= 200, "{} clouds", clouds.len());
    let held: usize = clouds.iter().sum();

    let start = HELD.with(|held| held.get());
    PEAK.with(|peak| peak.set(start));
    let recording = Recording::read(&path).unwrap();
    let report = replay(&recording, true, None);
    assert_eq!(report.divergence, None);
    assert!(report.messages > clouds.len());
    let peak = PEAK.with(|peak| peak.get()) - start;
    assert!(
        4 * peak < held as isize,
        "the replay held {peak} bytes at its peak, the clouds are {held}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The inputs of a recording drive another run (here at another CFL number, as `bubbly run
/// --commands` does): each is received at the time it came, and a remapped zone name turns
/// the command the first run rejected into one applied. The driven run's recording replays
/// identically in its turn.
#[test]
fn a_recordings_commands_drive_a_changed_run() {
    use bubbly::cosim::replay::{Recording, recorded_inputs, remap_input, replay};
    use bubbly::cosim::runtime::Runtime;
    let dir = std::env::temp_dir().join(format!("bubbly-drive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bag = record_with_commands(&dir);
    let remap = [("nowhere".to_string(), "bottom_wall".to_string())];
    let inputs: Vec<_> = recorded_inputs(&bag)
        .unwrap()
        .into_iter()
        .map(|i| remap_input(i, &remap))
        .collect();
    assert_eq!(
        inputs
            .iter()
            .map(|(at, topic, _)| (*at, *topic))
            .collect::<Vec<_>>(),
        [
            (0.0, TopicKind::Heater),
            (0.0, TopicKind::Heater),
            (0.03, TopicKind::Outlet)
        ]
    );
    let cosim = node_set("heated_bubble", OFFLINE, 0.1, &["numerics.substep_cfl=0.4"]);
    let scene = toml::to_string(cosim.simulation().scene()).unwrap();
    let config = toml::to_string(cosim.config()).unwrap();
    let attachments = [
        ("scene.toml", scene.as_str()),
        ("node.toml", config.as_str()),
    ];
    let driven = dir.join("driven.mcap");
    let mut runtime = Runtime::new(cosim, Some(&driven), &attachments).unwrap();
    for (at, topic, cdr) in inputs {
        runtime.inject(at, topic, cdr);
    }
    runtime.run(&mut |_| {}).unwrap();
    let recording = Recording::read(&driven).unwrap();
    assert_eq!(recording.counts().1, 3);
    // Both heater commands accepted now, the outlet one still refused.
    let verdicts: Vec<(String, bool)> = recording_statuses(&driven)
        .iter()
        .filter(|s| !s.last_command_topic.is_empty())
        .map(|s| (s.last_command_topic.clone(), s.last_command_accepted))
        .collect();
    assert!(
        verdicts
            .iter()
            .all(|(t, ok)| (t == "/bubbly/heater") == *ok),
        "{verdicts:?}"
    );
    assert!(
        verdicts.iter().any(|(t, _)| t == "/bubbly/outlet"),
        "{verdicts:?}"
    );
    let report = replay(&recording, true, None);
    assert_eq!(report.divergence, None);
    std::fs::remove_dir_all(&dir).ok();
}

/// The statuses of a recording, in order.
fn recording_statuses(path: &std::path::Path) -> Vec<SolverStatus> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/bubbly/status")
        .map(|m| SolverStatus::from_cdr(&m.data).unwrap())
        .collect()
}

/// The golden recordings (tests/golden/*.mcap), replayed with `--compare` by
/// [`golden_recordings_replay_identically`].
const GOLDEN: [&str; 3] = ["heater_change", "separator_commands", "lockstep"];

/// Records one golden recording: `scene` (a shipped scene with `set`) under `node_toml`,
/// every transport off, fed `inputs` (time, topic, CDR), to `tests/golden/NAME.mcap`.
fn record_golden(
    name: &str,
    scene: &str,
    set: &[&str],
    node_toml: &str,
    inputs: Vec<(f64, TopicKind, Vec<u8>)>,
) {
    use bubbly::cosim::runtime::Runtime;
    let overrides: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(format!("config/scenes/{scene}.toml").as_ref(), &overrides).unwrap();
    let config = NodeConfig::parse(&format!("{OFFLINE}{node_toml}"), "golden").unwrap();
    let scene_text = toml::to_string(&scene).unwrap();
    let config_text = toml::to_string(&config).unwrap();
    let cosim = CoSim::new(Simulation::new(scene).unwrap(), config);
    let attachments = [
        ("scene.toml", scene_text.as_str()),
        ("node.toml", config_text.as_str()),
    ];
    std::fs::create_dir_all("tests/golden").unwrap();
    let path = format!("tests/golden/{name}.mcap");
    let mut runtime = Runtime::new(cosim, Some(path.as_ref()), &attachments).unwrap();
    for (at, topic, cdr) in inputs {
        runtime.inject(at, topic, cdr);
    }
    runtime.run(&mut |_| {}).unwrap();
}

/// Makes the golden recordings anew (`cargo test --release --test node -- --ignored
/// golden`); `bubbly replay --rebless FILE` records one again from its own inputs.
#[test]
#[ignore]
fn golden_recordings_are_made() {
    // The heated bubble, coarse: the wall raised at t = 0.05 (commanded at 0.02), and a
    // command for a zone the scene lacks, rejected.
    record_golden(
        "heater_change",
        "heated_bubble",
        &["numerics.dx=0.05", "numerics.end_time=0.1"],
        "[rates]\nparticles = 20.0\n",
        vec![
            (0.02, TopicKind::Heater, heater(0.05, "bottom_wall", 330.0)),
            (0.04, TopicKind::Heater, heater(0.0, "pipe_wall", 330.0)),
        ],
    );
    // The small separator: the water valve closed to 0.4 and more oil, less gas in the
    // feed, mid-run.
    let inflow = InflowCommand {
        inlet: "feed".into(),
        velocity: 0.2,
        oil_fraction: 0.2,
        water_fraction: 0.75,
        gas_fraction: 0.05,
        droplet_diameter: 0.006,
        ..Default::default()
    };
    record_golden(
        "separator_commands",
        "separator_small",
        &["numerics.end_time=0.04"],
        "[rates]\nparticles = 50.0\nmetrics = 100.0\n[particles]\nmax_points = 500\n",
        vec![
            (
                0.01,
                TopicKind::Outlet,
                outlet("water", bubbly::command::OUTLET_OPENING, 0.4),
            ),
            (0.02, TopicKind::Inflow, inflow.to_cdr()),
        ],
    );
    // Lockstep: three grants, one of them to a time already granted.
    let grant = |until: f64| {
        StepRequest {
            until,
            ..Default::default()
        }
        .to_cdr()
    };
    record_golden(
        "lockstep",
        "heated_bubble",
        &["numerics.dx=0.05", "numerics.end_time=0.06"],
        "[pacing]\nmode = \"lockstep\"\nlockstep_timeout_s = 1.0\n",
        vec![
            (0.0, TopicKind::StepRequest, grant(0.025)),
            (0.025, TopicKind::StepRequest, grant(0.02)),
            (0.025, TopicKind::StepRequest, grant(0.06)),
        ],
    );
}

/// Every golden recording replays message for message on this build. A change that alters
/// results fails here until its recordings are recorded again on purpose (`bubbly replay
/// --rebless tests/golden/NAME.mcap`), and its commit says why.
#[test]
fn golden_recordings_replay_identically() {
    use bubbly::cosim::replay::{Recording, replay};
    for name in GOLDEN {
        let path = format!("tests/golden/{name}.mcap");
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size < 1 << 20, "{path}: {size} bytes");
        let recording = Recording::read(path.as_ref()).unwrap();
        let (messages, received) = recording.counts();
        assert!(
            received >= 2 && messages > 10,
            "{path}: {messages} messages, {received} received"
        );
        let report = replay(&recording, true, None);
        assert_eq!(
            report.divergence, None,
            "{path} no longer replays: if the change is meant to alter results, run \
             `bubbly replay --rebless {path}` and say why in the commit"
        );
        assert_eq!(
            (report.messages, report.commands),
            (messages, received),
            "{path}"
        );
    }
}
