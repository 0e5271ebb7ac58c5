//! The live view's wire side, sans-IO: the Foxglove WebSocket protocol (`foxglove.websocket.v1`,
//! also offered by current Foxglove apps as `foxglove.sdk.v1`) as pure encode and parse
//! functions ([`protocol`]), one client's subscriptions ([`session`]), the channels served
//! ([`LiveChannel`]: the flight record's channels and the link status) and the status message
//! ([`LinkStatus`]). The sockets, the tasks and the publisher thread are in
//! `crate::daemon::live`; nothing here does I/O or reads a clock.

pub mod protocol;
pub mod session;
mod status;

pub use session::{Reply, Session};
pub use status::{LinkStatus, STATUS_SCHEMA_NAME};

use crate::record::{Channel, ChannelDef};

/// Topic of the link-status channel (JSON [`LinkStatus`]).
pub const STATUS_TOPIC: &str = "/morphoplan/status";

/// A channel the live view serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LiveChannel {
    /// A channel of the flight record, with the very messages the recorder writes.
    Record(Channel),
    /// The link's status ([`LinkStatus`], JSON), about once per planner cycle.
    Status,
}

impl LiveChannel {
    /// How many channels are served.
    pub const COUNT: usize = Channel::ALL.len() + 1;

    /// Every channel, in the order of their ids.
    pub fn all() -> impl Iterator<Item = LiveChannel> {
        Channel::ALL
            .into_iter()
            .map(LiveChannel::Record)
            .chain(std::iter::once(LiveChannel::Status))
    }

    /// Its index in [`Self::all`], 0-based.
    pub fn index(self) -> usize {
        match self {
            LiveChannel::Record(c) => Channel::ALL.iter().position(|x| *x == c).unwrap_or(0),
            LiveChannel::Status => Channel::ALL.len(),
        }
    }

    /// The channel id advertised to clients: stable for a build, 1-based.
    pub fn id(self) -> u32 {
        // COUNT is 13: the cast cannot truncate.
        self.index() as u32 + 1
    }

    /// The channel with advertised id `id`, if any.
    pub fn from_id(id: u32) -> Option<Self> {
        let i = usize::try_from(id).ok()?.checked_sub(1)?;
        Self::all().nth(i)
    }

    /// Topic, schema name and encodings.
    pub fn def(self) -> ChannelDef {
        match self {
            LiveChannel::Record(c) => c.def(),
            LiveChannel::Status => ChannelDef {
                topic: STATUS_TOPIC,
                schema_name: STATUS_SCHEMA_NAME,
                schema_encoding: "jsonschema",
                message_encoding: "json",
            },
        }
    }

    /// The schema text in the channel's schema encoding.
    pub fn schema(self) -> String {
        match self {
            LiveChannel::Record(c) => c.schema(),
            LiveChannel::Status => status::schema(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_and_are_dense_from_one() {
        let ids: Vec<u32> = LiveChannel::all().map(LiveChannel::id).collect();
        assert_eq!(ids, (1..=LiveChannel::COUNT as u32).collect::<Vec<_>>());
        for c in LiveChannel::all() {
            assert_eq!(LiveChannel::from_id(c.id()), Some(c));
        }
        assert_eq!(LiveChannel::from_id(0), None);
        assert_eq!(LiveChannel::from_id(LiveChannel::COUNT as u32 + 1), None);
        assert_eq!(LiveChannel::from_id(u32::MAX), None);
    }

    #[test]
    fn the_status_topic_is_new_and_its_schema_names_itself() {
        assert!(Channel::ALL.iter().all(|c| c.def().topic != STATUS_TOPIC));
        let v: serde_json::Value = serde_json::from_str(&LiveChannel::Status.schema()).unwrap();
        assert_eq!(v["title"], STATUS_SCHEMA_NAME);
    }
}
