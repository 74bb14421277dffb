//! Reading a recording back, also one cut short (`kill -9`, a full disk):
//! every message of the whole chunks before the cut.

use super::wire::{Wire, from_bytes};
use super::{RecordError, topic};
use mcap::read::Options;
use mcap::records::Record;
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A recorded message: the recorder's receive time and the sample.
#[derive(Debug, Clone, Copy)]
pub struct Recorded<T> {
    /// Receive time of the recorder (MCAP log time), ns.
    pub log_time: u64,
    /// The sample.
    pub msg: T,
}

/// What one file held.
#[derive(Debug, Clone, Default)]
pub struct RecordingFile {
    /// The file.
    pub path: PathBuf,
    /// Whether it ended before its summary (cut short): its messages are
    /// those of the whole chunks before the cut.
    pub truncated: bool,
    /// Messages read.
    pub messages: u64,
    /// Messages of a topic not of the contract, or of the wrong size.
    pub foreign: u64,
}

/// One recording (one file, or the files of a rotated series in order).
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The files, in order.
    pub files: Vec<RecordingFile>,
    /// The metadata records of the first file, by name (`ssm.config`, …).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The `ssm.summary` record of each file closed normally.
    pub summaries: Vec<BTreeMap<String, String>>,
    /// Robot states, in the order received.
    pub robot: Vec<Recorded<RobotState>>,
    /// Path messages.
    pub path: Vec<Recorded<PathMessage>>,
    /// Human samples.
    pub human: Vec<Recorded<HumanState>>,
    /// Commands.
    pub command: Vec<Recorded<SafetyCommand>>,
}

fn push<T: Wire>(v: &mut Vec<Recorded<T>>, log_time: u64, data: &[u8]) -> bool {
    match from_bytes::<T>(data) {
        Some(msg) => {
            v.push(Recorded { log_time, msg });
            true
        }
        None => false,
    }
}

impl Recording {
    /// Read `paths` (one recording, in order).
    ///
    /// # Errors
    ///
    /// [`RecordError::Io`] if a file cannot be read,
    /// [`RecordError::Mcap`] if it is not an MCAP file at all.
    pub fn read(paths: &[PathBuf]) -> Result<Self, RecordError> {
        let mut rec = Self::default();
        for (i, p) in paths.iter().enumerate() {
            rec.read_one(p, i == 0)?;
        }
        Ok(rec)
    }

    /// The value of `key` in the metadata record `name`.
    pub fn meta(&self, name: &str, key: &str) -> Option<&str> {
        self.metadata.get(name)?.get(key).map(String::as_str)
    }

    fn read_one(&mut self, path: &Path, first: bool) -> Result<(), RecordError> {
        let buf = std::fs::read(path).map_err(|source| RecordError::Io {
            path: path.display().to_string(),
            source,
        })?;
        // Every MCAP file starts with its magic: anything else (a README, a
        // truncated download) is said to be no recording at all.
        const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
        if !buf.starts_with(MCAP_MAGIC) {
            return Err(RecordError::Content(format!(
                "{} is not an MCAP file (it does not start with the MCAP magic): give a \
                 recording of `ssm record` / `ssmd record`",
                path.display()
            )));
        }
        let mcap_err = |source| RecordError::Mcap {
            path: path.display().to_string(),
            source,
        };
        let mut file = RecordingFile {
            path: path.to_path_buf(),
            ..Default::default()
        };
        // Metadata: the records outside chunks, up to the first damage.
        let mut complete = false;
        for r in mcap::read::LinearReader::new_with_options(&buf, Options::IgnoreEndMagic.into())
            .map_err(mcap_err)?
        {
            match r {
                Ok(Record::Metadata(m)) => {
                    if m.name == super::meta::SUMMARY {
                        self.summaries.push(m.metadata);
                    } else if first {
                        self.metadata.entry(m.name).or_insert(m.metadata);
                    }
                }
                Ok(Record::DataEnd(_)) => complete = true,
                Ok(_) => {}
                Err(_) => break,
            }
        }
        file.truncated = !complete;
        let (robot, path_t, human, command) = (
            topic(RobotState::BASE),
            topic(PathMessage::BASE),
            topic(HumanState::BASE),
            topic(SafetyCommand::BASE),
        );
        for m in mcap::MessageStream::new_with_options(&buf, Options::IgnoreEndMagic.into())
            .map_err(mcap_err)?
        {
            // A cut-short file ends in a damaged record: stop there.
            let Ok(m) = m else { break };
            let t = m.channel.topic.as_str();
            // A message of another contract version: its layout is not
            // this build's (said in words, not as "foreign" bytes).
            let expected = [
                (robot.as_str(), RobotState::TYPE_NAME),
                (path_t.as_str(), PathMessage::TYPE_NAME),
                (human.as_str(), HumanState::TYPE_NAME),
                (command.as_str(), SafetyCommand::TYPE_NAME),
            ];
            if let Some((_, want)) = expected.iter().find(|(topic, _)| *topic == t)
                && let Some(schema) = &m.channel.schema
                && schema.name != *want
            {
                return Err(RecordError::Content(format!(
                    "{}: channel {t} was recorded as {} but this build reads {want} (contract \
                     version {}): replay it with the ssm build that recorded it",
                    path.display(),
                    schema.name,
                    ssm_shm_types::CONTRACT_VERSION
                )));
            }
            let ok = if t == robot {
                push(&mut self.robot, m.log_time, &m.data)
            } else if t == path_t {
                push(&mut self.path, m.log_time, &m.data)
            } else if t == human {
                push(&mut self.human, m.log_time, &m.data)
            } else if t == command {
                push(&mut self.command, m.log_time, &m.data)
            } else {
                false
            };
            if ok {
                file.messages += 1;
            } else {
                file.foreign += 1;
            }
        }
        self.files.push(file);
        Ok(())
    }
}
