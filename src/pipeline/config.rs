//! `PipelineConfig`: the few settings the pipeline reads, apart from the node's parameter
//! table, so the core does not depend on how a front end is configured.

use crate::encoding::{DenseShape, EncodingParams, Interpolation, RegionPolicy, TensorNorm};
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

/// What shared memory carries as crops (`crops.format`); messages always carry images.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CropFormat {
    /// The crop's bytes, in the image's own pixel format.
    #[default]
    Image,
    /// Float32 CHW, RGB or mono, normalised ([`TensorNorm`]).
    Tensor,
}

/// How images arrive (`image_transport`, image_transport's transport names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImageTransport {
    /// `sensor_msgs/msg/Image` on `topics.image`.
    #[default]
    Raw,
    /// `sensor_msgs/msg/CompressedImage` (JPEG or PNG) on `<topics.image>/compressed`.
    Compressed,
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
    /// The filter crops are sampled with.
    pub crop_filter: Interpolation,
    /// Crops as normalised tensors in shared memory (`crops.format: tensor`), or not.
    pub crop_tensor: Option<TensorNorm>,
    pub camera_info_policy: CameraInfoPolicy,
    pub sync_slop_ms: f64,
    pub sync_queue_size: u32,
    pub max_rois: u32,
    pub max_frame_bytes: u64,
    /// The largest input message accepted.
    pub max_message_bytes: u64,
    pub image_transport: ImageTransport,
    /// The most pixels a compressed image may decode to (checked before decoding).
    pub max_image_pixels: u64,
}

impl PipelineConfig {
    pub fn crops_enabled(&self) -> bool {
        self.crops.is_some()
    }
    /// Whether crops are on and read from images of `transport`.
    pub fn reads_images(&self, transport: ImageTransport) -> bool {
        self.crops_enabled() && self.image_transport == transport
    }
}
