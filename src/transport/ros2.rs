//! ROS 2 over DDS with ros2-client (RustDDS): `rt/<topic>` with the `pkg::msg::dds_::Type_`
//! type names, on the configured networks only (loopback by default).
//!
//! Outputs are published as the node's own CDR bytes (so what goes out is what the MCAP file
//! holds); inputs are decoded once, by RustDDS's serde CDR into the message mirrors, and
//! handed over decoded (RustDDS gives no access to the bytes of a sample).

use super::{Transport, TransportError};
use crate::contract::{
    Inbound, InputMessage, NodeConfig, TopicInfo, TopicKind, TopicVisitor, Topics,
};
use crate::msgs::RosMessage;
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use std::collections::BTreeMap;
use std::net::Ipv4Addr;

const NAME: &str = "ros2";

fn err(e: impl std::fmt::Debug) -> TransportError {
    TransportError::new(NAME, format!("{e:?}"))
}

/// A CDR body (after the 4-byte encapsulation header, which RustDDS writes itself),
/// serialised byte by byte so the bytes on the wire are exactly ours.
struct CdrBody(Vec<u8>);

impl serde::Serialize for CdrBody {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(self.0.len())?;
        for b in &self.0 {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

/// A subscription that hands over decoded inputs.
trait Input {
    /// The next message, `Ok(None)` when there is none, or why one could not be read.
    fn take_input(&self) -> Result<Option<crate::contract::Input>, String>;
}

impl<M: InputMessage> Input for Subscription<M> {
    fn take_input(&self) -> Result<Option<crate::contract::Input>, String> {
        match self.take() {
            Ok(m) => Ok(m.map(|(m, _info)| m.into())),
            Err(e) => Err(format!("{e:?}")),
        }
    }
}

/// Creates a typed subscription for each input topic of the table.
struct Subscribe<'a> {
    node: &'a mut Node,
    topics: &'a Topics,
    qos: QosProfile,
    inputs: Vec<(TopicKind, Box<dyn Input>)>,
    error: Option<TransportError>,
}

impl Subscribe<'_> {
    fn subscribe<M: InputMessage>(&mut self, kind: TopicKind) -> Result<(), TransportError> {
        let topic = self.topics.get(kind);
        let (package, short) = topic.package_and_type();
        let t = self
            .node
            .create_topic(
                &name_of(&topic.name)?,
                MessageTypeName::new(package, short),
                &self.qos,
            )
            .map_err(err)?;
        let subscription = self.node.create_subscription::<M>(&t, None).map_err(err)?;
        self.inputs.push((kind, Box::new(subscription)));
        Ok(())
    }
}

impl TopicVisitor for Subscribe<'_> {
    fn output<M: RosMessage>(&mut self, _: TopicKind, _: &str) {}
    fn input<M: InputMessage>(&mut self, kind: TopicKind, _: &str) {
        if self.error.is_none() {
            self.error = self.subscribe::<M>(kind).err();
        }
    }
}

/// The DDS participant, node, publishers and subscriptions.
pub struct Ros2Transport {
    _context: Context,
    _node: Node,
    publishers: BTreeMap<TopicKind, Publisher<CdrBody>>,
    inputs: Vec<(TopicKind, Box<dyn Input>)>,
    warned_undecodable: bool,
}

fn name_of(topic: &str) -> Result<Name, TransportError> {
    Name::parse(topic).map_err(err)
}

impl Ros2Transport {
    /// Joins the DDS domain on the configured networks and creates every topic.
    pub fn open(config: &NodeConfig, topics: &Topics) -> Result<Ros2Transport, TransportError> {
        let networks: Vec<Ipv4Addr> = config
            .ros2
            .networks
            .iter()
            .map(|n| n.parse().map_err(err))
            .collect::<Result<_, _>>()?;
        let participant = DomainParticipantBuilder::new(config.ros2.domain_id)
            .with_only_networks(networks)
            .build()
            .map_err(err)?;
        let context = Context::from_domain_participant(participant).map_err(err)?;
        let node_name = NodeName::new(&config.node.namespace, &config.node.name).map_err(err)?;
        let options = NodeOptions::new()
            .enable_rosout(false)
            .start_parameter_services(false);
        let mut node = context.new_node(node_name, options).map_err(err)?;

        // Never let a slow subscriber stall the solver: a full send window fails the publish
        // at once (the sample is dropped and counted as a transport error). The events topic
        // keeps a deep history instead, so that a reader that falls behind still gets them.
        let qos = |depth| {
            QosProfile::publisher_default()
                .reliability_reliable(WhenFull::Fail)
                .durability(Durability::Volatile)
                .history(History::KeepLast { depth })
        };
        let mut publishers = BTreeMap::new();
        for topic in topics.outputs() {
            let (package, short) = topic.package_and_type();
            let depth = topic.history_depth;
            let t = node
                .create_topic(
                    &name_of(&topic.name)?,
                    MessageTypeName::new(package, short),
                    &qos(depth),
                )
                .map_err(err)?;
            publishers.insert(
                topic.kind,
                node.create_publisher::<CdrBody>(&t, None).map_err(err)?,
            );
        }
        let mut subscribe = Subscribe {
            node: &mut node,
            topics,
            qos: qos(10),
            inputs: Vec::new(),
            error: None,
        };
        crate::contract::topics::visit_topics(&mut subscribe);
        if let Some(e) = subscribe.error {
            return Err(e);
        }
        let inputs = subscribe.inputs;
        Ok(Ros2Transport {
            _context: context,
            _node: node,
            publishers,
            inputs,
            warned_undecodable: false,
        })
    }
}

impl Transport for Ros2Transport {
    fn name(&self) -> &'static str {
        NAME
    }

    fn publish(&mut self, topic: &TopicInfo, _time: f64, cdr: &[u8]) -> Result<(), TransportError> {
        let Some(publisher) = self.publishers.get(&topic.kind) else {
            return Ok(());
        };
        let body = CdrBody(cdr[4..].to_vec());
        publisher
            .publish(body)
            .map_err(|e| TransportError::new(NAME, format!("{}: {e:?}", topic.name)))
    }

    fn poll(&mut self, inbox: &mut Vec<Inbound>) {
        for (kind, input) in &mut self.inputs {
            loop {
                match input.take_input() {
                    Ok(Some(m)) => inbox.push(Inbound::Decoded(m)),
                    Ok(None) => break,
                    // RustDDS does not hand over the bytes of a sample it cannot decode, so
                    // it cannot be recorded; say so once per run.
                    Err(e) => {
                        if !self.warned_undecodable {
                            tracing::warn!(
                                "ros2: a received {kind:?} message does not decode: {e}"
                            );
                            self.warned_undecodable = true;
                        }
                        break;
                    }
                }
            }
        }
    }
}

impl std::fmt::Debug for CdrBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CdrBody({} bytes)", self.0.len())
    }
}
