//! Live view without ROS: a Foxglove WebSocket server (bound to `foxglove.host`, loopback by
//! default) with one `cdr` channel per output topic and its `ros2msg` schema.

use super::{Transport, TransportError};
use crate::contract::{NodeConfig, TopicInfo, TopicKind, Topics};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::collections::BTreeMap;
use std::sync::Arc;

const NAME: &str = "foxglove";

/// The server and its channels.
pub struct FoxgloveTransport {
    // The server and channels hold the context weakly: it must live as long as they do.
    _context: Arc<Context>,
    server: Option<foxglove::WebSocketServerHandle>,
    channels: BTreeMap<TopicKind, Arc<RawChannel>>,
}

fn err(e: impl std::fmt::Display) -> TransportError {
    TransportError::new(NAME, e)
}

impl FoxgloveTransport {
    /// Starts the server and declares the output channels.
    pub fn open(config: &NodeConfig, topics: &Topics) -> Result<FoxgloveTransport, TransportError> {
        let context = Context::new();
        let server = WebSocketServer::new()
            .name(config.node.name.clone())
            .bind(config.foxglove.host.clone(), config.foxglove.port)
            .context(&context)
            .start_blocking()
            .map_err(err)?;
        let mut channels = BTreeMap::new();
        for topic in topics.outputs() {
            let schema = Schema::new(
                topic.type_name,
                "ros2msg",
                topic.schema.clone().into_bytes(),
            );
            let channel = ChannelBuilder::new(topic.name.clone())
                .context(&context)
                .message_encoding("cdr")
                .schema(schema)
                .build_raw()
                .map_err(err)?;
            channels.insert(topic.kind, channel);
        }
        Ok(FoxgloveTransport {
            _context: context,
            server: Some(server),
            channels,
        })
    }

    /// The port the server listens on.
    pub fn port(&self) -> Option<u16> {
        self.server.as_ref().map(|s| s.port())
    }
}

impl Transport for FoxgloveTransport {
    fn name(&self) -> &'static str {
        NAME
    }

    fn publish(&mut self, topic: &TopicInfo, time: f64, cdr: &[u8]) -> Result<(), TransportError> {
        if let Some(channel) = self.channels.get(&topic.kind).filter(|c| c.has_sinks()) {
            let nanos = crate::msgs::types::Time::nanos_of(time);
            channel.log_with_meta(cdr, PartialMetadata::with_log_time(nanos));
        }
        Ok(())
    }
}

impl Drop for FoxgloveTransport {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
    }
}
