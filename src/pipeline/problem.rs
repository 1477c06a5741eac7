//! `Problem`: why a frame, an input or an output did not go as it should. The pipeline and
//! the outputs both report through it; diagnostics, rosout and the replay
//! summary show its one-line text.

use thiserror::Error;

use crate::encoding::CropError;
use crate::geometry::CalibrationError;

/// Which input a problem concerns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    CameraInfo,
    Detections,
    Image,
    /// `sensor_msgs/CompressedImage` on `<topics.image>/compressed` (`image_transport: compressed`).
    CompressedImage,
    /// `/clock` with `use_sim_time` (read by the ROS 2 front end, counted here).
    Clock,
}

impl std::fmt::Display for Input {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Input::CameraInfo => "camera info",
            Input::Detections => "detections",
            Input::Image => "image",
            Input::CompressedImage => "compressed image",
            Input::Clock => "clock",
        })
    }
}

/// The last thing that went wrong, kept for diagnostics.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Problem {
    /// A payload that does not decode; `reason` is the decoder's own message (the
    /// pipeline's CDR decoder, or a transport's).
    #[error("undecodable {input}: {reason}")]
    Undecodable { input: Input, reason: String },
    #[error("{input} of {len} bytes skipped: larger than limits.max_message_bytes ({limit})")]
    TooLarge {
        input: Input,
        len: usize,
        limit: u64,
    },
    #[error("bad calibration: {0}")]
    BadCalibration(CalibrationError),
    #[error("no crops: {0}")]
    NoCrops(CropError),
    /// An encoder refused a buffer the pipeline sized: a bug, reported rather than panicked.
    #[error("internal: {0}")]
    Internal(String),
    /// An output's own trouble with a frame (the frame still reached the other outputs);
    /// `output` names it as users know it ("shared memory").
    #[error("{output}: {reason}")]
    Output {
        output: &'static str,
        reason: String,
    },
}
