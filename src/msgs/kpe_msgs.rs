//! `kpe_msgs`: the node's output, as defined in `msgs/msg/*.msg` (the one source of truth;
//! `schema` embeds those files and a test checks these structs against them).

use serde::{Deserialize, Serialize};

use super::sensor_msgs::Image;
use super::std_msgs::Header;

/// `kpe_msgs/msg/RoiEncoding`: the encoding of one box.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RoiEncoding {
    pub id: String,
    pub x_min: f64,
    pub y_min: f64,
    pub x_max: f64,
    pub y_max: f64,
    pub clipped: bool,
    pub angles: Vec<f32>,
    pub sparse: Vec<f32>,
    pub dense_channels: u32,
    pub dense_height: u32,
    pub dense_width: u32,
    pub dense: Vec<f32>,
    pub crop: Image,
}

/// `kpe_msgs/msg/RoiEncodingArray`: all boxes of one frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RoiEncodingArray {
    pub header: Header,
    pub image_width: u32,
    pub image_height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub distortion_model: String,
    pub encoding: String,
    pub dense_layout: String,
    pub num_frequencies: u8,
    pub rois: Vec<RoiEncoding>,
}
