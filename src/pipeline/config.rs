//! `PipelineConfig`: the few settings the pipeline reads, apart from the node's parameter
//! table, so the core does not depend on how a front end is configured.

use crate::encoding::{DenseShape, EncodingParams, RegionPolicy};
use crate::geometry::LensMode;

/// What each box is encoded into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    #[default]
    Sparse,
    Dense,
    Both,
}

impl Mode {
    pub fn sparse(self) -> bool {
        matches!(self, Mode::Sparse | Mode::Both)
    }
    pub fn dense(self) -> bool {
        matches!(self, Mode::Dense | Mode::Both)
    }
}

/// Which CameraInfo a frame uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CameraInfoPolicy {
    /// Use the latest CameraInfo received (camera info is often latched or slow).
    #[default]
    Latest,
    /// Use only a CameraInfo with the detections' exact stamp.
    Exact,
}

/// Everything the pipeline needs to know, checked by whoever built it.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineConfig {
    pub mode: Mode,
    /// The encodings, with the dense grid already the crop's when crops are on.
    pub encoding: EncodingParams,
    pub lens: LensMode,
    pub image_is_rectified: bool,
    /// From the detector's box to the region encoded and cropped.
    pub region: RegionPolicy,
    /// Crop samples outside the image, with `keep` and `paper`.
    pub pad_value: u16,
    /// Crops of this grid (the dense grid), or none.
    pub crops: Option<DenseShape>,
    pub camera_info_policy: CameraInfoPolicy,
    pub sync_slop_ms: f64,
    pub sync_queue_size: u32,
    pub max_rois: u32,
    pub max_frame_bytes: u64,
    /// The largest input message accepted.
    pub max_message_bytes: u64,
}

impl PipelineConfig {
    pub fn crops_enabled(&self) -> bool {
        self.crops.is_some()
    }
}
