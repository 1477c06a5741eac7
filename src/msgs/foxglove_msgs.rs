//! `foxglove_msgs`: the image annotations Foxglove draws over an image (boxes and labels),
//! which `replay` and `demo` write next to the encodings so a log can be looked at.

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;

/// `foxglove_msgs/msg/Point2`: image coordinates whose origin is the top-left corner of the
/// top-left pixel (ROS puts pixel centres at integers: add half a pixel).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point2 {
    pub x: f64,
    pub y: f64,
}

/// `foxglove_msgs/msg/Color`, each channel 0..1.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

/// `foxglove_msgs/msg/CircleAnnotation`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CircleAnnotation {
    pub timestamp: Time,
    pub position: Point2,
    pub diameter: f64,
    pub thickness: f64,
    pub fill_color: Color,
    pub outline_color: Color,
}

/// `foxglove_msgs/msg/PointsAnnotation`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointsAnnotation {
    pub timestamp: Time,
    /// 1 POINTS, 2 LINE_LOOP, 3 LINE_STRIP, 4 LINE_LIST.
    pub r#type: u8,
    pub points: Vec<Point2>,
    pub outline_color: Color,
    pub outline_colors: Vec<Color>,
    pub fill_color: Color,
    pub thickness: f64,
}

/// `PointsAnnotation.type` of a closed polygon.
pub const LINE_LOOP: u8 = 2;

/// `foxglove_msgs/msg/TextAnnotation`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TextAnnotation {
    pub timestamp: Time,
    /// The bottom-left corner of the text.
    pub position: Point2,
    pub text: String,
    pub font_size: f64,
    pub text_color: Color,
    pub background_color: Color,
}

/// `foxglove_msgs/msg/ImageAnnotations`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ImageAnnotations {
    pub circles: Vec<CircleAnnotation>,
    pub points: Vec<PointsAnnotation>,
    pub texts: Vec<TextAnnotation>,
}
