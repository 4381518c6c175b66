//! The Zenoh side of the example controllers: a client session on the node's default
//! loopback endpoint (tcp/127.0.0.1:7447; it listens nowhere itself), the node's topics on it,
//! and a sender that stamps each message with the attachment the node reads (sequence
//! number, send time, the controller's id).

use bubbly::cosim::{NodeConfig, TopicKind, Topics};
use bubbly::msgs::RosMessage;
use bubbly::msgs::types::{Header, SeparatorMetrics, SolverStatus, StepRequest};
use bubbly::transport::zenoh::{attachment, session_config};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;

/// A client session to a node run with the default node settings.
pub struct NodeLink {
    session: zenoh::Session,
    topics: Topics,
    domain_id: u16,
}

impl NodeLink {
    /// Opens the session.
    pub fn connect() -> anyhow::Result<Self> {
        let node = NodeConfig::default();
        let mut client = node.zenoh.clone();
        client.listen = vec![];
        client.connect = vec!["tcp/127.0.0.1:7447".into()];
        let session = zenoh::open(session_config(&client)?)
            .wait()
            .map_err(anyhow::Error::msg)?;
        Ok(NodeLink {
            session,
            topics: Topics::new(&node),
            domain_id: node.zenoh.domain_id,
        })
    }

    /// The node's topic table.
    #[allow(dead_code)] // not every example that includes this file names topics
    pub fn topics(&self) -> &Topics {
        &self.topics
    }

    fn key(&self, kind: TopicKind) -> String {
        self.topics.get(kind).zenoh_key(self.domain_id)
    }

    /// Subscribes to one of the node's topics.
    pub fn subscribe(
        &self,
        kind: TopicKind,
    ) -> anyhow::Result<Subscriber<FifoChannelHandler<Sample>>> {
        self.session
            .declare_subscriber(self.key(kind))
            .wait()
            .map_err(anyhow::Error::msg)
    }

    /// A publisher on one of the node's inputs.
    pub fn publisher(&self, kind: TopicKind) -> anyhow::Result<Publisher<'static>> {
        self.session
            .declare_publisher(self.key(kind))
            .wait()
            .map_err(anyhow::Error::msg)
    }
}

/// Puts messages with the attachment the node reads, numbering them from 1.
pub struct Sender {
    gid: [u8; 16],
    sequence: i64,
}

impl Sender {
    /// A sender with the controller's 16-byte id.
    pub fn new(gid: [u8; 16]) -> Self {
        Sender { gid, sequence: 0 }
    }

    /// Puts `cdr` on `publisher`, stamped with the next sequence number and the time now.
    pub fn send(&mut self, publisher: &Publisher, cdr: Vec<u8>) -> anyhow::Result<()> {
        self.sequence += 1;
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)?
            .as_nanos();
        let att = attachment(self.sequence, now as i64, &self.gid);
        publisher
            .put(cdr)
            .attachment(att.to_vec())
            .wait()
            .map_err(anyhow::Error::msg)
    }
}

/// A controller's lockstep exchange with the node: grants, commands and the metrics and
/// status that answer them.
#[allow(dead_code)] // not every example that includes this file runs in lockstep
pub struct Lockstep {
    link: NodeLink,
    status: Subscriber<FifoChannelHandler<Sample>>,
    metrics: Subscriber<FifoChannelHandler<Sample>>,
    step: Publisher<'static>,
    sender: Sender,
    /// The latest metrics received.
    pub latest: Option<SeparatorMetrics>,
}

#[allow(dead_code)]
impl Lockstep {
    /// Connects as the controller `gid`.
    pub fn connect(gid: [u8; 16]) -> anyhow::Result<Self> {
        let link = NodeLink::connect()?;
        Ok(Lockstep {
            status: link.subscribe(TopicKind::Status)?,
            metrics: link.subscribe(TopicKind::Metrics)?,
            step: link.publisher(TopicKind::StepRequest)?,
            link,
            sender: Sender::new(gid),
            latest: None,
        })
    }

    /// A publisher on one of the node's inputs.
    pub fn publisher(&self, kind: TopicKind) -> anyhow::Result<Publisher<'static>> {
        self.link.publisher(kind)
    }

    /// Sends `cdr` on `publisher` (topic `kind`) every half second until the node answers it
    /// (a status naming the topic: the first message may go out before the node's
    /// subscriber is known), then waits until `done` accepts a status (with the metrics
    /// received so far). Fails on a failed node, or without an answer in a minute, or
    /// without `done` in ten.
    pub fn exchange(
        &mut self,
        kind: TopicKind,
        publisher: Option<&Publisher>,
        cdr: Vec<u8>,
        done: &dyn Fn(&SolverStatus, &Option<SeparatorMetrics>) -> bool,
    ) -> anyhow::Result<SolverStatus> {
        let publisher = publisher.unwrap_or(&self.step);
        let name = &self.link.topics().get(kind).name;
        let mut answered = false;
        let mut deadline = Instant::now() + Duration::from_secs(60);
        let mut last_sent = Instant::now() - Duration::from_secs(1);
        loop {
            if !answered && last_sent.elapsed() > Duration::from_millis(500) {
                self.sender.send(publisher, cdr.clone())?;
                last_sent = Instant::now();
            }
            while let Ok(Some(s)) = self.metrics.try_recv() {
                self.latest = Some(SeparatorMetrics::from_cdr(&s.payload().to_bytes())?);
            }
            while let Ok(Some(s)) = self.status.try_recv() {
                let s = SolverStatus::from_cdr(&s.payload().to_bytes())?;
                if s.health == SolverStatus::HEALTH_FAILED {
                    anyhow::bail!("the node failed: {}", s.health_detail);
                }
                if !answered && s.last_command_topic == *name {
                    answered = true;
                    deadline = Instant::now() + Duration::from_secs(600);
                }
                if done(&s, &self.latest) {
                    return Ok(s);
                }
            }
            anyhow::ensure!(Instant::now() < deadline, "no answer from the node in time");
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Grants the node time up to `until` and waits until it reaches it (the node publishes
    /// the metrics, then the status, there) or finishes short of it. Returns the status and
    /// whether the node stopped at `until`.
    pub fn grant(&mut self, until: f64) -> anyhow::Result<(SolverStatus, bool)> {
        let at = move |t: f64| (t - until).abs() < 1e-9;
        let request = StepRequest {
            header: Header::default(),
            until,
        };
        let reached = self.exchange(TopicKind::StepRequest, None, request.to_cdr(), &|s, m| {
            if at(s.sim_time) {
                m.as_ref().is_some_and(|m| at(m.header.stamp.seconds()))
            } else {
                s.health == SolverStatus::HEALTH_FINISHED
            }
        })?;
        let there = at(reached.sim_time);
        Ok((reached, there))
    }

    /// Sends a command on `publisher` (topic `kind`) while the node waits at `until`, and
    /// waits for the node to confirm it; fails if the node rejected it.
    pub fn command(
        &mut self,
        kind: TopicKind,
        publisher: &Publisher,
        cdr: Vec<u8>,
        until: f64,
    ) -> anyhow::Result<()> {
        let suffix = self.link.topics().get(kind).name.clone();
        let ack = self.exchange(kind, Some(publisher), cdr, &|s, _| {
            (s.sim_time - until).abs() < 1e-9 && s.last_command_topic == suffix
        })?;
        anyhow::ensure!(
            ack.last_command_accepted,
            "command on {suffix} rejected: {}",
            ack.last_command_detail
        );
        Ok(())
    }
}
