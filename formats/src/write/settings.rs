//! `WriteSettings` and `ChunkCompression`: how session files are chunked and compressed.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{FormatsError, Result};

/// Chunk compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ChunkCompression {
    /// Uncompressed chunks.
    None,
    /// LZ4 frames.
    Lz4,
    /// Zstandard (the default).
    #[default]
    Zstd,
}

impl ChunkCompression {
    /// The name as in settings files and MCAP chunk records (`none` for uncompressed).
    pub fn name(self) -> &'static str {
        match self {
            ChunkCompression::None => "none",
            ChunkCompression::Lz4 => "lz4",
            ChunkCompression::Zstd => "zstd",
        }
    }

    /// The compression level used: zstd level 1 (most of a session is JPEG, which does not
    /// compress, and level 1 spends the least time finding that out), lz4's default.
    pub(crate) fn level(self) -> u32 {
        match self {
            ChunkCompression::Zstd => 1,
            ChunkCompression::None | ChunkCompression::Lz4 => 0,
        }
    }

    pub(crate) fn to_mcap(self) -> Option<mcap::Compression> {
        match self {
            ChunkCompression::None => None,
            ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
        }
    }
}

impl std::fmt::Display for ChunkCompression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ChunkCompression {
    type Err = FormatsError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "none" => Ok(Self::None),
            "lz4" => Ok(Self::Lz4),
            "zstd" => Ok(Self::Zstd),
            other => Err(FormatsError::BadSetting {
                setting: "compression".into(),
                reason: format!("{other:?} is not one of none, lz4, zstd"),
            }),
        }
    }
}

/// How files are written.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct WriteSettings {
    /// Chunk compression.
    pub compression: ChunkCompression,
    /// Uncompressed size after which a chunk is closed (bytes).
    pub chunk_size_bytes: u64,
}

impl WriteSettings {
    /// The default chunk size, 4 MiB.
    pub const DEFAULT_CHUNK_SIZE: u64 = 4 * 1024 * 1024;
    /// The largest chunk size accepted, 1 GiB.
    pub const MAX_CHUNK_SIZE: u64 = 1024 * 1024 * 1024;

    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if self.chunk_size_bytes == 0 || self.chunk_size_bytes > Self::MAX_CHUNK_SIZE {
            return Err(FormatsError::BadSetting {
                setting: "chunk_size_bytes".into(),
                reason: format!(
                    "{} is not in 1..={} bytes",
                    self.chunk_size_bytes,
                    Self::MAX_CHUNK_SIZE
                ),
            });
        }
        Ok(())
    }
}

impl Default for WriteSettings {
    fn default() -> Self {
        Self {
            compression: ChunkCompression::default(),
            chunk_size_bytes: Self::DEFAULT_CHUNK_SIZE,
        }
    }
}
