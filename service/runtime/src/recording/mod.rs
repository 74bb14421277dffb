//! The flight recorder and its replay: every sample of the four services
//! in an MCAP file, and the pure check re-run on what each recorded
//! check answered.
//!
//! # The recording
//!
//! One MCAP file (or a series `FILE-0001.mcap`, `FILE-0002.mcap`, … when
//! rotating), zstd-compressed chunks, each finished at least every
//! [`RecordOptions::flush`] (0.25 s), so that a recorder killed with
//! `kill -9` leaves a file readable up to its last finished chunk.
//!
//! | MCAP channel (topic) | schema (name, encoding) | message encoding | log time | publish time |
//! |---|---|---|---|---|
//! | `/ssm/robot_state` | `ssm::RobotState::v3`, [`SCHEMA_ENCODING`] | [`MESSAGE_ENCODING`] | receive time of the recorder, ns of `CLOCK_MONOTONIC` | the sample's `stamp_ns` |
//! | `/ssm/path` | `ssm::PathMessage::v3` | the same | the same | the same |
//! | `/ssm/human` | `ssm::HumanState::v3` | the same | the same | the same |
//! | `/ssm/command` | `ssm::SafetyCommand::v3` | the same | the same | the same |
//!
//! A message is the struct's bytes as they were in shared memory
//! ([`wire`]); the schema's data is its C declaration. Metadata records,
//! written before the first message of every file ([`meta`] for the
//! names and keys): `ssm.recording` (program and contract version,
//! prefix, start time, file index), `ssm.config` (the settings' path,
//! text, SHA-256, the `--rate-hz` override), `ssm.model` (the model
//! file's path, text, SHA-256, kind), `ssm.urdf` (for a robot file: its
//! URDF's path, text, SHA-256) and `ssm.channels` (the settings of each
//! channel found and the buffer the recorder got); `ssm.summary` at the
//! end of a file that was closed normally.
//!
//! With the view on (`ssm record --foxglove`, `--live`; `scene`, built
//! with the `view` feature only, which `ssm` turns on and `ssmd` leaves off;
//! docs/foxglove.md), every file also has three channels Foxglove
//! decodes, one message each per command: `/ssm/view/scene`
//! (`foxglove.SceneUpdate`, protobuf), `/ssm/view/tf`
//! (`foxglove.FrameTransforms`, protobuf) and `/ssm/view/check` (JSON);
//! the raw channels above are unchanged, and the replay ignores the rest.
//!
//! This module lives in `ssm_runtime` because recording opens shared
//! memory (only this crate does), and the replay reads the same format;
//! it keeps the `mcap` dependency out of the offline `ssm_lab`. The
//! what-if's pictures (timeline, cell) are drawn by the offline `ssm`
//! command from [`WhatIfRun`]; the runtime draws nothing.

mod capture;
mod error;
pub mod meta;
mod read;
mod replay;
#[cfg(feature = "view")]
pub mod scene;
mod sink;
mod whatif;
pub mod wire;

pub use capture::{
    ChannelSummary, RECORDER_NODE_NAME, RecordOptions, RecordSummary, record, source_metadata,
};
pub use error::RecordError;
pub use read::{Recorded, Recording, RecordingFile};
pub use replay::{
    Mismatch, ReplayOptions, ReplayReport, ReplaySettings, Replayed, replay, replay_with,
};
pub use sink::segment_path;
pub use whatif::{
    CheckPair, Distributions, Episode, EpisodeCounts, ReplayCounts, Spread, StopCounts, TaskTime,
    WhatIfError, WhatIfReport, WhatIfRun, is_moving, is_stop, recorded_stop, run_whatif,
    whatif_report, whatif_stop, write_report,
};
pub use wire::{Wire, from_bytes, to_bytes};

/// Encoding of every schema: a C declaration (docs/contract.md §3).
pub const SCHEMA_ENCODING: &str = "ssm-c-struct";
/// Encoding of every message: the `#[repr(C)]` struct's bytes, native
/// (little-endian) byte order.
pub const MESSAGE_ENCODING: &str = "ssm-c-struct-v2";
/// The MCAP profile of a recording.
pub const PROFILE: &str = "ssm";

/// The MCAP topic of a base service name: `/ssm/robot_state`, …
pub fn topic(base: &str) -> String {
    format!("/{base}")
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    use std::fmt::Write;
    let digest = sha2::Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in digest.iter() {
        let _ = write!(s, "{b:02x}");
    }
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn sha256_of_abc_is_the_standard_one() {
        assert_eq!(
            super::sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
