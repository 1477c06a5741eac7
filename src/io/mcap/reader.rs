//! Reading an input log: one `.mcap` file or a rosbag2 folder (`metadata.yaml` + `.mcap`).
//!
//! Files are read whole into memory and streamed message by message. A file cut short is
//! read as far as it is readable; what stopped the reading is reported, not fatal.

use std::path::{Path, PathBuf};

use thiserror::Error;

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

/// The bytes of every file of an input log, in playback order.
#[derive(Debug)]
pub struct InputLog {
    pub files: Vec<(PathBuf, Vec<u8>)>,
}

/// How reading went.
#[derive(Debug, Default)]
pub struct ReadOutcome {
    pub messages: u64,
    /// Set when a file stopped being readable before its end (truncated or corrupt).
    pub stopped_early: Option<String>,
}

fn read(path: &Path) -> Result<Vec<u8>, InputError> {
    let bytes = std::fs::read(path).map_err(|source| InputError::Read {
        path: path.display().to_string(),
        source,
    })?;
    if bytes.is_empty() {
        return Err(InputError::Empty(path.display().to_string()));
    }
    if !bytes.starts_with(MAGIC) {
        return Err(InputError::NotMcap(path.display().to_string()));
    }
    Ok(bytes)
}

/// The `relative_file_paths` of a rosbag2 `metadata.yaml`.
fn bag_files(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    let meta_path = dir.join("metadata.yaml");
    let text = std::fs::read_to_string(&meta_path).map_err(|source| InputError::Read {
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
    pub fn open(path: &Path) -> Result<Self, InputError> {
        let paths = if path.is_dir() {
            bag_files(path)?
        } else {
            vec![path.to_path_buf()]
        };
        let files = paths
            .into_iter()
            .map(|p| read(&p).map(|b| (p, b)))
            .collect::<Result<_, _>>()?;
        Ok(Self { files })
    }

    /// Total size in bytes, for progress.
    pub fn len_bytes(&self) -> u64 {
        self.files.iter().map(|(_, b)| b.len() as u64).sum()
    }

    /// Calls `f` for every readable message of every file, in file order. Stops early
    /// (reporting why) at the first unreadable record, or when `f` fails.
    pub fn for_each_message<E>(
        &self,
        mut f: impl FnMut(&mcap::Message<'_>) -> Result<(), E>,
    ) -> Result<ReadOutcome, E> {
        let mut out = ReadOutcome::default();
        for (path, bytes) in &self.files {
            for m in BoundedMessages::new(bytes) {
                match m {
                    Ok(m) => {
                        out.messages += 1;
                        f(&m)?;
                    }
                    Err(e) => {
                        out.stopped_early = Some(format!(
                            "{}: {e} (after {} messages)",
                            path.display(),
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

/// The largest record accepted inside a file: the file's own size, or 256 MiB (SPEC's default
/// `limits.max_frame_bytes`) for records that compressed well. A length field beyond it is
/// an error, not an allocation.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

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
/// and a record-length limit ([`MAX_RECORD_BYTES`]), every record checked by
/// [`record_fits`] before it is parsed. The end magic is not required: a file cut short yields
/// what precedes the damage, then one error. (Written on the sans-I/O layer because the
/// crate's `MessageStream` sets no length limit inside chunks: fuzzing found a 4 EiB
/// request.)
pub struct BoundedMessages<'a> {
    reader: mcap::sans_io::LinearReader,
    channels: mcap::read::ChannelAccumulator<'static>,
    rest: &'a [u8],
    done: bool,
}

impl<'a> BoundedMessages<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_emit_chunks(false)
            .with_record_length_limit(bytes.len().max(MAX_RECORD_BYTES));
        Self {
            reader: mcap::sans_io::LinearReader::new_with_options(options),
            channels: mcap::read::ChannelAccumulator::default(),
            rest: bytes,
            done: false,
        }
    }

    fn fail(
        &mut self,
        e: mcap::McapError,
    ) -> Option<Result<mcap::Message<'static>, mcap::McapError>> {
        self.done = true;
        Some(Err(e))
    }
}

impl Iterator for BoundedMessages<'_> {
    type Item = Result<mcap::Message<'static>, mcap::McapError>;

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
                    let n = need.min(self.rest.len());
                    self.reader.insert(n).copy_from_slice(&self.rest[..n]);
                    self.reader.notify_read(n);
                    self.rest = &self.rest[n..];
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
