//! Reading a recording back: the particle cloud stamped nearest to a time, the contours of
//! the same stamp and the scene the run was made from (what `bubbly render` draws).
//!
//! Channels are found by schema name, not topic, so a node namespace other than `/bubbly`
//! reads the same. `render`'s snapshot reads the file whole into memory; [`Records`] reads
//! one record at a time, for what may meet a recording of any size (replay, attachments).

use crate::msgs::cdr::{CdrError, CdrReader};
use crate::msgs::field::RosField;
use crate::msgs::types::{Contours, Header, PointCloud2};
use crate::msgs::{RosMessage, full_name};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The attachment that holds the scene as run (see [`super::Recorder::create`]'s callers).
pub const SCENE_ATTACHMENT: &str = "scene.toml";

/// The phase names of a scene attachment's table in the solver's numbering: the solver
/// numbers the phases in the alphabetical order of their names.
pub fn scene_phase_names(scene: &toml::Table) -> Vec<String> {
    let mut phases: Vec<String> = scene
        .get("phase")
        .and_then(|p| p.as_table())
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    phases.sort();
    phases
}

/// Why a recording could not be read.
#[derive(Debug, Error)]
pub enum ReadError {
    /// Opening or reading the file.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
    /// The file is not a readable MCAP file.
    #[error("{path} is not a readable MCAP file: {cause}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Cause.
        cause: mcap::McapError,
    },
    /// No message of type `sensor_msgs/msg/PointCloud2`.
    #[error("{path} holds no particle cloud (sensor_msgs/msg/PointCloud2); its topics: {}",
        if topics.is_empty() { "none".to_string() } else { topics.join(", ") })]
    NoCloud {
        /// The file.
        path: PathBuf,
        /// The topics it does hold.
        topics: Vec<String>,
    },
    /// A message that does not decode as its schema says.
    #[error("{topic} at t = {time} s does not decode: {cause}")]
    Decode {
        /// Its topic.
        topic: String,
        /// Its log time in s.
        time: f64,
        /// Cause.
        cause: CdrError,
    },
}

/// One moment of a recording.
#[derive(Clone, Debug)]
pub struct Snapshot {
    /// The cloud's topic.
    pub topic: String,
    /// The cloud stamped nearest to the time asked for.
    pub cloud: PointCloud2,
    /// The contours with the cloud's stamp, if the recording has them.
    pub contours: Option<Contours>,
    /// The scene as run (the `scene.toml` attachment), if attached.
    pub scene: Option<String>,
    /// Stamps of the first and the last cloud on `topic`, in s.
    pub span: (f64, f64),
    /// How many clouds `topic` holds.
    pub clouds: usize,
}

impl Snapshot {
    /// The cloud's stamp in s.
    pub fn time(&self) -> f64 {
        seconds(self.cloud.header.stamp.nanos())
    }
}

/// The recording at `path` at the cloud stamped nearest to `time` (s). A file that breaks off
/// (a killed run) is read up to the break.
pub fn snapshot_at(path: &Path, time: f64) -> Result<Snapshot, ReadError> {
    let bytes = std::fs::read(path).map_err(|cause| ReadError::Io {
        path: path.to_path_buf(),
        cause,
    })?;
    let mcap_err = |cause| ReadError::Mcap {
        path: path.to_path_buf(),
        cause,
    };
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let stream = mcap::MessageStream::new_with_options(&bytes, options).map_err(mcap_err)?;
    let mut scan = Scan::new(crate::msgs::types::Time::nanos_of(time));
    for message in stream {
        match message {
            Ok(m) => scan.add(m)?,
            Err(e) if scan.best.is_some() => {
                tracing::warn!("{}: read up to a damaged part: {e}", path.display());
                break;
            }
            Err(e) => return Err(mcap_err(e)),
        }
    }
    drop(bytes);
    let scene = attachments_of(path, &[SCENE_ATTACHMENT]).pop().flatten();
    scan.finish(path, scene)
}

/// The cloud nearest the target so far, and the contours that may still share its stamp.
struct Scan {
    target_ns: u64,
    topics: Vec<String>,
    /// (topic, stamp in ns, CDR bytes) of the nearest cloud.
    best: Option<(String, u64, Vec<u8>)>,
    /// Contours by (topic, stamp in ns); only stamps no farther from the target than `best`.
    contours: BTreeMap<(String, u64), Vec<u8>>,
    span: (u64, u64),
    clouds: usize,
}

impl Scan {
    fn new(target_ns: u64) -> Scan {
        Scan {
            target_ns,
            topics: Vec::new(),
            best: None,
            contours: BTreeMap::new(),
            span: (u64::MAX, 0),
            clouds: 0,
        }
    }

    fn best_distance(&self) -> u64 {
        self.best
            .as_ref()
            .map_or(u64::MAX, |(_, stamp, _)| stamp.abs_diff(self.target_ns))
    }

    fn add(&mut self, m: mcap::Message<'static>) -> Result<(), ReadError> {
        let topic = &m.channel.topic;
        if !self.topics.contains(topic) {
            self.topics.push(topic.clone());
        }
        // Rejected inputs are recorded on `<topic>/rejected`: never an output.
        if m.channel
            .metadata
            .get("rejected")
            .is_some_and(|v| v == "true")
        {
            return Ok(());
        }
        let schema = m.channel.schema.as_ref().map(|s| full_name(&s.name));
        let is_cloud = schema.as_deref() == Some(PointCloud2::TYPE_NAME);
        let is_contours = schema.as_deref() == Some(Contours::TYPE_NAME);
        if !is_cloud && !is_contours {
            return Ok(());
        }
        let stamp = stamp_of(&m.data).map_err(|cause| ReadError::Decode {
            topic: topic.clone(),
            time: seconds(m.log_time),
            cause,
        })?;
        if is_contours {
            if stamp.abs_diff(self.target_ns) <= self.best_distance() {
                self.contours
                    .insert((topic.clone(), stamp), m.data.into_owned());
            }
            return Ok(());
        }
        // The first cloud topic is the one drawn; another node's clouds are left alone.
        if self.best.as_ref().is_some_and(|(t, _, _)| t != topic) {
            return Ok(());
        }
        self.clouds += 1;
        self.span = (self.span.0.min(stamp), self.span.1.max(stamp));
        if stamp.abs_diff(self.target_ns) < self.best_distance() {
            self.best = Some((topic.clone(), stamp, m.data.into_owned()));
            let (target, limit) = (self.target_ns, self.best_distance());
            self.contours
                .retain(|(_, s), _| s.abs_diff(target) <= limit);
        }
        Ok(())
    }

    fn finish(self, path: &Path, scene: Option<String>) -> Result<Snapshot, ReadError> {
        let Some((topic, stamp, bytes)) = self.best else {
            return Err(ReadError::NoCloud {
                path: path.to_path_buf(),
                topics: self.topics,
            });
        };
        let decode_err = |topic: &str| {
            let topic = topic.to_string();
            move |cause| ReadError::Decode {
                topic,
                time: seconds(stamp),
                cause,
            }
        };
        let cloud = PointCloud2::from_cdr(&bytes).map_err(decode_err(&topic))?;
        // The node's contours are `<namespace>/contours` beside `<namespace>/particles`.
        let namespace = topic.rsplit_once('/').map_or("", |(ns, _)| ns);
        let same_node = |t: &str| t.rsplit_once('/').is_some_and(|(ns, _)| ns == namespace);
        let contours = self
            .contours
            .iter()
            .find(|((t, s), _)| *s == stamp && same_node(t))
            .map(|((t, _), b)| Contours::from_cdr(b).map_err(decode_err(t)))
            .transpose()?;
        Ok(Snapshot {
            topic,
            cloud,
            contours,
            scene,
            span: (seconds(self.span.0), seconds(self.span.1)),
            clouds: self.clouds,
        })
    }
}

/// `nanos` in s; a division, so that 50 000 000 ns prints as 0.05.
fn seconds(nanos: u64) -> f64 {
    nanos as f64 / 1e9
}

/// The stamp in ns of a message that starts with a `std_msgs/Header`.
fn stamp_of(cdr: &[u8]) -> Result<u64, CdrError> {
    Ok(Header::read_cdr(&mut CdrReader::new(cdr)?)?.stamp.nanos())
}

/// The text attachments `names` of the recording at `path`, read as the file streams past
/// (each `None` when the file cannot be read or has no such attachment). Attachments lie
/// outside chunks, so the chunks are passed over without being unpacked.
pub fn attachments_of(path: &Path, names: &[&str]) -> Vec<Option<String>> {
    let mut found: Vec<Option<String>> = vec![None; names.len()];
    let Ok(records) = Records::open(path, true) else {
        return found;
    };
    for record in records.map_while(Result::ok) {
        if let mcap::records::Record::Attachment { header, data, .. } = record
            && let Some(k) = names.iter().position(|&name| name == header.name)
            && found[k].is_none()
        {
            found[k] = String::from_utf8(data.into_owned()).ok();
            if found.iter().all(Option::is_some) {
                break;
            }
        }
    }
    found
}

/// The records of an MCAP file in file order, read from disk as they are wanted: what is
/// held is the record at hand and the chunk it lies in, never the whole file, so a
/// recording of any size reads in bounded memory. After an error (a file that breaks off
/// mid-record, as a killed run leaves it) it ends.
pub struct Records {
    path: PathBuf,
    file: std::fs::File,
    reader: mcap::sans_io::linear_reader::LinearReader,
    done: bool,
}

impl Records {
    /// Opens the file at `path`. With `chunks_whole`, a chunk comes as one record, not
    /// unpacked (for what lies outside chunks: attachments, metadata).
    pub fn open(path: &Path, chunks_whole: bool) -> Result<Records, ReadError> {
        let file = std::fs::File::open(path).map_err(|cause| ReadError::Io {
            path: path.to_path_buf(),
            cause,
        })?;
        let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
            .with_emit_chunks(chunks_whole);
        Ok(Records {
            path: path.to_path_buf(),
            file,
            reader: mcap::sans_io::linear_reader::LinearReader::new_with_options(options),
            done: false,
        })
    }
}

impl Iterator for Records {
    type Item = Result<mcap::records::Record<'static>, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::sans_io::linear_reader::LinearReadEvent;
        use std::io::Read;
        while !self.done {
            let record = match self.reader.next_event()? {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    match self.file.read(self.reader.insert(need)) {
                        Ok(read) => self.reader.notify_read(read),
                        Err(cause) => {
                            self.done = true;
                            let path = self.path.clone();
                            return Some(Err(ReadError::Io { path, cause }));
                        }
                    }
                    continue;
                }
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    mcap::parse_record(opcode, data).map(mcap::records::Record::into_owned)
                }
                Err(cause) => Err(cause),
            };
            self.done = record.is_err();
            let path = &self.path;
            return Some(record.map_err(|cause| ReadError::Mcap {
                path: path.clone(),
                cause,
            }));
        }
        None
    }
}

/// One message of a recording, with its channel's topic and schema (type) name.
#[derive(Clone, Debug)]
pub struct RecordedMessage {
    /// The channel's topic.
    pub topic: String,
    /// The full type name (`sensor_msgs/msg/PointCloud2`), if the channel has a schema.
    pub schema: Option<String>,
    /// Its log time in ns.
    pub log_time: u64,
    /// The CDR bytes.
    pub data: Vec<u8>,
}

/// The output messages of a recording in file order, read as [`Records`] reads (bounded
/// memory). Inputs the node rejected (`<topic>/rejected`) are passed over. A file that breaks
/// off is read up to the break, with a warning.
pub struct Messages {
    records: Records,
    schemas: BTreeMap<u16, String>,
    /// Channel id to (topic, schema name); `None` for a rejected-input channel.
    channels: BTreeMap<u16, Option<(String, Option<String>)>>,
    read_any: bool,
}

impl Messages {
    /// Opens the recording at `path`.
    pub fn open(path: &Path) -> Result<Messages, ReadError> {
        Ok(Messages {
            records: Records::open(path, false)?,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            read_any: false,
        })
    }
}

impl Iterator for Messages {
    type Item = Result<RecordedMessage, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::records::Record;
        loop {
            let record = match self.records.next()? {
                Ok(record) => record,
                Err(e) if self.read_any => {
                    tracing::warn!("read up to a damaged part: {e}");
                    return None;
                }
                Err(e) => return Some(Err(e)),
            };
            match record {
                Record::Schema { header, .. } => {
                    self.schemas.insert(header.id, full_name(&header.name));
                }
                Record::Channel(c) => {
                    let rejected = c.metadata.get("rejected").is_some_and(|v| v == "true");
                    let schema = self.schemas.get(&c.schema_id).cloned();
                    self.channels
                        .insert(c.id, (!rejected).then_some((c.topic, schema)));
                }
                Record::Message { header, data } => {
                    self.read_any = true;
                    if let Some(Some((topic, schema))) = self.channels.get(&header.channel_id) {
                        return Some(Ok(RecordedMessage {
                            topic: topic.clone(),
                            schema: schema.clone(),
                            log_time: header.log_time,
                            data: data.into_owned(),
                        }));
                    }
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::types::Time;
    use std::borrow::Cow;
    use std::sync::Arc;

    /// A message on `topic` of type `schema` stamped `t`, its header (frame id: the topic)
    /// the only content.
    fn message(topic: &str, schema: &str, t: f64) -> mcap::Message<'static> {
        let header = Header {
            stamp: Time::from_seconds(t),
            frame_id: topic.into(),
        };
        let data = match schema {
            PointCloud2::TYPE_NAME | "sensor_msgs/PointCloud2" => PointCloud2 {
                header,
                ..Default::default()
            }
            .to_cdr(),
            _ => Contours {
                header,
                contours: Vec::new(),
            }
            .to_cdr(),
        };
        let schema = mcap::Schema {
            id: 1,
            name: schema.into(),
            encoding: "ros2msg".into(),
            data: Cow::Borrowed(&[]),
        };
        let channel = mcap::Channel {
            id: 1,
            topic: topic.into(),
            schema: Some(Arc::new(schema)),
            message_encoding: "cdr".into(),
            metadata: BTreeMap::new(),
        };
        mcap::Message {
            channel: Arc::new(channel),
            sequence: 0,
            log_time: Time::nanos_of(t),
            publish_time: Time::nanos_of(t),
            data: Cow::Owned(data),
        }
    }

    #[test]
    fn picks_the_nearest_cloud_and_the_contours_of_its_stamp_and_node() {
        let (cloud, contours) = (PointCloud2::TYPE_NAME, Contours::TYPE_NAME);
        let mut scan = Scan::new(Time::nanos_of(0.47));
        for (topic, schema, t) in [
            ("/tank/contours", contours, 0.4),
            ("/tank/particles", cloud, 0.4),
            ("/tank/contours", contours, 0.45),
            ("/other/particles", cloud, 0.47),
            ("/other/contours", contours, 0.5),
            ("/tank/particles", cloud, 0.5),
            ("/tank/contours", contours, 0.5),
            ("/tank/contours", contours, 0.55),
            // Another writer's short schema name.
            ("/tank/particles", "sensor_msgs/PointCloud2", 0.6),
        ] {
            scan.add(message(topic, schema, t)).unwrap();
        }
        let snapshot = scan.finish(Path::new("x.mcap"), None).unwrap();
        assert_eq!(snapshot.topic, "/tank/particles");
        assert_eq!(snapshot.time(), 0.5);
        assert_eq!(snapshot.span, (0.4, 0.6));
        assert_eq!(snapshot.clouds, 3);
        let contours = snapshot.contours.expect("the contours stamped 0.5");
        assert_eq!(contours.header.stamp.seconds(), 0.5);
        assert_eq!(contours.header.frame_id, "/tank/contours");
    }

    #[test]
    fn a_recording_without_clouds_names_its_topics() {
        let mut scan = Scan::new(0);
        scan.add(message("/a/contours", Contours::TYPE_NAME, 0.0))
            .unwrap();
        let e = scan.finish(Path::new("x.mcap"), None).unwrap_err();
        assert!(e.to_string().contains("its topics: /a/contours"), "{e}");
    }
}
