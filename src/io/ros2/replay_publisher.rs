//! The ROS 2 side of `kpe_node replay --publish ros2|both`: a node whose output publisher
//! joins the replay's `Outputs`, and, with `--publish-inputs`, the log's own messages on
//! their topics (as `ros2 bag play` does), bytes as recorded.

use std::collections::BTreeMap;

use ros2_client::{NodeOptions, Publisher, QosProfile};

use super::graph::{GraphError, RosGraph, SENSOR_DATA};
use super::raw_cdr::RawCdr;
use super::ros_output::RosOutput;
use crate::config::{NODE_NAME, RosArgs};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::{RosMessage, encode_into};

/// Input messages republished (or not: not CDR, or no publisher could be made).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Ros2ReplayCounters {
    pub encodings_published: u64,
    pub inputs_published: u64,
    pub inputs_skipped: u64,
    pub clock_published: u64,
}

/// The replay's node and its input publishers, one per log channel.
pub struct Ros2Replay {
    graph: RosGraph,
    /// The republished inputs' profile: the output's (`qos.output_history`,
    /// `qos.output_depth`). A replay sends in bursts a live camera does not, and with a
    /// keep-last 10 writer a reader slow to acknowledge under load lost a detection.
    input_qos: QosProfile,
    inputs: BTreeMap<u16, Option<Publisher<RawCdr>>>,
    /// `/clock` at log time (`--clock`).
    clock: Option<Publisher<RawCdr>>,
    clock_cdr: Vec<u8>,
    pub counters: Ros2ReplayCounters,
}

fn is_cdr_le(bytes: &[u8]) -> bool {
    bytes.len() >= 4 && bytes[0] == 0 && bytes[1] == 1
}

impl Ros2Replay {
    /// The node, and the encodings' publisher on `output_topic` for the replay's outputs.
    pub fn new(
        ros: &RosArgs,
        output_topic: &str,
        output_qos: QosProfile,
    ) -> Result<(Self, RosOutput), GraphError> {
        let mut graph = RosGraph::new(ros, NODE_NAME, NodeOptions::new())?;
        let output = RosOutput::new(&mut graph, output_topic, output_qos.clone())?;
        let replay = Self {
            graph,
            input_qos: output_qos,
            inputs: BTreeMap::new(),
            clock: None,
            clock_cdr: Vec::new(),
            counters: Ros2ReplayCounters::default(),
        };
        Ok((replay, output))
    }

    /// Publishes `/clock` (`rosgraph_msgs/msg/Clock`, best effort, as ROS 2's clock QoS).
    pub fn enable_clock(&mut self, ros: &RosArgs) -> Result<(), GraphError> {
        let topic = ros.remap("/clock");
        self.clock = Some(
            self.graph
                .publisher(&topic, Clock::TYPE_NAME, SENSOR_DATA)?,
        );
        Ok(())
    }

    /// One `/clock` message at log time `ns` (nanoseconds since the epoch).
    pub fn publish_clock(&mut self, ns: u64) {
        let Some(p) = &self.clock else { return };
        let clock = Clock {
            clock: Time {
                sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
                nanosec: (ns % 1_000_000_000) as u32,
            },
        };
        if encode_into(&clock, &mut self.clock_cdr).is_ok()
            && p.publish(RawCdr::from_encapsulated(&self.clock_cdr))
                .is_ok()
        {
            self.counters.clock_published += 1;
        }
    }

    /// A publisher for a log channel (`None` when it is not CDR or has no usable type).
    pub fn declare_input(&mut self, channel: &mcap::Channel<'_>) {
        let (graph, qos) = (&mut self.graph, &self.input_qos);
        self.inputs.entry(channel.id).or_insert_with(|| {
            if channel.message_encoding != "cdr" {
                return None;
            }
            let ty = channel.schema.as_ref()?.name.clone();
            graph.publisher(&channel.topic, &ty, qos.clone()).ok()
        });
    }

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
