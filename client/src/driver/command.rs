//! Step 1 of the tick, the command intake: the newest command from the
//! service, once. What it then does (a stop plan scheduled, the
//! watchdog's deadline moved) is the state machine's,
//! [`ControllerCore::on_command`](crate::controller::ControllerCore::on_command).

use super::Driver;
use ssm_shm_types::SafetyCommand;

impl Driver {
    /// The newest command if it is not the one handled last (another
    /// `seq`); a failed read counts in the stats and keeps the newest read
    /// before. A fresh command's answer to one of our states closes that
    /// state's round trip.
    pub(super) fn read_command(&mut self, now_ns: u64) -> Option<SafetyCommand> {
        if self.ports.command.update(&mut self.latest).is_err() {
            self.stats.receive_errors += 1;
        }
        let fresh = self
            .latest
            .filter(|c| self.last_cmd.is_none_or(|l| l.seq != c.seq));
        if let Some(cmd) = fresh {
            self.rtt.answered(cmd.state_seq, now_ns);
        }
        fresh
    }
}
