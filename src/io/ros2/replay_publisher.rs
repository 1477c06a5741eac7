//! The ROS 2 side of `kpe_node replay --publish ros2|both`: the encodings on the output
//! topic and, with `--publish-inputs`, the log's own messages on their topics (as
//! `ros2 bag play` does), bytes as recorded.

use std::collections::BTreeMap;

use ros2_client::{NodeOptions, Publisher};

use super::graph::{RELIABLE_10, RosGraph, topic_name, type_name};
use super::node::NodeError;
use super::raw_cdr::RawCdr;
use crate::config::{NODE_NAME, RosArgs};
use crate::msgs::RosMessage;
use crate::msgs::kpe_msgs::RoiEncodingArray;

/// Counters of what went out.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Ros2ReplayCounters {
    pub encodings_published: u64,
    pub inputs_published: u64,
    /// Input messages not republished: big-endian CDR, or a topic or type DDS refused.
    pub inputs_skipped: u64,
}

pub struct Ros2ReplayPublisher {
    graph: RosGraph,
    output: Publisher<RawCdr>,
    inputs: BTreeMap<u16, Option<Publisher<RawCdr>>>,
    pub counters: Ros2ReplayCounters,
}

/// CDR with the little-endian encapsulation header: what RawCdr can send unchanged.
fn is_cdr_le(bytes: &[u8]) -> bool {
    bytes.len() >= 4 && bytes[0] == 0 && bytes[1] == 1
}

impl Ros2ReplayPublisher {
    pub fn new(ros: &RosArgs, output_topic: &str) -> Result<Self, NodeError> {
        let mut graph = RosGraph::new(ros, NODE_NAME, NodeOptions::new())?;
        let topic = graph
            .node
            .create_topic(
                &topic_name(output_topic)?,
                type_name(RoiEncodingArray::TYPE_NAME)?,
                &RELIABLE_10,
            )
            .map_err(|e| NodeError::Runtime(format!("output topic: {e:?}")))?;
        let output = graph
            .node
            .create_publisher(&topic, Some(RELIABLE_10))
            .map_err(|e| NodeError::Runtime(format!("output publisher: {e:?}")))?;
        Ok(Self {
            graph,
            output,
            inputs: BTreeMap::new(),
            counters: Ros2ReplayCounters::default(),
        })
    }

    /// One frame's encodings (CDR with encapsulation header).
    pub fn publish_output(&mut self, cdr: &[u8]) {
        if self.output.publish(RawCdr::from_encapsulated(cdr)).is_ok() {
            self.counters.encodings_published += 1;
        }
    }

    /// Creates the publisher of a log channel ahead of its first message, so that
    /// subscribers can match it during `--delay` (a volatile topic keeps nothing for late
    /// joiners).
    pub fn declare_input(&mut self, channel: &mcap::Channel<'_>) {
        let node = &mut self.graph.node;
        self.inputs.entry(channel.id).or_insert_with(|| {
            if channel.message_encoding != "cdr" {
                return None;
            }
            let ty = channel.schema.as_ref()?.name.clone();
            let topic = node
                .create_topic(
                    &topic_name(&channel.topic).ok()?,
                    type_name(&ty).ok()?,
                    &RELIABLE_10,
                )
                .ok()?;
            node.create_publisher(&topic, Some(RELIABLE_10)).ok()
        });
    }

    /// One input message of log channel `channel`, as recorded.
    pub fn publish_input(&mut self, channel: &mcap::Channel<'_>, cdr: &[u8]) {
        if !is_cdr_le(cdr) || channel.message_encoding != "cdr" {
            self.counters.inputs_skipped += 1;
            return;
        }
        self.declare_input(channel);
        let publisher = self.inputs.get(&channel.id).and_then(Option::as_ref);
        let Some(p) = publisher else {
            self.counters.inputs_skipped += 1;
            return;
        };
        if p.publish(RawCdr::from_encapsulated(cdr)).is_ok() {
            self.counters.inputs_published += 1;
        }
    }
}
