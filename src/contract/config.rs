//! The node configuration (`config/node.toml`): topics, pacing, rates, recorder, transports.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The shipped defaults, every option present with a one-line comment.
pub const DEFAULT_NODE_TOML: &str = include_str!("../../config/node.toml");

/// A whole node configuration.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeConfig {
    /// Names.
    pub node: NodeNames,
    /// How simulation time follows wall-clock time.
    pub pacing: PacingConfig,
    /// Publications per simulated second.
    pub rates: Rates,
    /// Point-cloud and marker settings.
    pub particles: ParticleOutput,
    /// MCAP recorder.
    pub record: RecordConfig,
    /// ROS 2 over DDS.
    pub ros2: Ros2Config,
    /// Zenoh.
    pub zenoh: ZenohConfig,
    /// iceoryx2 frames.
    pub shm: ShmConfig,
    /// Foxglove WebSocket server.
    pub foxglove: FoxgloveConfig,
}

/// `[node]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeNames {
    /// Prefix of every topic but `/clock`.
    pub namespace: String,
    /// ROS node name.
    pub name: String,
    /// `header.frame_id` of every output.
    pub frame_id: String,
}

/// Pacing modes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PacingMode {
    /// As fast as the solver goes.
    Asap,
    /// Simulation time follows wall-clock time times a factor.
    Realtime,
    /// Advance only to the time a step request grants, then publish and wait.
    Lockstep,
}

/// `[pacing]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PacingConfig {
    /// The mode.
    pub mode: PacingMode,
    /// Realtime: simulated seconds per wall-clock second.
    pub realtime_factor: f64,
    /// Lockstep: give up after this many wall-clock seconds without a request (0 = never).
    pub lockstep_timeout_s: f64,
}

/// `[rates]`: publications per simulated second; 0 = never.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rates {
    /// Point cloud and iceoryx2 frames.
    pub particles: f64,
    /// Contours and their markers.
    pub contours: f64,
    /// Separator metrics.
    pub metrics: f64,
    /// Solver status.
    pub status: f64,
    /// `/clock`.
    pub clock: f64,
}

/// `[particles]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleOutput {
    /// At most this many points in the PointCloud2 (0 = all).
    pub max_points: usize,
    /// Contour marker line width in m.
    pub marker_line_width: f64,
}

/// `[record]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordConfig {
    /// Record at all.
    pub enabled: bool,
    /// Uncompressed bytes per chunk.
    pub chunk_size: u64,
    /// LZ4 compression.
    pub compress: bool,
    /// Wall-clock seconds between forced chunk flushes.
    pub flush_interval_s: f64,
}

/// `[ros2]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ros2Config {
    /// On or off.
    pub enabled: bool,
    /// ROS domain.
    pub domain_id: u16,
    /// IPv4 interfaces DDS may use.
    pub networks: Vec<String>,
}

/// `[zenoh]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZenohConfig {
    /// On or off.
    pub enabled: bool,
    /// First key segment.
    pub domain_id: u16,
    /// `peer` or `client`.
    pub mode: String,
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// Multicast scouting (leaves loopback when on).
    pub multicast_scouting: bool,
}

/// `[shm]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShmConfig {
    /// On or off.
    pub enabled: bool,
    /// iceoryx2 service name; empty (the default) derives it from the namespace, see
    /// [`NodeConfig::shm_service`].
    pub service: String,
    /// Frames a subscriber may hold.
    pub subscriber_buffer: usize,
}

/// `[foxglove]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoxgloveConfig {
    /// On or off.
    pub enabled: bool,
    /// Bind address.
    pub host: String,
    /// Port.
    pub port: u16,
}

/// Why a node configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum NodeConfigError {
    /// Unreadable file.
    #[error("cannot read node config {file}: {cause}")]
    Io {
        /// File.
        file: String,
        /// Cause (in the message, so not a `source`: a chain would print it twice).
        cause: std::io::Error,
    },
    /// Syntax, unknown key or bad value.
    #[error("node config {file}: {message}")]
    Invalid {
        /// File.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl Default for NodeConfig {
    fn default() -> Self {
        NodeConfig::parse(DEFAULT_NODE_TOML, "config/node.toml").expect("shipped defaults parse")
    }
}

impl NodeConfig {
    /// Turns every transport off (ROS 2, Zenoh, iceoryx2, Foxglove): a run that only
    /// records, or a replay.
    pub fn disable_transports(&mut self) {
        self.ros2.enabled = false;
        self.zenoh.enabled = false;
        self.shm.enabled = false;
        self.foxglove.enabled = false;
    }

    /// Reads a file; options it leaves out keep the shipped defaults.
    pub fn load(path: &Path) -> Result<NodeConfig, NodeConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| NodeConfigError::Io {
            file: file.clone(),
            cause,
        })?;
        NodeConfig::parse(&text, &file)
    }

    /// Parses `text` over the shipped defaults and checks the values.
    pub fn parse(text: &str, file: &str) -> Result<NodeConfig, NodeConfigError> {
        let invalid = |message: String| NodeConfigError::Invalid {
            file: file.into(),
            message,
        };
        let mut merged: toml::Table = toml::from_str(DEFAULT_NODE_TOML).expect("defaults parse");
        let given: toml::Table = toml::from_str(text).map_err(|e| invalid(e.to_string()))?;
        for (section, value) in given {
            match (merged.get_mut(&section), value) {
                (Some(toml::Value::Table(base)), toml::Value::Table(over)) => base.extend(over),
                (_, value) => {
                    merged.insert(section, value);
                }
            }
        }
        let config: NodeConfig = toml::Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| invalid(e.to_string()))?;
        config.validate().map_err(invalid)?;
        Ok(config)
    }

    fn validate(&self) -> Result<(), String> {
        let r = &self.rates;
        for (key, v) in [
            ("rates.particles", r.particles),
            ("rates.contours", r.contours),
            ("rates.metrics", r.metrics),
            ("rates.status", r.status),
            ("rates.clock", r.clock),
            ("pacing.lockstep_timeout_s", self.pacing.lockstep_timeout_s),
            ("record.flush_interval_s", self.record.flush_interval_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{key} = {v} is invalid: must be finite and >= 0"));
            }
        }
        let f = self.pacing.realtime_factor;
        if !(f.is_finite() && f > 0.0) {
            return Err(format!(
                "pacing.realtime_factor = {f} is invalid: must be > 0"
            ));
        }
        if !self.node.namespace.starts_with('/') {
            return Err(format!(
                "node.namespace = \"{}\" is invalid: must start with '/'",
                self.node.namespace
            ));
        }
        if !["peer", "client"].contains(&self.zenoh.mode.as_str()) {
            return Err(format!(
                "zenoh.mode = \"{}\" is invalid: one of \"peer\", \"client\"",
                self.zenoh.mode
            ));
        }
        for n in &self.ros2.networks {
            n.parse::<std::net::Ipv4Addr>().map_err(|_| {
                format!("ros2.networks: \"{n}\" is invalid: must be an IPv4 address")
            })?;
        }
        Ok(())
    }

    /// The iceoryx2 service of the frames: `shm.service` if set, else the namespace without its
    /// leading `/` and `particles` (`/bubbly` → `bubbly/particles`). A service admits one
    /// publisher, so two nodes on one host need different namespaces (or services).
    pub fn shm_service(&self) -> String {
        if self.shm.service.is_empty() {
            let ns = self.node.namespace.trim_matches('/');
            if ns.is_empty() {
                "particles".into()
            } else {
                format!("{ns}/particles")
            }
        } else {
            self.shm.service.clone()
        }
    }

    /// The full name of a topic under the namespace (`particles` → `/bubbly/particles`).
    pub fn topic(&self, name: &str) -> String {
        format!("{}/{name}", self.node.namespace.trim_end_matches('/'))
    }
}
