//! `RosOutput`: the encodings' ROS 2 publisher, as the node and `replay --publish ros2`
//! share it. Frames arrive as ready CDR and go out without another serialisation.

use ros2_client::Publisher;

use super::graph::{GraphError, RELIABLE_10, RosGraph};
use super::raw_cdr::RawCdr;
use crate::msgs::RosMessage;
use crate::msgs::kpe_msgs::RoiEncodingArray;

pub struct RosOutput {
    publisher: Publisher<RawCdr>,
    /// Frames handed to DDS.
    pub published: u64,
}

impl RosOutput {
    /// A reliable, keep-last-10 publisher of `kpe_msgs/RoiEncodingArray` on `topic`.
    pub fn new(graph: &mut RosGraph, topic: &str) -> Result<Self, GraphError> {
        Ok(Self {
            publisher: graph.publisher(topic, RoiEncodingArray::TYPE_NAME, RELIABLE_10)?,
            published: 0,
        })
    }

    /// Publishes one frame's CDR (encapsulation header included). A full send window loses
    /// this frame for a slow subscriber; it is not a stop, and it is not counted.
    pub fn publish(&mut self, cdr: &[u8]) {
        if self
            .publisher
            .publish(RawCdr::from_encapsulated(cdr))
            .is_ok()
        {
            self.published += 1;
        }
    }
}
