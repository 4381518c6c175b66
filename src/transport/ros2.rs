//! ROS 2 over DDS with ros2-client (RustDDS): `rt/<topic>` with the `pkg::msg::dds_::Type_`
//! type names, on the configured networks only (loopback by default).
//!
//! Outputs are published as the node's own CDR bytes (so what goes out is what the MCAP file
//! holds); inputs are decoded by serde into the message mirrors and re-encoded for the node.

use super::{Transport, TransportError};
use crate::cosim::{NodeConfig, TopicInfo, TopicKind, Topics};
use crate::msgs::RosMessage;
use crate::msgs::types::{HeaterCommand, InflowCommand, StepRequest};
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

/// A subscription that hands over re-encoded CDR.
trait Input {
    /// The next message, `Ok(None)` when there is none, or why one could not be read.
    fn take_cdr(&self) -> Result<Option<Vec<u8>>, String>;
}

impl<M: RosMessage + serde::de::DeserializeOwned + 'static> Input for Subscription<M> {
    fn take_cdr(&self) -> Result<Option<Vec<u8>>, String> {
        match self.take() {
            Ok(m) => Ok(m.map(|(m, _info)| m.to_cdr())),
            Err(e) => Err(format!("{e:?}")),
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
        // at once (the sample is dropped and counted as a transport error).
        let qos = |depth| {
            QosProfile::publisher_default()
                .reliability_reliable(WhenFull::Fail)
                .durability(Durability::Volatile)
                .history(History::KeepLast { depth })
        };
        let mut publishers = BTreeMap::new();
        for topic in topics.outputs() {
            let (package, short) = topic.package_and_type();
            let depth = 10;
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
        let mut inputs: Vec<(TopicKind, Box<dyn Input>)> = Vec::new();
        for topic in topics.inputs() {
            let (package, short) = topic.package_and_type();
            let t = node
                .create_topic(
                    &name_of(&topic.name)?,
                    MessageTypeName::new(package, short),
                    &qos(10),
                )
                .map_err(err)?;
            let input: Box<dyn Input> = match topic.kind {
                TopicKind::Heater => Box::new(
                    node.create_subscription::<HeaterCommand>(&t, None)
                        .map_err(err)?,
                ),
                TopicKind::Inflow => Box::new(
                    node.create_subscription::<InflowCommand>(&t, None)
                        .map_err(err)?,
                ),
                _ => Box::new(
                    node.create_subscription::<StepRequest>(&t, None)
                        .map_err(err)?,
                ),
            };
            inputs.push((topic.kind, input));
        }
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

    fn poll(&mut self, inbox: &mut Vec<(TopicKind, Vec<u8>)>) {
        for (kind, input) in &mut self.inputs {
            loop {
                match input.take_cdr() {
                    Ok(Some(cdr)) => inbox.push((*kind, cdr)),
                    Ok(None) => break,
                    // RustDDS does not hand over the bytes of a sample it cannot decode, so
                    // it cannot be recorded; say so once per run.
                    Err(e) => {
                        if !self.warned_undecodable {
                            eprintln!(
                                "warning: ros2: a received {kind:?} message does not decode: {e}"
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
