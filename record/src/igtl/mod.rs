//! OpenIGTLink (PLUS Server, 3D Slicer), without I/O: the 58-byte header of versions 1 and 2,
//! the CRC-64 (ECMA-182) of the body, version 2's extended header and metadata, and the
//! messages a session records (TRANSFORM, POSITION, IMAGE, STATUS). A body size is checked
//! against a limit before anything is allocated. Lengths are as sent (millimetres by the
//! convention of PLUS and Slicer); the recording source ([`source`]) converts them.

pub mod crc64;
pub mod message;
pub mod source;

pub use message::{Content, IgtlError, IgtlReader, ImageContent, Message, MessageHeader};
pub use source::{IgtlConfig, IgtlSource};
