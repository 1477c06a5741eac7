//! `FileSink`: the output MCAP file as a `Sink`: the encodings (and, with
//! `annotations.enabled`, Foxglove annotations of them) on their channels, and, with
//! passthrough, the replayed log's own messages copied as they were recorded.

use std::collections::BTreeMap;
use std::path::Path;

use super::{
    BackgroundWriter, ChunkCompression, QosProfile, Ros2McapWriter, WriterError, WriterOptions,
};

use crate::io::sink::{InputMessage, OutputError, Sink, SinkReport};
use crate::msgs::RosMessage;
use crate::msgs::foxglove_msgs::ImageAnnotations;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::pipeline::{BlockView, EncodedFrame, annotations_cdr_into, annotations_into};

/// What a file output holds besides the encodings.
#[derive(Debug, Clone, Default)]
pub struct FileContents<'a> {
    /// The encodings' topic.
    pub output_topic: &'a str,
    /// The annotations' topic, when they are written.
    pub annotations_topic: Option<&'a str>,
    /// Copy every input message of a replayed log.
    pub passthrough: bool,
}

/// Where the writer's calls run: on the caller's thread when compression workers take the
/// chunks (they are the other cores' work, and handing each message to a thread first would
/// copy it once more), else on a thread of its own, which then compresses and writes while
/// the caller reads and encodes.
enum OutputWriter {
    Here(Box<Ros2McapWriter>),
    Background(BackgroundWriter),
}

impl OutputWriter {
    fn new(path: &Path, options: &WriterOptions) -> Result<Self, WriterError> {
        let writer = Ros2McapWriter::create_with(path, options)?;
        let pooled = options.workers > 0 && options.compression != ChunkCompression::None;
        Ok(match pooled {
            true => Self::Here(Box::new(writer)),
            false => Self::Background(BackgroundWriter::spawn(writer)?),
        })
    }

    fn add_channel(&mut self, topic: &str, ty: &str, qos: QosProfile) -> Result<u16, WriterError> {
        match self {
            Self::Here(w) => w.add_channel(topic, ty, qos),
            Self::Background(w) => w.add_channel(topic, ty, qos),
        }
    }

    fn copy_channel(&mut self, ch: &mcap::Channel<'_>) -> Result<u16, WriterError> {
        match self {
            Self::Here(w) => w.copy_channel(ch),
            Self::Background(w) => w.copy_channel(ch),
        }
    }

    fn write(
        &mut self,
        ch: u16,
        sequence: Option<u32>,
        t: [u64; 2],
        data: &[u8],
    ) -> Result<(), WriterError> {
        match (self, sequence) {
            (Self::Here(w), None) => w.write(ch, t[0], t[1], data),
            (Self::Here(w), Some(s)) => w.write_with_sequence(ch, s, t[0], t[1], data),
            (Self::Background(w), None) => w.write(ch, t[0], t[1], data),
            (Self::Background(w), Some(s)) => w.write_with_sequence(ch, s, t[0], t[1], data),
        }
    }

    fn finish(self) -> Result<(), WriterError> {
        match self {
            Self::Here(w) => w.finish(),
            Self::Background(w) => w.finish(),
        }
    }
}

pub struct FileSink {
    /// `None` once the first pass of `replay --loop` has ended (the file holds one pass).
    writer: Option<OutputWriter>,
    channel: u16,
    annotations: Option<u16>,
    notes: ImageAnnotations,
    notes_cdr: Vec<u8>,
    passthrough: bool,
    /// Output channel ids of the copied input channels, by input channel id.
    copied: BTreeMap<u16, u16>,
}

impl FileSink {
    pub fn create(
        path: &Path,
        options: &WriterOptions,
        contents: &FileContents<'_>,
    ) -> Result<Self, WriterError> {
        let mut writer = OutputWriter::new(path, options)?;
        let channel = writer.add_channel(
            contents.output_topic,
            RoiEncodingArray::TYPE_NAME,
            QosProfile::RELIABLE_10,
        )?;
        let annotations = match contents.annotations_topic {
            Some(topic) => Some(writer.add_channel(
                topic,
                ImageAnnotations::TYPE_NAME,
                QosProfile::RELIABLE_10,
            )?),
            None => None,
        };
        Ok(Self {
            writer: Some(writer),
            channel,
            annotations,
            notes: ImageAnnotations::default(),
            notes_cdr: Vec::new(),
            passthrough: contents.passthrough,
            copied: BTreeMap::new(),
        })
    }
}

impl Sink for FileSink {
    fn name(&self) -> &'static str {
        "mcap"
    }

    fn write(
        &mut self,
        frame: &EncodedFrame,
        view: &BlockView<'_>,
        cdr: &[u8],
    ) -> Result<(), OutputError> {
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        let t = [frame.log_time; 2];
        writer.write(self.channel, None, t, cdr)?;
        if let Some(channel) = self.annotations {
            annotations_into(frame, view, &mut self.notes);
            annotations_cdr_into(&self.notes, &mut self.notes_cdr);
            writer.write(channel, None, t, &self.notes_cdr)?;
        }
        Ok(())
    }

    fn pass_input(&mut self, m: &InputMessage<'_>) -> Result<(), OutputError> {
        let Some(writer) = self.writer.as_mut().filter(|_| self.passthrough) else {
            return Ok(());
        };
        let id = match self.copied.get(&m.channel.id) {
            Some(id) => *id,
            None => {
                let id = writer.copy_channel(&m.channel)?;
                self.copied.insert(m.channel.id, id);
                id
            }
        };
        let t = [m.log_time, m.publish_time];
        writer.write(id, Some(m.sequence), t, &m.data)?;
        Ok(())
    }

    fn end_pass(&mut self) -> Result<(), OutputError> {
        if let Some(writer) = self.writer.take() {
            writer.finish()?;
        }
        Ok(())
    }

    fn report(&self) -> SinkReport {
        SinkReport::default()
    }

    fn finish(mut self: Box<Self>) -> Result<(), OutputError> {
        self.end_pass()
    }
}
