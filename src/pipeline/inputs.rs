//! The pipeline's inputs as one table: which messages it reads, the parameter that names
//! each topic, and its ROS type. The node's subscriptions, `replay`'s dispatch and checks,
//! `record`'s default topics and the sequence-gap counters all read this table, so a new
//! input is a row here, a decoder arm in `Pipeline::push`, and its parameter.
//!
//! `HeldImage` is an image as it arrived: a decoded message, or CDR bytes whose header alone
//! was read (to match it by stamp), decoded only when a frame that needs it is emitted.

use super::compressed::{self, DecodeError, DecodeLimits, ImageDecoder};
use super::config::{ImageTransport, PipelineConfig};
use super::problem::Input;
use crate::msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use crate::msgs::std_msgs::Header;
use crate::msgs::vision_msgs::Detection2DArray;
use crate::msgs::{self, CdrError, RosMessage};

/// One input of the pipeline.
#[derive(Debug, Clone, Copy)]
pub struct InputRow {
    pub input: Input,
    /// The parameter whose value is the topic (before remapping).
    pub topic_parameter: &'static str,
    /// What follows that topic (image_transport's `/compressed`).
    pub topic_suffix: &'static str,
    /// `pkg/msg/Type`.
    pub type_name: &'static str,
    /// Whether a pipeline of this configuration reads it (the image only with crops).
    pub wanted: fn(&PipelineConfig) -> bool,
}

/// Every input, in the order front ends list them.
pub const INPUTS: [InputRow; 4] = [
    InputRow {
        input: Input::CameraInfo,
        topic_parameter: "topics.camera_info",
        topic_suffix: "",
        type_name: CameraInfo::TYPE_NAME,
        wanted: |_| true,
    },
    InputRow {
        input: Input::Detections,
        topic_parameter: "topics.detections",
        topic_suffix: "",
        type_name: Detection2DArray::TYPE_NAME,
        wanted: |_| true,
    },
    InputRow {
        input: Input::Image,
        topic_parameter: "topics.image",
        topic_suffix: "",
        type_name: Image::TYPE_NAME,
        wanted: |c| c.reads_images(ImageTransport::Raw),
    },
    InputRow {
        input: Input::CompressedImage,
        topic_parameter: "topics.image",
        topic_suffix: "/compressed",
        type_name: CompressedImage::TYPE_NAME,
        wanted: |c| c.reads_images(ImageTransport::Compressed),
    },
];

/// The row of `input` (`None` for `/clock`, which the ROS 2 front end reads itself).
pub fn input_row(input: Input) -> Option<&'static InputRow> {
    INPUTS.iter().find(|r| r.input == input)
}

/// An image as received, decoded when a frame that needs it is emitted.
#[derive(Debug, Clone)]
pub enum HeldImage {
    Decoded(Image),
    Cdr {
        header: Header,
        bytes: Vec<u8>,
    },
    /// A `sensor_msgs/CompressedImage`, its pixels not decoded yet.
    Compressed(CompressedImage),
}

/// Why a held image gave no pixels.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error(transparent)]
    Cdr(#[from] CdrError),
    #[error(transparent)]
    Decode(#[from] DecodeError),
}

impl HeldImage {
    /// The CDR bytes of an image, of which only the header is read now.
    pub fn from_cdr(bytes: &[u8]) -> Result<Self, CdrError> {
        // A message decodes from its prefix: trailing bytes are ignored.
        let header = msgs::decode::<Header>(bytes)?;
        Ok(HeldImage::Cdr {
            header,
            bytes: bytes.to_vec(),
        })
    }

    pub fn stamp_ns(&self) -> i64 {
        match self {
            HeldImage::Decoded(i) => i.header.stamp.as_nanos(),
            HeldImage::Cdr { header, .. } => header.stamp.as_nanos(),
            HeldImage::Compressed(c) => c.header.stamp.as_nanos(),
        }
    }

    /// The image, decoded now if it was kept as bytes (a compressed one into `decoder`'s
    /// buffer, which takes it back after the crops).
    pub fn into_image(
        self,
        decoder: &mut ImageDecoder,
        limits: DecodeLimits,
    ) -> Result<Image, ImageError> {
        match self {
            HeldImage::Decoded(i) => Ok(i),
            HeldImage::Cdr { bytes, .. } => Ok(msgs::decode(&bytes)?),
            HeldImage::Compressed(c) => Ok(decoder.decode(&compressed::view(&c), limits)?),
        }
    }
}
