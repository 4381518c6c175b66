//! The co-simulation node: [`CoSim`] turns received messages into scheduled commands and the
//! simulation's state into messages at their rates in simulation time; [`runtime`] paces it
//! against the wall clock and carries the messages over the transports and into the recorder.
//!
//! `CoSim` has no transport: a control loop that links the solver in-process drives it
//! directly with the same messages (or typed [`Command`]s) and reads the same outputs.

pub mod convert;
pub mod replay;
pub mod runtime;

// The contract the node speaks, re-exported for its users.
pub use crate::contract::{
    Direction, Inbound, Input, Message, NodeConfig, PacingMode, TopicInfo, TopicKind, Topics,
};

use crate::analysis::bodies::Body;
use crate::analysis::tracking::Tracker;
use crate::command::{Command, CommandError};
use crate::export::ExportFrame;
use crate::msgs::RosMessage;
use crate::msgs::types::*;
use crate::{SimError, Simulation};
use convert::CommandOutcome;

/// Why the node refused a received message or an in-process command.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// The command names something the scene lacks, or a value out of range.
    #[error(transparent)]
    Command(#[from] CommandError),
    /// Stamped after the end of the run.
    #[error("stamped for t = {at} s, after the run's end at t = {end} s")]
    AfterEnd {
        /// The stamp.
        at: f64,
        /// The run's end time.
        end: f64,
    },
    /// A step request while the node is not in lockstep.
    #[error("step requests need pacing.mode = \"lockstep\"")]
    NotLockstep,
    /// A step request to a time that is not finite.
    #[error("until = {0} is invalid: must be finite")]
    BadGrant(f64),
    /// Received on a topic the node publishes.
    #[error("{0} is not an input topic")]
    NotAnInput(String),
    /// The bytes are not a message of the topic's type.
    #[error(transparent)]
    Decode(#[from] crate::contract::DecodeError),
}

/// What one call to [`CoSim::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepOutcome {
    /// A step was taken.
    Stepped,
    /// Lockstep: at the granted time, waiting for the next step request.
    Waiting,
    /// The end time is reached.
    Finished,
}

/// A command waiting for its time.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Pending {
    at: f64,
    topic: TopicKind,
    command: Command,
}

/// Output streams with a rate.
const STREAMS: [TopicKind; 5] = [
    TopicKind::Particles,
    TopicKind::Contours,
    TopicKind::Metrics,
    TopicKind::Status,
    TopicKind::Clock,
];

/// The transport-free node: schedule, outputs, command handling.
pub struct CoSim {
    sim: Simulation,
    config: NodeConfig,
    topics: Topics,
    end_time: f64,
    /// Lockstep grant (infinite in the other modes).
    grant: f64,
    pending: Vec<Pending>,
    /// Next output time per stream in `STREAMS` order (infinite for rate 0).
    next_due: [f64; 5],
    outbox: Vec<Message>,
    last_outcome: CommandOutcome,
    last_dt: f64,
    real_time_factor: f64,
    rtf_mark: (f64, std::time::Instant),
    /// Build a full-resolution frame at each particle output (for shared memory).
    frames_wanted: bool,
    /// The latest frame not yet taken.
    frame: Option<ExportFrame>,
    /// Wall-clock seconds in solver steps and in building outputs.
    timing: Timing,
    /// The outputs at the start time have been emitted.
    started: bool,
    /// The bodies' ids from contour output to contour output.
    tracker: Tracker,
    /// What the openings had let through at the last metrics message.
    flow_mark: Option<convert::FlowMark>,
}

/// What the node carries from step to step besides the simulation: saved in checkpoints, so
/// that a resumed run publishes what an unbroken one would have.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct NodeState {
    grant: f64,
    pending: Vec<Pending>,
    next_due: [f64; 5],
    last_outcome: CommandOutcome,
    last_dt: f64,
    started: bool,
    /// The recording the run wrote to when it was saved (a resumed run says it follows it).
    recording: Option<String>,
    /// The bodies of the last contour output, by id (empty in checkpoints from before it).
    #[serde(default)]
    tracker: Tracker,
    /// The openings' masses at the last metrics message (absent before it, or in
    /// checkpoints from before openings).
    #[serde(default)]
    flow_mark: Option<convert::FlowMark>,
}

/// Where the node's wall-clock time goes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// In solver steps.
    pub step_s: f64,
    /// Building output messages (clouds, contours, metrics) and frames (not sending them).
    pub output_s: f64,
}

/// Round-off allowance when comparing simulation times.
fn eps(t: f64) -> f64 {
    if t.is_finite() {
        1e-12 * t.abs().max(1.0)
    } else {
        0.0
    }
}

impl CoSim {
    /// A node over `sim`, running to the scene's end time.
    pub fn new(sim: Simulation, config: NodeConfig) -> CoSim {
        let end_time = sim.scene().numerics.end_time;
        let topics = Topics::new(&config);
        let grant = if config.pacing.mode == PacingMode::Lockstep {
            sim.time()
        } else {
            f64::INFINITY
        };
        let mut cosim = CoSim {
            end_time,
            grant,
            topics,
            pending: Vec::new(),
            next_due: [f64::INFINITY; 5],
            outbox: Vec::new(),
            last_outcome: CommandOutcome::default(),
            last_dt: 0.0,
            real_time_factor: 0.0,
            rtf_mark: (sim.time(), std::time::Instant::now()),
            frames_wanted: false,
            frame: None,
            timing: Timing::default(),
            started: false,
            tracker: Tracker::default(),
            flow_mark: None,
            sim,
            config,
        };
        let t0 = cosim.sim.time();
        for (k, &kind) in STREAMS.iter().enumerate() {
            if cosim.rate(kind) > 0.0 {
                cosim.next_due[k] = t0;
            }
        }
        cosim
    }

    /// The state now, node state included (pending commands, lockstep grant, output
    /// schedule), for [`CoSim::resume`]; `recording` names the MCAP file being written.
    pub fn checkpoint(&self, recording: Option<&str>) -> crate::checkpoint::Checkpoint {
        let state = NodeState {
            grant: self.grant,
            pending: self.pending.clone(),
            next_due: self.next_due,
            last_outcome: self.last_outcome.clone(),
            last_dt: self.last_dt,
            started: self.started,
            recording: recording.map(str::to_string),
            tracker: self.tracker.clone(),
            flow_mark: self.flow_mark.clone(),
        };
        let mut extra = toml::map::Map::new();
        extra.insert(
            "node".into(),
            toml::Value::try_from(state).expect("node state serialises"),
        );
        self.sim.checkpoint(toml::Value::Table(extra))
    }

    /// A node that goes on from a checkpoint written by [`CoSim::checkpoint`] for the same
    /// scene and node settings, bit-identically to one never stopped. Returns the recording
    /// the saved run was writing.
    pub fn resume(
        scene: crate::Scene,
        config: NodeConfig,
        checkpoint: &crate::checkpoint::Checkpoint,
        path: &std::path::Path,
    ) -> Result<(CoSim, Option<String>), crate::SimulationError> {
        let invalid = |reason: String| crate::checkpoint::CheckpointError::Invalid {
            path: path.to_path_buf(),
            reason,
        };
        let state: NodeState = checkpoint
            .extra()
            .get("node")
            .cloned()
            .ok_or_else(|| invalid("it holds no node state (written by validate?)".into()))?
            .try_into()
            .map_err(|e| invalid(format!("bad node state: {e}")))?;
        let sim = Simulation::resume(scene, checkpoint, path)?;
        let mut cosim = CoSim::new(sim, config);
        cosim.grant = state.grant;
        cosim.pending = state.pending;
        cosim.next_due = state.next_due;
        cosim.last_outcome = state.last_outcome;
        cosim.last_dt = state.last_dt;
        cosim.started = state.started;
        cosim.tracker = state.tracker;
        cosim.flow_mark = state.flow_mark;
        Ok((cosim, state.recording))
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The node configuration.
    pub fn config(&self) -> &NodeConfig {
        &self.config
    }

    /// The topics.
    pub fn topics(&self) -> &Topics {
        &self.topics
    }

    /// Simulation time the run ends at.
    pub fn end_time(&self) -> f64 {
        self.end_time
    }

    /// Lockstep: the time granted so far.
    pub fn grant(&self) -> f64 {
        self.grant
    }

    fn rate(&self, kind: TopicKind) -> f64 {
        let r = &self.config.rates;
        match kind {
            TopicKind::Particles => r.particles,
            TopicKind::Contours => r.contours,
            TopicKind::Metrics => r.metrics,
            TopicKind::Status => r.status,
            _ => r.clock,
        }
    }

    /// Messages produced since the last call, in order.
    pub fn drain(&mut self) -> std::vec::Drain<'_, Message> {
        self.outbox.drain(..)
    }

    /// Whether to build a full-resolution frame of every particle at each particle output
    /// (off by default; the runtime turns it on when a transport carries frames).
    pub fn want_frames(&mut self, on: bool) {
        self.frames_wanted = on;
    }

    /// The frame of the latest particle output, if one was built since the last call.
    pub fn take_frame(&mut self) -> Option<ExportFrame> {
        self.frame.take()
    }

    /// Wall-clock time spent stepping and building outputs so far.
    pub fn timing(&self) -> Timing {
        self.timing
    }

    fn push<M: RosMessage>(&mut self, topic: TopicKind, direction: Direction, msg: &M) {
        let time = self.sim.time();
        self.outbox.push(Message {
            topic,
            direction,
            time,
            cdr: msg.to_cdr(),
        });
    }

    /// Handles CDR bytes received on `topic`, decoded with the project's codec: see
    /// [`CoSim::receive_input`]. Bytes that do not decode are kept too, but apart (see
    /// [`Direction::Undecodable`]).
    pub fn receive(&mut self, topic: TopicKind, cdr: &[u8]) {
        match Input::decode(topic, cdr) {
            Ok(input) => {
                debug_assert_eq!(input.kind(), topic, "the table decodes to the topic's kind");
                self.handle(input, cdr.to_vec())
            }
            Err(crate::contract::DecodeError::NotAnInput(_)) => {
                let name = self.topics.get(topic).name.clone();
                let reason = Rejection::NotAnInput(name);
                self.answer(topic, Direction::Rejected, cdr.to_vec(), Err(reason))
            }
            Err(e) => self.answer(topic, Direction::Undecodable, cdr.to_vec(), Err(e.into())),
        }
    }

    /// Handles a received message: commands are checked and scheduled or rejected, step
    /// requests extend the lockstep grant. The message itself (marked accepted or rejected)
    /// and a status reply go to the outbox.
    pub fn receive_input(&mut self, input: Input) {
        let cdr = input.to_cdr();
        self.handle(input, cdr);
    }

    /// What a transport handed over.
    pub fn receive_inbound(&mut self, inbound: Inbound) {
        match inbound {
            Inbound::Cdr(topic, cdr) => self.receive(topic, &cdr),
            Inbound::Decoded(input) => self.receive_input(input),
        }
    }

    fn handle(&mut self, input: Input, cdr: Vec<u8>) {
        let topic = input.kind();
        let result = match input {
            Input::Heater(m) => {
                self.schedule_command(topic, convert::apply_time(&m.header), (&m).into())
            }
            Input::Inflow(m) => {
                self.schedule_command(topic, convert::apply_time(&m.header), (&m).into())
            }
            Input::Outlet(m) => {
                self.schedule_command(topic, convert::apply_time(&m.header), (&m).into())
            }
            Input::StepRequest(m) => self.extend_grant(m.until),
        };
        let direction = if result.is_ok() {
            Direction::In
        } else {
            Direction::Rejected
        };
        self.answer(topic, direction, cdr, result);
    }

    /// Puts a received command (as its message) in the outbox, marked as `direction`, records
    /// its outcome and replies with a status.
    fn answer(
        &mut self,
        topic: TopicKind,
        direction: Direction,
        cdr: Vec<u8>,
        result: Result<String, Rejection>,
    ) {
        let time = self.sim.time();
        self.outbox.push(Message {
            topic,
            direction,
            time,
            cdr,
        });
        self.last_outcome = CommandOutcome {
            topic: self.topics.get(topic).name.clone(),
            accepted: result.is_ok(),
            detail: result.unwrap_or_else(|e| e.to_string()),
        };
        self.emit_status();
    }

    /// Schedules a typed command from an in-process controller: at `at` (simulation time)
    /// or, for `None`, before the next step. Like [`CoSim::receive`], the command goes to the
    /// outbox as its message (accepted or rejected) with a status reply. Returns when it
    /// applies, or why it was rejected.
    pub fn schedule(&mut self, at: Option<f64>, command: Command) -> Result<String, Rejection> {
        let message = convert::command_message(at, &command);
        let (topic, cdr) = (message.kind(), message.to_cdr());
        let result = self.schedule_command(topic, at, command);
        let direction = if result.is_ok() {
            Direction::In
        } else {
            Direction::Rejected
        };
        self.answer(topic, direction, cdr, result.clone());
        result
    }

    fn schedule_command(
        &mut self,
        topic: TopicKind,
        at: Option<f64>,
        command: Command,
    ) -> Result<String, Rejection> {
        let now = self.sim.time();
        self.sim.check(&command)?;
        match at {
            Some(at) if at < now - eps(now) => Err(CommandError::InThePast { at, now }.into()),
            Some(at) if at > self.end_time + eps(self.end_time) => Err(Rejection::AfterEnd {
                at,
                end: self.end_time,
            }),
            Some(at) if at > now + eps(now) => {
                let note = self.no_effect_note(&command);
                self.pending.push(Pending { at, topic, command });
                // Stable: equal times keep arrival order.
                self.pending.sort_by(|a, b| a.at.total_cmp(&b.at));
                Ok(format!("scheduled for t = {at} s{note}"))
            }
            _ => {
                let note = self.no_effect_note(&command);
                self.sim.apply(command)?;
                Ok(format!("applied at t = {now} s{note}"))
            }
        }
    }

    /// `"; no physical effect in this scene: ..."` for a valid command that moves nothing
    /// here, else empty.
    fn no_effect_note(&self, command: &Command) -> String {
        self.sim
            .no_effect_reason(command)
            .map_or_else(String::new, |r| {
                format!("; no physical effect in this scene: {r}")
            })
    }

    fn extend_grant(&mut self, until: f64) -> Result<String, Rejection> {
        if self.config.pacing.mode != PacingMode::Lockstep {
            return Err(Rejection::NotLockstep);
        }
        if !until.is_finite() {
            return Err(Rejection::BadGrant(until));
        }
        let now = self.sim.time();
        if until <= self.grant {
            return Ok(format!(
                "already granted to t = {} s (now t = {now} s)",
                self.grant
            ));
        }
        self.grant = until.min(self.end_time);
        let clamp = if until > self.end_time {
            " (the end time)"
        } else {
            ""
        };
        Ok(format!("granted to t = {} s{clamp}", self.grant))
    }

    /// Emits the outputs due at the start (t = 0). Call once before stepping.
    pub fn start(&mut self) {
        if !self.started {
            self.started = true;
            self.emit_due();
        }
    }

    /// Takes one step towards the next event (output time, command time, grant, end time),
    /// landing exactly on it; then applies the commands and emits the outputs due.
    pub fn step(&mut self) -> Result<StepOutcome, SimError> {
        self.start();
        let now = self.sim.time();
        if now >= self.end_time - eps(self.end_time) {
            return Ok(StepOutcome::Finished);
        }
        if now >= self.grant - eps(self.grant) {
            return Ok(StepOutcome::Waiting);
        }
        let mut target = self.end_time.min(self.grant);
        for &t in &self.next_due {
            target = target.min(t);
        }
        if let Some(p) = self.pending.first() {
            target = target.min(p.at);
        }
        let started = std::time::Instant::now();
        let result = self.sim.step_toward(target);
        self.timing.step_s += started.elapsed().as_secs_f64();
        let report = match result {
            Ok(r) => r,
            Err(e) => {
                self.emit_failure(&e);
                return Err(e);
            }
        };
        self.last_dt = report.dt;
        self.apply_due();
        self.emit_due();
        let now = self.sim.time();
        let reached_grant = now >= self.grant - eps(self.grant);
        let finished = now >= self.end_time - eps(self.end_time);
        if reached_grant || finished {
            // The controller (or the log) learns the node is here, whatever the rates.
            if !self.emitted_now(TopicKind::Status) {
                self.emit_status();
            }
            if !self.emitted_now(TopicKind::Clock) {
                let m = convert::clock(now);
                self.push(TopicKind::Clock, Direction::Out, &m);
            }
        }
        Ok(StepOutcome::Stepped)
    }

    /// Whether the outbox holds a message on `topic` stamped now.
    fn emitted_now(&self, topic: TopicKind) -> bool {
        let now = self.sim.time();
        self.outbox
            .iter()
            .any(|m| m.topic == topic && m.time == now)
    }

    fn apply_due(&mut self) {
        let now = self.sim.time();
        while self.pending.first().is_some_and(|p| p.at <= now + eps(now)) {
            let p = self.pending.remove(0);
            let name = self.topics.get(p.topic).name.clone();
            let note = self.no_effect_note(&p.command);
            let outcome = self.sim.apply(p.command);
            self.last_outcome = CommandOutcome {
                topic: name,
                accepted: outcome.is_ok(),
                detail: match outcome {
                    Ok(()) => format!("applied at t = {now} s{note}"),
                    Err(e) => e.to_string(),
                },
            };
            self.emit_status();
        }
    }

    fn emit_due(&mut self) {
        let now = self.sim.time();
        let due: Vec<TopicKind> = STREAMS
            .iter()
            .enumerate()
            .filter(|(k, _)| self.next_due[*k] <= now + eps(now))
            .map(|(_, &kind)| kind)
            .collect();
        if due.is_empty() {
            return;
        }
        let started = std::time::Instant::now();
        let frame_id = self.config.node.frame_id.clone();
        let bodies: Option<Vec<Body>> = (due.contains(&TopicKind::Contours)
            || due.contains(&TopicKind::Metrics))
        .then(|| self.bodies());
        for &kind in &due {
            match kind {
                TopicKind::Clock => {
                    let m = convert::clock(now);
                    self.push(kind, Direction::Out, &m);
                }
                TopicKind::Particles => {
                    let m = convert::particle_cloud(
                        &self.sim,
                        self.config.particles.max_points,
                        &frame_id,
                    );
                    self.push(kind, Direction::Out, &m);
                    if self.frames_wanted {
                        self.frame = Some(self.sim.export_all());
                    }
                }
                TopicKind::Contours => {
                    let bodies = bodies.as_deref().unwrap_or(&[]);
                    let (ids, events) = self.tracker.update(now, bodies);
                    let events: Vec<BodyEvent> = events
                        .iter()
                        .map(|e| convert::body_event(&self.sim, e, &frame_id))
                        .collect();
                    let contours = convert::contours(&self.sim, bodies, Some(&ids), &frame_id);
                    let markers = convert::contour_markers(
                        &self.sim,
                        &contours,
                        self.config.particles.marker_line_width,
                    );
                    self.push(kind, Direction::Out, &contours);
                    self.push(TopicKind::Markers, Direction::Out, &markers);
                    for e in &events {
                        tracing::debug!(
                            "t = {now}: {} of {} bodies {:?} into {:?}",
                            e.kind,
                            e.phase,
                            e.before,
                            e.after
                        );
                        self.push(TopicKind::Events, Direction::Out, e);
                    }
                }
                TopicKind::Metrics => {
                    let (m, mark) = convert::separator_metrics(
                        &self.sim,
                        bodies.as_deref().unwrap_or(&[]),
                        &frame_id,
                        self.flow_mark.as_ref(),
                    );
                    self.flow_mark = Some(mark);
                    self.push(kind, Direction::Out, &m);
                }
                TopicKind::Status => self.emit_status(),
                _ => {}
            }
        }
        for (k, &kind) in STREAMS.iter().enumerate() {
            if due.contains(&kind) {
                // Output k of a stream lands at k / rate exactly, not at accumulated sums.
                let period = 1.0 / self.rate(kind);
                let index = ((now + eps(now)) / period).floor() + 1.0;
                self.next_due[k] = index * period;
            }
        }
        self.timing.output_s += started.elapsed().as_secs_f64();
    }

    /// The dispersed bodies now (bubbles and droplets).
    pub fn bodies(&self) -> Vec<Body> {
        self.sim.bodies()
    }

    /// The real-time factor over the last half second of wall time or more (statuses that
    /// answer commands come close together and would give noise).
    fn update_rtf(&mut self) {
        let (t0, w0) = self.rtf_mark;
        let wall = w0.elapsed().as_secs_f64();
        if wall >= 0.5 {
            self.real_time_factor = (self.sim.time() - t0) / wall;
            self.rtf_mark = (self.sim.time(), std::time::Instant::now());
        }
    }

    fn emit_status(&mut self) {
        self.update_rtf();
        let finished = self.sim.time() >= self.end_time - eps(self.end_time);
        let health = if finished {
            SolverStatus::HEALTH_FINISHED
        } else {
            SolverStatus::HEALTH_RUNNING
        };
        self.push_status(health, "");
    }

    fn emit_failure(&mut self, e: &SimError) {
        self.push_status(SolverStatus::HEALTH_FAILED, &e.to_string());
    }

    fn push_status(&mut self, health: u8, detail: &str) {
        let m = convert::status(
            &self.sim,
            self.last_dt,
            self.real_time_factor,
            health,
            detail,
            &self.last_outcome,
            &self.config.node.frame_id,
        );
        self.push(TopicKind::Status, Direction::Out, &m);
    }
}
