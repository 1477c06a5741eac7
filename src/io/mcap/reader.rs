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

/// Whether every length inside a Schema, Channel or Message record fits in the record. The
/// mcap crate's parser reserves a string's declared length before reading it (fuzzing found a
/// 4 GiB request from a 300-byte record), so lengths are checked here first.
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
            _ => {}
        }
        Some(())
    };
    check().is_some()
}

/// The messages of one MCAP file in file order, read with the mcap crate's sans-I/O reader
/// from any `Read` and a record-length limit (`limits.max_message_bytes`), every record checked
/// by [`record_fits`] before it is parsed. Memory is a few times the largest record, whatever
/// the file's size. The end magic is not required: a file cut short yields what precedes the
/// damage, then one error. (Written on the sans-I/O layer because the crate's `MessageStream`
/// sets no length limit inside chunks: fuzzing found a 4 EiB request.)
pub struct BoundedMessages<'a> {
    reader: mcap::sans_io::LinearReader,
    channels: mcap::read::ChannelAccumulator<'static>,
    source: Box<dyn Read + 'a>,
    limit: usize,
    done: bool,
}

impl<'a> BoundedMessages<'a> {
    pub fn new(source: impl Read + 'a, max_record_bytes: usize) -> Self {
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_emit_chunks(false)
            .with_record_length_limit(max_record_bytes);
        Self {
            reader: mcap::sans_io::LinearReader::new_with_options(options),
            channels: mcap::read::ChannelAccumulator::default(),
            source: Box::new(source),
            limit: max_record_bytes,
            done: false,
        }
    }

    fn fail(&mut self, e: mcap::McapError) -> Option<Result<mcap::Message<'static>, RecordError>> {
        self.done = true;
        Some(Err(match e {
            mcap::McapError::RecordTooLarge { len, .. } | mcap::McapError::ChunkTooLarge(len) => {
                RecordError::TooLarge {
                    len,
                    limit: self.limit,
                }
            }
            e => RecordError::Mcap(e),
        }))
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
}

impl Iterator for BoundedMessages<'_> {
    type Item = Result<mcap::Message<'static>, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::records::{Record, op};
        use mcap::sans_io::LinearReadEvent;
        use std::borrow::Cow;
        if self.done {
            return None;
        }
        loop {
            let event = match self.reader.next_event()? {
                Ok(ev) => ev,
                Err(e) => return self.fail(e),
            };
            let (opcode, data) = match event {
                LinearReadEvent::ReadRequest(need) => {
                    match self.fill(need) {
                        Ok(n) => self.reader.notify_read(n),
                        Err(e) => return self.fail(mcap::McapError::Io(e)),
                    }
                    continue;
                }
                LinearReadEvent::Record { opcode, data } => (opcode, data),
            };
            match opcode {
                op::SCHEMA | op::CHANNEL | op::MESSAGE => {}
                // Messages end at the data section; the summary only repeats what came before.
                op::DATA_END => {
                    self.done = true;
                    return None;
                }
                _ => continue,
            }
            if !record_fits(opcode, data) {
                let e = mcap::McapError::UnexpectedEof;
                return self.fail(e);
            }
            let record = match mcap::parse_record(opcode, data) {
                Ok(r) => r.into_owned(),
                Err(e) => return self.fail(e),
            };
            let added = match record {
                Record::Schema { header, data } => self
                    .channels
                    .add_schema(header, Cow::Owned(data.into_owned()))
                    .map(|_| ()),
                Record::Channel(chan) => self.channels.add_channel(chan),
                Record::Message { header, data } => {
                    let Some(channel) = self.channels.get(header.channel_id) else {
                        return self.fail(mcap::McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        ));
                    };
                    return Some(Ok(mcap::Message {
                        channel,
                        sequence: header.sequence,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data: Cow::Owned(data.into_owned()),
                    }));
                }
                _ => Ok(()),
            };
            if let Err(e) = added {
                return self.fail(e);
            }
        }
    }
}
