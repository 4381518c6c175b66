//! Zenoh with rmw_zenoh's conventions, so ROS 2 nodes on rmw_zenoh see the topics: data keys
//! `<domain>/<topic>/<pkg>::msg::dds_::<Type>_/<RIHS01 hash>`, CDR payloads, the 33-byte
//! attachment (sequence, source timestamp, GID) and liveliness tokens for the node and each
//! publisher and subscriber.

use super::{Transport, TransportError};
use crate::contract::{Inbound, NodeConfig, TopicInfo, TopicKind, Topics};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;

const NAME: &str = "zenoh";

/// rmw_zenoh's QoS text of reliable, volatile, keep-last `depth` (empty fields are its
/// defaults).
fn qos_text(depth: usize) -> String {
    format!("::,{depth}:,:,:,,")
}

/// What names the node in rmw_zenoh's liveliness keys.
struct NodeNames<'a> {
    domain: u16,
    zid: &'a str,
    namespace: &'a str,
    node: &'a str,
}

impl NodeNames<'_> {
    /// Node id within this session (one node per session).
    const NODE_ID: usize = 0;

    /// `@ros2_lv/<domain>/<zid>/<nid>/<nid>/NN/<enclave>/<namespace>/<node>`.
    fn node_key(&self) -> String {
        let n = Self::NODE_ID;
        format!(
            "@ros2_lv/{}/{}/{n}/{n}/NN/{}",
            self.domain,
            self.zid,
            self.node_part()
        )
    }

    /// `@ros2_lv/<domain>/<zid>/<nid>/<eid>/<MP|MS>/<enclave>/<ns>/<node>/<topic>/<type>/<hash>/<qos>`.
    fn entity_key(
        &self,
        entity: usize,
        kind: &str,
        topic: &str,
        dds_type: &str,
        hash: &str,
        qos: &str,
    ) -> String {
        format!(
            "@ros2_lv/{}/{}/{}/{entity}/{kind}/{}/{}/{dds_type}/{hash}/{qos}",
            self.domain,
            self.zid,
            Self::NODE_ID,
            self.node_part(),
            mangle(topic)
        )
    }

    /// Enclave (the default `/`), namespace and node name, mangled.
    fn node_part(&self) -> String {
        format!("%/{}/{}", mangle(self.namespace), mangle(self.node))
    }
}

/// The endpoint with its port replaced by 0 (any free port): `tcp/127.0.0.1:7447` →
/// `tcp/127.0.0.1:0`.
fn free_port(endpoint: &str) -> String {
    match endpoint.rsplit_once(':') {
        Some((host, _)) => format!("{host}:0"),
        None => endpoint.to_string(),
    }
}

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
    c: &crate::contract::config::ZenohConfig,
) -> Result<zenoh::Config, TransportError> {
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

/// A config value as JSON text: `insert_json5` takes JSON, so strings need their quotes.
fn json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string(value).expect("config values serialise")
}

impl ZenohTransport {
    /// Opens a session and declares every topic with its liveliness token.
    pub fn open(config: &NodeConfig, topics: &Topics) -> Result<ZenohTransport, TransportError> {
        let zc = &config.zenoh;
        let session = match zenoh::open(session_config(zc)?).wait() {
            Ok(session) => session,
            // Someone (a zenohd / rmw_zenohd router, another node) already listens there:
            // join it instead, listening on a free port as rmw_zenoh's own nodes do.
            Err(e) if !zc.listen.is_empty() && zc.connect.is_empty() => {
                let mut joining = zc.clone();
                joining.connect = zc.listen.clone();
                joining.listen = zc.listen.iter().map(|l| free_port(l)).collect();
                tracing::warn!(
                    "zenoh: cannot listen on {:?} ({e}); connecting to it instead",
                    zc.listen
                );
                zenoh::open(session_config(&joining)?).wait().map_err(err)?
            }
            Err(e) => return Err(err(e)),
        };
        let domain = zc.domain_id;
        let zid = session.zid().to_string();
        let names = NodeNames {
            domain,
            zid: &zid,
            namespace: &config.node.namespace,
            node: &config.node.name,
        };
        let liveliness = session.liveliness();
        let node_token = liveliness
            .declare_token(names.node_key())
            .wait()
            .map_err(err)?;
        let mut outputs = BTreeMap::new();
        let mut inputs = Vec::new();
        for (k, topic) in topics.outputs().chain(topics.inputs()).enumerate() {
            let kind = if topic.kind.is_input() { "MS" } else { "MP" };
            let entity_key = names.entity_key(
                k + 1,
                kind,
                &topic.name,
                &topic.dds_type,
                &topic.type_hash,
                &qos_text(topic.history_depth),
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
                // Events are few and must all arrive: a full queue waits rather than drops
                // them (the other outputs drop, so a slow reader never stalls the solver).
                let congestion = match topic.kind {
                    TopicKind::Events => CongestionControl::Block,
                    _ => CongestionControl::Drop,
                };
                let publisher = session
                    .declare_publisher(key)
                    .congestion_control(congestion)
                    .wait()
                    .map_err(err)?;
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

    fn poll(&mut self, inbox: &mut Vec<Inbound>) {
        for (kind, sub, _) in &self.inputs {
            while let Ok(Some(sample)) = sub.try_recv() {
                inbox.push(Inbound::Cdr(
                    *kind,
                    sample.payload().to_bytes().into_owned(),
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liveliness_keys_follow_rmw_zenoh() {
        // The examples of rmw_zenoh's design document (docs/design.md, "Graph Cache").
        let names = NodeNames {
            domain: 2,
            zid: "8b20917502ee955ac4476e0266340d5c",
            namespace: "/",
            node: "talker",
        };
        let hash = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";
        assert_eq!(
            names.entity_key(
                10,
                "MP",
                "/chatter",
                "std_msgs::msg::dds_::String_",
                hash,
                "::,7:,:,:,,"
            ),
            format!(
                "@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/std_msgs::msg::dds_::String_/{hash}/::,7:,:,:,,"
            )
        );
        let listener = NodeNames {
            zid: "aac3178e146ba6f1fc6e6a4085e77f21",
            node: "listener",
            ..names
        };
        assert_eq!(
            listener.node_key(),
            "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"
        );
        let ours = NodeNames {
            namespace: "/bubbly",
            node: "bubbly",
            ..names
        };
        assert!(ours.node_key().ends_with("/NN/%/%bubbly/bubbly"));
    }

    #[test]
    fn attachment_is_33_bytes_little_endian() {
        let a = attachment(7, -2, &[9; 16]);
        assert_eq!(&a[..8], &7i64.to_le_bytes());
        assert_eq!(&a[8..16], &(-2i64).to_le_bytes());
        assert_eq!(a[16], 16);
        assert_eq!(&a[17..], &[9; 16]);
    }
}
