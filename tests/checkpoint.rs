//! A run stopped at a checkpoint and resumed is bit-identical to one never stopped; a
//! checkpoint of another scene or a damaged one is refused with a clear error.

// `as f64` marks where the solver's float type (src/real.rs) meets f64.
#![allow(clippy::unnecessary_cast)]

use bubbly::cases::{self, CaseOptions};
use bubbly::checkpoint::Checkpoint;
use bubbly::{Command, Scene, Simulation, SimulationError};
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bubbly-checkpoint-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Coarse heated Hysing bubble: walls, gravity, surface tension, repulsion, shifting, heat,
/// reordering every 10 steps, and a heater ramp in the controls.
fn scene(extra: &[&str]) -> Scene {
    let mut overrides: Vec<String> = [
        "numerics.dx=0.04",
        "numerics.jitter=0.2",
        "numerics.seed=7",
        "shifting.coefficient=0.01",
    ]
    .iter()
    .chain(extra)
    .map(|s| s.to_string())
    .collect();
    overrides.dedup();
    Scene::load("config/scenes/heated_bubble.toml".as_ref(), &overrides).unwrap()
}

/// Every particle column of the registry (state and scratch, module fields too), ghosts
/// included, as bits.
fn state(sim: &Simulation) -> Vec<u64> {
    let p = sim.solver().particles();
    let mut out: Vec<u64> = p.columns().flat_map(|(_, column)| column.bits()).collect();
    out.push(p.next_id as u64);
    out.push(sim.time().to_bits());
    out
}

#[test]
fn a_resumed_run_is_bit_identical_to_an_unbroken_one() {
    resumed_matches_unbroken(&[]);
}

/// The default scheme (dual-criteria) checkpoints between advection steps: what follows
/// needs nothing the state does not hold. The predictor–corrector's resumes as exactly.
#[test]
fn a_resumed_predictor_corrector_run_is_bit_identical_to_an_unbroken_one() {
    resumed_matches_unbroken(&["numerics.scheme=predictor_corrector"]);
}

fn resumed_matches_unbroken(options: &[&str]) {
    let scene = |extra: &[&str]| scene(&[options, extra].concat());
    let heat = Command::Heater {
        zone: "bottom_wall".into(),
        temperature: 320.0,
        ramp_rate: 5.0,
    };
    let mut straight = Simulation::new(scene(&[])).unwrap();
    straight.apply(heat.clone()).unwrap();
    let mut first = Simulation::new(scene(&[])).unwrap();
    first.apply(heat).unwrap();
    // 13 steps: the checkpoint falls between two reorderings.
    for _ in 0..13 {
        straight.step().unwrap();
        first.step().unwrap();
    }
    let path = scratch(&format!("resume-{}.ck", options.len()));
    first
        .checkpoint(toml::Value::Table(toml::Table::from_iter([(
            "note".to_string(),
            toml::Value::from("mine"),
        )])))
        .write(&path)
        .unwrap();
    drop(first);
    let checkpoint = Checkpoint::read(&path).unwrap();
    assert_eq!(checkpoint.extra()["note"].as_str(), Some("mine"));
    assert_eq!(checkpoint.step(), 13);
    // A later end time and another density-error bound are allowed: a run may be continued
    // further, or past the bound it stopped on.
    let overrides = ["numerics.end_time=5.0", "numerics.max_density_error=0.3"];
    let mut resumed = Simulation::resume(scene(&overrides), &checkpoint, &path).unwrap();
    assert_eq!(resumed.time().to_bits(), straight.time().to_bits());
    for _ in 0..17 {
        straight.step().unwrap();
        resumed.step().unwrap();
    }
    assert_eq!(state(&resumed), state(&straight));
    assert_eq!(resumed.controls(), straight.controls());
    assert_eq!(resumed.solver().step_count(), 30);
}

#[test]
fn a_checkpoint_of_another_scene_or_a_damaged_one_is_refused() {
    let sim = Simulation::new(scene(&[])).unwrap();
    let path = scratch("refused.ck");
    sim.checkpoint(toml::Value::Table(Default::default()))
        .write(&path)
        .unwrap();
    let checkpoint = Checkpoint::read(&path).unwrap();
    let err = Simulation::resume(
        scene(&["gravity.acceleration=[0.0, -9.8]"]),
        &checkpoint,
        &path,
    )
    .err()
    .expect("another scene is refused");
    let text = err.to_string();
    assert!(matches!(err, SimulationError::Checkpoint(_)), "{text}");
    assert!(
        text.contains("another scene") && text.contains("-9.8"),
        "{text}"
    );

    let bytes = std::fs::read(&path).unwrap();
    let cut = scratch("truncated.ck");
    std::fs::write(&cut, &bytes[..bytes.len() - 5]).unwrap();
    let text = Checkpoint::read(&cut).unwrap_err().to_string();
    assert!(text.contains("truncated"), "{text}");
    let wrong = scratch("not-a-checkpoint.ck");
    std::fs::write(&wrong, b"hello").unwrap();
    let text = Checkpoint::read(&wrong).unwrap_err().to_string();
    assert!(text.contains("BUBBLYCK"), "{text}");
}

/// `bubbly validate --checkpoint`: a case run to t = 0.3, then continued to t = 0.4 from its
/// checkpoint, reports exactly what a straight run to t = 0.4 reports, time series included.
/// (With outputs every 0.1, `3 × 0.1` is 0.30000000000000004: the continued run must not
/// sample t = 0.3 a second time.)
#[test]
fn a_validation_case_continues_from_its_checkpoint() {
    let opts = |end: f64, checkpoint: Option<PathBuf>, series: &str| CaseOptions {
        resolution: Some(6.25),
        end_time: Some(end),
        checkpoint,
        series: Some(scratch(series)),
        overrides: vec!["numerics.output_interval=0.1".into()],
        ..Default::default()
    };
    let path = scratch("case.ck");
    let _ = std::fs::remove_file(&path);
    let first = cases::run(
        "hysing1",
        &opts(0.3, Some(path.clone()), "first.csv"),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(path.exists());
    let continued = cases::run(
        "hysing1",
        &opts(0.4, Some(path.clone()), "continued.csv"),
        &mut |_, _| {},
    )
    .unwrap();
    let straight = cases::run("hysing1", &opts(0.4, None, "straight.csv"), &mut |_, _| {}).unwrap();
    assert_eq!(continued.len(), straight.len());
    for (c, s) in continued.iter().zip(&straight) {
        assert_eq!(
            (c.metric.as_str(), c.value.to_bits(), c.steps),
            (s.metric.as_str(), s.value.to_bits(), s.steps)
        );
    }
    let read = |name| std::fs::read_to_string(scratch(name)).unwrap();
    assert_eq!(read("continued.csv"), read("straight.csv"));
    assert_eq!(read("straight.csv").lines().count(), 1 + 4);
    // The first leg's maximum is at its end (the bubble is still accelerating), the
    // continued run's later: the case state really went on.
    assert!(continued[0].value > first[0].value);
    // A checkpoint past the asked end is refused.
    let err = cases::run(
        "hysing1",
        &opts(0.2, Some(path), "early.csv"),
        &mut |_, _| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("past this run's end time"), "{err}");
}

/// A node (pending command, output schedule) saved mid-run and resumed publishes exactly what
/// the unbroken node publishes (statuses aside: their real-time factor is wall-clock time).
#[test]
fn a_resumed_node_publishes_what_an_unbroken_one_does() {
    use bubbly::cosim::{CoSim, Message, NodeConfig, StepOutcome, TopicKind};
    let node = || {
        let config = NodeConfig::parse("[rates]\nparticles = 100.0\n", "test").unwrap();
        let mut n = CoSim::new(
            Simulation::new(scene(&["numerics.end_time=0.06"])).unwrap(),
            config,
        );
        let heat = Command::Heater {
            zone: "bottom_wall".into(),
            temperature: 330.0,
            ramp_rate: 2.0,
        };
        n.schedule(Some(0.045), heat).unwrap();
        n
    };
    let run_until = |n: &mut CoSim, t: f64, log: &mut Vec<Message>| {
        while n.simulation().time() < t - 1e-12 {
            assert_eq!(n.step().unwrap(), StepOutcome::Stepped);
            log.extend(n.drain());
        }
    };
    let (mut straight, mut first) = (node(), node());
    let (mut log_straight, mut log_resumed) = (Vec::new(), Vec::new());
    run_until(&mut straight, 0.06, &mut log_straight);
    run_until(&mut first, 0.02, &mut log_resumed);
    let path = scratch("node.ck");
    first.checkpoint(Some("run.mcap")).write(&path).unwrap();
    let config = NodeConfig::parse("[rates]\nparticles = 100.0\n", "test").unwrap();
    let (mut resumed, follows) = CoSim::resume(
        scene(&["numerics.end_time=0.06"]),
        config,
        &Checkpoint::read(&path).unwrap(),
        &path,
    )
    .unwrap();
    assert_eq!(follows.as_deref(), Some("run.mcap"));
    run_until(&mut resumed, 0.06, &mut log_resumed);
    let key = |log: &[Message]| -> Vec<(TopicKind, u64, Vec<u8>)> {
        log.iter()
            .filter(|m| m.topic != TopicKind::Status)
            .map(|m| (m.topic, m.time.to_bits(), m.cdr.clone()))
            .collect()
    };
    let (a, b) = (key(&log_straight), key(&log_resumed));
    assert!(
        a.iter().any(|m| m.0 == TopicKind::Heater),
        "the pending command applied"
    );
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the resumed node's messages differ");
    assert_eq!(state(straight.simulation()), state(resumed.simulation()));
    assert_eq!(
        resumed.simulation().controls(),
        straight.simulation().controls()
    );
}

/// `bubbly run --checkpoint`: a first run saves at its end, the same command with a later
/// end time resumes and records into `<out>.part2.mcap`, whose metadata names the first.
#[test]
fn bubbly_run_resumes_from_its_checkpoint_into_a_new_recording() {
    let dir = std::env::temp_dir().join(format!("bubbly-run-ck-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (out, ck) = (dir.join("run.mcap"), dir.join("run.ck"));
    let run = |end: f64| {
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_bubbly"))
            .args(["run", "config/scenes/heated_bubble.toml", "--offline"])
            .args(["--set", "numerics.dx=0.05", "--set"])
            .arg(format!("numerics.end_time={end}"))
            .arg("--out")
            .arg(&out)
            .arg("--checkpoint")
            .arg(&ck)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        String::from_utf8_lossy(&status.stderr).into_owned()
    };
    run(0.02);
    assert!(ck.exists() && out.exists());
    let second = run(0.04);
    assert!(second.contains("resuming from"), "{second}");
    let part2 = dir.join("run.part2.mcap");
    let bytes = std::fs::read(&part2).unwrap();
    let mut follows = None;
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Metadata(m) = record.unwrap() {
            follows = follows.or(m.metadata.get("follows").cloned());
        }
    }
    assert_eq!(follows.as_deref(), Some("run.mcap"));
    let saved = Checkpoint::read(&ck).unwrap();
    assert!(
        (saved.time() - 0.04).abs() < 1e-12,
        "saved at the second end"
    );
}
