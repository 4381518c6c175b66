//! The node's main loop: polls the transports, feeds [`CoSim`], paces it (asap, realtime,
//! lockstep), publishes its outputs and frames over the transports and records every
//! message.

use super::{CoSim, StepOutcome};
use crate::SimError;
use crate::contract::{Direction, Message, PacingMode, TopicKind};
use crate::msgs::types::Time;
use crate::record::{ChannelId, RecordError, RecordOptions, Recorder};
use crate::transport::{Transport, TransportError};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// Why the node loop stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The solver stopped on a bad state (the status says so, and the file is finished).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The recorder failed.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A transport could not be opened.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A checkpoint could not be written.
    #[error(transparent)]
    Checkpoint(#[from] crate::checkpoint::CheckpointError),
}

/// Where and how often a run saves checkpoints.
struct CheckpointPlan {
    path: std::path::PathBuf,
    every: Duration,
    last: Instant,
}

/// Counts of one run.
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    /// Messages published (per transport sends are not counted separately).
    pub published: u64,
    /// Messages received (accepted and rejected).
    pub received: u64,
    /// Received messages rejected.
    pub rejected: u64,
    /// Transport send errors (the run went on).
    pub transport_errors: u64,
    /// iceoryx2 frames sent.
    pub frames: u64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// Ended before the end time: by the stop flag, or a lockstep controller that went quiet
    /// for `pacing.lockstep_timeout_s`.
    pub stopped: bool,
    /// Seconds spent publishing (messages and frames) and recording.
    pub io_s: f64,
    /// Seconds in solver steps.
    pub step_s: f64,
    /// Seconds building output messages and frames.
    pub output_s: f64,
}

/// The running node.
pub struct Runtime {
    cosim: CoSim,
    transports: Vec<Box<dyn Transport>>,
    recorder: Option<Recorder>,
    channels: BTreeMap<(TopicKind, u8), ChannelId>,
    last_flush: Instant,
    summary: RunSummary,
    warned: Vec<&'static str>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    /// File name of the recording (what a resumed run's recording says it follows).
    recording_name: Option<String>,
    checkpoints: Option<CheckpointPlan>,
    /// Scripted inputs, `(time, topic, CDR)` in time order: each is received at the first
    /// step end at or after its time, as if a transport had brought it then.
    script: std::collections::VecDeque<(f64, TopicKind, Vec<u8>)>,
}

fn direction_code(d: Direction) -> u8 {
    match d {
        Direction::Out => 0,
        Direction::In => 1,
        Direction::Rejected | Direction::Undecodable => 2,
    }
}

impl Runtime {
    /// Opens the enabled transports and, with `record`, the MCAP file (storing `attachments`).
    pub fn new(
        cosim: CoSim,
        record: Option<&Path>,
        attachments: &[(&str, &str)],
    ) -> Result<Runtime, RuntimeError> {
        Self::open(cosim, record, attachments, BTreeMap::new())
    }

    /// Like [`Runtime::new`] for a run resumed from a checkpoint: the recording's metadata
    /// says which recording it follows (`follows`) and from what time (`resumed_at`).
    pub fn continuing(
        cosim: CoSim,
        record: Option<&Path>,
        attachments: &[(&str, &str)],
        follows: &str,
        mut metadata: BTreeMap<String, String>,
    ) -> Result<Runtime, RuntimeError> {
        metadata.insert("follows".to_string(), follows.to_string());
        metadata.insert(
            "resumed_at".to_string(),
            format!("{}", cosim.simulation().time()),
        );
        Self::open(cosim, record, attachments, metadata)
    }

    /// [`Runtime::new`] with more entries for the recording's `bubbly` metadata (say, the
    /// recording whose commands drive the run).
    pub fn with_metadata(
        cosim: CoSim,
        record: Option<&Path>,
        attachments: &[(&str, &str)],
        metadata: BTreeMap<String, String>,
    ) -> Result<Runtime, RuntimeError> {
        Self::open(cosim, record, attachments, metadata)
    }

    fn open(
        mut cosim: CoSim,
        record: Option<&Path>,
        attachments: &[(&str, &str)],
        mut metadata: BTreeMap<String, String>,
    ) -> Result<Runtime, RuntimeError> {
        let config = cosim.config().clone();
        let transports = crate::transport::open_enabled(&config, cosim.topics())?;
        cosim.want_frames(transports.iter().any(|t| t.takes_frames()));
        let recorder = match record.filter(|_| config.record.enabled) {
            Some(path) => {
                let options = RecordOptions {
                    chunk_size: config.record.chunk_size,
                    compress: config.record.compress,
                };
                metadata.insert("scene".into(), cosim.simulation().scene().name.clone());
                metadata.insert("pacing".into(), format!("{:?}", config.pacing.mode));
                metadata.insert("bubbly_version".into(), env!("CARGO_PKG_VERSION").into());
                metadata.insert("bubbly_commit".into(), env!("BUBBLY_GIT_COMMIT").into());
                Some(Recorder::create(path, &options, attachments, metadata)?)
            }
            None => None,
        };
        Ok(Runtime {
            cosim,
            transports,
            recorder,
            channels: BTreeMap::new(),
            last_flush: Instant::now(),
            summary: RunSummary::default(),
            warned: Vec::new(),
            stop: Default::default(),
            recording_name: record
                .filter(|_| config.record.enabled)
                .and_then(|p| p.file_name())
                .map(|n| n.to_string_lossy().into_owned()),
            checkpoints: None,
            script: Default::default(),
        })
    }

    /// Setting this flag (from a signal handler, say) ends the run cleanly after the
    /// current step: the outputs so far are published and the MCAP file is finished.
    pub fn stop_flag(&self) -> std::sync::Arc<std::sync::atomic::AtomicBool> {
        self.stop.clone()
    }

    /// Saves a checkpoint (node state included) to `path` every `every` of wall-clock time
    /// and when the run ends, finished or stopped by a signal.
    pub fn save_checkpoints(&mut self, path: &Path, every: Duration) {
        self.checkpoints = Some(CheckpointPlan {
            path: path.to_path_buf(),
            every,
            last: Instant::now(),
        });
    }

    fn save_checkpoint(&mut self) -> Result<(), RuntimeError> {
        if let Some(plan) = &mut self.checkpoints {
            let name = self.recording_name.as_deref();
            self.cosim.checkpoint(name).write(&plan.path)?;
            plan.last = Instant::now();
        }
        Ok(())
    }

    /// Scripts an input: `cdr` on `topic` is received at the first step end at or after
    /// simulation time `at` (inputs of one time in the order given), recorded with its
    /// verdict as a transport's would be. A command's own stamp still says when it applies.
    pub fn inject(&mut self, at: f64, topic: TopicKind, cdr: Vec<u8>) {
        let k = self.script.partition_point(|(t, _, _)| *t <= at);
        self.script.insert(k, (at, topic, cdr));
    }

    /// The node state.
    pub fn cosim(&self) -> &CoSim {
        &self.cosim
    }

    /// Runs to the scene's end time (or a lockstep timeout), calling `progress` after each
    /// step. The MCAP file is finished whatever the outcome.
    pub fn run(mut self, progress: &mut dyn FnMut(&CoSim)) -> Result<RunSummary, RuntimeError> {
        let mut result = self.run_loop(progress);
        self.dispatch();
        if !matches!(result, Err(RuntimeError::Sim(_))) {
            // A clean end or stop: the state is worth going on from.
            if let Err(e) = self.save_checkpoint() {
                result = result.and(Err(e));
            }
        }
        if let Some(recorder) = self.recorder.take() {
            recorder.finish()?;
        }
        self.summary.step_s = self.cosim.timing().step_s;
        self.summary.output_s = self.cosim.timing().output_s;
        result.map(|()| self.summary)
    }

    fn run_loop(&mut self, progress: &mut dyn FnMut(&CoSim)) -> Result<(), RuntimeError> {
        let started = Instant::now();
        let t0 = self.cosim.simulation().time();
        let pacing = self.cosim.config().pacing.clone();
        let mut waiting_since: Option<Instant> = None;
        self.cosim.start();
        self.dispatch();
        let mut inbox = Vec::new();
        while !self.stop.load(std::sync::atomic::Ordering::Relaxed) {
            for t in &mut self.transports {
                t.poll(&mut inbox);
            }
            let now = self.cosim.simulation().time();
            while self
                .script
                .front()
                .is_some_and(|(at, _, _)| *at <= now + 1e-12 * now.abs().max(1.0))
            {
                let (_, topic, cdr) = self.script.pop_front().expect("a scripted input");
                self.cosim.receive(topic, &cdr);
            }
            for inbound in inbox.drain(..) {
                self.cosim.receive_inbound(inbound);
            }
            self.dispatch();
            if pacing.mode == PacingMode::Realtime {
                let ahead = (self.cosim.simulation().time() - t0) / pacing.realtime_factor
                    - started.elapsed().as_secs_f64();
                if ahead > 0.0 {
                    std::thread::sleep(Duration::from_secs_f64(ahead.min(0.005)));
                    continue;
                }
            }
            match self.cosim.step() {
                Ok(StepOutcome::Stepped) => {
                    waiting_since = None;
                    if self
                        .checkpoints
                        .as_ref()
                        .is_some_and(|c| c.last.elapsed() >= c.every)
                    {
                        self.dispatch(); // what the saved state has emitted is sent first
                        self.save_checkpoint()?;
                    }
                }
                Ok(StepOutcome::Finished) => break,
                Ok(StepOutcome::Waiting) => {
                    let since = *waiting_since.get_or_insert_with(Instant::now);
                    let limit = pacing.lockstep_timeout_s;
                    if limit > 0.0 && since.elapsed().as_secs_f64() > limit {
                        // The controller is gone: end cleanly, with a finished recording.
                        let now = self.cosim.simulation().time();
                        tracing::warn!(
                            "lockstep: no step request for {limit} s at t = {now} s; stopping"
                        );
                        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
                    }
                    std::thread::sleep(Duration::from_micros(500));
                }
                Err(e) => return Err(e.into()),
            }
            self.dispatch();
            progress(&self.cosim);
        }
        self.summary.wall_s = started.elapsed().as_secs_f64();
        self.summary.stopped = self.stop.load(std::sync::atomic::Ordering::Relaxed);
        Ok(())
    }

    /// Publishes the outbox, sends the frame, records everything.
    fn dispatch(&mut self) {
        let started = Instant::now();
        let messages: Vec<Message> = self.cosim.drain().collect();
        if let Some(frame) = self.cosim.take_frame() {
            for t in &mut self.transports {
                match t.publish_frame(&frame) {
                    Ok(sent) => self.summary.frames += u64::from(sent),
                    Err(e) => warn_once(&mut self.summary, &mut self.warned, t.name(), &e),
                }
            }
        }
        for m in &messages {
            if m.direction == Direction::Out {
                let topic = self.cosim.topics().get(m.topic);
                self.summary.published += 1;
                for t in &mut self.transports {
                    if let Err(e) = t.publish(topic, m.time, &m.cdr) {
                        warn_once(&mut self.summary, &mut self.warned, t.name(), &e);
                    }
                }
            } else {
                self.summary.received += 1;
                if matches!(m.direction, Direction::Rejected | Direction::Undecodable) {
                    self.summary.rejected += 1;
                }
            }
            if let Err(e) = self.record(m) {
                tracing::warn!("recording stopped: {e}");
                self.recorder = None;
            }
        }
        if let Some(recorder) = &mut self.recorder {
            let interval = self.cosim.config().record.flush_interval_s;
            if self.last_flush.elapsed().as_secs_f64() >= interval {
                if let Err(e) = recorder.flush() {
                    tracing::warn!("recording stopped: {e}");
                    self.recorder = None;
                }
                self.last_flush = Instant::now();
            }
        }
        self.summary.io_s += started.elapsed().as_secs_f64();
    }

    fn record(&mut self, m: &Message) -> Result<(), RecordError> {
        let Some(recorder) = &mut self.recorder else {
            return Ok(());
        };
        if m.direction == Direction::Undecodable {
            let topic = &self.cosim.topics().get(m.topic).name;
            return recorder.record_undecodable(topic, Time::nanos_of(m.time), &m.cdr);
        }
        let key = (m.topic, direction_code(m.direction));
        let channel = match self.channels.get(&key) {
            Some(&c) => c,
            None => {
                let c = recorder.channel(self.cosim.topics().get(m.topic), m.direction)?;
                self.channels.insert(key, c);
                c
            }
        };
        recorder.record(channel, Time::nanos_of(m.time), &m.cdr)
    }
}

/// Counts a transport error and reports the first of each transport.
fn warn_once(
    summary: &mut RunSummary,
    warned: &mut Vec<&'static str>,
    transport: &'static str,
    e: &TransportError,
) {
    summary.transport_errors += 1;
    if !warned.contains(&transport) {
        tracing::warn!("{e} (further {transport} errors are counted)");
        warned.push(transport);
    }
}
