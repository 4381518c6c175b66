//! The node's topics: one table maps each topic kind to its name under the namespace and its
//! message type; from it come what a transport needs to announce a topic (DDS type name,
//! RIHS01 hash, `ros2msg` schema) and the typed decoding of inputs.

use super::config::NodeConfig;
use crate::msgs::RosMessage;
use crate::msgs::types::*;

/// What a topic carries.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum TopicKind {
    /// `particles`: PointCloud2.
    Particles,
    /// `contours`: bubbly_msgs/Contours.
    Contours,
    /// `contours/markers`: MarkerArray.
    Markers,
    /// `events`: bubbly_msgs/BodyEvent, one per coalescence or breakup.
    Events,
    /// `metrics`: bubbly_msgs/SeparatorMetrics.
    Metrics,
    /// `status`: bubbly_msgs/SolverStatus.
    Status,
    /// `/clock`: rosgraph_msgs/Clock.
    Clock,
    /// `heater` (in): bubbly_msgs/HeaterCommand.
    Heater,
    /// `inflow` (in): bubbly_msgs/InflowCommand.
    Inflow,
    /// `outlet` (in): bubbly_msgs/OutletCommand.
    Outlet,
    /// `step` (in): bubbly_msgs/StepRequest.
    StepRequest,
}

impl TopicKind {
    /// Every topic, outputs first.
    pub const ALL: [TopicKind; 11] = [
        TopicKind::Particles,
        TopicKind::Contours,
        TopicKind::Markers,
        TopicKind::Events,
        TopicKind::Metrics,
        TopicKind::Status,
        TopicKind::Clock,
        TopicKind::Heater,
        TopicKind::Inflow,
        TopicKind::Outlet,
        TopicKind::StepRequest,
    ];

    /// True for topics the node receives (as the table says).
    pub fn is_input(self) -> bool {
        struct Find(TopicKind, bool);
        impl TopicVisitor for Find {
            fn output<M: RosMessage>(&mut self, _: TopicKind, _: &str) {}
            fn input<M: InputMessage>(&mut self, kind: TopicKind, _: &str) {
                self.1 |= kind == self.0;
            }
        }
        let mut find = Find(self, false);
        visit_topics(&mut find);
        find.1
    }

    /// Keep-last depth of the topic's QoS: 10, and for events 1000, so that a subscriber
    /// that falls behind still gets every event (they come a few at a contour output).
    pub fn history_depth(self) -> usize {
        match self {
            TopicKind::Events => 1000,
            _ => 10,
        }
    }
}

/// A topic and its type's identity.
#[derive(Clone, Debug)]
pub struct TopicInfo {
    /// What it carries.
    pub kind: TopicKind,
    /// Full ROS name, `/bubbly/particles`.
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: &'static str,
    /// `pkg::msg::dds_::Type_`.
    pub dds_type: String,
    /// `RIHS01_…`.
    pub type_hash: String,
    /// `ros2msg` schema text with dependencies.
    pub schema: String,
    /// Keep-last depth of its QoS (reliable and volatile for every topic).
    pub history_depth: usize,
}

impl TopicInfo {
    fn of<M: RosMessage>(kind: TopicKind, name: String) -> TopicInfo {
        TopicInfo {
            kind,
            name,
            type_name: M::TYPE_NAME,
            dds_type: M::dds_type_name(),
            type_hash: M::type_hash(),
            schema: M::schema_text(),
            history_depth: kind.history_depth(),
        }
    }

    /// The rmw_zenoh data key: `<domain>/<topic>/<pkg>::msg::dds_::<Type>_/<RIHS01 hash>`.
    pub fn zenoh_key(&self, domain_id: u16) -> String {
        let topic = self.name.trim_matches('/');
        format!("{domain_id}/{topic}/{}/{}", self.dds_type, self.type_hash)
    }

    /// The DDS topic name: `rt` and the ROS name (`rt/bubbly/particles`).
    pub fn dds_topic(&self) -> String {
        format!("rt{}", self.name)
    }

    /// The package and short type name (`bubbly_msgs`, `Contours`).
    pub fn package_and_type(&self) -> (&str, &str) {
        let mut parts = self.type_name.split('/');
        let package = parts.next().unwrap_or_default();
        (package, parts.next_back().unwrap_or_default())
    }
}

/// All topics of one node, indexable by kind.
#[derive(Clone, Debug)]
pub struct Topics {
    all: Vec<TopicInfo>,
}

impl Topics {
    /// The topics under the configured namespace.
    pub fn new(config: &NodeConfig) -> Topics {
        struct Collect<'a> {
            config: &'a NodeConfig,
            all: Vec<TopicInfo>,
        }
        impl Collect<'_> {
            fn add<M: RosMessage>(&mut self, kind: TopicKind, name: &str) {
                let full = match name.strip_prefix('/') {
                    Some(_) => name.to_string(),
                    None => self.config.topic(name),
                };
                self.all.push(TopicInfo::of::<M>(kind, full));
            }
        }
        impl TopicVisitor for Collect<'_> {
            fn output<M: RosMessage>(&mut self, kind: TopicKind, name: &str) {
                self.add::<M>(kind, name);
            }
            fn input<M: InputMessage>(&mut self, kind: TopicKind, name: &str) {
                self.add::<M>(kind, name);
            }
        }
        let mut collect = Collect {
            config,
            all: Vec::new(),
        };
        visit_topics(&mut collect);
        let all = collect.all;
        // `get` indexes by kind: the table must list every kind once, in `ALL` order.
        assert!(
            all.len() == TopicKind::ALL.len()
                && all.iter().zip(TopicKind::ALL).all(|(t, k)| t.kind == k),
            "the topic table is out of TopicKind order"
        );
        Topics { all }
    }

    /// The topic of `kind`.
    pub fn get(&self, kind: TopicKind) -> &TopicInfo {
        &self.all[kind as usize]
    }

    /// The topic called `name`.
    pub fn by_name(&self, name: &str) -> Option<&TopicInfo> {
        self.all.iter().find(|t| t.name == name)
    }

    /// Output topics.
    pub fn outputs(&self) -> impl Iterator<Item = &TopicInfo> {
        self.all.iter().filter(|t| !t.kind.is_input())
    }

    /// Input topics.
    pub fn inputs(&self) -> impl Iterator<Item = &TopicInfo> {
        self.all.iter().filter(|t| t.kind.is_input())
    }
}

/// Something that wants each topic with its message type as a type parameter.
pub trait TopicVisitor {
    /// An output topic carrying `M`.
    fn output<M: RosMessage>(&mut self, kind: TopicKind, name: &str);
    /// An input topic carrying `M`.
    fn input<M: InputMessage>(&mut self, kind: TopicKind, name: &str);
}

/// The one table of topics, in [`TopicKind::ALL`] order: kind, name (under the namespace
/// unless it starts with `/`) and message type.
pub fn visit_topics(v: &mut impl TopicVisitor) {
    use TopicKind as K;
    v.output::<PointCloud2>(K::Particles, "particles");
    v.output::<Contours>(K::Contours, "contours");
    v.output::<MarkerArray>(K::Markers, "contours/markers");
    v.output::<BodyEvent>(K::Events, "events");
    v.output::<SeparatorMetrics>(K::Metrics, "metrics");
    v.output::<SolverStatus>(K::Status, "status");
    v.output::<Clock>(K::Clock, "/clock");
    v.input::<HeaterCommand>(K::Heater, "heater");
    v.input::<InflowCommand>(K::Inflow, "inflow");
    v.input::<OutletCommand>(K::Outlet, "outlet");
    v.input::<StepRequest>(K::StepRequest, "step");
}

/// A received message, decoded.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// On `heater`.
    Heater(HeaterCommand),
    /// On `inflow`.
    Inflow(InflowCommand),
    /// On `outlet`.
    Outlet(OutletCommand),
    /// On `step`.
    StepRequest(StepRequest),
}

/// The message type of an input topic.
pub trait InputMessage:
    RosMessage + Into<Input> + Default + serde::de::DeserializeOwned + 'static
{
}

macro_rules! input_messages {
    ($($variant:ident($message:ident)),*) => {$(
        impl From<$message> for Input {
            fn from(m: $message) -> Input {
                Input::$variant(m)
            }
        }
        impl InputMessage for $message {}
    )*};
}
input_messages!(
    Heater(HeaterCommand),
    Inflow(InflowCommand),
    Outlet(OutletCommand),
    StepRequest(StepRequest)
);

/// Why received bytes are not a message of their topic.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// The topic is one the node publishes.
    #[error("{0:?} is not an input topic")]
    NotAnInput(TopicKind),
    /// The bytes are not a valid CDR message of the topic's type.
    #[error("does not decode as {type_name}: {reason}")]
    Malformed {
        /// The topic's message type.
        type_name: &'static str,
        /// What the decoder found.
        reason: String,
    },
}

impl Input {
    /// Decodes `cdr` received on `kind` with the project's codec.
    pub fn decode(kind: TopicKind, cdr: &[u8]) -> Result<Input, DecodeError> {
        struct Decode<'a> {
            kind: TopicKind,
            cdr: &'a [u8],
            out: Option<Result<Input, DecodeError>>,
        }
        impl TopicVisitor for Decode<'_> {
            fn output<M: RosMessage>(&mut self, _: TopicKind, _: &str) {}
            fn input<M: InputMessage>(&mut self, kind: TopicKind, _: &str) {
                if kind == self.kind {
                    self.out = Some(M::from_cdr(self.cdr).map(Into::into).map_err(|e| {
                        DecodeError::Malformed {
                            type_name: M::TYPE_NAME,
                            reason: e.to_string(),
                        }
                    }));
                }
            }
        }
        let mut decode = Decode {
            kind,
            cdr,
            out: None,
        };
        visit_topics(&mut decode);
        decode.out.unwrap_or(Err(DecodeError::NotAnInput(kind)))
    }

    /// The topic it came on.
    pub fn kind(&self) -> TopicKind {
        match self {
            Input::Heater(_) => TopicKind::Heater,
            Input::Inflow(_) => TopicKind::Inflow,
            Input::Outlet(_) => TopicKind::Outlet,
            Input::StepRequest(_) => TopicKind::StepRequest,
        }
    }

    /// Its CDR bytes (for the record).
    pub fn to_cdr(&self) -> Vec<u8> {
        match self {
            Input::Heater(m) => m.to_cdr(),
            Input::Inflow(m) => m.to_cdr(),
            Input::Outlet(m) => m.to_cdr(),
            Input::StepRequest(m) => m.to_cdr(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table lists every kind once, in order, and each input type decodes to its own
    /// topic's kind (a row pairing a kind with another input's type would fail here).
    #[test]
    fn the_table_and_the_inputs_agree() {
        let topics = Topics::new(&NodeConfig::default());
        for (t, k) in topics.all.iter().zip(TopicKind::ALL) {
            assert_eq!(t.kind, k);
        }
        struct Check(Vec<TopicKind>);
        impl TopicVisitor for Check {
            fn output<M: RosMessage>(&mut self, kind: TopicKind, _: &str) {
                assert!(!kind.is_input());
            }
            fn input<M: InputMessage>(&mut self, kind: TopicKind, _: &str) {
                let bytes = M::default().to_cdr();
                assert_eq!(Input::decode(kind, &bytes).unwrap().kind(), kind);
                assert!(kind.is_input());
                self.0.push(kind);
            }
        }
        let mut check = Check(Vec::new());
        visit_topics(&mut check);
        assert_eq!(
            check.0,
            [
                TopicKind::Heater,
                TopicKind::Inflow,
                TopicKind::Outlet,
                TopicKind::StepRequest
            ]
        );
    }
}
