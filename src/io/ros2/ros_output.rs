//! `RosOutput`: the encodings' ROS 2 publisher, as the node and `replay --publish ros2`
//! share it. Frames arrive as ready CDR and go out without another serialisation.

use ros2_client::{Publisher, QosProfile};

use super::graph::{GraphError, RosGraph, replaced_unacknowledged};
use super::raw_cdr::RawCdr;
use crate::msgs::RosMessage;
use crate::msgs::kpe_msgs::RoiEncodingArray;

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

    /// Frames replaced in the writer before some subscriber had acknowledged them.
    pub fn replaced(&self) -> u64 {
        replaced_unacknowledged(&self.publisher)
    }
}
