//! How every front end (`run`, `replay`, `demo`, the benches) builds what sits around the
//! pipeline from the parameters: the topics after remapping, the pipeline with its fallback
//! calibration, and the shared-memory publisher. One place, so the front ends cannot drift.

use std::path::Path;

use thiserror::Error;

use crate::config::{CalibrationFileError, Parameters, RosArgs, load_calibration};
#[cfg(feature = "iceoryx2")]
use crate::io::iceoryx2::{ShmError, ShmPublisher, ShmSettings};
use crate::pipeline::Pipeline;

#[derive(Debug, Error)]
pub enum WiringError {
    #[error("camera_info_url: {0}")]
    Calibration(#[from] CalibrationFileError),
    #[cfg(feature = "iceoryx2")]
    #[error(transparent)]
    Shm(#[from] ShmError),
}

/// The node's topics, after `-r from:=to` remaps.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    pub camera_info: String,
    pub detections: String,
    pub image: String,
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
            output: ros.remap(&p.topic_output),
            annotations: ros.remap("/kpe/annotations"),
            clock: ros.remap("/clock"),
        }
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

/// The shared-memory publisher of the `iceoryx2.*` parameters, when `on`.
#[cfg(feature = "iceoryx2")]
pub fn shm_publisher(params: &Parameters, on: bool) -> Result<Option<ShmPublisher>, WiringError> {
    if !on {
        return Ok(None);
    }
    Ok(Some(ShmPublisher::new(&ShmSettings::from_params(params))?))
}
