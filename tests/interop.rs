//! Interop with third-party peers (Python: eclipse-zenoh, Cyclone DDS, iceoryx2, mcap,
//! mcap-ros2-support, rosbags), each run inside a loopback-only network namespace made here.
//!
//! The peers come from `.venv` (made by `.ci/run`) or `$BUBBLY_PYTHON`. Without them these
//! tests say so and pass, unless `BUBBLY_REQUIRE_PEERS=1` (set by `.ci/run`) makes that a failure.

use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{PointCloud2, SolverStatus};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::Command;

fn python() -> Option<PathBuf> {
    let candidate = std::env::var_os("BUBBLY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python"));
    if candidate.exists() {
        return Some(candidate);
    }
    let required = std::env::var("BUBBLY_REQUIRE_PEERS").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "BUBBLY_REQUIRE_PEERS=1 but no Python peers at {}",
        candidate.display()
    );
    eprintln!(
        "skipped: no Python peers at {} (run .ci/run to install them)",
        candidate.display()
    );
    None
}

/// A fresh folder for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bubbly-interop-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `script` under `sh` in a new network namespace whose only interface is loopback
/// (multicast routed to it). Returns stdout + stderr; panics if the script fails.
fn in_loopback_netns(script: &str) -> String {
    let setup =
        "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo";
    let full = format!("{setup} && {{ {script} ; }}");
    // As root `unshare -n` works; elsewhere a user namespace grants the rights it needs.
    for args in [&["-n"][..], &["-r", "-n"][..]] {
        let out = Command::new("unshare")
            .args(args)
            .args(["sh", "-c", &full])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("unshare is installed");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        if out.status.success() {
            return text;
        }
        if !text.contains("unshare failed") && !text.contains("Operation not permitted") {
            panic!("script failed in the loopback namespace:\n{script}\n---\n{text}");
        }
    }
    panic!("cannot create a network namespace (unshare -n and unshare -rn both refused)");
}

fn hex_sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// One recorded message: topic, channel metadata, log time, CDR bytes.
struct Recorded {
    topic: String,
    metadata: std::collections::BTreeMap<String, String>,
    log_time: u64,
    data: Vec<u8>,
}

fn read_mcap(path: &Path) -> Vec<Recorded> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            Recorded {
                topic: m.channel.topic.clone(),
                metadata: m.channel.metadata.clone(),
                log_time: m.log_time,
                data: m.data.into_owned(),
            }
        })
        .collect()
}

fn statuses(recorded: &[Recorded]) -> Vec<SolverStatus> {
    recorded
        .iter()
        .filter(|m| m.topic == "/bubbly/status")
        .map(|m| SolverStatus::from_cdr(&m.data).unwrap())
        .collect()
}

/// Writes a node config: realtime pacing at a tenth of wall-clock speed, plus `extra`.
fn node_config(dir: &Path, extra: &str) -> PathBuf {
    let path = dir.join("node.toml");
    let text = format!("[pacing]\nmode = \"realtime\"\nrealtime_factor = 0.1\n{extra}");
    std::fs::write(&path, text).unwrap();
    path
}

/// The cloud's fields for the heated scene: the base ones with `temperature` after
/// `density`.
fn heated_cloud_fields() -> Vec<&'static str> {
    let mut fields = bubbly::cosim::convert::BASE_CLOUD_FIELDS.to_vec();
    let at = fields.iter().position(|&f| f == "density").unwrap() + 1;
    fields.insert(at, "temperature");
    fields
}

/// The bubbly command for a coarse heated Hysing bubble (800 particles) to `end_time`.
fn bubbly_run(node: &Path, mcap: &Path, end_time: f64) -> String {
    format!(
        "{} run config/scenes/heated_bubble.toml --set numerics.dx=0.05 --set numerics.end_time={end_time} --node {} --out {}",
        env!("CARGO_BIN_EXE_bubbly"),
        node.display(),
        mcap.display()
    )
}

/// The bubbly command for the channel scene (an inlet "feed", 1600 particles) to `end_time`.
fn channel_run(node: &Path, mcap: &Path, end_time: f64) -> String {
    format!(
        "{} run config/scenes/channel.toml --set numerics.end_time={end_time} --node {} --out {}",
        env!("CARGO_BIN_EXE_bubbly"),
        node.display(),
        mcap.display()
    )
}

/// `decode_mcap.py`'s summary of a recording (both third-party readers, every message).
fn decode_with_peers(py: &Path, mcap: &Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(py)
        .arg("tests/peers/decode_mcap.py")
        .arg(mcap)
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn topics_json(node: &Path, dir: &Path) -> (PathBuf, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(["topics", "--json", "--node"])
        .arg(node)
        .output()
        .unwrap();
    assert!(out.status.success());
    let path = dir.join("topics.json");
    std::fs::write(&path, &out.stdout).unwrap();
    (path, serde_json::from_slice(&out.stdout).unwrap())
}

fn key_of(topics: &serde_json::Value, name: &str) -> String {
    topics
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == name)
        .unwrap()["zenoh_key"]
        .as_str()
        .unwrap()
        .to_string()
}

#[test]
fn zenoh_peer_gets_particles_and_its_inflow_commands_are_applied() {
    let Some(py) = python() else { return };
    let dir = scratch("zenoh");
    let node = node_config(
        &dir,
        "[ros2]\nenabled = false\n[shm]\nenabled = false\n[zenoh]\nlisten = [\"tcp/127.0.0.1:7447\"]\n",
    );
    let (_, topics) = topics_json(&node, &dir);
    let mcap = dir.join("run.mcap");
    let peer = format!(
        "{} tests/peers/zenoh_peer.py --connect tcp/127.0.0.1:7447 --particles-key '{}' --inflow-key '{}' --msg-dir msgs/msg --seconds 10 --out {}",
        py.display(),
        key_of(&topics, "/bubbly/particles"),
        key_of(&topics, "/bubbly/inflow"),
        dir.join("peer.json").display()
    );
    let started = std::time::Instant::now();
    in_loopback_netns(&format!(
        "{peer} & P=$!; {}; S=$?; wait $P || exit 1; exit $S",
        channel_run(&node, &mcap, 0.6)
    ));
    // Realtime pacing at a factor 0.1: 0.6 s simulated take at least 6 s.
    assert!(started.elapsed().as_secs_f64() >= 6.0);
    let result: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("peer.json")).unwrap()).unwrap();
    let clouds = result["clouds"].as_array().unwrap();
    assert!(
        clouds.len() >= 2,
        "the peer received particle clouds: {result}"
    );
    let recorded = read_mcap(&mcap);
    let mut last_seq = 0;
    for c in clouds {
        assert_eq!(c["attachment_len"], 33, "rmw_zenoh attachment");
        assert_eq!(c["attachment_gid_len"], 16);
        let seq = c["attachment_seq"].as_i64().unwrap();
        assert!(seq > last_seq, "sequence numbers increase");
        last_seq = seq;
        let fields: Vec<&str> = c["fields"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap())
            .collect();
        assert_eq!(fields, bubbly::cosim::convert::BASE_CLOUD_FIELDS);
        // What went over Zenoh is byte for byte what the MCAP file holds at that time.
        let stamp = c["stamp_ns"].as_u64().unwrap();
        let copy = recorded
            .iter()
            .find(|m| m.topic == "/bubbly/particles" && m.log_time == stamp)
            .expect("the MCAP copy of the cloud");
        assert_eq!(hex_sha256(&copy.data), c["sha256"].as_str().unwrap());
        assert_eq!(
            PointCloud2::from_cdr(&copy.data).unwrap().width,
            c["width"].as_u64().unwrap() as u32
        );
    }
    let accepted = recorded
        .iter()
        .filter(|m| m.topic == "/bubbly/inflow")
        .count();
    let rejected: Vec<&Recorded> = recorded
        .iter()
        .filter(|m| m.topic == "/bubbly/inflow/rejected")
        .collect();
    assert!(accepted >= 1, "inflow commands recorded as received");
    assert_eq!(
        rejected.len(),
        1,
        "the invalid command is recorded, marked rejected"
    );
    assert_eq!(
        rejected[0].metadata.get("rejected").map(String::as_str),
        Some("true")
    );
    let st = statuses(&recorded);
    assert!(st.iter().any(|s| s.last_command_topic == "/bubbly/inflow"
        && s.last_command_accepted
        && s.last_command_detail.starts_with("applied")));
    assert!(st.iter().any(
        |s| !s.last_command_accepted && s.last_command_detail.contains("water_fraction = -0.5")
    ));
    assert_eq!(st.last().unwrap().health, SolverStatus::HEALTH_FINISHED);
    // The received channels decode with the third-party readers too.
    let summary = decode_with_peers(&py, &mcap, &[]);
    let inflow = &summary["channels"]["/bubbly/inflow"];
    assert_eq!(inflow["schema"], "bubbly_msgs/msg/InflowCommand");
    assert_eq!(inflow["metadata"]["direction"], "in");
    assert_eq!(inflow["first"]["inlet"], "feed");
    assert_eq!(
        summary["channels"]["/bubbly/inflow/rejected"]["rosbags_count"],
        1
    );
    // The bytes that were no InflowCommand are kept, as an attachment, not on a channel.
    let undecodable: Vec<&serde_json::Value> = summary["attachments"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|a| {
            a.as_str()
                .unwrap()
                .starts_with("undecodable/bubbly/inflow@")
        })
        .collect();
    assert_eq!(undecodable.len(), 1, "{}", summary["attachments"]);
}

#[test]
fn third_party_readers_decode_every_channel_and_agree_on_type_hashes() {
    let Some(py) = python() else { return };
    let dir = scratch("mcap");
    let node = node_config(&dir, "");
    let (topics_path, _) = topics_json(&node, &dir);
    let mcap = dir.join("offline.mcap");
    let run = Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args([
            "run",
            "config/scenes/heated_bubble.toml",
            "--offline",
            "--set",
            "numerics.dx=0.05",
        ])
        .args(["--set", "numerics.end_time=0.2", "--out"])
        .arg(&mcap)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let topics_arg = topics_path.display().to_string();
    let summary = decode_with_peers(
        &py,
        &mcap,
        &["--topics", &topics_arg, "--msg-dir", "msgs/msg"],
    );
    assert_eq!(summary["profile"], "ros2");
    assert_eq!(
        summary["attachments"],
        serde_json::json!(["scene.toml", "scene_source.toml", "node.toml"])
    );
    let channels = summary["channels"].as_object().unwrap();
    for topic in [
        "/bubbly/particles",
        "/bubbly/contours",
        "/bubbly/contours/markers",
        "/bubbly/metrics",
        "/bubbly/status",
        "/clock",
    ] {
        let c = &channels[topic];
        assert!(c["count"].as_u64().unwrap() >= 2, "{topic}: {c}");
        assert_eq!(
            c["count"], c["rosbags_count"],
            "{topic}: both readers see every message"
        );
    }
    // 0.2 s at 20 Hz: t = 0, 0.05, ..., 0.2.
    assert_eq!(channels["/bubbly/particles"]["count"], 5);
    assert_eq!(channels["/bubbly/metrics"]["first"]["body_count"], 1);
    // Recorded again on purpose (`replay --rebless`), it reads the same for both readers,
    // the received commands and their rejections included.
    let golden = dir.join("reblessed.mcap");
    std::fs::copy("tests/golden/heater_change.mcap", &golden).unwrap();
    let rebless = Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(["replay", "--rebless"])
        .arg(&golden)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        rebless.status.success(),
        "{}",
        String::from_utf8_lossy(&rebless.stderr)
    );
    let summary = decode_with_peers(&py, &golden, &["--msg-dir", "msgs/msg"]);
    let channels = summary["channels"].as_object().unwrap();
    for topic in [
        "/bubbly/particles",
        "/bubbly/status",
        "/bubbly/heater",
        "/bubbly/heater/rejected",
    ] {
        let c = &channels[topic];
        assert!(c["count"].as_u64().unwrap() >= 1, "{topic}: {c}");
        assert_eq!(
            c["count"], c["rosbags_count"],
            "{topic}: both readers see every message"
        );
    }
}

#[test]
fn iceoryx2_peer_reads_frames_equal_to_their_mcap_copies() {
    let Some(py) = python() else { return };
    let dir = scratch("shm");
    // A service of this run alone: shared memory is not namespaced.
    let service = format!("bubbly_test/interop_{}", std::process::id());
    let node = node_config(
        &dir,
        &format!(
            "[particles]\nmax_points = 0\n[ros2]\nenabled = false\n[zenoh]\nenabled = false\n[shm]\nservice = \"{service}\"\n"
        ),
    );
    let mcap = dir.join("run.mcap");
    let result = dir.join("peer.json");
    in_loopback_netns(&format!(
        "{} tests/peers/shm_peer.py --service {service} --frames 2 --seconds 10 --out {} & P=$!; {}; S=$?; wait $P || exit 1; exit $S",
        py.display(),
        result.display(),
        bubbly_run(&node, &mcap, 0.5)
    ));
    let frames: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&result).unwrap()).unwrap();
    let frames = frames["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    for f in frames {
        assert_eq!(f["type_name"], bubbly::msgs::frame::FRAME_TYPE_NAME);
        assert_eq!(f["particle_count"], 800);
        let copy = Command::new(&py)
            .arg("tests/peers/cloud_columns.py")
            .arg(&mcap)
            .arg(f["log_time_ns"].to_string())
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(
            copy.status.success(),
            "{}",
            String::from_utf8_lossy(&copy.stderr)
        );
        let copy: serde_json::Value = serde_json::from_slice(&copy.stdout).unwrap();
        let frame_columns: Vec<serde_json::Value> = f["columns"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| serde_json::json!({"name": c["name"], "sha256": c["sha256"]}))
            .collect();
        let names: Vec<&str> = f["columns"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap())
            .collect();
        let mut base = heated_cloud_fields();
        base.retain(|&name| name != "z");
        assert_eq!(names, base, "the frame names its columns");
        let mcap_columns: Vec<serde_json::Value> = copy["columns"].as_array().unwrap().clone();
        assert_eq!(
            frame_columns, mcap_columns,
            "frame at {} equals its MCAP copy",
            f["sim_time"]
        );
    }
}

#[test]
fn cyclone_dds_peer_gets_metrics_and_its_heater_commands_are_applied() {
    let Some(py) = python() else { return };
    let dir = scratch("dds");
    let node = node_config(&dir, "[zenoh]\nenabled = false\n[shm]\nenabled = false\n");
    let mcap = dir.join("run.mcap");
    let result = dir.join("peer.json");
    in_loopback_netns(&format!(
        "{} tests/peers/dds_peer.py --domain 0 --seconds 10 --zone bottom_wall --temperature 330.0 --out {} & P=$!; {}; S=$?; wait $P || exit 1; exit $S",
        py.display(),
        result.display(),
        bubbly_run(&node, &mcap, 0.6)
    ));
    let peer: serde_json::Value = serde_json::from_slice(&std::fs::read(&result).unwrap()).unwrap();
    assert!(peer["metrics_received"].as_u64().unwrap() >= 3, "{peer}");
    assert_eq!(peer["first_metrics"]["body_count"], 1, "{peer}");
    assert_eq!(
        peer["first_metrics"]["heaters"][0]["name"], "bottom_wall",
        "the heater zone sub-message decodes in Cyclone DDS: {peer}"
    );
    let recorded = read_mcap(&mcap);
    let heater: Vec<&Recorded> = recorded
        .iter()
        .filter(|m| m.topic == "/bubbly/heater")
        .collect();
    assert!(
        !heater.is_empty(),
        "heater commands from Cyclone DDS recorded as received"
    );
    let cmd = bubbly::msgs::types::HeaterCommand::from_cdr(&heater[0].data).unwrap();
    assert_eq!((cmd.zone.as_str(), cmd.temperature), ("bottom_wall", 330.0));
    assert!(
        statuses(&recorded)
            .iter()
            .any(|s| s.last_command_topic == "/bubbly/heater"
                && s.last_command_accepted
                && s.last_command_detail.starts_with("applied"))
    );
    // Recorded live, the peer's commands taken between steps whenever they came: replayed
    // offline (no network), every message is the same.
    let out = Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(["replay", mcap.to_str().unwrap(), "--compare"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("identical:"), "{text}");
}

/// Regression: the Foxglove context was dropped after start-up, so no channel was advertised.
#[test]
fn foxglove_client_sees_every_channel_and_gets_metrics() {
    let Some(py) = python() else { return };
    let dir = scratch("foxglove");
    let node = node_config(
        &dir,
        "[ros2]\nenabled = false\n[zenoh]\nenabled = false\n[shm]\nenabled = false\n[foxglove]\nenabled = true\nport = 8765\n",
    );
    let result = dir.join("peer.json");
    in_loopback_netns(&format!(
        "{} tests/peers/foxglove_peer.py --port 8765 --topic /bubbly/metrics --messages 2 --seconds 10 --out {} & P=$!; {}; S=$?; wait $P || exit 1; exit $S",
        py.display(),
        result.display(),
        bubbly_run(&node, &dir.join("run.mcap"), 0.6)
    ));
    let peer: serde_json::Value = serde_json::from_slice(&std::fs::read(&result).unwrap()).unwrap();
    let channels = peer["channels"].as_array().unwrap();
    // Every output topic: particles, contours, markers, events, metrics, status, clock.
    assert_eq!(channels.len(), 7, "{peer}");
    for c in channels {
        assert_eq!(
            (c["encoding"].as_str(), c["schemaEncoding"].as_str()),
            (Some("cdr"), Some("ros2msg"))
        );
    }
    for m in peer["messages"].as_array().unwrap() {
        assert_eq!(m["head"], "00010000", "CDR little-endian encapsulation");
        // 108 bytes before heat; the heated scene adds four f64 and one HeaterZone
        // ("bottom_wall" and three f64): 188; the separator's fields (NaN without
        // [separator]: ten f64, three u32 counts each padded to its f64 d32, three empty
        // lists: 140) shift the HeaterZone so that its f64 need 4 bytes less padding: 136
        // more; then the empty inlet and outlet lists, a 4-byte count each: 332; the zone's
        // measured wall and fluid temperatures, two f64 more: 348.
        assert_eq!(m["length"], 348);
    }
}

#[test]
fn a_killed_run_keeps_its_recording_up_to_the_open_chunk() {
    let dir = scratch("killed");
    let node = node_config(
        &dir,
        "[ros2]\nenabled = false\n[zenoh]\nenabled = false\n[shm]\nenabled = false\n[record]\nflush_interval_s = 0.2\n",
    );
    let mcap = dir.join("killed.mcap");
    // SIGKILL: no handler runs, no summary or footer is written.
    let started = std::time::Instant::now();
    in_loopback_netns(&format!(
        "{} & P=$!; sleep 4; kill -KILL $P; wait $P; true",
        bubbly_run(&node, &mcap, 10.0)
    ));
    assert!(started.elapsed().as_secs_f64() < 30.0);
    let bytes = std::fs::read(&mcap).unwrap();
    let mut times = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        match m {
            Ok(m) => times.push(m.log_time),
            Err(_) => break, // the open chunk, cut off
        }
    }
    // 4 s of wall time at a tenth of real time is about 0.4 s simulated, flushed every 0.2 s.
    let last = *times.iter().max().expect("messages survive the kill") as f64 * 1e-9;
    assert!(last >= 0.1, "recorded up to t = {last} s");
}
