//! How every front end (`run`, `replay`, `demo`, the benches) builds what sits around the
//! pipeline from the parameters: the topics after remapping, the pipeline with its fallback
//! calibration, and the outputs as a list of sinks. The one place outside a transport's own
//! module that names the transports, so the front ends cannot drift.

use std::path::Path;

use thiserror::Error;

#[cfg(any(feature = "ros2", feature = "mcap"))]
use super::outputs::Outputs;
use crate::config::{CalibrationFileError, Parameters, RosArgs, load_calibration};
#[cfg(feature = "iceoryx2")]
use crate::io::iceoryx2::{ShmError, ShmPublisher, ShmSettings};
#[cfg(feature = "mcap")]
use crate::io::mcap::{FileContents, FileSink, InputLog, WriterError, WriterOptions};
#[cfg(feature = "ros2")]
use crate::io::ros2::{
    GraphError, RosGraph, RosOutput,
    graph::publisher_qos,
    replay_publisher::{ReplayPublishing, Ros2Replay},
};
use crate::pipeline::{INPUTS, Input, Pipeline};

#[derive(Debug, Error)]
pub enum WiringError {
    #[error("camera_info_url: {0}")]
    Calibration(#[from] CalibrationFileError),
    #[cfg(feature = "iceoryx2")]
    #[error(transparent)]
    Shm(#[from] ShmError),
    #[cfg(feature = "mcap")]
    #[error(transparent)]
    File(#[from] WriterError),
    #[cfg(feature = "ros2")]
    #[error(transparent)]
    Graph(#[from] GraphError),
    #[error("{0} output: kpe_node was built without its feature")]
    NotBuilt(&'static str),
}

/// The node's topics, after `-r from:=to` remaps.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    pub camera_info: String,
    pub detections: String,
    pub image: String,
    /// `<image>/compressed`, image_transport's compressed topic.
    pub compressed_image: String,
    pub output: String,
    /// Foxglove image annotations of the output (`/kpe/annotations`).
    pub annotations: String,
    /// The simulated clock (`/clock`), with `use_sim_time`.
    pub clock: String,
}

impl Topics {
    pub fn new(p: &Parameters, ros: &RosArgs) -> Self {
        Self {
            camera_info: ros.remap(&p.topic_camera_info),
            detections: ros.remap(&p.topic_detections),
            image: ros.remap(&p.topic_image),
            // image_transport remaps the base topic, then names the transport's topic.
            compressed_image: format!("{}/compressed", ros.remap(&p.topic_image)),
            output: ros.remap(&p.topic_output),
            annotations: ros.remap("/kpe/annotations"),
            clock: ros.remap("/clock"),
        }
    }

    /// The topic of a pipeline input (`/clock` for `Input::Clock`).
    pub fn input(&self, input: Input) -> &str {
        match input {
            Input::CameraInfo => &self.camera_info,
            Input::Detections => &self.detections,
            Input::Image => &self.image,
            Input::CompressedImage => &self.compressed_image,
            Input::Clock => &self.clock,
        }
    }

    /// The pipeline input whose topic is `topic`, if one is.
    pub fn input_of(&self, topic: &str) -> Option<Input> {
        INPUTS
            .iter()
            .map(|row| row.input)
            .find(|i| self.input(*i) == topic)
    }
}

/// The live transports a run publishes to (`transport.*`, or `replay --publish`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Transports {
    pub ros2: bool,
    pub iceoryx2: bool,
}

impl Transports {
    /// The names `replay --publish` takes, comma separated.
    pub const NAMES: &'static str = "ros2, iceoryx2, both (= ros2,iceoryx2) or none";

    /// A `--publish` list such as `ros2,iceoryx2`; `both` and `none` stay as aliases.
    pub fn parse(list: &str) -> Result<Self, String> {
        let mut t = Self::default();
        for name in list.split(',').map(str::trim) {
            match name {
                "ros2" => t.ros2 = true,
                "iceoryx2" => t.iceoryx2 = true,
                "both" => (t.ros2, t.iceoryx2) = (true, true),
                "none" => {}
                other => return Err(format!("{other:?} is not an output; use {}", Self::NAMES)),
            }
        }
        Ok(t)
    }

    pub fn any(&self) -> bool {
        self.ros2 || self.iceoryx2
    }
}

/// The pipeline of `params`, with `camera_info_url`'s calibration as its fallback.
pub fn pipeline(params: &Parameters) -> Result<Pipeline, WiringError> {
    let mut pipeline = Pipeline::new(&params.pipeline_config());
    if let Some(path) = params.camera_info_url.strip_prefix("file://") {
        pipeline.set_fallback_camera_info(load_calibration(Path::new(path))?);
    }
    Ok(pipeline)
}

/// The shared-memory sink of the `iceoryx2.*` parameters, first in `outputs` (it encodes
/// in place, the others then read its sample).
#[cfg(any(feature = "ros2", feature = "mcap"))]
fn add_shared_memory(outputs: &mut Outputs, params: &Parameters) -> Result<(), WiringError> {
    #[cfg(feature = "iceoryx2")]
    {
        let publisher = ShmPublisher::new(&ShmSettings::from_params(params))?;
        outputs.push(Box::new(publisher));
        Ok(())
    }
    #[cfg(not(feature = "iceoryx2"))]
    {
        let _ = (outputs, params);
        Err(WiringError::NotBuilt("iceoryx2"))
    }
}

/// The node's outputs: shared memory (`transport.iceoryx2`) and the encodings' ROS 2
/// publisher (`transport.ros2`) on `graph`.
#[cfg(feature = "ros2")]
pub fn node_outputs(
    graph: &mut RosGraph,
    params: &Parameters,
    topics: &Topics,
) -> Result<Outputs, WiringError> {
    let mut outputs = Outputs::default();
    if params.transport_iceoryx2 {
        add_shared_memory(&mut outputs, params)?;
    }
    if params.transport_ros2 {
        let qos = publisher_qos(params, &topics.output);
        outputs.push(Box::new(RosOutput::new(graph, &topics.output, qos)?));
    }
    Ok(outputs)
}

/// What a replay writes and publishes.
#[cfg(feature = "mcap")]
#[derive(Debug, Clone)]
pub struct ReplayPlan<'a> {
    /// The output file, if any, with its chunk compression.
    pub file: Option<(&'a Path, &'a WriterOptions)>,
    /// Copy the input messages into the file.
    pub passthrough: bool,
    pub transports: Transports,
    /// With ROS 2: republish the input messages (`--publish-inputs`).
    pub publish_inputs: bool,
    /// With ROS 2: publish `/clock` at log time (`--clock`).
    pub clock: bool,
}

/// A replay's outputs, in the order frames reach them: shared memory, the file, ROS 2.
#[cfg(feature = "mcap")]
pub fn replay_outputs(
    log: &InputLog,
    plan: &ReplayPlan<'_>,
    params: &Parameters,
    ros: &RosArgs,
) -> Result<Outputs, WiringError> {
    let topics = Topics::new(params, ros);
    let mut outputs = Outputs::default();
    if plan.transports.iceoryx2 {
        add_shared_memory(&mut outputs, params)?;
    }
    if let Some((path, options)) = plan.file {
        let contents = FileContents {
            output_topic: &topics.output,
            annotations_topic: params
                .annotations_enabled
                .then_some(&topics.annotations[..]),
            passthrough: plan.passthrough,
        };
        outputs.push(Box::new(FileSink::create(path, options, &contents)?));
    }
    if plan.transports.ros2 {
        add_ros2_replay(&mut outputs, log, plan, params, ros, &topics)?;
    }
    Ok(outputs)
}

#[cfg(feature = "mcap")]
fn add_ros2_replay(
    outputs: &mut Outputs,
    log: &InputLog,
    plan: &ReplayPlan<'_>,
    params: &Parameters,
    ros: &RosArgs,
    topics: &Topics,
) -> Result<(), WiringError> {
    #[cfg(feature = "ros2")]
    {
        let qos = publisher_qos(params, &topics.output);
        let publishing = ReplayPublishing {
            inputs: plan.publish_inputs,
            clock: plan.clock,
        };
        let channels = match plan.publish_inputs {
            true => log.channels(),
            false => Vec::new(),
        };
        let replay = Ros2Replay::new(ros, &topics.output, qos, publishing, &channels)?;
        outputs.push(Box::new(replay));
        Ok(())
    }
    #[cfg(not(feature = "ros2"))]
    {
        let _ = (outputs, log, plan, params, ros, topics);
        Err(WiringError::NotBuilt("ros2"))
    }
}
