//! The MCAP recorder: every message the node publishes or receives, in one file with `ros2msg`
//! schemas and `cdr` encoding (profile `ros2`), log time = simulation time, chunked and LZ4
//! compressed. The scene file and the node configuration are stored as attachments.
//!
//! Received messages that were rejected go to a sibling channel `<topic>/rejected` (channel
//! metadata `rejected = true`), so a reader sees what came in and what was refused.
//! Chunks are written straight to the file as they fill, and [`Recorder::flush`] closes the
//! open chunk, so a killed run loses at most the chunk in progress.
//!
//! [`read`] reads a recording back (the moment `bubbly render` draws).

pub mod read;

use crate::contract::Direction;
use crate::contract::TopicInfo;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The node's QoS of a topic (reliable, volatile, keep last `depth`) in rosbag2's YAML.
fn reliable_volatile_qos(depth: usize) -> String {
    format!(
        "- history: 1
  depth: {depth}
  reliability: 1
  durability: 2
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: 1
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false
"
    )
}

/// Recorder failures (they stop recording, never a step).
#[derive(Debug, Error)]
pub enum RecordError {
    /// Creating or writing the file.
    #[error("MCAP file {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: mcap::McapError,
    },
    /// Creating the file's folder.
    #[error("cannot create {path}: {source}")]
    Io {
        /// The folder.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
}

/// A channel handle of one recorder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChannelId(u16);

/// Recorder settings (`[record]` in the node configuration).
#[derive(Clone, Debug)]
pub struct RecordOptions {
    /// Uncompressed bytes per chunk.
    pub chunk_size: u64,
    /// Compress chunks with LZ4.
    pub compress: bool,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            chunk_size: 1 << 20,
            compress: true,
        }
    }
}

/// Writes one MCAP file.
pub struct Recorder {
    path: PathBuf,
    writer: mcap::Writer<File>,
    channels: BTreeMap<(String, &'static str), ChannelId>,
    schemas: BTreeMap<&'static str, u16>,
    sequence: u32,
}

impl Recorder {
    /// Creates `path` (and its folder) and stores the scene and node configuration texts.
    pub fn create(
        path: &Path,
        options: &RecordOptions,
        attachments: &[(&str, &str)],
        metadata: BTreeMap<String, String>,
    ) -> Result<Recorder, RecordError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| RecordError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let mcap_err = |source| RecordError::Mcap {
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let compression = options.compress.then_some(mcap::Compression::Lz4);
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("bubbly {}", crate::VERSION))
            .compression(compression)
            .chunk_size(Some(options.chunk_size))
            .create(file)
            .map_err(mcap_err)?;
        for (name, text) in attachments {
            let attachment = mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.to_string(),
                media_type: "application/toml".into(),
                data: std::borrow::Cow::Borrowed(text.as_bytes()),
            };
            writer.attach(&attachment).map_err(mcap_err)?;
        }
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "bubbly".into(),
                metadata,
            })
            .map_err(mcap_err)?;
        Ok(Recorder {
            path: path.to_path_buf(),
            writer,
            channels: BTreeMap::new(),
            schemas: BTreeMap::new(),
            sequence: 0,
        })
    }

    fn err(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// The channel of `topic`'s messages in `direction` (added on first use).
    pub fn channel(
        &mut self,
        topic: &TopicInfo,
        direction: Direction,
    ) -> Result<ChannelId, RecordError> {
        let (info, type_name) = (topic, topic.type_name);
        let topic = match direction {
            Direction::Rejected => format!("{}/rejected", info.name),
            _ => info.name.clone(),
        };
        if let Some(&id) = self.channels.get(&(topic.clone(), type_name)) {
            return Ok(id);
        }
        let schema = match self.schemas.get(type_name) {
            Some(&id) => id,
            None => {
                let text = &info.schema;
                let id = self
                    .writer
                    .add_schema(type_name, "ros2msg", text.as_bytes())
                    .map_err(|e| self.err(e))?;
                self.schemas.insert(type_name, id);
                id
            }
        };
        let mut metadata = BTreeMap::new();
        let direction_name = match direction {
            Direction::Out => "out",
            Direction::In | Direction::Rejected | Direction::Undecodable => "in",
        };
        metadata.insert("direction".to_string(), direction_name.to_string());
        if direction == Direction::Rejected {
            metadata.insert("rejected".to_string(), "true".to_string());
        }
        // rosbag2 reads the publisher's QoS from here when it plays a file back.
        metadata.insert(
            "offered_qos_profiles".to_string(),
            reliable_volatile_qos(info.history_depth),
        );
        let id = self
            .writer
            .add_channel(schema, &topic, "cdr", &metadata)
            .map_err(|e| self.err(e))?;
        let id = ChannelId(id);
        self.channels.insert((topic, type_name), id);
        Ok(id)
    }

    /// Records one CDR message at simulation time `sim_time_ns` (log and publish time).
    pub fn record(
        &mut self,
        channel: ChannelId,
        sim_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), RecordError> {
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel.0,
            sequence: self.sequence,
            log_time: sim_time_ns,
            publish_time: sim_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, cdr)
            .map_err(|e| self.err(e))
    }

    /// Stores bytes received on `topic` that are not a valid message, as an attachment.
    pub fn record_undecodable(
        &mut self,
        topic: &str,
        sim_time_ns: u64,
        bytes: &[u8],
    ) -> Result<(), RecordError> {
        let attachment = mcap::Attachment {
            log_time: sim_time_ns,
            create_time: sim_time_ns,
            name: format!("undecodable{topic}@{sim_time_ns}"),
            media_type: "application/octet-stream".into(),
            data: std::borrow::Cow::Borrowed(bytes),
        };
        self.writer.attach(&attachment).map_err(|e| self.err(e))
    }

    /// Closes the open chunk and hands it to the operating system.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.writer.flush().map_err(|e| self.err(e))
    }

    /// Writes the summary and footer.
    pub fn finish(mut self) -> Result<PathBuf, RecordError> {
        self.writer.finish().map_err(|e| self.err(e))?;
        Ok(self.path)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
