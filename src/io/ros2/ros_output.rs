//! `RosOutput`: the encodings' ROS 2 publisher, as the node and `replay --publish ros2`
//! share it. Frames arrive as ready CDR and go out without another serialisation.

use ros2_client::QosProfile;

use super::graph::{GraphError, RosGraph};
use super::middleware::Publisher;
use super::patched_dds::{replaced_unacknowledged, wait_for_acknowledgments};
use super::raw_cdr::RawCdr;

use crate::io::sink::{OutputError, Sink, SinkCounter, SinkReport};
use crate::msgs::RosMessage;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::pipeline::{BlockView, EncodedFrame};

pub struct RosOutput {
    publisher: Publisher<RawCdr>,
    /// Frames handed to DDS.
    pub published: u64,
    /// Frames DDS refused at once (keep_all with `qos.output_depth` unacknowledged, or
    /// a send backlog the socket could not drain); each subscriber lost them.
    pub refused: u64,
}

impl RosOutput {
    /// A publisher of `kpe_msgs/RoiEncodingArray` on `topic` (`graph::output_qos`).
    pub fn new(graph: &mut RosGraph, topic: &str, qos: QosProfile) -> Result<Self, GraphError> {
        Ok(Self {
            publisher: graph.publisher(topic, RoiEncodingArray::TYPE_NAME, qos)?,
            published: 0,
            refused: 0,
        })
    }

    /// Publishes one frame's CDR (encapsulation header included), never waiting: a frame
    /// DDS cannot take now is counted in `refused`, and the node goes on.
    pub fn publish(&mut self, cdr: &[u8]) {
        match self.publisher.publish(RawCdr::from_encapsulated(cdr)) {
            Ok(()) => self.published += 1,
            Err(_) => self.refused += 1,
        }
    }

    /// Waits up to `max_wait` for every reliable subscriber to acknowledge every frame.
    pub fn wait_for_acknowledgments(&self, max_wait: std::time::Duration) -> bool {
        wait_for_acknowledgments(&self.publisher, max_wait)
    }

    /// Frames replaced in the writer before some subscriber had acknowledged them.
    pub fn replaced(&self) -> u64 {
        replaced_unacknowledged(&self.publisher)
    }
}

impl RosOutput {
    /// The counters as diagnostics label them.
    fn counters(&self) -> Vec<SinkCounter> {
        vec![
            SinkCounter::new("published", "ros2 frames published", self.published),
            SinkCounter::new("refused", "ros2 frames refused by DDS", self.refused),
            SinkCounter::new(
                "replaced",
                "ros2 frames replaced unacknowledged",
                self.replaced(),
            ),
        ]
    }

    /// This output's report (the node's and the replay's sink share it).
    pub fn report(&self) -> SinkReport {
        SinkReport {
            counters: self.counters(),
            warning: (self.refused > 0).then_some("some frames did not reach ROS 2"),
        }
    }
}

impl Sink for RosOutput {
    fn name(&self) -> &'static str {
        "ros2"
    }

    fn write(
        &mut self,
        _: &EncodedFrame,
        _: &BlockView<'_>,
        cdr: &[u8],
    ) -> Result<(), OutputError> {
        self.publish(cdr);
        Ok(())
    }

    fn report(&self) -> SinkReport {
        RosOutput::report(self)
    }
}
