//! One client's subscriptions: its text messages in, the subscription to address each
//! channel's messages to, and the status replies that say why a request was not followed
//! (the connection goes on whatever the client sends).

use super::protocol::{self, ClientOp, Level, Subscription};
use super::LiveChannel;

/// A status reply to the client.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reply {
    /// How serious.
    pub level: Level,
    /// Why the request was not followed, for the client's user.
    pub message: String,
}

impl Reply {
    fn warning(message: String) -> Self {
        Self {
            level: Level::Warning,
            message,
        }
    }

    /// The `status` message text.
    pub fn to_json(&self) -> String {
        protocol::status(self.level, &self.message)
    }
}

/// A client's subscriptions: at most one per channel (the protocol's rule).
#[derive(Debug, Clone, Default)]
pub struct Session {
    /// The subscription id of each channel, by [`LiveChannel::index`].
    by_channel: [Option<u32>; LiveChannel::COUNT],
}

impl Session {
    /// A client that subscribes to nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The client's subscription id for `c`, if it subscribed.
    pub fn subscription(&self, c: LiveChannel) -> Option<u32> {
        self.by_channel[c.index()]
    }

    /// How many channels the client subscribes to.
    pub fn subscribed(&self) -> usize {
        self.by_channel.iter().flatten().count()
    }

    /// Applies a text message; returns the replies (none when every request was followed).
    pub fn handle_text(&mut self, text: &str) -> Vec<Reply> {
        match protocol::parse_client(text) {
            Ok(ClientOp::Subscribe(subs)) => {
                subs.iter().filter_map(|s| self.subscribe(s)).collect()
            }
            Ok(ClientOp::Unsubscribe(ids)) => {
                ids.iter().filter_map(|id| self.unsubscribe(*id)).collect()
            }
            Ok(ClientOp::Unsupported(op)) => vec![Reply::warning(format!(
                "op \"{op}\" is not supported: this server only streams (no capabilities)"
            ))],
            Err(e) => vec![Reply::warning(format!("ignored a client message: {e}"))],
        }
    }

    /// The reply to a binary message: clients may not publish here.
    pub fn handle_binary(&self, len: usize) -> Reply {
        Reply {
            level: Level::Error,
            message: format!(
                "ignored a {len}-byte binary message: client publishing is not supported"
            ),
        }
    }

    fn subscribe(&mut self, s: &Subscription) -> Option<Reply> {
        let Some(c) = LiveChannel::from_id(s.channel_id) else {
            return Some(Reply::warning(format!(
                "subscribe {}: no channel with id {}",
                s.id, s.channel_id
            )));
        };
        if let Some(id) = self.by_channel[c.index()] {
            return Some(Reply::warning(format!(
                "subscribe {}: channel {} ({}) is already subscribed as {id}",
                s.id,
                s.channel_id,
                c.def().topic
            )));
        }
        if self.by_channel.contains(&Some(s.id)) {
            return Some(Reply::warning(format!(
                "subscribe {}: that subscription id is in use",
                s.id
            )));
        }
        self.by_channel[c.index()] = Some(s.id);
        None
    }

    fn unsubscribe(&mut self, id: u32) -> Option<Reply> {
        match self.by_channel.iter_mut().find(|x| **x == Some(id)) {
            Some(slot) => {
                *slot = None;
                None
            }
            None => Some(Reply::warning(format!(
                "unsubscribe: no subscription with id {id}"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Channel;

    fn sub(pairs: &[(u32, u32)]) -> String {
        let list: Vec<String> = pairs
            .iter()
            .map(|(id, ch)| format!(r#"{{"id":{id},"channelId":{ch}}}"#))
            .collect();
        format!(
            r#"{{"op":"subscribe","subscriptions":[{}]}}"#,
            list.join(",")
        )
    }

    #[test]
    fn subscribe_then_unsubscribe() {
        // GIVEN a new session
        let mut s = Session::new();
        let scan = LiveChannel::Record(Channel::LaserScan);
        // WHEN the client subscribes id 9 to the LaserScan channel and 10 to status
        let r = s.handle_text(&sub(&[(9, scan.id()), (10, LiveChannel::Status.id())]));
        // THEN both are followed and addressed by their ids
        assert!(r.is_empty(), "{r:?}");
        assert_eq!(s.subscription(scan), Some(9));
        assert_eq!(s.subscription(LiveChannel::Status), Some(10));
        assert_eq!(s.subscribed(), 2);
        // WHEN it unsubscribes 9, THEN the scan is no longer sent and id 9 may be reused
        assert!(s
            .handle_text(r#"{"op":"unsubscribe","subscriptionIds":[9]}"#)
            .is_empty());
        assert_eq!(s.subscription(scan), None);
        assert!(s.handle_text(&sub(&[(9, scan.id())])).is_empty());
    }

    #[test]
    fn bad_requests_get_a_warning_and_change_nothing() {
        let mut s = Session::new();
        let plan = LiveChannel::Record(Channel::PlanPoses);
        assert!(s.handle_text(&sub(&[(1, plan.id())])).is_empty());
        let cases = [
            (sub(&[(2, 999)]), "no channel with id 999"),
            (sub(&[(3, plan.id())]), "already subscribed as 1"),
            (sub(&[(1, LiveChannel::Status.id())]), "id is in use"),
            (
                r#"{"op":"unsubscribe","subscriptionIds":[77]}"#.into(),
                "no subscription with id 77",
            ),
            (
                r#"{"op":"advertise","channels":[]}"#.into(),
                "\"advertise\" is not supported",
            ),
            ("{".into(), "ignored a client message: not a JSON object"),
        ];
        for (text, want) in cases {
            let r = s.handle_text(&text);
            assert_eq!(r.len(), 1, "{text}: {r:?}");
            assert_eq!(r[0].level, Level::Warning);
            assert!(r[0].message.contains(want), "{text}: {}", r[0].message);
        }
        assert_eq!(s.subscription(plan), Some(1));
        assert_eq!(s.subscribed(), 1);
        let b = s.handle_binary(5);
        assert_eq!(b.level, Level::Error);
        assert!(b.to_json().contains("client publishing is not supported"));
    }
}
