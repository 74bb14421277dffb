//! The MCAP files of a recording: one, or a series when rotating; chunks
//! finished at every flush; write errors (a full disk) reported, never
//! fatal to the capture.

use super::{MESSAGE_ENCODING, PROFILE, RecordError, SCHEMA_ENCODING, Wire, topic};
use mcap::records::{MessageHeader, Metadata};
use mcap::{WriteOptions, Writer};
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The `index`-th file (from 1) of a recording to `out` when rotating:
/// `rec.mcap` → `rec-0001.mcap`; `out` itself when `rotating` is false.
pub fn segment_path(out: &Path, rotating: bool, index: u32) -> PathBuf {
    if !rotating {
        return out.to_path_buf();
    }
    let stem = out
        .file_stem()
        .map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
    let ext = out
        .extension()
        .map_or_else(|| "mcap".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}-{index:04}.{ext}"))
}

/// The four channel ids of a file, in the order of `services::ALL`.
type Ids = [u16; 4];

/// One open file.
struct Open {
    writer: Writer<BufWriter<File>>,
    path: PathBuf,
    ids: Ids,
    /// Channel ids of the Foxglove view (`scene::view_channels`), if on.
    #[cfg_attr(not(feature = "view"), allow(dead_code))]
    view_ids: Option<[u16; 3]>,
    opened_ns: u64,
    bytes_at_flush: u64,
}

/// Where the recorded messages go.
pub(super) struct Sink {
    out: PathBuf,
    rotating: bool,
    rotate_bytes: Option<u64>,
    rotate_ns: Option<u64>,
    index: u32,
    /// Whether every file also gets the Foxglove view's channels.
    view: bool,
    open: Option<Open>,
    /// Metadata written at the start of every file (with the file index
    /// filled in).
    header: Vec<Metadata>,
    /// Files finished so far.
    pub files: Vec<PathBuf>,
}

fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> RecordError + use<> {
    let path = path.display().to_string();
    move |source| RecordError::Mcap {
        path: path.clone(),
        source,
    }
}

impl Sink {
    pub(super) fn new(
        out: &Path,
        rotate_bytes: Option<u64>,
        rotate_ns: Option<u64>,
        header: Vec<Metadata>,
    ) -> Self {
        Self {
            out: out.to_path_buf(),
            rotating: rotate_bytes.is_some() || rotate_ns.is_some(),
            rotate_bytes,
            rotate_ns,
            index: 0,
            view: false,
            open: None,
            header,
            files: Vec::new(),
        }
    }

    /// Give every file (from the next one opened) the Foxglove view's
    /// channels (`scene::view_channels`).
    pub(super) fn with_view(mut self, on: bool) -> Self {
        self.view = on;
        self
    }

    /// Whether a file is open.
    pub(super) fn is_open(&self) -> bool {
        self.open.is_some()
    }

    /// Open the next file: header, schemas, channels and metadata. After
    /// a failed file, later files are numbered even without rotation (the
    /// first is never overwritten).
    pub(super) fn open_next(
        &mut self,
        now_ns: u64,
        channels: &BTreeMap<String, String>,
    ) -> Result<PathBuf, RecordError> {
        if self.index > 0 {
            self.rotating = true;
        }
        self.index += 1;
        let path = segment_path(&self.out, self.rotating, self.index);
        let file = File::create(&path).map_err(|source| RecordError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let opts = WriteOptions::new()
            .profile(PROFILE)
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(3)
            .compression_threads(0);
        let e = mcap_err(&path);
        let mut writer = opts.create(BufWriter::new(file)).map_err(&e)?;
        let mut ids = [0u16; 4];
        let mut add = |name: &str, decl: &str, base: &str| -> Result<u16, mcap::McapError> {
            let schema = writer.add_schema(name, SCHEMA_ENCODING, decl.as_bytes())?;
            let mut m = BTreeMap::new();
            if let Some(s) = channels.get(&format!("{}.service", topic(base))) {
                m.insert("iceoryx2_service".to_owned(), s.clone());
            }
            writer.add_channel(schema, &topic(base), MESSAGE_ENCODING, &m)
        };
        ids[0] = add(RobotState::TYPE_NAME, RobotState::C_DECL, RobotState::BASE).map_err(&e)?;
        ids[1] = add(
            PathMessage::TYPE_NAME,
            PathMessage::C_DECL,
            PathMessage::BASE,
        )
        .map_err(&e)?;
        ids[2] = add(HumanState::TYPE_NAME, HumanState::C_DECL, HumanState::BASE).map_err(&e)?;
        ids[3] = add(
            SafetyCommand::TYPE_NAME,
            SafetyCommand::C_DECL,
            SafetyCommand::BASE,
        )
        .map_err(&e)?;
        #[cfg(not(feature = "view"))]
        let view_ids = None;
        #[cfg(feature = "view")]
        let view_ids = if self.view {
            let mut v = [0u16; 3];
            for (id, c) in v.iter_mut().zip(super::scene::view_channels()) {
                let schema = writer
                    .add_schema(&c.schema_name, &c.schema_encoding, &c.schema_data)
                    .map_err(&e)?;
                *id = writer
                    .add_channel(schema, c.topic, &c.message_encoding, &BTreeMap::new())
                    .map_err(&e)?;
            }
            Some(v)
        } else {
            None
        };
        for m in &self.header {
            let mut m = m.clone();
            if m.name == super::meta::RECORDING {
                m.metadata
                    .insert("file_index".to_owned(), self.index.to_string());
            }
            writer.write_metadata(&m).map_err(&e)?;
        }
        writer.flush().map_err(&e)?;
        self.open = Some(Open {
            writer,
            path: path.clone(),
            ids,
            view_ids,
            opened_ns: now_ns,
            bytes_at_flush: 0,
        });
        Ok(path)
    }

    /// Write one message of channel `k` (the order of `services::ALL`).
    pub(super) fn write(
        &mut self,
        k: usize,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let Some(o) = self.open.as_mut() else {
            return Ok(());
        };
        let header = MessageHeader {
            channel_id: o.ids[k],
            sequence,
            log_time,
            publish_time,
        };
        o.writer
            .write_to_known_channel(&header, data)
            .map_err(mcap_err(&o.path))
    }

    /// Write one message of the view's channel `j` (the order of
    /// `scene::view_channels`); nothing when the view is off.
    #[cfg(feature = "view")]
    pub(super) fn write_view(
        &mut self,
        j: usize,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let Some(o) = self.open.as_mut() else {
            return Ok(());
        };
        let Some(channel_id) = o.view_ids.and_then(|v| v.get(j).copied()) else {
            return Ok(());
        };
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time,
            publish_time,
        };
        o.writer
            .write_to_known_channel(&header, data)
            .map_err(mcap_err(&o.path))
    }

    /// Finish the current chunk and hand it to the OS; whether the file is
    /// due for rotation (size or age).
    pub(super) fn flush(&mut self, now_ns: u64) -> Result<bool, RecordError> {
        let Some(o) = self.open.as_mut() else {
            return Ok(false);
        };
        o.writer.flush().map_err(mcap_err(&o.path))?;
        o.bytes_at_flush = std::fs::metadata(&o.path).map_or(o.bytes_at_flush, |m| m.len());
        let big = self.rotate_bytes.is_some_and(|b| o.bytes_at_flush >= b);
        let old = self
            .rotate_ns
            .is_some_and(|t| now_ns.saturating_sub(o.opened_ns) >= t);
        Ok(big || old)
    }

    /// Close the current file: `summary` as a last metadata record, then
    /// the MCAP summary section and footer.
    pub(super) fn close(&mut self, summary: Option<&Metadata>) -> Result<(), RecordError> {
        let Some(mut o) = self.open.take() else {
            return Ok(());
        };
        let e = mcap_err(&o.path);
        if let Some(s) = summary {
            o.writer.write_metadata(s).map_err(&e)?;
        }
        o.writer.finish().map_err(&e)?;
        let mut inner = o.writer.into_inner();
        std::io::Write::flush(&mut inner).map_err(|source| RecordError::Io {
            path: o.path.display().to_string(),
            source,
        })?;
        self.files.push(o.path);
        Ok(())
    }

    /// Drop the current file after a write error (what reached the disk
    /// stays readable up to its last whole chunk).
    pub(super) fn abandon(&mut self) {
        if let Some(o) = self.open.take() {
            let path = o.path.clone();
            // Dropping the writer tries to finish the file; its errors
            // are the ones already reported.
            drop(o);
            self.files.push(path);
        }
    }
}
