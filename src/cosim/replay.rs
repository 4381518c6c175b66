//! Replaying a recording: the scene and node settings stored in an MCAP file rebuilt, every
//! message the node received fed to it again at the simulation time it arrived (accepted and
//! rejected alike, so the same rejections happen), and, when asked, every message the replay
//! produces compared with the recorded one in order: clouds, contours, events, metrics and
//! the clock byte for byte, statuses field by field but for their wall-clock
//! `real_time_factor`.
//!
//! A recording is a script: its messages, in the order they were written, are the node's
//! outbox in order, and each received message sits where the node took it, between two
//! steps, at the time the node stood at. The replay steps until it stands there, feeds the
//! message, and goes on. Runs are deterministic (the same build gives the same bits on any
//! number of threads), so a replay of the same build is identical; the first difference
//! names the topic, the time, the field and the step.

use super::{CoSim, Direction, Message, NodeConfig, StepOutcome, TopicKind, Topics};
use crate::msgs::RosMessage;
use crate::msgs::types::{SolverStatus, Time};
use crate::record::read::{ReadError, Records, SCENE_ATTACHMENT};
use crate::{Scene, Simulation};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The attachment that holds the node settings as run.
pub const NODE_ATTACHMENT: &str = "node.toml";

/// Why a recording cannot be replayed.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// Reading the file, or an MCAP file that does not read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A file that does not start as an MCAP file does.
    #[error("{path} is not a readable MCAP file: it does not start with the MCAP magic")]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// A recording without the attachment a replay rebuilds from.
    #[error("{path} holds no {name} attachment: it was not recorded by `bubbly run`")]
    NoAttachment {
        /// The file.
        path: PathBuf,
        /// The attachment's name.
        name: &'static str,
    },
    /// The stored scene or node settings do not build with this version.
    #[error("{path}: its {what} does not build with this version: {cause}")]
    Rebuild {
        /// The file.
        path: PathBuf,
        /// `scene` or `node settings`.
        what: &'static str,
        /// Why.
        cause: String,
    },
    /// A resumed part whose first part is missing.
    #[error("{path} follows {follows}, which is not beside it")]
    MissingPart {
        /// The part.
        path: PathBuf,
        /// The recording it follows.
        follows: String,
    },
}

/// One recorded message.
#[derive(Clone, Debug)]
struct Recorded {
    topic: TopicKind,
    direction: Direction,
    time_ns: u64,
    cdr: Vec<u8>,
    /// At the last time of a part that another follows: a status there may say the run
    /// finished (the part's own end time), where the replay goes on.
    part_end: bool,
}

/// A recording read for replay.
pub struct Recording {
    /// The parts, first to last (one unless the run was resumed).
    pub parts: Vec<PathBuf>,
    /// The scene as run.
    pub scene: Scene,
    /// The node settings as run.
    pub config: NodeConfig,
    /// The commit of the build that recorded it (`None` in recordings from before commits
    /// were stored).
    pub commit: Option<String>,
    /// Bytes received that did not decode (kept apart, as attachments): not replayed.
    pub undecodable: usize,
    /// True when a part breaks off (a killed run): it is read up to the break.
    pub truncated: bool,
    /// Its topics, by the recording's own node settings.
    topics: Topics,
    /// Per part, the time of its last message (`None` for a part without one).
    part_ends: Vec<Option<u64>>,
    /// How many messages it holds, and how many of them the node received.
    counts: (usize, usize),
}

impl Recording {
    /// Reads the recording at `path`, and the parts it follows when it is a resumed part
    /// (`<out>.partN.mcap`, whose metadata names the one before).
    pub fn read(path: &Path) -> Result<Recording, ReplayError> {
        let parts = parts_of(path)?;
        let first = &parts[0];
        // A resumed part may run to a later end time: its scene is the one that ran last.
        let last = parts.last().unwrap_or(first);
        let [scene_text, node_text] = attachments(last, &[SCENE_ATTACHMENT, NODE_ATTACHMENT])?;
        let rebuild = |what, cause: String| ReplayError::Rebuild {
            path: last.clone(),
            what,
            cause,
        };
        let scene = Scene::parse(&scene_text, &last.display().to_string(), &[])
            .map_err(|e| rebuild("scene", e.to_string()))?;
        let config = NodeConfig::parse(&node_text, &last.display().to_string())
            .map_err(|e| rebuild("node settings", e.to_string()))?;
        let commit = metadata(first)?.get("bubbly_commit").cloned();
        let topics = Topics::new(&config);
        // A first pass for what is said before the replay starts; the messages themselves
        // are read again as the replay goes (`messages`), so the file is never held whole.
        let (mut undecodable, mut truncated) = (0, false);
        let (mut part_ends, mut counts) = (Vec::new(), (0, 0));
        for part in &parts {
            let mut read = PartReader::open(part, &topics)?;
            let mut end = None;
            for m in read.by_ref() {
                let m = m?;
                counts.0 += 1;
                counts.1 += usize::from(m.direction != Direction::Out);
                end = Some(m.time_ns);
            }
            part_ends.push(end);
            undecodable += read.undecodable;
            truncated |= read.truncated;
        }
        Ok(Recording {
            parts,
            scene,
            config,
            commit,
            undecodable,
            truncated,
            topics,
            part_ends,
            counts,
        })
    }

    /// Its messages in the order they were written, read from its files as they are wanted
    /// (one at a time: a recording of clouds of any size is compared in bounded memory).
    /// Where the first pass read a part to its end or break, this one ends there too.
    fn messages(&self) -> impl Iterator<Item = Recorded> + '_ {
        let last_part = self.parts.len() - 1;
        self.parts.iter().enumerate().flat_map(move |(k, part)| {
            let end = self.part_ends[k].filter(|_| k < last_part);
            let warn = move |e: ReplayError| {
                tracing::warn!("{}: read again, it fails: {e}", part.display());
            };
            PartReader::open(part, &self.topics)
                .map_err(warn)
                .into_iter()
                .flatten()
                .map_while(move |m| m.map_err(warn).ok())
                .map(move |mut m| {
                    m.part_end = end == Some(m.time_ns);
                    m
                })
        })
    }

    /// How many messages it holds, and how many of them the node received.
    pub fn counts(&self) -> (usize, usize) {
        self.counts
    }

    /// The simulation time of its last message in s.
    pub fn end(&self) -> f64 {
        let last = self.part_ends.iter().rev().find_map(|&end| end);
        last.map_or(0.0, |ns| ns as f64 / 1e9)
    }
}

/// An input the node received: when, on what topic, its CDR bytes.
pub type RecordedInput = (f64, TopicKind, Vec<u8>);

/// Every message the node of the recording at `path` received (accepted or rejected, step
/// requests too), in order, with the simulation time it came at, its parts included: to
/// drive another run with (`bubbly run --commands`). The recording's scene is not rebuilt,
/// so a recording of an older scene format drives a new scene as well.
pub fn recorded_inputs(path: &Path) -> Result<Vec<RecordedInput>, ReplayError> {
    let parts = parts_of(path)?;
    let [node_text] = attachments(&parts[0], &[NODE_ATTACHMENT])?;
    let config = NodeConfig::parse(&node_text, &parts[0].display().to_string()).map_err(|e| {
        ReplayError::Rebuild {
            path: parts[0].clone(),
            what: "node settings",
            cause: e.to_string(),
        }
    })?;
    let topics = Topics::new(&config);
    let mut inputs = Vec::new();
    for part in &parts {
        for m in PartReader::open(part, &topics)? {
            let m = m?;
            if m.direction != Direction::Out {
                inputs.push((m.time_ns as f64 / 1e9, m.topic, m.cdr));
            }
        }
    }
    Ok(inputs)
}

/// `input` with the heater zone, inlet or outlet it names renamed by `remap` (`(from, to)`
/// pairs); bytes that do not decode, and step requests, unchanged.
pub fn remap_input(input: RecordedInput, remap: &[(String, String)]) -> RecordedInput {
    use crate::contract::Input;
    let (at, topic, cdr) = input;
    let Ok(mut decoded) = Input::decode(topic, &cdr) else {
        return (at, topic, cdr);
    };
    let name = match &mut decoded {
        Input::Heater(m) => &mut m.zone,
        Input::Inflow(m) => &mut m.inlet,
        Input::Outlet(m) => &mut m.outlet,
        Input::StepRequest(_) => return (at, topic, cdr),
    };
    match remap.iter().find(|(from, _)| from == name) {
        Some((_, to)) => {
            *name = to.clone();
            (at, topic, decoded.to_cdr())
        }
        None => (at, topic, cdr),
    }
}

/// The parts of the recording that `path` ends, first to last: `path` alone, or with the
/// parts a resumed part follows (metadata `follows`), which lie beside it.
fn parts_of(path: &Path) -> Result<Vec<PathBuf>, ReplayError> {
    let mut parts = vec![path.to_path_buf()];
    while let Some(follows) = metadata(parts.last().unwrap())?.get("follows").cloned() {
        let dir = path.parent().unwrap_or(Path::new(""));
        let previous = dir.join(Path::new(&follows).file_name().unwrap_or_default());
        if !previous.exists() || parts.contains(&previous) {
            return Err(ReplayError::MissingPart {
                path: parts.last().unwrap().clone(),
                follows,
            });
        }
        parts.push(previous);
    }
    parts.reverse();
    Ok(parts)
}

/// The `bubbly` metadata record of a recording.
fn metadata(path: &Path) -> Result<std::collections::BTreeMap<String, String>, ReplayError> {
    check_magic(path)?;
    let mut records = Records::open(path, true)?;
    let first = records.next().transpose()?;
    Ok(first
        .into_iter()
        .chain(records.map_while(Result::ok))
        .find_map(|record| match record {
            mcap::records::Record::Metadata(m) if m.name == "bubbly" => Some(m.metadata),
            _ => None,
        })
        .unwrap_or_default())
}

/// An error unless the file at `path` starts with the MCAP magic.
fn check_magic(path: &Path) -> Result<(), ReplayError> {
    use std::io::Read;
    let io = |cause| ReadError::Io {
        path: path.to_path_buf(),
        cause,
    };
    let mut start = Vec::with_capacity(mcap::MAGIC.len());
    std::fs::File::open(path)
        .map_err(io)?
        .take(mcap::MAGIC.len() as u64)
        .read_to_end(&mut start)
        .map_err(io)?;
    if start != mcap::MAGIC {
        return Err(ReplayError::NotMcap {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

fn attachments<const N: usize>(
    path: &Path,
    names: &[&'static str; N],
) -> Result<[String; N], ReplayError> {
    // (`parts_of` has read the file as an MCAP one already.)
    let texts = crate::record::read::attachments_of(path, names);
    let mut out: [String; N] = std::array::from_fn(|_| String::new());
    for (k, text) in texts.into_iter().enumerate() {
        out[k] = text.ok_or_else(|| ReplayError::NoAttachment {
            path: path.to_path_buf(),
            name: names[k],
        })?;
    }
    Ok(out)
}

/// The messages of one part in the order they were written, read from the file as they are
/// wanted, each with its topic (by the recording's own node settings) and direction (a
/// `/rejected` channel holds refusals). A part that breaks off after its first message ends
/// at the break (`truncated`); one that breaks off before is an error.
struct PartReader<'a> {
    path: &'a Path,
    topics: &'a Topics,
    records: Records,
    /// By channel id: its topic and direction, `None` for a channel of another topic.
    channels: std::collections::HashMap<u16, Option<(TopicKind, Direction)>>,
    read_any: bool,
    /// Received inputs that did not decode (kept as attachments), counted as they pass.
    undecodable: usize,
    truncated: bool,
}

impl<'a> PartReader<'a> {
    fn open(path: &'a Path, topics: &'a Topics) -> Result<PartReader<'a>, ReplayError> {
        check_magic(path)?;
        Ok(PartReader {
            path,
            topics,
            records: Records::open(path, false)?,
            channels: Default::default(),
            read_any: false,
            undecodable: 0,
            truncated: false,
        })
    }

    /// A channel's topic and direction.
    fn channel(&self, topic: &str) -> Option<(TopicKind, Direction)> {
        let (name, rejected) = match topic.strip_suffix("/rejected") {
            Some(base) => (base, true),
            None => (topic, false),
        };
        let info = self.topics.by_name(name)?;
        let direction = match (info.kind.is_input(), rejected) {
            (_, true) => Direction::Rejected,
            (true, false) => Direction::In,
            (false, false) => Direction::Out,
        };
        Some((info.kind, direction))
    }
}

impl Iterator for PartReader<'_> {
    type Item = Result<Recorded, ReplayError>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::records::Record;
        loop {
            let record = match self.records.next()? {
                Ok(record) => record,
                Err(e) if self.read_any => {
                    tracing::warn!("{}: read up to a damaged part: {e}", self.path.display());
                    self.truncated = true;
                    return None;
                }
                Err(e) => return Some(Err(e.into())),
            };
            match record {
                Record::Channel(c) => {
                    let seen = self.channel(&c.topic);
                    self.channels.insert(c.id, seen);
                }
                Record::Message { header, data } => {
                    self.read_any = true;
                    if let Some(&Some((topic, direction))) = self.channels.get(&header.channel_id) {
                        return Some(Ok(Recorded {
                            topic,
                            direction,
                            time_ns: header.log_time,
                            cdr: data.into_owned(),
                            part_end: false,
                        }));
                    }
                }
                Record::Attachment { header, .. } if header.name.starts_with("undecodable") => {
                    self.undecodable += 1;
                }
                _ => {}
            }
        }
    }
}

/// Where a replay first differed from its recording.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Divergence {
    /// The topic (ROS name), or `"(end)"` when one side ended before the other.
    pub topic: String,
    /// Simulation time of the recorded message in s.
    pub time: f64,
    /// The first field that differs (for statuses and metrics), or what differs.
    pub field: String,
    /// Its recorded value.
    pub recorded: String,
    /// Its replayed value.
    pub replayed: String,
    /// The replay's step count there.
    pub step: u64,
}

/// What a replay did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ReplayReport {
    /// Messages compared (or replayed, without comparing).
    pub messages: usize,
    /// Received messages fed to the node again.
    pub commands: usize,
    /// Simulation time reached in s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The first difference, when comparing; `None`: identical.
    pub divergence: Option<Divergence>,
    /// The replay stopped on a solver failure the recording also ends with.
    pub failed: Option<String>,
}

/// Replays `recording` offline as fast as the solver goes, to its end or to `until` (s),
/// comparing every message with the recorded one when `compare`.
pub fn replay(recording: &Recording, compare: bool, until: Option<f64>) -> ReplayReport {
    let until_ns = until.map(Time::nanos_of);
    let mut config = recording.config.clone();
    // No transport, no recorder of its own: the replay is offline.
    config.disable_transports();
    let sim = match Simulation::new(recording.scene.clone()) {
        Ok(sim) => sim,
        Err(e) => {
            return ReplayReport {
                failed: Some(e.to_string()),
                ..ReplayReport::default()
            };
        }
    };
    let mut node = CoSim::new(sim, config);
    let topics = Topics::new(node.config());
    node.start();
    let mut produced: std::collections::VecDeque<Message> = node.drain().collect();
    let mut report = ReplayReport::default();
    let diverge = |node: &CoSim, topic: String, time_ns: u64, field: &str, a: String, b: String| {
        Some(Divergence {
            topic,
            time: time_ns as f64 / 1e9,
            field: field.into(),
            recorded: a,
            replayed: b,
            step: node.simulation().solver().step_count(),
        })
    };
    let name_of = |m: &Message| topics.get(m.topic).name.clone();
    for r in recording.messages() {
        if until_ns.is_some_and(|u| r.time_ns > u) {
            break;
        }
        let name = topics.get(r.topic).name.clone();
        if r.direction != Direction::Out {
            // Received between two steps, where the node stood at the time: step there.
            // No output comes on the way (the recording has none before this message).
            while produced.is_empty()
                && report.failed.is_none()
                && Time::nanos_of(node.simulation().time()) < r.time_ns
            {
                if !advance(&mut node, &mut produced, &mut report.failed) {
                    break;
                }
            }
            if let Some(extra) = produced.front() {
                if compare {
                    report.divergence = diverge(
                        &node,
                        name_of(extra),
                        r.time_ns,
                        "message",
                        format!("{name} received"),
                        format!("{} sent at t = {} s", name_of(extra), extra.time),
                    );
                    break;
                }
                produced.clear();
            }
            if Time::nanos_of(node.simulation().time()) != r.time_ns {
                report.divergence = diverge(
                    &node,
                    name,
                    r.time_ns,
                    "time received",
                    format!("{} s", r.time_ns as f64 / 1e9),
                    format!("the replay stood at t = {} s", node.simulation().time()),
                );
                break;
            }
            node.receive(r.topic, &r.cdr);
            report.commands += 1;
            produced.extend(node.drain());
        }
        // The next message the replay produces is this one (a received one's echo).
        while produced.is_empty() && report.failed.is_none() {
            if !advance(&mut node, &mut produced, &mut report.failed) {
                break;
            }
        }
        let Some(p) = produced.pop_front() else {
            if compare {
                report.divergence = diverge(
                    &node,
                    "(end)".into(),
                    r.time_ns,
                    "message",
                    format!("{name} at t = {} s", r.time_ns as f64 / 1e9),
                    "the replay ended".into(),
                );
            }
            break;
        };
        report.messages += 1;
        if compare && let Some((field, a, b)) = difference(&r, &p) {
            let topic = if p.topic == r.topic {
                name
            } else {
                format!("{name} / {}", name_of(&p))
            };
            report.divergence = diverge(&node, topic, r.time_ns, &field, a, b);
            break;
        }
    }
    report.time = node.simulation().time();
    report.steps = node.simulation().solver().step_count();
    report
}

/// One step of the replayed node, its outputs added to `produced`; false when it cannot go
/// on (at its end, waiting for a grant, or failed: `failed` then says why).
fn advance(
    node: &mut CoSim,
    produced: &mut std::collections::VecDeque<Message>,
    failed: &mut Option<String>,
) -> bool {
    let outcome = node.step();
    produced.extend(node.drain());
    match outcome {
        Ok(StepOutcome::Stepped) => true,
        Ok(_) => false,
        Err(e) => {
            *failed = Some(e.to_string());
            false
        }
    }
}

/// The first difference between a recorded and a replayed message: `(field, recorded,
/// replayed)`, or `None` when they are the same (a status but for its real-time factor).
fn difference(r: &Recorded, p: &Message) -> Option<(String, String, String)> {
    let direction = |d: Direction| format!("{d:?}").to_lowercase();
    if r.topic != p.topic || r.direction != p.direction {
        return Some((
            "message".into(),
            format!("{:?} {}", r.topic, direction(r.direction)),
            format!("{:?} {}", p.topic, direction(p.direction)),
        ));
    }
    if r.time_ns != Time::nanos_of(p.time) {
        return Some((
            "time".into(),
            format!("{} s", r.time_ns as f64 / 1e9),
            format!("{} s", p.time),
        ));
    }
    if r.topic == TopicKind::Status {
        let decode = |cdr: &[u8]| {
            SolverStatus::from_cdr(cdr).map(|mut s| {
                s.real_time_factor = 0.0;
                s
            })
        };
        return match (decode(&r.cdr), decode(&p.cdr)) {
            (Ok(mut a), Ok(b)) if r.part_end && a.health == SolverStatus::HEALTH_FINISHED => {
                a.health = b.health;
                (a != b).then(|| first_field(&format!("{a:?}"), &format!("{b:?}")))
            }
            (Ok(a), Ok(b)) if a == b => None,
            (Ok(a), Ok(b)) => Some(first_field(&format!("{a:?}"), &format!("{b:?}"))),
            _ => Some(("bytes".into(), "undecodable".into(), "".into())),
        };
    }
    if r.cdr == p.cdr {
        return None;
    }
    if r.topic == TopicKind::Metrics
        && let (Ok(a), Ok(b)) = (
            crate::msgs::types::SeparatorMetrics::from_cdr(&r.cdr),
            crate::msgs::types::SeparatorMetrics::from_cdr(&p.cdr),
        )
    {
        return Some(first_field(&format!("{a:?}"), &format!("{b:?}")));
    }
    let at = r
        .cdr
        .iter()
        .zip(&p.cdr)
        .position(|(a, b)| a != b)
        .unwrap_or(r.cdr.len().min(p.cdr.len()));
    Some((
        format!("byte {at}"),
        format!("{} bytes", r.cdr.len()),
        format!("{} bytes", p.cdr.len()),
    ))
}

/// The first top-level field that differs between two `Debug` renderings of one struct:
/// `(name, recorded, replayed)`.
fn first_field(a: &str, b: &str) -> (String, String, String) {
    let (fa, fb) = (fields(a), fields(b));
    for (x, y) in fa.iter().zip(&fb) {
        if x != y {
            let name = x.split(':').next().unwrap_or("").trim().to_string();
            let value = |f: &str| f.split_once(':').map_or(f, |(_, v)| v).trim().to_string();
            return (name, value(x), value(y));
        }
    }
    ("fields".into(), a.into(), b.into())
}

/// The top-level `name: value` parts of `Type { a: 1, b: [2, 3] }`.
fn fields(debug: &str) -> Vec<String> {
    let inner = debug
        .split_once('{')
        .map_or(debug, |(_, rest)| rest.trim_end().trim_end_matches('}'));
    let (mut parts, mut depth, mut current) = (Vec::new(), 0i32, String::new());
    let mut quoted = false;
    for c in inner.chars() {
        match c {
            '"' => quoted = !quoted,
            _ if quoted => {}
            '{' | '[' | '(' => depth += 1,
            '}' | ']' | ')' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut current).trim().to_string());
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    if !current.trim().is_empty() {
        parts.push(current.trim().to_string());
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_differing_field_is_named() {
        let a = "S { header: H { t: 1, f: \"a, b\" }, note: \"x, y\", count: 3, list: [1, 2] }";
        let b = "S { header: H { t: 1, f: \"a, b\" }, note: \"x, y\", count: 4, list: [1, 2] }";
        assert_eq!(
            first_field(a, b),
            ("count".to_string(), "3".to_string(), "4".to_string())
        );
    }
}
