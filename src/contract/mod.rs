//! What the node logic, its transports and its recorder share, below all three: the topic
//! table (kind → name, message type), the node settings, and the units they pass around (a
//! [`Message`] with its [`Direction`], a received [`Inbound`]).

pub mod config;
pub mod topics;

pub use config::{NodeConfig, NodeConfigError, PacingMode};
pub use topics::{DecodeError, Input, InputMessage, TopicInfo, TopicKind, TopicVisitor, Topics};

/// Whether a message was sent or received by the node, and what became of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Published by the node.
    Out,
    /// Received by the node and accepted.
    In,
    /// Received by the node and rejected.
    Rejected,
    /// Received, but not a valid message of the topic's type: kept as an attachment
    /// `undecodable<topic>@<sim time ns>` so the channels stay decodable for every reader.
    Undecodable,
}

/// One message the node sent or received, in CDR, stamped with simulation time.
#[derive(Clone, Debug)]
pub struct Message {
    /// Its topic.
    pub topic: TopicKind,
    /// Out, in (accepted) or rejected.
    pub direction: Direction,
    /// Simulation time it was sent or received at.
    pub time: f64,
    /// CDR bytes with encapsulation header.
    pub cdr: Vec<u8>,
}

/// What a transport hands over: bytes for the project's codec, or a message its middleware
/// has already decoded (RustDDS does), so that each input is decoded once.
#[derive(Clone, Debug)]
pub enum Inbound {
    /// CDR bytes received on a topic.
    Cdr(TopicKind, Vec<u8>),
    /// A decoded message.
    Decoded(Input),
}
