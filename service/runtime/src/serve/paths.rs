//! The newest path message and the one before it.

use crate::Input;
use ssm_shm_types::{PathMessage, RobotState};

/// The newest path message and the one before it (of another id).
///
/// The controller publishes a new path before the states that follow it,
/// and the daemon reads the robot state before the path; so a state read
/// in the same check as a newer path may still refer to the previous one,
/// which is kept for exactly that case (not an unknown path).
#[derive(Default)]
pub(super) struct PathPair {
    newest: Option<PathMessage>,
    previous: Option<PathMessage>,
}

impl PathPair {
    pub(super) fn update(
        &mut self,
        input: &Input<PathMessage>,
    ) -> Result<bool, iceoryx2::port::ReceiveError> {
        let mut latest = None;
        let fresh = input.update(&mut latest)?;
        if let Some(p) = latest {
            if self.newest.is_some_and(|n| n.id != p.id) {
                self.previous = self.newest;
            }
            self.newest = Some(p);
        }
        Ok(fresh)
    }

    /// The robot state names a path other than both kept (an unknown one,
    /// or one this reader skipped).
    pub(super) fn behind(&self, robot: Option<&RobotState>) -> bool {
        robot.is_some_and(|r| self.for_robot(Some(r)).is_some_and(|p| p.id != r.path_id))
    }

    /// The path the robot state refers to, else the newest.
    pub(super) fn for_robot(&self, robot: Option<&RobotState>) -> Option<&PathMessage> {
        match (robot, &self.previous) {
            (Some(r), Some(prev))
                if self.newest.is_some_and(|n| n.id != r.path_id) && prev.id == r.path_id =>
            {
                Some(prev)
            }
            _ => self.newest.as_ref(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s_18_state_before_path_switch_gets_previous_path() {
        let msg = |id| PathMessage {
            id,
            ..Default::default()
        };
        let state = |path_id| RobotState {
            path_id,
            ..Default::default()
        };
        let pair = PathPair {
            newest: Some(msg(8)),
            previous: Some(msg(7)),
        };
        assert_eq!(pair.for_robot(Some(&state(7))).map(|p| p.id), Some(7));
        assert_eq!(pair.for_robot(Some(&state(8))).map(|p| p.id), Some(8));
        // An unknown id gets the newest (and the check says unknown_path).
        assert_eq!(pair.for_robot(Some(&state(3))).map(|p| p.id), Some(8));
        assert_eq!(pair.for_robot(None).map(|p| p.id), Some(8));
        assert!(PathPair::default().for_robot(Some(&state(1))).is_none());
        // Read again only for a state on neither.
        assert!(!pair.behind(Some(&state(7))) && !pair.behind(Some(&state(8))));
        assert!(pair.behind(Some(&state(3))));
        assert!(!pair.behind(None) && !PathPair::default().behind(Some(&state(1))));
    }
}
