//! Writing MCAP in the ROS 2 profile: `ros2msg` schemas, `cdr` messages, QoS metadata,
//! zstd chunks, summary with statistics and indexes. Deterministic: no clock, no thread-count
//! dependent compression, the same calls give the same bytes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use mcap::{Compression, WriteOptions, Writer};
use thiserror::Error;

use super::qos::{QosProfile, offered_qos_yaml};
use crate::msgs::schema;

#[derive(Debug, Error)]
pub enum WriterError {
    #[error("cannot create {path}")]
    Create {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("writing MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("no schema known for {0}")]
    UnknownType(String),
    #[error("cannot start the MCAP writer thread")]
    Thread(#[source] std::io::Error),
    #[error("the MCAP writer thread stopped")]
    ThreadStopped,
}

/// How chunks are compressed (`--compression`, `--compression-level`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChunkCompression {
    #[default]
    Zstd,
    Lz4,
    None,
}

/// The file's write buffer. The mcap writer writes each record of an uncompressed chunk
/// (and each message's 31-byte header) on its own; with std's 8 KiB buffer every message of
/// a few KiB became two system calls. A chunk's end seeks back to its header, which flushes
/// the buffer, so a chunk still reaches the file when it is finished.
const WRITE_BUFFER_BYTES: usize = 1 << 20;

/// The zstd level rosbag2 writes MCAP chunks with unless told otherwise.
pub const ROSBAG2_ZSTD_LEVEL: u32 = 1;

/// The writer's options; the default is rosbag2's compression, zstd at its default level (1),
/// in the mcap crate's 1 MiB chunks (rosbag2's C++ writer uses 768 KiB), compressed on
/// [`default_workers`] threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriterOptions {
    pub compression: ChunkCompression,
    /// 0: the compressor's default.
    pub level: u32,
    /// Largest uncompressed chunk; `None`: the mcap crate's default.
    pub chunk_size: Option<u64>,
    /// Threads that compress full chunks while the next is filled (vendored mcap patch 0001);
    /// 0: compress on the writing thread as messages come. The file is the same bytes for any
    /// number.
    pub workers: usize,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            compression: ChunkCompression::default(),
            level: 0,
            chunk_size: None,
            workers: default_workers(),
        }
    }
}

/// Compression workers unless told otherwise: one per core the process may use, at most 4
/// (a replay fills chunks on one thread; more workers than cores only take turns).
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(4))
}

pub struct Ros2McapWriter {
    w: Writer<BufWriter<File>>,
    sequences: BTreeMap<u16, u32>,
}

impl Ros2McapWriter {
    pub fn create(path: &Path) -> Result<Self, WriterError> {
        Self::create_with(path, &WriterOptions::default())
    }

    /// As [`Self::create`], with chunks of at most `chunk_size` uncompressed bytes (the mcap
    /// crate's default when `None`). A recorder uses small chunks: a killed process loses
    /// at most its last chunk.
    pub fn create_with_chunk_size(
        path: &Path,
        chunk_size: Option<u64>,
    ) -> Result<Self, WriterError> {
        Self::create_with(
            path,
            &WriterOptions {
                chunk_size,
                ..WriterOptions::default()
            },
        )
    }

    pub fn create_with(path: &Path, o: &WriterOptions) -> Result<Self, WriterError> {
        let file = File::create(path).map_err(|source| WriterError::Create {
            path: path.display().to_string(),
            source,
        })?;
        let compression = match o.compression {
            ChunkCompression::Zstd => Some(Compression::Zstd),
            ChunkCompression::Lz4 => Some(Compression::Lz4),
            ChunkCompression::None => None,
        };
        let w = WriteOptions::new()
            .profile("ros2")
            .library(format!("kpe_node {}", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .compression_level(match (o.compression, o.level) {
                // rosbag2's MCAP default: the mcap C++ writer's `CompressionLevel::Default`,
                // zstd level 1 (zstd's own default, 3, costs about twice the time).
                (ChunkCompression::Zstd, 0) => ROSBAG2_ZSTD_LEVEL,
                (_, level) => level,
            })
            // Single-threaded zstd: output independent of the machine's core count. The
            // workers compress whole chunks instead, with the same bytes for any count.
            .compression_threads(0)
            .compression_workers(o.workers)
            .chunk_size(o.chunk_size.or(Some(WriteOptions::DEFAULT_CHUNK_SIZE)))
            .create(BufWriter::with_capacity(WRITE_BUFFER_BYTES, file))?;
        Ok(Self {
            w,
            sequences: BTreeMap::new(),
        })
    }

    /// A channel for one of kpe_node's own types (schema from `msgs::schema`).
    pub fn add_channel(
        &mut self,
        topic: &str,
        type_name: &str,
        qos: QosProfile,
    ) -> Result<u16, WriterError> {
        let text = schema::full_definition(type_name)
            .ok_or_else(|| WriterError::UnknownType(type_name.into()))?;
        let schema_id = self.w.add_schema(type_name, "ros2msg", text.as_bytes())?;
        let mut meta = BTreeMap::new();
        meta.insert("offered_qos_profiles".to_string(), offered_qos_yaml(qos));
        Ok(self.w.add_channel(schema_id, topic, "cdr", &meta)?)
    }

    /// A channel copied from an input file (passthrough): same schema, encoding and metadata,
    /// with `offered_qos_profiles` added when the input had none.
    pub fn copy_channel(&mut self, ch: &mcap::Channel<'_>) -> Result<u16, WriterError> {
        let schema_id = match &ch.schema {
            Some(s) => self.w.add_schema(&s.name, &s.encoding, &s.data)?,
            None => 0,
        };
        let mut meta = ch.metadata.clone();
        meta.entry("offered_qos_profiles".to_string())
            .or_insert_with(|| offered_qos_yaml(QosProfile::SENSOR_DATA));
        Ok(self
            .w
            .add_channel(schema_id, &ch.topic, &ch.message_encoding, &meta)?)
    }

    /// Writes one message; sequence numbers count per channel from 0 unless given.
    pub fn write(
        &mut self,
        channel: u16,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), WriterError> {
        let seq = self.sequences.entry(channel).or_insert(0);
        let sequence = *seq;
        *seq = seq.wrapping_add(1);
        self.write_with_sequence(channel, sequence, log_time, publish_time, data)
    }

    pub fn write_with_sequence(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), WriterError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time,
            publish_time,
        };
        Ok(self.w.write_to_known_channel(&header, data)?)
    }

    /// Writes the summary (statistics, indexes) and the footer.
    pub fn finish(mut self) -> Result<(), WriterError> {
        self.w.finish()?;
        Ok(())
    }
}
