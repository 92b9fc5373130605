//! The Foxglove WebSocket protocol v1 messages the live view uses, sans I/O: the server's
//! `serverInfo`, `advertise` and `status` (JSON text), its Message Data (binary opcode 0x01),
//! and the client's `subscribe` / `unsubscribe`. Channels are advertised with the file's own
//! encoding (`cdr`) and schema (`ros2msg`), so the payloads are the file's bytes.

use serde_json::{Value, json};

use super::frame::{self, Opcode};

/// Binary opcode of Message Data.
pub const MESSAGE_DATA: u8 = 0x01;

/// One advertised channel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Channel id (unique on this server).
    pub id: u32,
    /// Topic.
    pub topic: String,
    /// ROS 2 type, `pkg/msg/Type`.
    pub schema_name: String,
    /// The `ros2msg` schema text (the definition with its dependencies), as in the file.
    pub schema: String,
}

/// `serverInfo`: no optional capabilities (the view only subscribes).
pub fn server_info(name: &str, session_id: &str, metadata: &[(String, String)]) -> String {
    let metadata: serde_json::Map<String, Value> = metadata
        .iter()
        .map(|(k, v)| (k.clone(), Value::String(v.clone())))
        .collect();
    json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "metadata": metadata,
        "sessionId": session_id,
    })
    .to_string()
}

/// `advertise` of `channels`.
pub fn advertise(channels: &[Channel]) -> String {
    let list: Vec<Value> = channels
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "topic": c.topic,
                "encoding": "cdr",
                "schemaName": c.schema_name,
                "schema": c.schema,
                "schemaEncoding": "ros2msg",
            })
        })
        .collect();
    json!({ "op": "advertise", "channels": list }).to_string()
}

/// Status levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// 0.
    Info,
    /// 1.
    Warning,
    /// 2.
    Error,
}

/// `status`.
pub fn status(level: Level, message: &str) -> String {
    let level = match level {
        Level::Info => 0,
        Level::Warning => 1,
        Level::Error => 2,
    };
    json!({ "op": "status", "level": level, "message": message }).to_string()
}

/// The WebSocket frame of one Message Data: opcode, subscription id, receive time, payload.
pub fn message_data_frame(subscription: u32, log_time_nanos: u64, payload: &[u8]) -> Vec<u8> {
    let mut f = frame::header(Opcode::Binary, 13 + payload.len());
    f.reserve(13 + payload.len());
    f.push(MESSAGE_DATA);
    f.extend_from_slice(&subscription.to_le_bytes());
    f.extend_from_slice(&log_time_nanos.to_le_bytes());
    f.extend_from_slice(payload);
    f
}

/// What a client asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientOp {
    /// (subscription id, channel id) pairs.
    Subscribe(Vec<(u32, u32)>),
    /// Subscription ids.
    Unsubscribe(Vec<u32>),
    /// An op this server does not offer (publishing, parameters, services): named in a status.
    Unsupported(String),
}

/// Parses a client's text message.
///
/// # Errors
///
/// Not JSON, no `op`, or a subscribe/unsubscribe without its fields; the text says which.
pub fn parse_client(text: &str) -> Result<ClientOp, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let op = v
        .get("op")
        .and_then(Value::as_str)
        .ok_or("no \"op\" field")?;
    let u32_of = |x: &Value, what: &str| {
        x.as_u64()
            .and_then(|n| u32::try_from(n).ok())
            .ok_or_else(|| format!("{op}: {what} is not a 32-bit unsigned number"))
    };
    match op {
        "subscribe" => {
            let subs = v
                .get("subscriptions")
                .and_then(Value::as_array)
                .ok_or("subscribe: no \"subscriptions\" array")?;
            let mut out = Vec::with_capacity(subs.len());
            for s in subs {
                let id = u32_of(s.get("id").unwrap_or(&Value::Null), "id")?;
                let ch = u32_of(s.get("channelId").unwrap_or(&Value::Null), "channelId")?;
                out.push((id, ch));
            }
            Ok(ClientOp::Subscribe(out))
        }
        "unsubscribe" => {
            let ids = v
                .get("subscriptionIds")
                .and_then(Value::as_array)
                .ok_or("unsubscribe: no \"subscriptionIds\" array")?;
            let ids = ids
                .iter()
                .map(|x| u32_of(x, "a subscription id"))
                .collect::<Result<_, _>>()?;
            Ok(ClientOp::Unsubscribe(ids))
        }
        other => Ok(ClientOp::Unsupported(other.to_owned())),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Tests fail loudly on purpose.

    use super::*;

    #[test]
    fn server_messages_have_the_fields_of_the_spec() {
        let info: Value = serde_json::from_str(&server_info(
            "ctr-record",
            "42",
            &[("out".into(), "s.mcap".into())],
        ))
        .unwrap();
        assert_eq!(info["op"], "serverInfo");
        assert_eq!(info["capabilities"], json!([]));
        assert_eq!(info["metadata"]["out"], "s.mcap");
        assert_eq!(info["sessionId"], "42");
        let ch = Channel {
            id: 3,
            topic: "/ctr/tip_command".into(),
            schema_name: "geometry_msgs/msg/PointStamped".into(),
            schema: "std_msgs/Header header\ngeometry_msgs/Point point\n".into(),
        };
        let adv: Value = serde_json::from_str(&advertise(&[ch])).unwrap();
        let c = &adv["channels"][0];
        assert_eq!(
            (&c["id"], &c["encoding"], &c["schemaEncoding"]),
            (&json!(3), &json!("cdr"), &json!("ros2msg"))
        );
        assert_eq!(c["schemaName"], "geometry_msgs/msg/PointStamped");
        let st: Value = serde_json::from_str(&status(Level::Warning, "slow")).unwrap();
        assert_eq!((&st["level"], &st["message"]), (&json!(1), &json!("slow")));
    }

    #[test]
    fn message_data_is_opcode_subscription_time_payload_little_endian() {
        let f = message_data_frame(0x0102_0304, 0x1122_3344_5566_7788, b"cdr!");
        // Frame header: FIN + binary, 17 bytes.
        assert_eq!(&f[..2], &[0x82, 17]);
        assert_eq!(f[2], 0x01);
        assert_eq!(&f[3..7], &[4, 3, 2, 1]);
        assert_eq!(&f[7..15], &[0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11]);
        assert_eq!(&f[15..], b"cdr!");
    }

    #[test]
    fn client_ops_parse_and_bad_ones_say_why() {
        assert_eq!(
            parse_client(
                r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]}"#
            ),
            Ok(ClientOp::Subscribe(vec![(0, 3), (1, 5)]))
        );
        assert_eq!(
            parse_client(r#"{"op":"unsubscribe","subscriptionIds":[0,1]}"#),
            Ok(ClientOp::Unsubscribe(vec![0, 1]))
        );
        assert_eq!(
            parse_client(r#"{"op":"getParameters","parameterNames":[]}"#),
            Ok(ClientOp::Unsupported("getParameters".into()))
        );
        assert!(parse_client("nope").unwrap_err().contains("not JSON"));
        assert!(parse_client("{}").unwrap_err().contains("op"));
        let neg = parse_client(r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":3}]}"#);
        assert!(neg.unwrap_err().contains("id"));
        assert!(parse_client(r#"{"op":"unsubscribe"}"#).is_err());
    }
}
