//! Transport adapters: each carries the node's CDR messages (and, for shared memory, its
//! particle frames) to and from one middleware, and knows nothing of the solver or the node
//! logic: it sees the topic table, the settings and plain data. A transport error is
//! reported and the run goes on.

#[cfg(feature = "foxglove")]
pub mod foxglove;
#[cfg(feature = "ros2")]
pub mod ros2;
#[cfg(feature = "shm")]
pub mod shm;
#[cfg(feature = "zenoh")]
pub mod zenoh;

use crate::contract::{Inbound, NodeConfig, TopicInfo, Topics};
use crate::export::ExportFrame;

/// A transport failure.
#[derive(Debug, thiserror::Error)]
#[error("{transport}: {message}")]
pub struct TransportError {
    /// Which transport.
    pub transport: &'static str,
    /// What went wrong.
    pub message: String,
}

impl TransportError {
    /// An error of `transport` with a message.
    pub fn new(transport: &'static str, message: impl std::fmt::Display) -> TransportError {
        TransportError {
            transport,
            message: message.to_string(),
        }
    }
}

/// One middleware the node publishes on and receives from.
pub trait Transport {
    /// Short name for messages (`ros2`, `zenoh`, `foxglove`).
    fn name(&self) -> &'static str;
    /// Sends one output message.
    fn publish(&mut self, topic: &TopicInfo, time: f64, cdr: &[u8]) -> Result<(), TransportError>;
    /// Sends a full-resolution particle frame; `Ok(false)` from a transport that carries none.
    fn publish_frame(&mut self, _frame: &ExportFrame) -> Result<bool, TransportError> {
        Ok(false)
    }
    /// Whether this transport carries particle frames (the node builds them only then).
    fn takes_frames(&self) -> bool {
        false
    }
    /// Appends every message received since the last call.
    fn poll(&mut self, _inbox: &mut Vec<Inbound>) {}
}

/// Opens every transport the configuration enables (and the build includes).
pub fn open_enabled(
    config: &NodeConfig,
    topics: &Topics,
) -> Result<Vec<Box<dyn Transport>>, TransportError> {
    for (enabled, name, built) in [
        (config.ros2.enabled, "ros2", cfg!(feature = "ros2")),
        (config.zenoh.enabled, "zenoh", cfg!(feature = "zenoh")),
        (config.shm.enabled, "shm", cfg!(feature = "shm")),
        (
            config.foxglove.enabled,
            "foxglove",
            cfg!(feature = "foxglove"),
        ),
    ] {
        if enabled && !built {
            return Err(TransportError::new(
                name,
                format!("enabled in the node config, but this build lacks feature `{name}`"),
            ));
        }
    }
    let mut out: Vec<Box<dyn Transport>> = Vec::new();
    #[cfg(feature = "ros2")]
    if config.ros2.enabled {
        out.push(Box::new(ros2::Ros2Transport::open(config, topics)?));
    }
    #[cfg(feature = "zenoh")]
    if config.zenoh.enabled {
        out.push(Box::new(zenoh::ZenohTransport::open(config, topics)?));
    }
    #[cfg(feature = "shm")]
    if config.shm.enabled {
        out.push(Box::new(shm::ShmTransport::open(config)?));
    }
    #[cfg(feature = "foxglove")]
    if config.foxglove.enabled {
        out.push(Box::new(foxglove::FoxgloveTransport::open(config, topics)?));
    }
    let _ = (config, topics);
    Ok(out)
}
