//! CDR encoding and decoding of the message structs, as ROS 2 (rmw_fastrtps/cyclonedds)
//! puts them on the wire and `ros2 bag` stores them: the 4-byte encapsulation header
//! `00 01 00 00` (little-endian CDR), then the fields with alignment counted from the byte
//! after that header (the `cdr` crate resets its position after the header).
//!
//! Decoding first walks the data with the type's registered schema (without allocating), so a
//! corrupt length can only produce an error: the `cdr` crate allocates string and byte-block
//! lengths before it checks them against the data.

use crate::error::{FormatsError, Result};
use crate::msgs::RosMessage;
use crate::schema;

/// Encodes `msg` to CDR (little-endian, with the encapsulation header).
pub fn encode<M: RosMessage>(msg: &M) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    encode_into(msg, &mut out)?;
    Ok(out)
}

/// Encodes `msg` into `out`, replacing its contents (reuse one buffer to avoid allocating).
pub fn encode_into<M: RosMessage>(msg: &M, out: &mut Vec<u8>) -> Result<()> {
    out.clear();
    cdr::serialize_into::<_, _, _, cdr::CdrLe>(&mut *out, msg, cdr::Infinite).map_err(|e| {
        FormatsError::Cdr {
            topic: String::new(),
            type_name: M::TYPE_NAME.to_owned(),
            sequence: None,
            reason: e.to_string(),
        }
    })
}

/// Decodes one CDR message of type `M`.
pub fn decode<M: RosMessage>(data: &[u8]) -> Result<M> {
    let err = |reason: String| FormatsError::Cdr {
        topic: String::new(),
        type_name: M::TYPE_NAME.to_owned(),
        sequence: None,
        reason,
    };
    let schema =
        schema::parsed_schema(M::TYPE_NAME).ok_or_else(|| FormatsError::UnknownSchema {
            topic: String::new(),
            type_name: M::TYPE_NAME.to_owned(),
            encoding: schema::SCHEMA_ENCODING.to_owned(),
        })?;
    schema.validate(data).map_err(|e| err(e.to_string()))?;
    cdr::deserialize::<M>(data).map_err(|e| err(e.to_string()))
}

/// [`FormatsError::Cdr`] errors from [`decode`] with the topic and sequence filled in.
pub(crate) fn with_context(e: FormatsError, topic: &str, sequence: u32) -> FormatsError {
    match e {
        FormatsError::Cdr {
            type_name, reason, ..
        } => FormatsError::Cdr {
            topic: topic.to_owned(),
            type_name,
            sequence: Some(sequence),
            reason,
        },
        FormatsError::UnknownSchema {
            type_name,
            encoding,
            ..
        } => FormatsError::UnknownSchema {
            topic: topic.to_owned(),
            type_name,
            encoding,
        },
        other => other,
    }
}
