//! The Foxglove WebSocket protocol v1, server side, as pure functions: the handshake's
//! subprotocol choice, the JSON messages the server sends (`serverInfo`, `advertise`,
//! `status`), the binary Message Data frame, and the client's JSON operations parsed into
//! [`ClientOp`]. Field names and opcodes follow the protocol's published specification
//! (foxglove/ws-protocol, docs/spec.md); integers in binary frames are little-endian.
//!
//! Current Foxglove apps offer the same protocol under the name `foxglove.sdk.v1`, older ones
//! and Lichtblick under `foxglove.websocket.v1`; both are answered.

use super::LiveChannel;
use serde::Deserialize;
use serde_json::{json, Value};

/// The subprotocol names this server speaks, all the same protocol v1.
pub const SUBPROTOCOLS: [&str; 2] = ["foxglove.websocket.v1", "foxglove.sdk.v1"];

/// Opcode of a server Message Data frame.
pub const MESSAGE_DATA: u8 = 0x01;

/// Bytes before the payload in a Message Data frame: opcode, subscription id, log time.
pub const MESSAGE_DATA_HEADER: usize = 1 + 4 + 8;

/// The subprotocol to answer a client that offered `offered` (each item one
/// `Sec-WebSocket-Protocol` header value, a comma-separated list): the first the client lists
/// that this server speaks, or None (the handshake is then refused).
pub fn select_subprotocol<'a>(offered: impl IntoIterator<Item = &'a str>) -> Option<&'static str> {
    offered
        .into_iter()
        .flat_map(|h| h.split(','))
        .find_map(|name| SUBPROTOCOLS.iter().find(|s| **s == name.trim()).copied())
}

/// `serverInfo`: the first message to a client. No optional capability is offered: the
/// client may only subscribe and unsubscribe.
pub fn server_info(name: &str, session_id: &str) -> String {
    json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "metadata": {},
        "sessionId": session_id,
    })
    .to_string()
}

/// `advertise` of `channels`: id, topic, message encoding, schema name, schema text and
/// schema encoding of each.
pub fn advertise(channels: impl IntoIterator<Item = LiveChannel>) -> String {
    let list: Vec<Value> = channels
        .into_iter()
        .map(|c| {
            let d = c.def();
            json!({
                "id": c.id(),
                "topic": d.topic,
                "encoding": d.message_encoding,
                "schemaName": d.schema_name,
                "schema": c.schema(),
                "schemaEncoding": d.schema_encoding,
            })
        })
        .collect();
    json!({"op": "advertise", "channels": list}).to_string()
}

/// Severity of a `status` message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// For information.
    Info = 0,
    /// A request was not followed; the connection goes on.
    Warning = 1,
    /// Something the client sent cannot be used at all.
    Error = 2,
}

/// `status`: a note for the client's user (here: why a request was not followed).
pub fn status(level: Level, message: &str) -> String {
    json!({"op": "status", "level": level as u8, "message": message}).to_string()
}

/// A Message Data frame: opcode 0x01, the client's `subscription_id` (u32), the log time in
/// nanoseconds (u64), then the payload in the channel's encoding.
pub fn message_data(subscription_id: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(MESSAGE_DATA_HEADER + payload.len());
    out.push(MESSAGE_DATA);
    out.extend_from_slice(&subscription_id.to_le_bytes());
    out.extend_from_slice(&log_time_ns.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// Time `t_s` (s since the run's epoch, as in the flight record) in whole nanoseconds;
/// negative and non-finite times are 0.
pub fn log_time_ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        // Saturating: f64 → u64 `as` clamps at u64::MAX.
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

/// One subscription a client asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Subscription {
    /// Chosen by the client, unique among its active subscriptions.
    pub id: u32,
    /// An advertised channel id.
    pub channel_id: u32,
}

/// A client operation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientOp {
    /// `subscribe`: start sending these channels, addressed by these ids.
    Subscribe(Vec<Subscription>),
    /// `unsubscribe`: stop these subscription ids.
    Unsubscribe(Vec<u32>),
    /// A well-formed operation of the protocol this server does not offer (client publishing,
    /// parameters, services …): named, to answer with a status.
    Unsupported(String),
}

/// Why a client's text message was not an operation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// The text does not parse as JSON (the parser's message).
    #[error("not a JSON object: {0}")]
    NotJson(String),
    /// A JSON value without a string `op` field.
    #[error("no string \"op\" field")]
    NoOp,
    /// An operation whose fields do not fit the protocol.
    #[error("{op}: {what}")]
    Malformed {
        /// The operation.
        op: String,
        /// What does not fit (the parser's message).
        what: String,
    },
}

#[derive(Deserialize)]
struct SubscribeMsg {
    subscriptions: Vec<Subscription>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct UnsubscribeMsg {
    subscription_ids: Vec<u32>,
}

/// Parses a client's text message.
///
/// # Errors
/// [`ProtocolError`] naming what is wrong: not JSON, no `op`, or a `subscribe` /
/// `unsubscribe` whose fields do not fit the protocol.
pub fn parse_client(text: &str) -> Result<ClientOp, ProtocolError> {
    let v: Value = serde_json::from_str(text).map_err(|e| ProtocolError::NotJson(e.to_string()))?;
    let op = v
        .get("op")
        .and_then(Value::as_str)
        .ok_or(ProtocolError::NoOp)?
        .to_string();
    let malformed = |e: serde_json::Error| ProtocolError::Malformed {
        op: op.clone(),
        what: e.to_string(),
    };
    match op.as_str() {
        "subscribe" => Ok(ClientOp::Subscribe(
            SubscribeMsg::deserialize(&v)
                .map_err(malformed)?
                .subscriptions,
        )),
        "unsubscribe" => Ok(ClientOp::Unsubscribe(
            UnsubscribeMsg::deserialize(&v)
                .map_err(malformed)?
                .subscription_ids,
        )),
        _ => Ok(ClientOp::Unsupported(op)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Channel;

    #[test]
    fn message_data_frame_bytes() {
        // GIVEN subscription 7, log time 1.5 s, payload "{}"
        // WHEN framed
        let f = message_data(7, log_time_ns(1.5), b"{}");
        // THEN opcode 1, u32 7 LE, u64 1_500_000_000 = 0x59682F00 LE, then the payload.
        assert_eq!(
            f,
            [
                0x01, 0x07, 0x00, 0x00, 0x00, 0x00, 0x2f, 0x68, 0x59, 0x00, 0x00, 0x00, 0x00, b'{',
                b'}'
            ]
        );
        assert_eq!(f.len(), MESSAGE_DATA_HEADER + 2);
    }

    #[test]
    fn log_times_clamp_at_zero() {
        assert_eq!(log_time_ns(-1.0), 0);
        assert_eq!(log_time_ns(f64::NAN), 0);
        assert_eq!(log_time_ns(f64::INFINITY), 0);
        assert_eq!(log_time_ns(2.0e-9), 2);
    }

    #[test]
    fn either_name_of_protocol_v1_is_chosen_in_the_clients_order() {
        assert_eq!(
            select_subprotocol(["foxglove.websocket.v1"]),
            Some("foxglove.websocket.v1")
        );
        assert_eq!(
            select_subprotocol(["x, foxglove.sdk.v1 ,foxglove.websocket.v1"]),
            Some("foxglove.sdk.v1")
        );
        assert_eq!(
            select_subprotocol(["chat", "foxglove.websocket.v1"]),
            Some("foxglove.websocket.v1")
        );
        assert_eq!(select_subprotocol(["foxglove.sdk.v1.1"]), None);
        assert_eq!(select_subprotocol([""]), None);
        assert_eq!(select_subprotocol(Vec::<&str>::new()), None);
    }

    #[test]
    fn advertise_lists_every_channel_with_schema_and_encodings() {
        let v: Value = serde_json::from_str(&advertise(LiveChannel::all())).unwrap();
        assert_eq!(v["op"], "advertise");
        let chans = v["channels"].as_array().unwrap();
        assert_eq!(chans.len(), LiveChannel::COUNT);
        let scan = chans
            .iter()
            .find(|c| c["topic"] == "/foxglove/scan")
            .unwrap();
        assert_eq!(scan["id"], LiveChannel::Record(Channel::LaserScan).id());
        assert_eq!(scan["encoding"], "json");
        assert_eq!(scan["schemaName"], "foxglove.LaserScan");
        assert_eq!(scan["schemaEncoding"], "jsonschema");
        let schema: Value = serde_json::from_str(scan["schema"].as_str().unwrap()).unwrap();
        assert_eq!(schema["title"], "foxglove.LaserScan");
        let ros = chans.iter().find(|c| c["topic"] == "/scan").unwrap();
        assert_eq!(
            (&ros["encoding"], &ros["schemaEncoding"]),
            (&json!("cdr"), &json!("ros2msg"))
        );
    }

    #[test]
    fn server_info_and_status_shapes() {
        let v: Value = serde_json::from_str(&server_info("morphoplan", "42")).unwrap();
        assert_eq!(v["op"], "serverInfo");
        assert_eq!(v["capabilities"], json!([]));
        assert_eq!(v["sessionId"], "42");
        let s: Value = serde_json::from_str(&status(Level::Warning, "no")).unwrap();
        assert_eq!(s, json!({"op": "status", "level": 1, "message": "no"}));
    }

    #[test]
    fn client_operations_parse() {
        let sub =
            r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]}"#;
        assert_eq!(
            parse_client(sub),
            Ok(ClientOp::Subscribe(vec![
                Subscription {
                    id: 0,
                    channel_id: 3
                },
                Subscription {
                    id: 1,
                    channel_id: 5
                }
            ]))
        );
        assert_eq!(
            parse_client(r#"{"op":"unsubscribe","subscriptionIds":[0,1]}"#),
            Ok(ClientOp::Unsubscribe(vec![0, 1]))
        );
        assert_eq!(
            parse_client(r#"{"op":"getParameters","parameterNames":[]}"#),
            Ok(ClientOp::Unsupported("getParameters".into()))
        );
    }

    #[test]
    fn malformed_client_messages_are_errors_naming_the_fault() {
        assert!(matches!(
            parse_client("nope"),
            Err(ProtocolError::NotJson(_))
        ));
        assert!(matches!(parse_client("[1]"), Err(ProtocolError::NoOp)));
        assert!(matches!(
            parse_client(r#"{"op":3}"#),
            Err(ProtocolError::NoOp)
        ));
        for bad in [
            r#"{"op":"subscribe"}"#,
            r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]}"#,
            r#"{"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]}"#,
            r#"{"op":"unsubscribe","subscriptionIds":"all"}"#,
        ] {
            match parse_client(bad) {
                Err(ProtocolError::Malformed { op, .. }) => assert!(bad.contains(&op)),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }
}
