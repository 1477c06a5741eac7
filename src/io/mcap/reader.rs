//! Reading an input log: one `.mcap` file or a rosbag2 folder (`metadata.yaml` + `.mcap`).
//!
//! Files are streamed from disk message by message, so memory is bounded by the largest record
//! (`limits.max_message_bytes`), not by the file. A file cut short is read as far as it is
//! readable; what stopped the reading is reported, not fatal.

use std::io::Read;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::config::read_text_file;

#[derive(Debug, Error)]
pub enum InputError {
    #[error("cannot read {path}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0} is empty")]
    Empty(String),
    #[error("{0} is not an MCAP file (no MCAP magic at its start)")]
    NotMcap(String),
    #[error("{path}: bad rosbag2 metadata.yaml: {message}")]
    Metadata { path: String, message: String },
    #[error("{0}: rosbag2 folder holds no .mcap file")]
    NoFiles(String),
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Where one file's bytes come from: the disk (streamed), or memory (tests and fuzzing).
#[derive(Debug)]
enum Source {
    Disk,
    Memory(Vec<u8>),
}

/// One MCAP file of an input log.
#[derive(Debug)]
pub struct LogFile {
    pub path: PathBuf,
    /// Size in bytes when opened.
    pub len: u64,
    source: Source,
}

impl LogFile {
    /// A fresh reader from the file's start.
    pub fn reader(&self) -> Result<Box<dyn Read + '_>, InputError> {
        Ok(match &self.source {
            Source::Memory(b) => Box::new(b.as_slice()),
            Source::Disk => {
                Box::new(
                    std::fs::File::open(&self.path).map_err(|source| InputError::Read {
                        path: self.path.display().to_string(),
                        source,
                    })?,
                )
            }
        })
    }

    /// Its messages, in file order, records bounded by `max_record_bytes`.
    pub fn messages(&self, max_record_bytes: usize) -> Result<BoundedMessages<'_>, InputError> {
        Ok(BoundedMessages::new(self.reader()?, max_record_bytes))
    }
}

/// The files of an input log, in playback order.
#[derive(Debug)]
pub struct InputLog {
    pub files: Vec<LogFile>,
    /// The largest record read from any file (`limits.max_message_bytes`).
    pub max_record_bytes: usize,
}

/// How reading went.
#[derive(Debug, Default)]
pub struct ReadOutcome {
    pub messages: u64,
    /// Set when a file stopped being readable before its end (truncated or corrupt).
    pub stopped_early: Option<String>,
}

/// Checks that `path` is a non-empty MCAP file (by its magic) and returns its size.
fn probe(path: &Path) -> Result<u64, InputError> {
    let io = |source| InputError::Read {
        path: path.display().to_string(),
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len();
    if len == 0 {
        return Err(InputError::Empty(path.display().to_string()));
    }
    let mut head = Vec::with_capacity(MAGIC.len());
    (&mut f)
        .take(MAGIC.len() as u64)
        .read_to_end(&mut head)
        .map_err(io)?;
    if head != MAGIC {
        return Err(InputError::NotMcap(path.display().to_string()));
    }
    Ok(len)
}

/// The `relative_file_paths` of a rosbag2 `metadata.yaml`.
fn bag_files(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    let meta_path = dir.join("metadata.yaml");
    let text = read_text_file(&meta_path).map_err(|source| InputError::Read {
        path: meta_path.display().to_string(),
        source,
    })?;
    let bad = |message: String| InputError::Metadata {
        path: dir.display().to_string(),
        message,
    };
    let doc: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let info = doc
        .get("rosbag2_bagfile_information")
        .ok_or_else(|| bad("no rosbag2_bagfile_information".into()))?;
    if let Some(id) = info.get("storage_identifier").and_then(|v| v.as_str())
        && id != "mcap"
    {
        return Err(bad(format!(
            "storage_identifier is {id:?}; only mcap bags are supported"
        )));
    }
    let mut files: Vec<PathBuf> = match info
        .get("relative_file_paths")
        .and_then(|v| v.as_sequence())
    {
        Some(list) => list
            .iter()
            .filter_map(|v| v.as_str())
            .map(|name| {
                // A path naming the bag folder itself (as some versions write) is relative to
                // the folder's parent.
                let p = dir.join(name);
                if p.exists() {
                    p
                } else {
                    dir.join(Path::new(name).file_name().unwrap_or_default())
                }
            })
            .collect(),
        None => Vec::new(),
    };
    if files.is_empty() {
        let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|source| InputError::Read {
                path: dir.display().to_string(),
                source,
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        found.sort();
        files = found;
    }
    if files.is_empty() {
        return Err(InputError::NoFiles(dir.display().to_string()));
    }
    Ok(files)
}

impl InputLog {
    /// Opens a `.mcap` file or a rosbag2 folder; records inside may be up to
    /// `max_record_bytes` long.
    pub fn open(path: &Path, max_record_bytes: usize) -> Result<Self, InputError> {
        let paths = if path.is_dir() {
            bag_files(path)?
        } else {
            vec![path.to_path_buf()]
        };
        let files = paths
            .into_iter()
            .map(|p| {
                probe(&p).map(|len| LogFile {
                    path: p,
                    len,
                    source: Source::Disk,
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            files,
            max_record_bytes,
        })
    }

    /// A log of one file held in memory (tests and fuzzing).
    pub fn from_bytes(name: &str, bytes: Vec<u8>, max_record_bytes: usize) -> Self {
        Self {
            files: vec![LogFile {
                path: name.into(),
                len: bytes.len() as u64,
                source: Source::Memory(bytes),
            }],
            max_record_bytes,
        }
    }

    /// Total size in bytes, for progress.
    pub fn len_bytes(&self) -> u64 {
        self.files.iter().map(|f| f.len).sum()
    }

    /// Every channel that carries a readable message, once each, in order of first use
    /// (a pass over the messages: a log's summary is not trusted as input).
    pub fn channels(&self) -> Vec<std::sync::Arc<mcap::Channel<'_>>> {
        let mut seen = std::collections::BTreeSet::new();
        let mut out = Vec::new();
        for file in &self.files {
            let Ok(messages) = file.messages(self.max_record_bytes) else {
                continue;
            };
            for m in messages.map_while(Result::ok) {
                if seen.insert(m.channel.id) {
                    out.push(m.channel);
                }
            }
        }
        out
    }

    /// Calls `f` for every readable message of every file, in file order. Stops early
    /// (reporting why) at the first unreadable record, or when `f` fails.
    pub fn for_each_message<E>(
        &self,
        mut f: impl FnMut(&mcap::Message<'_>) -> Result<(), E>,
    ) -> Result<ReadOutcome, E> {
        let mut out = ReadOutcome::default();
        for file in &self.files {
            let messages = match file.messages(self.max_record_bytes) {
                Ok(m) => m,
                Err(e) => {
                    out.stopped_early = Some(format!("{e} (after {} messages)", out.messages));
                    break;
                }
            };
            for m in messages {
                match m {
                    Ok(m) => {
                        out.messages += 1;
                        f(&m)?;
                    }
                    Err(e) => {
                        out.stopped_early = Some(format!(
                            "{}: {e} (after {} messages)",
                            file.path.display(),
                            out.messages
                        ));
                        break;
                    }
                }
            }
            if out.stopped_early.is_some() {
                break;
            }
        }
        Ok(out)
    }
}

/// Why a file's messages stopped before its end.
#[derive(Debug, Error)]
pub enum RecordError {
    #[error("a record of {len} bytes is larger than limits.max_message_bytes ({limit})")]
    TooLarge { len: u64, limit: usize },
    #[error(transparent)]
    Mcap(#[from] mcap::McapError),
}

/// Takes a u32-length-prefixed field off the front of `b`, if it fits.
fn take_prefixed<'a>(b: &mut &'a [u8]) -> Option<&'a [u8]> {
    let len = u32::from_le_bytes(b.get(..4)?.try_into().ok()?) as usize;
    let field = b.get(4..4usize.checked_add(len)?)?;
    *b = &b[4 + len..];
    Some(field)
}

/// Whether every length inside a Schema, Channel, Message or Chunk record fits in the record.
/// The mcap crate's parser reserves a string's declared length before reading it (fuzzing found
/// 4 GiB requests from a 300-byte schema record and from a chunk's compression name), so
/// lengths are checked here first.
fn record_fits(op: u8, body: &[u8]) -> bool {
    use mcap::records::op;
    let check = || -> Option<()> {
        match op {
            op::SCHEMA => {
                let mut b = body.get(2..)?;
                take_prefixed(&mut b)?; // name
                take_prefixed(&mut b)?; // encoding
                take_prefixed(&mut b)?; // data
            }
            op::CHANNEL => {
                let mut b = body.get(4..)?;
                take_prefixed(&mut b)?; // topic
                take_prefixed(&mut b)?; // message encoding
                let mut map = take_prefixed(&mut b)?; // metadata, key/value strings
                while !map.is_empty() {
                    take_prefixed(&mut map)?;
                    take_prefixed(&mut map)?;
                }
            }
            op::MESSAGE => {
                body.get(..22)?;
            }
            op::CHUNK => {
                let mut b = body.get(28..)?; // start, end, uncompressed size, crc
                take_prefixed(&mut b)?; // compression
                b.get(..8)?; // compressed size
            }
            _ => {}
        }
        Some(())
    };
    check().is_some()
}

/// The messages of one MCAP file in file order. Top-level records come from the mcap crate's
/// sans-I/O reader, fed from any `Read`, with a record-length limit (`limits.max_message_bytes`);
/// chunks are unpacked here. Every record is checked by [`record_fits`] before it is parsed.
/// Memory is a few times the largest record or chunk, whatever the file's size. The end magic
/// is not required: a file cut short yields what precedes the damage, then one error.
///
/// Why not the crate's own readers: `MessageStream` sets no length limit inside chunks (fuzzing
/// found a 4 EiB request), and the sans-I/O reader's walk through an uncompressed chunk
/// subtracts a record's length from the chunk's without checking it (fuzzing found the
/// overflow panic in a debug build; a release build wraps and reads past the chunk).
pub struct BoundedMessages<'a> {
    reader: mcap::sans_io::LinearReader,
    channels: mcap::read::ChannelAccumulator<'static>,
    source: Box<dyn Read + 'a>,
    limit: usize,
    /// The records of the chunk being read, and where the next one starts.
    chunk: Vec<u8>,
    chunk_pos: usize,
    done: bool,
}

/// What one record contributed.
enum Step {
    Message(mcap::Message<'static>),
    Chunk,
    Continue,
    End,
}

impl<'a> BoundedMessages<'a> {
    pub fn new(source: impl Read + 'a, max_record_bytes: usize) -> Self {
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_emit_chunks(true)
            .with_record_length_limit(max_record_bytes);
        Self {
            reader: mcap::sans_io::LinearReader::new_with_options(options),
            channels: mcap::read::ChannelAccumulator::default(),
            source: Box::new(source),
            limit: max_record_bytes,
            chunk: Vec::new(),
            chunk_pos: 0,
            done: false,
        }
    }

    fn fail(&mut self, e: RecordError) -> Option<Result<mcap::Message<'static>, RecordError>> {
        self.done = true;
        Some(Err(e))
    }

    fn mcap_error(&self, e: mcap::McapError) -> RecordError {
        match e {
            mcap::McapError::RecordTooLarge { len, .. } | mcap::McapError::ChunkTooLarge(len) => {
                RecordError::TooLarge {
                    len,
                    limit: self.limit,
                }
            }
            e => RecordError::Mcap(e),
        }
    }

    /// Fills up to `need` bytes of the reader's buffer from the source; 0 at the end.
    fn fill(&mut self, need: usize) -> std::io::Result<usize> {
        let buf = self.reader.insert(need);
        loop {
            match self.source.read(buf) {
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                r => return r,
            }
        }
    }

    /// The next record inside the current chunk, as `(opcode, body)`.
    fn next_in_chunk(&mut self) -> Option<Result<(u8, std::ops::Range<usize>), RecordError>> {
        let rest = self.chunk.get(self.chunk_pos..).filter(|r| !r.is_empty())?;
        let bad = || Err(RecordError::Mcap(mcap::McapError::UnexpectedEoc));
        let (Some(&opcode), Some(len)) = (rest.first(), rest.get(1..9)) else {
            return Some(bad());
        };
        let len = u64::from_le_bytes(len.try_into().unwrap_or([0xff; 8]));
        let start = self.chunk_pos + 9;
        let end = match usize::try_from(len).ok().and_then(|l| start.checked_add(l)) {
            Some(end) if end <= self.chunk.len() => end,
            _ => return Some(bad()),
        };
        self.chunk_pos = end;
        Some(Ok((opcode, start..end)))
    }
}

/// The records of a chunk (its body as the reader gave it), decompressed into `out` and
/// checked against the chunk's declared size and CRC. Sizes are checked against `limit`
/// before anything is allocated.
fn unpack_chunk(body: &[u8], limit: usize, out: &mut Vec<u8>) -> Result<(), RecordError> {
    let Ok(mcap::records::Record::Chunk { header, data }) =
        mcap::parse_record(mcap::records::op::CHUNK, body)
    else {
        return Err(RecordError::Mcap(mcap::McapError::UnexpectedEoc));
    };
    let size = header.uncompressed_size;
    let size = match usize::try_from(size) {
        Ok(n) if n <= limit => n,
        _ => return Err(RecordError::TooLarge { len: size, limit }),
    };
    out.clear();
    match header.compression.as_str() {
        "" => out.extend_from_slice(&data),
        "zstd" => {
            *out = zstd::bulk::decompress(&data, size).map_err(mcap::McapError::Io)?;
        }
        "lz4" => {
            let decoder = lz4::Decoder::new(&data[..]).map_err(mcap::McapError::Io)?;
            decoder
                .take(size as u64 + 1)
                .read_to_end(out)
                .map_err(mcap::McapError::Io)?;
        }
        other => {
            return Err(RecordError::Mcap(mcap::McapError::UnsupportedCompression(
                other.to_string(),
            )));
        }
    }
    if out.len() != size {
        return Err(RecordError::Mcap(mcap::McapError::UnexpectedEoc));
    }
    if header.uncompressed_crc != 0 {
        let calculated = crc32fast::hash(out);
        if calculated != header.uncompressed_crc {
            return Err(RecordError::Mcap(mcap::McapError::BadChunkCrc {
                saved: header.uncompressed_crc,
                calculated,
            }));
        }
    }
    Ok(())
}

/// One record's effect on the channel table: a message, a chunk to unpack, or nothing.
fn step(
    channels: &mut mcap::read::ChannelAccumulator<'static>,
    opcode: u8,
    data: &[u8],
) -> Result<Step, RecordError> {
    use mcap::records::{Record, op};
    use std::borrow::Cow;
    match opcode {
        op::SCHEMA | op::CHANNEL | op::MESSAGE | op::CHUNK => {}
        // Messages end at the data section; the summary only repeats what came before.
        op::DATA_END => return Ok(Step::End),
        _ => return Ok(Step::Continue),
    }
    if !record_fits(opcode, data) {
        return Err(RecordError::Mcap(mcap::McapError::UnexpectedEof));
    }
    if opcode == op::CHUNK {
        return Ok(Step::Chunk);
    }
    match mcap::parse_record(opcode, data)? {
        Record::Schema { header, data } => {
            channels.add_schema(header, Cow::Owned(data.into_owned()))?;
        }
        Record::Channel(chan) => channels.add_channel(chan)?,
        Record::Message { header, data } => {
            let Some(channel) = channels.get(header.channel_id) else {
                return Err(RecordError::Mcap(mcap::McapError::UnknownChannel(
                    header.sequence,
                    header.channel_id,
                )));
            };
            return Ok(Step::Message(mcap::Message {
                channel,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data: Cow::Owned(data.into_owned()),
            }));
        }
        _ => {}
    }
    Ok(Step::Continue)
}

impl Iterator for BoundedMessages<'_> {
    type Item = Result<mcap::Message<'static>, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::sans_io::LinearReadEvent;
        if self.done {
            return None;
        }
        loop {
            // Records of the current chunk first, then the file's next top-level record.
            let result = match self.next_in_chunk() {
                Some(Err(e)) => Err(e),
                // A chunk inside a chunk is not MCAP.
                Some(Ok((mcap::records::op::CHUNK, _))) => {
                    Err(RecordError::Mcap(mcap::McapError::UnexpectedEoc))
                }
                Some(Ok((opcode, range))) => match self.chunk.get(range) {
                    Some(data) => step(&mut self.channels, opcode, data),
                    None => Err(RecordError::Mcap(mcap::McapError::UnexpectedEoc)),
                },
                None => {
                    let event = match self.reader.next_event()? {
                        Ok(ev) => ev,
                        Err(e) => {
                            let e = self.mcap_error(e);
                            return self.fail(e);
                        }
                    };
                    let (opcode, data) = match event {
                        LinearReadEvent::ReadRequest(need) => {
                            match self.fill(need) {
                                Ok(n) => self.reader.notify_read(n),
                                Err(e) => {
                                    return self.fail(RecordError::Mcap(mcap::McapError::Io(e)));
                                }
                            }
                            continue;
                        }
                        LinearReadEvent::Record { opcode, data } => (opcode, data),
                    };
                    match step(&mut self.channels, opcode, data) {
                        Ok(Step::Chunk) => {
                            self.chunk_pos = 0;
                            unpack_chunk(data, self.limit, &mut self.chunk).map(|()| Step::Continue)
                        }
                        r => r,
                    }
                }
            };
            match result {
                Ok(Step::Message(m)) => return Some(Ok(m)),
                Ok(Step::End) => {
                    self.done = true;
                    return None;
                }
                Ok(Step::Chunk | Step::Continue) => continue,
                Err(e) => return self.fail(e),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::borrow::Cow;
    use std::collections::BTreeMap;

    /// A log of `n` messages on two channels, written by the mcap crate with `compression`
    /// and small chunks (so that there are many).
    fn log(compression: Option<mcap::Compression>, n: u32) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut w = mcap::WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(2048))
            .create(&mut out)
            .expect("writer");
        let schema = w.add_schema("s", "ros2msg", b"int32 x").expect("schema");
        let a = w
            .add_channel(schema, "/a", "cdr", &BTreeMap::new())
            .expect("channel");
        let b = w
            .add_channel(schema, "/b", "cdr", &BTreeMap::new())
            .expect("channel");
        for i in 0..n {
            let header = mcap::records::MessageHeader {
                channel_id: if i.is_multiple_of(3) { b } else { a },
                sequence: i,
                log_time: u64::from(i) * 10,
                publish_time: u64::from(i) * 10,
            };
            let data: Vec<u8> = (0..(i % 97) * 7).map(|k| (k ^ i) as u8).collect();
            w.write_to_known_channel(&header, &data).expect("write");
        }
        w.finish().expect("finish");
        drop(w);
        out.into_inner()
    }

    #[test]
    fn reads_every_message_of_every_compression() {
        for compression in [
            None,
            Some(mcap::Compression::Zstd),
            Some(mcap::Compression::Lz4),
        ] {
            let bytes = log(compression, 500);
            let got: Vec<_> = BoundedMessages::new(&bytes[..], 1 << 20)
                .map(|m| m.expect("message"))
                .collect();
            assert_eq!(got.len(), 500, "{compression:?}");
            for (i, m) in got.iter().enumerate() {
                let i = i as u32;
                assert_eq!((m.sequence, m.log_time), (i, u64::from(i) * 10));
                assert_eq!(
                    m.channel.topic,
                    if i.is_multiple_of(3) { "/b" } else { "/a" }
                );
                let want: Vec<u8> = (0..(i % 97) * 7).map(|k| (k ^ i) as u8).collect();
                assert_eq!(m.data, Cow::from(want));
            }
        }
    }

    #[test]
    fn a_chunk_larger_than_the_limit_or_damaged_stops_with_a_reason() {
        let bytes = log(Some(mcap::Compression::Zstd), 500);
        // Chunks hold about 2 KiB uncompressed: a 1 KiB limit refuses the first one.
        let mut it = BoundedMessages::new(&bytes[..], 1024);
        let e = it.next().expect("item").expect_err("too large");
        assert!(
            matches!(e, RecordError::TooLarge { limit: 1024, .. }),
            "{e}"
        );
        assert!(it.next().is_none());

        // A record inside an uncompressed chunk claiming more bytes than the chunk holds, but
        // fewer than the limit (the case fuzzing found).
        let mut bytes = log(None, 50);
        let at = bytes
            .windows(9)
            .position(|w| w[0] == mcap::records::op::MESSAGE && w[1..9] == 22u64.to_le_bytes())
            .expect("a message record with an empty payload");
        bytes[at + 1..at + 9].copy_from_slice(&100_000u64.to_le_bytes());
        let got: Vec<_> = BoundedMessages::new(&bytes[..], 1 << 20).collect();
        let (ok, err): (Vec<_>, Vec<_>) = got.into_iter().partition(Result::is_ok);
        assert_eq!(err.len(), 1);
        assert!(ok.is_empty(), "the damaged record is the first message");
    }
}
