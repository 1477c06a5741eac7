//! `Outputs`: where encoded frames go (an MCAP file, a ROS 2 publisher, shared memory, each
//! optional), and the one loop every front end uses to send each ready frame to all of them.
//!
//! A frame is encoded once: into the shared-memory sample when that output is on (the
//! other outputs then read the sample itself), else into the pipeline's own blocks; and it
//! is written once as CDR for the outputs that take messages.

use thiserror::Error;

#[cfg(feature = "iceoryx2")]
use crate::io::iceoryx2::ShmPublisher;
#[cfg(feature = "mcap")]
use crate::io::mcap::{BackgroundWriter, WriterError};
#[cfg(feature = "ros2")]
use crate::io::ros2::RosOutput;
#[cfg(feature = "mcap")]
use crate::msgs::{encode_into, foxglove_msgs::ImageAnnotations};
#[cfg(feature = "mcap")]
use crate::pipeline::annotations_into;
use crate::pipeline::{BlockView, EncodedFrame, Pipeline, Problem};

/// The output MCAP file and the channel the encodings go to.
#[cfg(feature = "mcap")]
pub struct McapOutput {
    /// On its own thread: chunk compression runs on the second core.
    pub writer: BackgroundWriter,
    pub channel: u16,
    /// The channel of Foxglove annotations, when `annotations.enabled`.
    pub annotations: Option<u16>,
}

/// Why a frame could not be written (a full disk, say): this ends the run.
#[derive(Debug, Error)]
pub enum OutputError {
    #[cfg(feature = "mcap")]
    #[error(transparent)]
    Mcap(#[from] WriterError),
}

/// Every output of a run; `Outputs::default()` has none.
#[derive(Default)]
pub struct Outputs {
    #[cfg(feature = "iceoryx2")]
    pub shm: Option<ShmPublisher>,
    #[cfg(feature = "mcap")]
    pub mcap: Option<McapOutput>,
    #[cfg(feature = "ros2")]
    pub ros2: Option<RosOutput>,
    cdr: Vec<u8>,
    #[cfg(feature = "mcap")]
    notes: Annotations,
}

/// Reused buffers of the annotations channel (written to MCAP files only).
#[cfg(feature = "mcap")]
#[derive(Default)]
struct Annotations {
    message: ImageAnnotations,
    cdr: Vec<u8>,
}

/// The outputs that take a frame as a ROS message.
struct MessageOutputs<'a> {
    #[cfg(feature = "mcap")]
    mcap: Option<&'a mut McapOutput>,
    #[cfg(feature = "ros2")]
    ros2: Option<&'a mut RosOutput>,
    cdr: &'a mut Vec<u8>,
    #[cfg(feature = "mcap")]
    notes: &'a mut Annotations,
}

impl MessageOutputs<'_> {
    fn wanted(&self) -> bool {
        #[cfg(feature = "mcap")]
        if self.mcap.is_some() {
            return true;
        }
        #[cfg(feature = "ros2")]
        if self.ros2.is_some() {
            return true;
        }
        false
    }

    fn write(&mut self, frame: &EncodedFrame, view: BlockView<'_>) -> Result<(), OutputError> {
        if !self.wanted() {
            return Ok(());
        }
        frame.write_cdr_with(view, self.cdr);
        #[cfg(feature = "mcap")]
        if let Some(m) = self.mcap.as_deref_mut() {
            m.writer
                .write(m.channel, frame.log_time, frame.log_time, self.cdr)?;
            if let Some(channel) = m.annotations {
                let n = &mut *self.notes;
                annotations_into(frame, &view, &mut n.message);
                // Plain structs of numbers and strings: encoding cannot fail.
                if encode_into(&n.message, &mut n.cdr).is_ok() {
                    m.writer
                        .write(channel, frame.log_time, frame.log_time, &n.cdr)?;
                }
            }
        }
        #[cfg(feature = "ros2")]
        if let Some(r) = self.ros2.as_deref_mut() {
            r.publish(self.cdr);
        }
        Ok(())
    }
}

impl Outputs {
    /// Encodes every frame the pipeline has ready, sends it to each output, and calls `each`
    /// with it. A frame that fails to encode is counted by the pipeline and skipped; the
    /// first write error stops. Returns the frames emitted.
    pub fn emit(
        &mut self,
        pipeline: &mut Pipeline,
        mut each: impl FnMut(&EncodedFrame),
    ) -> Result<u64, OutputError> {
        let mut messages = MessageOutputs {
            #[cfg(feature = "mcap")]
            mcap: self.mcap.as_mut(),
            #[cfg(feature = "ros2")]
            ros2: self.ros2.as_mut(),
            cdr: &mut self.cdr,
            #[cfg(feature = "mcap")]
            notes: &mut self.notes,
        };
        let mut emitted = 0;
        while pipeline.prepare_next().is_some() {
            let mut written = Ok(());
            let mut send = |frame: &EncodedFrame, view: BlockView<'_>| {
                written = messages.write(frame, view);
                each(frame);
            };
            #[cfg(feature = "iceoryx2")]
            let encoded = match self.shm.as_mut() {
                Some(p) => p.publish_prepared(pipeline, &mut send).is_ok(),
                None => encode_owned(pipeline, &mut send),
            };
            #[cfg(not(feature = "iceoryx2"))]
            let encoded = encode_owned(pipeline, &mut send);
            written?;
            emitted += u64::from(encoded);
        }
        Ok(emitted)
    }

    /// The last problem of an output (shared memory's), if any.
    pub fn problem(&self) -> Option<Problem> {
        #[cfg(feature = "iceoryx2")]
        if let Some(p) = self.shm.as_ref().and_then(|s| s.last_problem.clone()) {
            return Some(Problem::SharedMemory(p));
        }
        None
    }

    /// Closes the MCAP file, writing its summary.
    pub fn finish(self) -> Result<(), OutputError> {
        #[cfg(feature = "mcap")]
        if let Some(m) = self.mcap {
            m.writer.finish()?;
        }
        Ok(())
    }
}

/// Encodes the prepared frame into the pipeline's own blocks and sends it.
fn encode_owned(
    pipeline: &mut Pipeline,
    send: &mut impl FnMut(&EncodedFrame, BlockView<'_>),
) -> bool {
    match pipeline.encode_prepared_owned() {
        Ok(frame) => {
            send(frame, frame.blocks());
            true
        }
        Err(_) => false,
    }
}
