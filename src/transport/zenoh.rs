//! Zenoh with rmw_zenoh's conventions, so ROS 2 nodes on rmw_zenoh see the topics: data keys
//! `<domain>/<topic>/<pkg>::msg::dds_::<Type>_/<RIHS01 hash>`, CDR payloads, the 33-byte
//! attachment (sequence, source timestamp, GID) and liveliness tokens for the node and each
//! publisher and subscriber.

use super::{Transport, TransportError};
use crate::cosim::{NodeConfig, TopicInfo, TopicKind, Topics};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;

const NAME: &str = "zenoh";

/// `/` → `%`, as rmw_zenoh mangles names inside liveliness keys.
fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// The 33-byte attachment: sequence (i64 LE), source timestamp in ns (i64 LE), 16, GID.
pub fn attachment(sequence: i64, timestamp_ns: i64, gid: &[u8; 16]) -> [u8; 33] {
    let mut a = [0u8; 33];
    a[..8].copy_from_slice(&sequence.to_le_bytes());
    a[8..16].copy_from_slice(&timestamp_ns.to_le_bytes());
    a[16] = 16;
    a[17..].copy_from_slice(gid);
    a
}

struct Output {
    publisher: Publisher<'static>,
    gid: [u8; 16],
    sequence: i64,
    _token: LivelinessToken,
}

/// The Zenoh session, one publisher per output topic, one subscriber per input topic.
pub struct ZenohTransport {
    session: zenoh::Session,
    outputs: BTreeMap<TopicKind, Output>,
    inputs: Vec<(
        TopicKind,
        Subscriber<FifoChannelHandler<Sample>>,
        LivelinessToken,
    )>,
    _node_token: LivelinessToken,
}

fn err(e: impl std::fmt::Display) -> TransportError {
    TransportError::new(NAME, e)
}

/// The Zenoh configuration of the node config: mode, endpoints, multicast scouting.
pub fn session_config(
    c: &crate::cosim::config::ZenohConfig,
) -> Result<zenoh::Config, TransportError> {
    // insert_json5 takes JSON text: strings need their quotes.
    let json = |v: &dyn erased_json::Json| v.to_json();
    let mut z = zenoh::Config::default();
    z.insert_json5("mode", &json(&c.mode)).map_err(err)?;
    z.insert_json5("scouting/multicast/enabled", &json(&c.multicast_scouting))
        .map_err(err)?;
    z.insert_json5("listen/endpoints", &json(&c.listen))
        .map_err(err)?;
    z.insert_json5("connect/endpoints", &json(&c.connect))
        .map_err(err)?;
    Ok(z)
}

mod erased_json {
    /// A config value as JSON text (object-safe, so one closure serves every value type).
    pub trait Json {
        fn to_json(&self) -> String;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> String {
            serde_json::to_string(self).expect("config values serialise")
        }
    }
}

impl ZenohTransport {
    /// Opens a session and declares every topic with its liveliness token.
    pub fn open(config: &NodeConfig, topics: &Topics) -> Result<ZenohTransport, TransportError> {
        let zc = &config.zenoh;
        let session = zenoh::open(session_config(zc)?).wait().map_err(err)?;
        let domain = zc.domain_id;
        let zid = session.zid().to_string();
        let node_id = 0;
        let (namespace, node) = (&config.node.namespace, &config.node.name);
        let node_part = format!("%/{}/{}", mangle(namespace), mangle(node));
        let node_key = format!("@ros2_lv/{domain}/{zid}/{node_id}/{node_id}/NN/{node_part}");
        let liveliness = session.liveliness();
        let node_token = liveliness.declare_token(node_key).wait().map_err(err)?;
        // Reliable, volatile, keep-last 10: the rmw_zenoh QoS text of the ROS defaults.
        let qos = "::,10:,:,:,,";
        let mut outputs = BTreeMap::new();
        let mut inputs = Vec::new();
        let mut entity = 1;
        for topic in topics.outputs().chain(topics.inputs()) {
            entity += 1;
            let kind = if topic.kind.is_input() { "MS" } else { "MP" };
            let entity_key = format!(
                "@ros2_lv/{domain}/{zid}/{node_id}/{entity}/{kind}/{node_part}/{}/{}/{}/{qos}",
                mangle(&topic.name),
                topic.dds_type,
                topic.type_hash
            );
            let key = topic.zenoh_key(domain);
            let token = liveliness
                .declare_token(entity_key.clone())
                .wait()
                .map_err(err)?;
            if topic.kind.is_input() {
                let sub = session.declare_subscriber(key).wait().map_err(err)?;
                inputs.push((topic.kind, sub, token));
            } else {
                let publisher = session.declare_publisher(key).wait().map_err(err)?;
                let digest = Sha256::digest(entity_key.as_bytes());
                let gid: [u8; 16] = digest[..16].try_into().expect("16 bytes");
                outputs.insert(
                    topic.kind,
                    Output {
                        publisher,
                        gid,
                        sequence: 0,
                        _token: token,
                    },
                );
            }
        }
        Ok(ZenohTransport {
            session,
            outputs,
            inputs,
            _node_token: node_token,
        })
    }

    /// The session's Zenoh ID.
    pub fn zid(&self) -> String {
        self.session.zid().to_string()
    }
}

impl Transport for ZenohTransport {
    fn name(&self) -> &'static str {
        NAME
    }

    fn publish(&mut self, topic: &TopicInfo, _time: f64, cdr: &[u8]) -> Result<(), TransportError> {
        let Some(out) = self.outputs.get_mut(&topic.kind) else {
            return Ok(());
        };
        out.sequence += 1;
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i64);
        let att = attachment(out.sequence, now, &out.gid);
        out.publisher
            .put(cdr.to_vec())
            .attachment(att.to_vec())
            .wait()
            .map_err(err)
    }

    fn poll(&mut self, inbox: &mut Vec<(TopicKind, Vec<u8>)>) {
        for (kind, sub, _) in &self.inputs {
            while let Ok(Some(sample)) = sub.try_recv() {
                inbox.push((*kind, sample.payload().to_bytes().into_owned()));
            }
        }
    }
}
