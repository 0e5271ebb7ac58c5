//! Periodic sends and bounded command retries, on the caller's clock.

use mavlink::dialects::common::MavCmd;

/// A periodic send: next due time.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Every {
    pub next_s: f64,
}

impl Every {
    /// Due at `t_s`? Advances by `period`, without bursts after a gap.
    pub fn due(&mut self, t_s: f64, period_s: f64) -> bool {
        if t_s + 1e-9 < self.next_s {
            return false;
        }
        self.next_s += period_s;
        if self.next_s <= t_s {
            self.next_s = t_s + period_s;
        }
        true
    }
}

/// What a retry turn decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Turn {
    /// Nothing to send now.
    Wait,
    /// Send attempt number `n` (1-based).
    Send(u32),
    /// Every attempt was used and none was confirmed.
    GiveUp(u32),
}

/// One command sent until confirmed, at most `max` times.
#[derive(Debug, Clone)]
pub(super) struct Retry {
    pub command: Option<MavCmd>,
    attempts: u32,
    max: u32,
    every: Every,
}

/// An accepted command gets this long for the 1 Hz HEARTBEAT to confirm it.
const CONFIRM_S: f64 = 1.5;

impl Retry {
    pub fn new(max: u32) -> Self {
        Self {
            command: None,
            attempts: 0,
            max: max.max(1),
            every: Every::default(),
        }
    }

    /// Starts sending `command` at `t_s`.
    pub fn start(&mut self, command: MavCmd, t_s: f64) {
        self.command = Some(command);
        self.attempts = 0;
        self.every.next_s = t_s;
    }

    pub fn stop(&mut self) {
        self.command = None;
    }

    /// The autopilot accepted the command: wait for the HEARTBEAT before resending.
    pub fn accepted(&mut self, t_s: f64, retry_s: f64) {
        self.every.next_s = self.every.next_s.max(t_s + retry_s.max(CONFIRM_S));
    }

    /// What to do at `t_s`.
    pub fn turn(&mut self, t_s: f64, retry_s: f64) -> Turn {
        if self.command.is_none() || !self.every.due(t_s, retry_s) {
            return Turn::Wait;
        }
        if self.attempts >= self.max {
            self.command = None;
            return Turn::GiveUp(self.attempts);
        }
        self.attempts += 1;
        Turn::Send(self.attempts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The times in `ts` at which `f` said yes.
    fn yes_at(ts: &[f64], mut f: impl FnMut(f64) -> bool) -> Vec<f64> {
        ts.iter().copied().filter(|&t| f(t)).collect()
    }

    #[test]
    fn after_a_gap_a_periodic_send_resumes_its_period_without_a_burst() {
        // GIVEN a 0.5 s period polled every 0.1 s, then nothing for 4 s
        let mut e = Every::default();
        let mut ts: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        ts.extend((0..=10).map(|k| 5.0 + k as f64 * 0.1));
        // THEN it sends on the period, once when polling resumes, and a period after that
        let got = yes_at(&ts, |t| e.due(t, 0.5));
        let want = [0.0, 0.5, 1.0, 5.0, 5.5, 6.0];
        assert_eq!(got.len(), want.len(), "{got:?}");
        assert!(
            got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-9),
            "{got:?}"
        );
    }

    #[test]
    fn an_accepted_command_waits_for_the_heartbeat_before_it_is_sent_again() {
        // GIVEN an ARM sent at 0, retried every 0.5 s, and accepted at 0.1
        let mut r = Retry::new(5);
        r.start(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 0.0);
        assert_eq!(r.turn(0.0, 0.5), Turn::Send(1));
        r.accepted(0.1, 0.5);
        // THEN nothing is sent until the HEARTBEAT had CONFIRM_S to show it
        let ts: Vec<f64> = (1..=20).map(|k| k as f64 * 0.1).collect();
        let sent = yes_at(&ts, |t| r.turn(t, 0.5) != Turn::Wait);
        assert!((sent[0] - (0.1 + CONFIRM_S)).abs() < 1e-9, "{sent:?}");
    }

    #[test]
    fn a_command_is_sent_max_times_then_given_up() {
        // GIVEN 3 tries every 0.5 s from t 0 THEN sends at 0, 0.5, 1.0 and gives up at 1.5.
        let mut r = Retry::new(3);
        r.start(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 0.0);
        let turns: Vec<(f64, Turn)> = (0..40)
            .map(|k| k as f64 * 0.05)
            .map(|t| (t, r.turn(t, 0.5)))
            .filter(|(_, x)| *x != Turn::Wait)
            .collect();
        let want = [
            (0.0, Turn::Send(1)),
            (0.5, Turn::Send(2)),
            (1.0, Turn::Send(3)),
            (1.5, Turn::GiveUp(3)),
        ];
        assert_eq!(turns.len(), want.len(), "{turns:?}");
        for ((t, x), (wt, wx)) in turns.iter().zip(want) {
            assert!((t - wt).abs() < 1e-9 && *x == wx, "{turns:?}");
        }
    }
}
