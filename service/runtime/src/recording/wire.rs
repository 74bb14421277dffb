//! The four contract messages as the bytes a recording stores: the
//! `#[repr(C)]` struct exactly as it lay in shared memory (native byte
//! order, little-endian on x86-64 and aarch64), one MCAP message each.
#![allow(unsafe_code)] // byte views of four padding-free plain-data structs, see SAFETY

use iceoryx2::prelude::ZeroCopySend;
use ssm_shm_types::services;
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};
use std::fmt::Debug;

mod sealed {
    pub trait Sealed {}
    impl Sealed for ssm_shm_types::RobotState {}
    impl Sealed for ssm_shm_types::PathMessage {}
    impl Sealed for ssm_shm_types::HumanState {}
    impl Sealed for ssm_shm_types::SafetyCommand {}
}

/// One of the four messages of the contract (implemented for those only).
///
/// Each is `#[repr(C)]`, built of `u32`, `u64` and `f64` fields and arrays
/// with explicit `reserved` padding only (docs/contract.md §3; the layout
/// tables are checked by `shm-types/tests/contract.rs`): every byte is
/// initialised and every bit pattern is a valid value.
pub trait Wire: sealed::Sealed + Copy + Default + Debug + ZeroCopySend + 'static {
    /// Base service name (`ssm/robot_state`, …).
    const BASE: &'static str;
    /// iceoryx2 type name, also the MCAP schema name.
    const TYPE_NAME: &'static str;
    /// The C declaration (the MCAP schema's data).
    const C_DECL: &'static str;
    /// Sequence number (`seq`), or the id for a path message.
    fn seq(&self) -> u64;
    /// `stamp_ns`.
    fn stamp_ns(&self) -> u64;
}

/// The message's bytes (`size_of::<T>()` of them).
pub fn to_bytes<T: Wire>(v: &T) -> &[u8] {
    // SAFETY: `T` is one of the four sealed plain-data structs: no
    // implicit padding (every byte initialised), alignment ≥ 1; the slice
    // borrows `v` and covers exactly its size.
    unsafe { std::slice::from_raw_parts((v as *const T).cast::<u8>(), size_of::<T>()) }
}

/// The message stored in `bytes`, if they are exactly its size.
pub fn from_bytes<T: Wire>(bytes: &[u8]) -> Option<T> {
    if bytes.len() != size_of::<T>() {
        return None;
    }
    // SAFETY: the length is checked; `read_unaligned` needs no alignment;
    // every bit pattern is a valid `T` (integers and floats only).
    Some(unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) })
}

impl Wire for RobotState {
    const BASE: &'static str = services::ROBOT_STATE;
    const TYPE_NAME: &'static str = services::ROBOT_STATE_TYPE;
    const C_DECL: &'static str = "/* ssm::RobotState::v3, 192 B, docs/contract.md §3 */\n\
typedef struct { uint32_t version, mode, dof, reserved; uint64_t seq, stamp_ns, path_id;\n\
  double q[8], qd[8]; double gamma, gamma_dot, gamma_ddot; } RobotState;\n";
    fn seq(&self) -> u64 {
        self.seq
    }
    fn stamp_ns(&self) -> u64 {
        self.stamp_ns
    }
}

impl Wire for PathMessage {
    const BASE: &'static str = services::PATH;
    const TYPE_NAME: &'static str = services::PATH_TYPE;
    const C_DECL: &'static str = "/* ssm::PathMessage::v3, 7224 B, docs/contract.md §3-§5 */\n\
typedef struct { uint32_t n_segments, dof; double breaks[17]; double coeffs[16][8][6]; } JointPath;\n\
typedef struct { uint32_t n_segments, reserved; double breaks[17]; double coeffs[16][6]; } TimingLaw;\n\
typedef struct { uint32_t version, reserved; uint64_t id, stamp_ns; JointPath path; TimingLaw timing; } PathMessage;\n";
    fn seq(&self) -> u64 {
        self.id
    }
    fn stamp_ns(&self) -> u64 {
        self.stamp_ns
    }
}

impl Wire for HumanState {
    const BASE: &'static str = services::HUMAN;
    const TYPE_NAME: &'static str = services::HUMAN_TYPE;
    const C_DECL: &'static str = "/* ssm::HumanState::v3, 920 B, docs/contract.md §3 */\n\
typedef struct { double a[3], b[3]; double radius; } Capsule;\n\
typedef struct { uint32_t version, count; uint64_t seq, stamp_ns; Capsule capsules[16]; } HumanState;\n";
    fn seq(&self) -> u64 {
        self.seq
    }
    fn stamp_ns(&self) -> u64 {
        self.stamp_ns
    }
}

impl Wire for SafetyCommand {
    const BASE: &'static str = services::COMMAND;
    const TYPE_NAME: &'static str = services::COMMAND_TYPE;
    const C_DECL: &'static str = "/* ssm::SafetyCommand::v3, 272 B, docs/contract.md §3 */\n\
typedef struct { uint32_t kind, reserved; double t_star, gamma, gamma_dot, gamma_ddot, t_s;\n\
  double phase[3], jerk[3]; } StopPlan;\n\
typedef struct { uint32_t version, action, reason, plan_valid; uint64_t seq, stamp_ns, state_seq, path_id, human_seq;\n\
  StopPlan plan; double t_wc; double radii[12]; double min_clearance; uint32_t flags, num_radii; } SafetyCommand;\n";
    fn seq(&self) -> u64 {
        self.seq
    }
    fn stamp_ns(&self) -> u64 {
        self.stamp_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_round_trip_bit_for_bit() {
        let cmd = SafetyCommand {
            seq: 7,
            min_clearance: f64::NAN,
            ..Default::default()
        };
        let b = to_bytes(&cmd);
        assert_eq!(b.len(), 272);
        let back: SafetyCommand = from_bytes(b).expect("size");
        assert_eq!(to_bytes(&back), b);
        assert!(from_bytes::<SafetyCommand>(&b[1..]).is_none());
        assert_eq!(to_bytes(&RobotState::default()).len(), 192);
        assert_eq!(to_bytes(&HumanState::default()).len(), 920);
        assert_eq!(to_bytes(&PathMessage::default()).len(), 7224);
    }
}
