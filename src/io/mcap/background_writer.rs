//! An MCAP writer on its own thread, so a replay uses both cores: the caller's thread hands
//! messages over in batches and goes on reading, decoding and encoding while the writer's
//! thread compresses chunks and writes the file (compression is most of a replay's time).
//!
//! The writer thread makes exactly the calls the caller made, in the same order, so the file
//! is byte-identical to the one [`Ros2McapWriter`] makes directly. After warm-up no call
//! allocates: a few batches circulate between the two threads.

use std::borrow::Cow;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::qos::QosProfile;
use super::writer::{Ros2McapWriter, WriterError};

/// Bytes a batch collects before it is handed over.
const BATCH_BYTES: usize = 1 << 20;
/// Batches in existence: the caller runs at most this many batches ahead of the file.
const BATCHES: usize = 3;

/// One message of a batch: its bytes are the next `len` of the batch's data.
struct Entry {
    channel: u16,
    /// `None`: the writer numbers the channel's messages itself.
    sequence: Option<u32>,
    log_time: u64,
    publish_time: u64,
    len: usize,
}

#[derive(Default)]
struct Batch {
    data: Vec<u8>,
    entries: Vec<Entry>,
}

/// A channel to add, owned so it can cross to the writer's thread.
enum NewChannel {
    Own {
        topic: String,
        type_name: String,
        qos: QosProfile,
    },
    Copy(mcap::Channel<'static>),
}

enum Command {
    Batch(Batch),
    Channel(NewChannel, SyncSender<Result<u16, WriterError>>),
    Finish,
}

/// [`Ros2McapWriter`]'s calls, carried out on a thread of their own.
pub struct BackgroundWriter {
    commands: Option<SyncSender<Command>>,
    returned: Receiver<Batch>,
    batch: Batch,
    made: usize,
    thread: Option<JoinHandle<Result<(), WriterError>>>,
}

impl BackgroundWriter {
    pub fn spawn(writer: Ros2McapWriter) -> Result<Self, WriterError> {
        let (commands, inbox) = sync_channel(BATCHES);
        let (give_back, returned) = sync_channel(BATCHES);
        let thread = std::thread::Builder::new()
            .name("kpe-mcap-writer".into())
            .spawn(move || serve(writer, inbox, give_back))
            .map_err(WriterError::Thread)?;
        Ok(Self {
            commands: Some(commands),
            returned,
            batch: Batch::default(),
            made: 1,
            thread: Some(thread),
        })
    }

    /// As [`Ros2McapWriter::add_channel`].
    pub fn add_channel(
        &mut self,
        topic: &str,
        type_name: &str,
        qos: QosProfile,
    ) -> Result<u16, WriterError> {
        self.channel(NewChannel::Own {
            topic: topic.into(),
            type_name: type_name.into(),
            qos,
        })
    }

    /// As [`Ros2McapWriter::copy_channel`].
    pub fn copy_channel(&mut self, ch: &mcap::Channel<'_>) -> Result<u16, WriterError> {
        let schema = ch.schema.as_ref().map(|s| {
            Arc::new(mcap::Schema {
                id: s.id,
                name: s.name.clone(),
                encoding: s.encoding.clone(),
                data: Cow::Owned(s.data.to_vec()),
            })
        });
        self.channel(NewChannel::Copy(mcap::Channel {
            id: ch.id,
            topic: ch.topic.clone(),
            schema,
            message_encoding: ch.message_encoding.clone(),
            metadata: ch.metadata.clone(),
        }))
    }

    /// As [`Ros2McapWriter::write`].
    pub fn write(
        &mut self,
        channel: u16,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), WriterError> {
        self.push(channel, None, log_time, publish_time, data)
    }

    /// As [`Ros2McapWriter::write_with_sequence`].
    pub fn write_with_sequence(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), WriterError> {
        self.push(channel, Some(sequence), log_time, publish_time, data)
    }

    /// Hands over what is left, then waits for the writer to write the summary and footer.
    pub fn finish(mut self) -> Result<(), WriterError> {
        self.hand_over()?;
        self.send(Command::Finish)?;
        self.commands = None;
        self.join()
    }

    fn push(
        &mut self,
        channel: u16,
        sequence: Option<u32>,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), WriterError> {
        self.batch.data.extend_from_slice(data);
        self.batch.entries.push(Entry {
            channel,
            sequence,
            log_time,
            publish_time,
            len: data.len(),
        });
        if self.batch.data.len() >= BATCH_BYTES {
            self.hand_over()?;
        }
        Ok(())
    }

    fn channel(&mut self, ch: NewChannel) -> Result<u16, WriterError> {
        // Messages already written go first: the file keeps the caller's order.
        self.hand_over()?;
        let (reply, answer) = sync_channel(1);
        self.send(Command::Channel(ch, reply))?;
        match answer.recv() {
            Ok(r) => r,
            Err(_) => Err(self.stopped()),
        }
    }

    /// Sends the current batch (if it holds anything) and takes an empty one: a returned one,
    /// a new one while fewer than `BATCHES` exist, or else the next one the writer returns.
    fn hand_over(&mut self) -> Result<(), WriterError> {
        if self.batch.entries.is_empty() {
            return Ok(());
        }
        let next = match self.returned.try_recv() {
            Ok(b) => Some(b),
            Err(_) if self.made < BATCHES => {
                self.made += 1;
                Some(Batch {
                    data: Vec::with_capacity(BATCH_BYTES + BATCH_BYTES / 4),
                    entries: Vec::new(),
                })
            }
            Err(_) => None,
        };
        let full = std::mem::replace(&mut self.batch, next.unwrap_or_default());
        self.send(Command::Batch(full))?;
        if self.batch.data.capacity() == 0 {
            self.batch = self.returned.recv().map_err(|_| self.stopped())?;
        }
        Ok(())
    }

    fn send(&mut self, c: Command) -> Result<(), WriterError> {
        let sent = self.commands.as_ref().map(|tx| tx.send(c).is_ok());
        if sent == Some(true) {
            Ok(())
        } else {
            Err(self.stopped())
        }
    }

    /// The writer thread ended early: its own error, or that it stopped.
    fn stopped(&mut self) -> WriterError {
        self.commands = None;
        match self.join() {
            Err(e) => e,
            Ok(()) => WriterError::ThreadStopped,
        }
    }

    fn join(&mut self) -> Result<(), WriterError> {
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(WriterError::ThreadStopped),
            None => Ok(()),
        }
    }
}

impl Drop for BackgroundWriter {
    /// Without `finish` (the run failed): the writer closes the file as far as it got, and
    /// this waits for it, so the file is complete on disk when the caller reports the error.
    fn drop(&mut self) {
        self.commands = None;
        let _ = self.join();
    }
}

/// The writer's thread: carries out commands until `Finish` (or until the caller is gone),
/// returning each emptied batch for reuse.
fn serve(
    mut w: Ros2McapWriter,
    inbox: Receiver<Command>,
    give_back: SyncSender<Batch>,
) -> Result<(), WriterError> {
    for command in inbox {
        match command {
            Command::Batch(mut b) => {
                let mut at = 0;
                for e in &b.entries {
                    let Some(data) = b.data.get(at..at + e.len) else {
                        break; // cannot happen: entries describe the data they came with
                    };
                    at += e.len;
                    match e.sequence {
                        Some(s) => {
                            w.write_with_sequence(e.channel, s, e.log_time, e.publish_time, data)?
                        }
                        None => w.write(e.channel, e.log_time, e.publish_time, data)?,
                    }
                }
                b.data.clear();
                b.entries.clear();
                let _ = give_back.try_send(b);
            }
            Command::Channel(ch, reply) => {
                let id = match ch {
                    NewChannel::Own {
                        topic,
                        type_name,
                        qos,
                    } => w.add_channel(&topic, &type_name, qos),
                    NewChannel::Copy(c) => w.copy_channel(&c),
                };
                let _ = reply.send(id);
            }
            Command::Finish => return w.finish(),
        }
    }
    // The caller went away without finishing (it failed): close the file as far as it got.
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::RosMessage;
    use crate::msgs::kpe_msgs::RoiEncodingArray;
    use crate::msgs::sensor_msgs::CameraInfo;

    /// The calls both writers take, so one script drives either.
    trait Calls {
        fn add(&mut self, topic: &str, ty: &str) -> u16;
        fn copy(&mut self, ch: &mcap::Channel<'_>) -> u16;
        fn put(&mut self, ch: u16, sequence: Option<u32>, t: u64, data: &[u8]);
    }

    macro_rules! calls_for {
        ($w:ty) => {
            impl Calls for $w {
                fn add(&mut self, topic: &str, ty: &str) -> u16 {
                    self.add_channel(topic, ty, QosProfile::RELIABLE_10)
                        .expect("add")
                }
                fn copy(&mut self, ch: &mcap::Channel<'_>) -> u16 {
                    self.copy_channel(ch).expect("copy")
                }
                fn put(&mut self, ch: u16, sequence: Option<u32>, t: u64, data: &[u8]) {
                    match sequence {
                        Some(s) => self.write_with_sequence(ch, s, t, t, data),
                        None => self.write(ch, t, t, data),
                    }
                    .expect("write")
                }
            }
        };
    }
    calls_for!(Ros2McapWriter);
    calls_for!(BackgroundWriter);

    /// The same calls for either writer: channels added between messages, a copied channel,
    /// explicit sequence numbers, and enough bytes to cycle every batch many times.
    fn script(w: &mut impl Calls) {
        let a = w.add("/kpe/encodings", RoiEncodingArray::TYPE_NAME);
        let schema = Arc::new(mcap::Schema {
            id: 7,
            name: "custom/msg/Thing".into(),
            encoding: "ros2msg".into(),
            data: Cow::Borrowed(b"uint8 x".as_slice()),
        });
        let input = mcap::Channel {
            id: 3,
            topic: "/input".into(),
            schema: Some(schema),
            message_encoding: "cdr".into(),
            metadata: Default::default(),
        };
        let mut b = None;
        let mut c = None;
        for i in 0u32..6000 {
            let len = 200 + (i as usize * 7919) % 3000;
            let data: Vec<u8> = (0..len).map(|k| ((k as u32 ^ i) % 251) as u8).collect();
            let t = 1_000_000 * u64::from(i);
            w.put(a, None, t, &data);
            if i == 100 {
                b = Some(w.add("/camera/camera_info", CameraInfo::TYPE_NAME));
            }
            if i == 2500 {
                c = Some(w.copy(&input));
            }
            if let Some(b) = b.filter(|_| i % 3 == 0) {
                w.put(b, None, t + 1, &data[..len / 2]);
            }
            if let Some(c) = c {
                w.put(c, Some(i * 2), t + 2, &data[..16]);
            }
        }
    }

    #[test]
    fn the_file_is_byte_identical_to_the_direct_writers() {
        let dir = std::env::temp_dir().join(format!("kpe_bgw_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let (p1, p2) = (dir.join("direct.mcap"), dir.join("background.mcap"));
        let mut direct = Ros2McapWriter::create(&p1).expect("create");
        script(&mut direct);
        direct.finish().expect("finish");
        let mut bg =
            BackgroundWriter::spawn(Ros2McapWriter::create(&p2).expect("create")).expect("spawn");
        script(&mut bg);
        bg.finish().expect("finish");
        let (a, b) = (
            std::fs::read(&p1).expect("read"),
            std::fs::read(&p2).expect("read"),
        );
        let _ = std::fs::remove_dir_all(&dir);
        assert!(
            a.len() > 3 * BATCH_BYTES / 2,
            "{} bytes: too few to cycle the batches",
            a.len()
        );
        assert!(a == b, "files differ: {} vs {} bytes", a.len(), b.len());
    }

    #[test]
    fn a_writer_dropped_without_finish_leaves_a_complete_file() {
        let dir = std::env::temp_dir().join(format!("kpe_bgw_drop_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("dropped.mcap");
        let mut bg =
            BackgroundWriter::spawn(Ros2McapWriter::create(&path).expect("create")).expect("spawn");
        let ch = bg
            .add_channel(
                "/kpe/encodings",
                RoiEncodingArray::TYPE_NAME,
                QosProfile::RELIABLE_10,
            )
            .expect("add");
        let data = vec![3u8; 10_000];
        for i in 0..400u64 {
            bg.write(ch, i, i, &data).expect("write");
        }
        drop(bg); // returns once the file is closed
        let bytes = std::fs::read(&path).expect("read");
        let _ = std::fs::remove_dir_all(&dir);
        let read = mcap::MessageStream::new(&bytes)
            .expect("an MCAP file")
            .count();
        // Everything handed over (whole batches of 1 MiB) is in the file, with its summary.
        assert!(read >= 300, "{read} of 400 messages");
        assert!(mcap::Summary::read(&bytes).expect("summary").is_some());
    }

    #[test]
    fn a_write_error_reaches_the_caller() {
        // A file on a full device: /dev/full accepts the open and fails every write.
        let Ok(w) = Ros2McapWriter::create(std::path::Path::new("/dev/full")) else {
            return; // no /dev/full here: nothing to show
        };
        let mut bg = BackgroundWriter::spawn(w).expect("spawn");
        let data = vec![7u8; 4096];
        let ch = bg.add_channel(
            "/kpe/encodings",
            RoiEncodingArray::TYPE_NAME,
            QosProfile::RELIABLE_10,
        );
        let mut failed = ch.is_err();
        for i in 0..20_000u64 {
            if failed {
                break;
            }
            failed = bg
                .write(ch.as_ref().map_or(0, |c| *c), i, i, &data)
                .is_err();
        }
        assert!(
            failed || bg.finish().is_err(),
            "writing to /dev/full never failed"
        );
    }
}
