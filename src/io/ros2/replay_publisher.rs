//! The ROS 2 side of `kpe_node replay --publish ros2`, as one sink of the replay's
//! `Outputs`: a node with the encodings' publisher, and, with `--publish-inputs`, the log's
//! own messages on their topics (as `ros2 bag play` does), bytes as recorded; with
//! `--clock`, `/clock` at log time.

use std::collections::BTreeMap;
use std::time::Duration;

use ros2_client::{NodeOptions, QosProfile};

use super::middleware::Publisher;

use super::graph::{GraphError, RosGraph, SENSOR_DATA};
use super::raw_cdr::RawCdr;
use super::ros_output::RosOutput;
use crate::config::{NODE_NAME, RosArgs};

use crate::io::sink::{InputMessage, OutputError, Sink, SinkCounter, SinkReport};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::{RosMessage, encode_into};
use crate::pipeline::{BlockView, EncodedFrame};

/// How long the replay's node stays at most after its last message for its reliable
/// subscribers to acknowledge everything (as `ros2 bag play --wait-for-all-acked`): they may
/// still be repairing the last samples (a lost datagram is resent on their acknack), and
/// leaving at once drops them with the participant. A fixed one-second linger once lost the
/// last detection of a replay under load (issue 34).
const ACK_WAIT: Duration = Duration::from_secs(10);

/// Input messages republished (or not: not CDR, or no publisher could be made).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Ros2ReplayCounters {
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
    output: RosOutput,
    publish_inputs: bool,
}

/// What the replay's ROS 2 side publishes besides the encodings.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReplayPublishing {
    /// `--publish-inputs`: the log's own messages.
    pub inputs: bool,
    /// `--clock`: `/clock` at log time.
    pub clock: bool,
}

fn is_cdr_le(bytes: &[u8]) -> bool {
    bytes.len() >= 4 && bytes[0] == 0 && bytes[1] == 1
}

impl Ros2Replay {
    /// The node with the encodings' publisher on `output_topic`, and the input publishers
    /// of every channel of `channels` when inputs are republished (declared before the first
    /// message, so that subscribers have matched them by then).
    pub fn new(
        ros: &RosArgs,
        output_topic: &str,
        output_qos: QosProfile,
        publishing: ReplayPublishing,
        channels: &[std::sync::Arc<mcap::Channel<'_>>],
    ) -> Result<Self, GraphError> {
        let mut graph = RosGraph::new(ros, NODE_NAME, NodeOptions::new())?;
        let output = RosOutput::new(&mut graph, output_topic, output_qos.clone())?;
        let mut replay = Self {
            graph,
            input_qos: output_qos,
            inputs: BTreeMap::new(),
            clock: None,
            clock_cdr: Vec::new(),
            counters: Ros2ReplayCounters::default(),
            output,
            publish_inputs: publishing.inputs,
        };
        if publishing.inputs {
            channels.iter().for_each(|c| replay.declare_input(c));
        }
        if publishing.clock {
            replay.enable_clock(ros)?;
        }
        Ok(replay)
    }

    /// Publishes `/clock` (`rosgraph_msgs/msg/Clock`, best effort, as ROS 2's clock QoS).
    fn enable_clock(&mut self, ros: &RosArgs) -> Result<(), GraphError> {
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
    fn declare_input(&mut self, channel: &mcap::Channel<'_>) {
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

/// The encodings go out as the node's do (`RosOutput`); the replay adds its inputs and clock.
impl Sink for Ros2Replay {
    fn name(&self) -> &'static str {
        self.output.name()
    }

    fn write(
        &mut self,
        frame: &EncodedFrame,
        view: &BlockView<'_>,
        cdr: &[u8],
    ) -> Result<(), OutputError> {
        self.output.write(frame, view, cdr)
    }

    fn pass_input(&mut self, m: &InputMessage<'_>) -> Result<(), OutputError> {
        if self.publish_inputs {
            self.publish_input(&m.channel, &m.data);
        }
        Ok(())
    }

    fn clock_tick(&mut self, ns: u64) {
        self.publish_clock(ns);
    }

    fn report(&self) -> SinkReport {
        let mut report = self.output.report();
        let c = &self.counters;
        report.counters.extend([
            SinkCounter::new(
                "inputs_published",
                "ros2 inputs republished",
                c.inputs_published,
            ),
            SinkCounter::new(
                "inputs_skipped",
                "ros2 inputs not republished",
                c.inputs_skipped,
            ),
            SinkCounter::new("clock_published", "ros2 clock messages", c.clock_published),
        ]);
        report
    }

    fn summary_line(&self) -> Option<String> {
        let c = &self.counters;
        let clock = match c.clock_published {
            0 => String::new(),
            n => format!(", {n} /clock messages"),
        };
        Some(format!(
            "ros2: {} encodings published, {} input messages republished, {} not republished{clock}",
            self.output.published, c.inputs_published, c.inputs_skipped
        ))
    }

    fn finish(self: Box<Self>) -> Result<(), OutputError> {
        // One deadline for all the writers; the clock is best effort (nothing to wait for).
        let end = std::time::Instant::now() + ACK_WAIT;
        let left = || end.saturating_duration_since(std::time::Instant::now());
        let mut acked = self.output.wait_for_acknowledgments(left());
        for p in self.inputs.values().flatten() {
            acked &= super::patched_dds::wait_for_acknowledgments(p, left());
        }
        if !acked {
            eprintln!(
                "kpe_node replay: some ROS 2 subscribers had not acknowledged every message after {} s",
                ACK_WAIT.as_secs()
            );
        }
        Ok(())
    }
}
