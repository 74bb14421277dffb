//! `record`: subscribe to the four services from a thread of its own
//! (the largest buffer each channel admits,
//! [`services::subscriber_max_buffer_size`]: 256 samples, 36 path
//! messages; polled every 0.5 ms), hand every
//! sample to the writer (this thread), which writes, flushes and rotates.

use super::meta;
#[cfg(feature = "view")]
use super::scene::{SceneBuilder, ViewOptions};
use super::sink::Sink;
use super::wire::{Wire, to_bytes};
use super::{RecordError, sha256_hex, topic};
use crate::clock::monotonic_ns;
use crate::ports::open_latest;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use mcap::records::Metadata;
use ssm_shm_types::services::{self, MAX_PUBLISHERS, service_name};
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

/// Node name of the recorder.
pub const RECORDER_NODE_NAME: &str = "ssm_recorder";

/// What [`record`] records, and where.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Prefix of the service names.
    pub prefix: String,
    /// The file (`FILE.mcap`; `FILE-0001.mcap`, … when rotating).
    pub out: PathBuf,
    /// Metadata for the settings, the model and its URDF (see
    /// [`source_metadata`]).
    pub sources: Vec<Metadata>,
    /// Rotate when a file reaches this many bytes.
    pub rotate_bytes: Option<u64>,
    /// Rotate when a file is this old.
    pub rotate_after: Option<Duration>,
    /// Finish a chunk and hand it to the OS at least this often.
    pub flush: Duration,
    /// Stop after this long (tests); `None`: until SIGINT/SIGTERM.
    pub duration: Option<Duration>,
    /// The Foxglove view of every command (docs/foxglove.md): into the
    /// file and/or served live; `None`: the raw channels only. Only with
    /// the `view` feature (the `ssm` command's build; `ssmd` records the
    /// raw channels).
    #[cfg(feature = "view")]
    pub view: Option<ViewOptions>,
}

/// What one channel of a recording holds.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct ChannelSummary {
    /// Messages recorded.
    pub messages: u64,
    /// Samples missing between recorded sequence numbers (within one
    /// publisher session; 0 for the path, which has no sequence number).
    pub gaps: u64,
    /// Publisher sessions seen (a sequence number going back).
    pub sessions: u64,
    /// First sequence number (path: id) recorded.
    pub first_seq: Option<u64>,
    /// Last sequence number (path: id) recorded.
    pub last_seq: Option<u64>,
    /// Distinct path ids (path only).
    pub distinct_ids: u64,
    /// The buffer the recorder's subscriber got.
    pub buffer: usize,
}

impl ChannelSummary {
    fn count(&mut self, seq: u64, has_seq: bool) {
        self.messages += 1;
        match self.last_seq {
            None => {
                self.first_seq = Some(seq);
                self.sessions = 1;
                self.distinct_ids = 1;
            }
            Some(last) if has_seq => {
                if seq > last {
                    self.gaps += seq - last - 1;
                } else {
                    self.sessions += 1;
                }
            }
            Some(last) => {
                if seq != last {
                    self.distinct_ids += 1;
                }
            }
        }
        self.last_seq = Some(seq);
    }
}

/// What [`record`] did.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RecordSummary {
    /// The files written, in order.
    pub files: Vec<PathBuf>,
    /// Per topic (`/ssm/robot_state`, …).
    pub channels: BTreeMap<String, ChannelSummary>,
    /// Samples received but not written (a write error, e.g. a full disk).
    pub not_written: u64,
    /// Write errors.
    pub write_errors: u64,
    /// Wall time recorded, s.
    pub seconds: f64,
    /// CPU time of the recorder process (user + system), s.
    pub cpu_s: f64,
    /// Commands whose Foxglove view was built (0 without the view).
    pub scenes: u64,
    /// Commands whose view could not be encoded.
    pub scene_errors: u64,
}

impl RecordSummary {
    /// Samples lost between recorded sequence numbers, all channels.
    pub fn gaps(&self) -> u64 {
        self.channels.values().map(|c| c.gaps).sum()
    }

    fn metadata(&self) -> Metadata {
        let mut m = BTreeMap::new();
        for (t, c) in &self.channels {
            m.insert(format!("{t}.messages"), c.messages.to_string());
            m.insert(format!("{t}.gaps"), c.gaps.to_string());
            m.insert(format!("{t}.sessions"), c.sessions.to_string());
            let opt = |v: Option<u64>| v.map_or_else(String::new, |v| v.to_string());
            m.insert(format!("{t}.first_seq"), opt(c.first_seq));
            m.insert(format!("{t}.last_seq"), opt(c.last_seq));
        }
        m.insert("not_written".into(), self.not_written.to_string());
        Metadata {
            name: meta::SUMMARY.into(),
            metadata: m,
        }
    }
}

/// The metadata of a source file: `name` with `path`, `sha256`, `text`
/// and `extra` keys.
pub fn source_metadata(
    name: &str,
    path: &std::path::Path,
    text: &str,
    extra: &[(&str, String)],
) -> Metadata {
    let mut m = BTreeMap::new();
    m.insert(meta::PATH.into(), path.display().to_string());
    m.insert(meta::SHA256.into(), sha256_hex(text.as_bytes()));
    m.insert(meta::TEXT.into(), text.to_owned());
    for (k, v) in extra {
        m.insert((*k).to_owned(), v.clone());
    }
    Metadata {
        name: name.into(),
        metadata: m,
    }
}

/// A sample handed from the capture thread to the writer.
struct Item {
    /// Channel, in the order of `services::ALL`.
    k: usize,
    recv_ns: u64,
    seq: u64,
    stamp_ns: u64,
    bytes: Vec<u8>,
}

/// What the capture thread sends.
enum Event {
    /// Subscribed: the channel settings as metadata keys, the buffers.
    Ready(BTreeMap<String, String>, [usize; 4]),
    Sample(Item),
    /// A termination request or the duration passed.
    Done,
    Failed(String),
}

struct Sub<T: Wire> {
    sub: Subscriber<ipc::Service, T, ()>,
    _channel: crate::ports::Channel<T>,
}

fn subscribe<T: Wire>(
    node: &Node<ipc::Service>,
    prefix: &str,
    keys: &mut BTreeMap<String, String>,
) -> Result<(Sub<T>, usize), RecordError> {
    let name = service_name(prefix, T::BASE);
    let channel = open_latest::<T>(node, &name, MAX_PUBLISHERS)?;
    let c = channel.static_config();
    let wanted = services::subscriber_max_buffer_size(core::mem::size_of::<T>());
    let buffer = wanted.min(c.subscriber_max_buffer_size()).max(1);
    let t = topic(T::BASE);
    keys.insert(format!("{t}.service"), name.clone());
    keys.insert(format!("{t}.type"), T::TYPE_NAME.into());
    keys.insert(
        format!("{t}.subscriber_max_buffer_size"),
        c.subscriber_max_buffer_size().to_string(),
    );
    keys.insert(format!("{t}.buffer"), buffer.to_string());
    keys.insert(format!("{t}.history_size"), c.history_size().to_string());
    keys.insert(
        format!("{t}.max_subscribers"),
        c.max_subscribers().to_string(),
    );
    if buffer < wanted {
        tracing::warn!(
            service = %name,
            buffer,
            wanted,
            "the channel admits a smaller subscriber buffer (created by an older peer?): samples may be lost"
        );
    }
    let sub = channel
        .subscriber_builder()
        .buffer_size(buffer)
        .create()
        .map_err(|error| ssm_client::ports::PortError::Subscriber {
            name: name.clone(),
            error,
        })?;
    Ok((
        Sub {
            sub,
            _channel: channel,
        },
        buffer,
    ))
}

impl<T: Wire> Sub<T> {
    /// Hand every waiting sample on; `false` when the writer is gone.
    fn drain(&self, k: usize, tx: &mpsc::Sender<Event>, errors: &mut u64) -> bool {
        loop {
            match self.sub.receive() {
                Ok(Some(sample)) => {
                    let v: T = *sample;
                    drop(sample);
                    let item = Item {
                        k,
                        recv_ns: monotonic_ns().unwrap_or(0),
                        seq: v.seq(),
                        stamp_ns: v.stamp_ns(),
                        bytes: to_bytes(&v).to_vec(),
                    };
                    if tx.send(Event::Sample(item)).is_err() {
                        return false;
                    }
                }
                Ok(None) => return true,
                Err(_) => {
                    *errors += 1;
                    return true;
                }
            }
        }
    }
}

/// The capture thread: node, four subscribers, poll until a signal.
fn capture(prefix: &str, duration: Option<Duration>, tx: &mpsc::Sender<Event>) {
    let run = || -> Result<(), RecordError> {
        let node = NodeBuilder::new()
            .name(&NodeName::new(RECORDER_NODE_NAME).map_err(RecordError::NodeName)?)
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<ipc::Service>()?;
        let _ = node.try_cleanup_dead_nodes();
        let mut keys = BTreeMap::new();
        // The command first: the service's answers to the inputs that
        // follow are then all heard.
        let (command, b3) = subscribe::<SafetyCommand>(&node, prefix, &mut keys)?;
        let (robot, b0) = subscribe::<RobotState>(&node, prefix, &mut keys)?;
        let (path, b1) = subscribe::<PathMessage>(&node, prefix, &mut keys)?;
        let (human, b2) = subscribe::<HumanState>(&node, prefix, &mut keys)?;
        if tx.send(Event::Ready(keys, [b0, b1, b2, b3])).is_err() {
            return Ok(());
        }
        let until = duration.map(|d| std::time::Instant::now() + d);
        let mut errors = 0u64;
        loop {
            // Inputs before the command that answers them.
            let ok = path.drain(1, tx, &mut errors)
                && robot.drain(0, tx, &mut errors)
                && human.drain(2, tx, &mut errors)
                && command.drain(3, tx, &mut errors);
            if !ok {
                return Ok(());
            }
            if node.wait(Duration::from_micros(500)).is_err()
                || until.is_some_and(|u| std::time::Instant::now() >= u)
            {
                // Last samples, then done.
                let _ = path.drain(1, tx, &mut errors)
                    && robot.drain(0, tx, &mut errors)
                    && human.drain(2, tx, &mut errors)
                    && command.drain(3, tx, &mut errors);
                if errors > 0 {
                    tracing::warn!(errors, "receive errors while recording");
                }
                return Ok(());
            }
        }
    };
    let event = match run() {
        Ok(()) => Event::Done,
        Err(e) => Event::Failed(e.to_string()),
    };
    let _ = tx.send(event);
}

/// CPU time of this process (user + system), s.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name (which is in parentheses).
    let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    // utime and stime are fields 14 and 15 of stat(5): 12 and 13 here.
    (ticks(11) + ticks(12)) / 100.0
}

/// How long to wait after a write error before trying a new file.
const RETRY_AFTER_NS: u64 = 5_000_000_000;

/// Record the four services under `opts.prefix` until SIGINT/SIGTERM (or
/// `opts.duration`); the files are finished on the way out.
///
/// A write error (a full disk) is logged; the samples are counted as not
/// written, and a new file is tried 5 s later. The service and its peers
/// never notice: the recorder is one more subscriber with safe overflow.
///
/// # Errors
///
/// [`RecordError`] if the node or a subscriber cannot be set up, or the
/// first file cannot be created.
pub fn record(opts: &RecordOptions) -> Result<RecordSummary, RecordError> {
    let clock = || monotonic_ns().map_err(RecordError::Clock);
    let start_ns = clock()?;
    let (tx, rx) = mpsc::channel::<Event>();
    let prefix = opts.prefix.clone();
    let duration = opts.duration;
    let thread = std::thread::Builder::new()
        .name("ssm-record-capture".into())
        .spawn(move || capture(&prefix, duration, &tx))
        .map_err(|e| RecordError::Capture(e.to_string()))?;
    let (keys, buffers) = match rx.recv() {
        Ok(Event::Ready(k, b)) => (k, b),
        Ok(Event::Failed(e)) => return Err(RecordError::Capture(e)),
        _ => return Err(RecordError::Capture("ended before subscribing".into())),
    };
    let mut recording = BTreeMap::new();
    recording.insert(meta::VERSION.into(), env!("CARGO_PKG_VERSION").to_owned());
    recording.insert(
        "contract_version".into(),
        ssm_shm_types::CONTRACT_VERSION.to_string(),
    );
    recording.insert("prefix".into(), opts.prefix.clone());
    recording.insert("started_monotonic_ns".into(), start_ns.to_string());
    let unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    recording.insert("started_unix_ns".into(), unix.to_string());
    recording.insert("flush_s".into(), opts.flush.as_secs_f64().to_string());
    let opt = |v: Option<String>| v.unwrap_or_default();
    recording.insert(
        "rotate_mb".into(),
        opt(opts.rotate_bytes.map(|b| (b as f64 / 1e6).to_string())),
    );
    recording.insert(
        "rotate_s".into(),
        opt(opts.rotate_after.map(|d| d.as_secs_f64().to_string())),
    );
    let mut header = vec![Metadata {
        name: meta::RECORDING.into(),
        metadata: recording,
    }];
    header.extend(opts.sources.iter().cloned());
    header.push(Metadata {
        name: meta::CHANNELS.into(),
        metadata: keys.clone(),
    });
    let rotate_ns = opts
        .rotate_after
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
    #[cfg(feature = "view")]
    let view_in_file = opts.view.as_ref().is_some_and(|v| v.in_file);
    #[cfg(not(feature = "view"))]
    let view_in_file = false;
    let mut sink =
        Sink::new(&opts.out, opts.rotate_bytes, rotate_ns, header).with_view(view_in_file);
    // The view is built here, in the writer, never in the capture thread.
    #[cfg(feature = "view")]
    let mut scene = opts
        .view
        .as_ref()
        .map(|v| SceneBuilder::new(v.model.clone()));
    #[cfg(feature = "view")]
    let live = opts.view.as_ref().and_then(|v| v.live.clone());
    let first = sink.open_next(start_ns, &keys)?;
    tracing::info!(file = %first.display(), prefix = %opts.prefix, "ssm record: recording");

    let mut summary = RecordSummary::default();
    for (base, b) in services::ALL
        .iter()
        .zip([buffers[0], buffers[1], buffers[2], buffers[3]])
    {
        summary.channels.insert(
            topic(base),
            ChannelSummary {
                buffer: b,
                ..Default::default()
            },
        );
    }
    let topics: Vec<String> = services::ALL.iter().map(|b| topic(b)).collect();
    let flush_ns = u64::try_from(opts.flush.as_nanos())
        .unwrap_or(u64::MAX)
        .max(1_000_000);
    let mut next_flush = start_ns.saturating_add(flush_ns);
    let mut retry_at: Option<u64> = None;
    let mut failure: Option<String> = None;
    let on_error = |sink: &mut Sink, summary: &mut RecordSummary, e: RecordError, now: u64| {
        summary.write_errors += 1;
        tracing::error!(error = %e, "ssm record: cannot write the recording; samples are dropped until a new file can be written (retry in 5 s)");
        sink.abandon();
        now.saturating_add(RETRY_AFTER_NS)
    };
    loop {
        let event = rx.recv_timeout(Duration::from_millis(50));
        let now = clock()?;
        match event {
            Ok(Event::Sample(item)) => {
                let Some(c) = topics.get(item.k).and_then(|t| summary.channels.get_mut(t)) else {
                    continue;
                };
                c.count(item.seq, item.k != 1);
                let sequence = (c.messages & 0xffff_ffff) as u32;
                if sink.is_open() {
                    if let Err(e) =
                        sink.write(item.k, sequence, item.recv_ns, item.stamp_ns, &item.bytes)
                    {
                        summary.not_written += 1;
                        retry_at = Some(on_error(&mut sink, &mut summary, e, now));
                    }
                } else {
                    summary.not_written += 1;
                }
                #[cfg(feature = "view")]
                if let Some(b) = scene.as_mut() {
                    match b.sample(item.k, &item.bytes) {
                        Ok(Some(view)) => {
                            summary.scenes += 1;
                            if let Some(l) = &live {
                                l.send(view, item.recv_ns);
                            }
                            if view_in_file && sink.is_open() {
                                let written =
                                    view.parts().iter().enumerate().try_for_each(|(j, d)| {
                                        sink.write_view(j, sequence, item.recv_ns, item.stamp_ns, d)
                                    });
                                if let Err(e) = written {
                                    retry_at = Some(on_error(&mut sink, &mut summary, e, now));
                                }
                            }
                        }
                        Ok(None) => {}
                        Err(e) => {
                            if summary.scene_errors == 0 {
                                tracing::warn!(error = %e, "ssm record: cannot encode the Foxglove view of a command (further ones are counted)");
                            }
                            summary.scene_errors += 1;
                        }
                    }
                }
            }
            Ok(Event::Ready(..)) => {}
            Ok(Event::Done) => break,
            Ok(Event::Failed(e)) => {
                failure = Some(e);
                break;
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        if retry_at.is_some_and(|t| now >= t) {
            retry_at = None;
            match sink.open_next(now, &keys) {
                Ok(p) => tracing::info!(file = %p.display(), "ssm record: writing again"),
                Err(e) => retry_at = Some(on_error(&mut sink, &mut summary, e, now)),
            }
        }
        if now >= next_flush {
            next_flush = now.saturating_add(flush_ns);
            match sink.flush(now) {
                Ok(true) => {
                    summary.seconds = (now - start_ns) as f64 * 1e-9;
                    let m = summary.metadata();
                    let rotated = sink
                        .close(Some(&m))
                        .and_then(|()| sink.open_next(now, &keys));
                    if let Err(e) = rotated {
                        retry_at = Some(on_error(&mut sink, &mut summary, e, now));
                    }
                }
                Ok(false) => {}
                Err(e) => retry_at = Some(on_error(&mut sink, &mut summary, e, now)),
            }
        }
    }
    let _ = thread.join();
    let end = clock()?;
    summary.seconds = (end - start_ns) as f64 * 1e-9;
    summary.cpu_s = cpu_seconds();
    let m = summary.metadata();
    if let Err(e) = sink.close(Some(&m)) {
        summary.write_errors += 1;
        tracing::error!(error = %e, "ssm record: cannot finish the recording");
        sink.abandon();
    }
    summary.files = sink.files.clone();
    if let Some(e) = failure {
        return Err(RecordError::Capture(e));
    }
    Ok(summary)
}
