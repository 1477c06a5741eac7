//! ROS 2 message types the node reads and writes, their CDR encoding and their schemas.
//!
//! Plain serde structs whose field order is the CDR wire order, so one derive gives both the
//! in-memory type and its serialisation. Grouped by ROS package; `schema` holds the
//! `ros2msg` definition texts that MCAP files carry.

pub mod builtin_interfaces;
pub mod cdr;
pub mod detection_boxes;
pub mod diagnostic_msgs;
pub mod foxglove_msgs;
pub mod geometry_msgs;
pub mod kpe_msgs;
pub mod lifecycle_msgs;
pub mod rosgraph_msgs;
pub mod schema;
pub mod sensor_msgs;
pub mod service_defs;
pub mod std_msgs;
pub mod type_hash;
pub mod vision_msgs;

pub use cdr::{CdrError, decode, decode_borrowed, encode, encode_into};

/// A ROS 2 message type: its name and (through `schema`) its full definition.
pub trait RosMessage: serde::Serialize + serde::de::DeserializeOwned {
    /// `pkg/msg/Type`, as on the wire and in MCAP schemas.
    const TYPE_NAME: &'static str;
}

macro_rules! ros_message {
    ($($t:ty => $name:literal),* $(,)?) => {
        $(impl RosMessage for $t {
            const TYPE_NAME: &'static str = $name;
        })*
    };
}

ros_message! {
    builtin_interfaces::Time => "builtin_interfaces/msg/Time",
    std_msgs::Header => "std_msgs/msg/Header",
    sensor_msgs::RegionOfInterest => "sensor_msgs/msg/RegionOfInterest",
    sensor_msgs::CameraInfo => "sensor_msgs/msg/CameraInfo",
    sensor_msgs::Image => "sensor_msgs/msg/Image",
    sensor_msgs::CompressedImage => "sensor_msgs/msg/CompressedImage",
    geometry_msgs::Point => "geometry_msgs/msg/Point",
    geometry_msgs::Quaternion => "geometry_msgs/msg/Quaternion",
    geometry_msgs::Pose => "geometry_msgs/msg/Pose",
    geometry_msgs::PoseWithCovariance => "geometry_msgs/msg/PoseWithCovariance",
    vision_msgs::Point2D => "vision_msgs/msg/Point2D",
    vision_msgs::Pose2D => "vision_msgs/msg/Pose2D",
    vision_msgs::BoundingBox2D => "vision_msgs/msg/BoundingBox2D",
    vision_msgs::BoundingBox2DArray => "vision_msgs/msg/BoundingBox2DArray",
    vision_msgs::ObjectHypothesis => "vision_msgs/msg/ObjectHypothesis",
    vision_msgs::ObjectHypothesisWithPose => "vision_msgs/msg/ObjectHypothesisWithPose",
    vision_msgs::Detection2D => "vision_msgs/msg/Detection2D",
    vision_msgs::Detection2DArray => "vision_msgs/msg/Detection2DArray",
    diagnostic_msgs::KeyValue => "diagnostic_msgs/msg/KeyValue",
    diagnostic_msgs::DiagnosticStatus => "diagnostic_msgs/msg/DiagnosticStatus",
    diagnostic_msgs::DiagnosticArray => "diagnostic_msgs/msg/DiagnosticArray",
    foxglove_msgs::Point2 => "foxglove_msgs/msg/Point2",
    foxglove_msgs::Color => "foxglove_msgs/msg/Color",
    foxglove_msgs::CircleAnnotation => "foxglove_msgs/msg/CircleAnnotation",
    foxglove_msgs::PointsAnnotation => "foxglove_msgs/msg/PointsAnnotation",
    foxglove_msgs::TextAnnotation => "foxglove_msgs/msg/TextAnnotation",
    foxglove_msgs::ImageAnnotations => "foxglove_msgs/msg/ImageAnnotations",
    rosgraph_msgs::Clock => "rosgraph_msgs/msg/Clock",
    lifecycle_msgs::TransitionEvent => "lifecycle_msgs/msg/TransitionEvent",
    kpe_msgs::RoiEncoding => "kpe_msgs/msg/RoiEncoding",
    kpe_msgs::RoiEncodingArray => "kpe_msgs/msg/RoiEncodingArray",
}
