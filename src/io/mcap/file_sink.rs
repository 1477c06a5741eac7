//! `FileSink`: the output MCAP file as a `Sink`: the encodings (and, with
//! `annotations.enabled`, Foxglove annotations of them) on their channels, and, with
//! passthrough, the replayed log's own messages copied as they were recorded.

use std::collections::BTreeMap;
use std::path::Path;

use super::{BackgroundWriter, QosProfile, Ros2McapWriter, WriterError, WriterOptions};

use crate::io::sink::{InputMessage, OutputError, Sink, SinkReport};
use crate::msgs::foxglove_msgs::ImageAnnotations;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::{RosMessage, encode_into};
use crate::pipeline::{BlockView, EncodedFrame, annotations_into};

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

pub struct FileSink {
    /// On its own thread: chunk compression runs on the second core. `None` once the
    /// first pass of `replay --loop` has ended (the file holds one pass).
    writer: Option<BackgroundWriter>,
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
        let mut writer = BackgroundWriter::spawn(Ros2McapWriter::create_with(path, options)?)?;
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
        writer.write(self.channel, frame.log_time, frame.log_time, cdr)?;
        if let Some(channel) = self.annotations {
            annotations_into(frame, view, &mut self.notes);
            // Plain structs of numbers and strings: encoding cannot fail.
            if encode_into(&self.notes, &mut self.notes_cdr).is_ok() {
                writer.write(channel, frame.log_time, frame.log_time, &self.notes_cdr)?;
            }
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
        writer.write_with_sequence(id, m.sequence, m.log_time, m.publish_time, &m.data)?;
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
