//! `ros2msg` schema texts, as rosbag2 writes them into MCAP files: the type's own definition,
//! then each dependency once, after a line of 80 `=` and a line `MSG: pkg/Type`.
//!
//! Upstream types are given by their field lists (names, types, constants, defaults); the
//! kpe_msgs definitions are the `.msg` files of `msgs/`, embedded verbatim.

/// The definition text of a type, by `pkg/Type` or `pkg/msg/Type`.
pub fn definition(type_name: &str) -> Option<&'static str> {
    Some(match short_name(type_name).as_str() {
        "builtin_interfaces/Time" => "int32 sec\nuint32 nanosec\n",
        "std_msgs/Header" => "builtin_interfaces/Time stamp\nstring frame_id\n",
        "sensor_msgs/RegionOfInterest" => {
            "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"
        }
        "sensor_msgs/CameraInfo" => {
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\n\
             float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n"
        }
        "sensor_msgs/Image" => {
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n"
        }
        "sensor_msgs/CompressedImage" => "std_msgs/Header header\nstring format\nuint8[] data\n",
        "geometry_msgs/Point" => "float64 x\nfloat64 y\nfloat64 z\n",
        "geometry_msgs/Quaternion" => "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
        "geometry_msgs/Pose" => "Point position\nQuaternion orientation\n",
        "geometry_msgs/PoseWithCovariance" => "Pose pose\nfloat64[36] covariance\n",
        "vision_msgs/Point2D" => "float64 x\nfloat64 y\n",
        "vision_msgs/Pose2D" => "Point2D position\nfloat64 theta\n",
        "vision_msgs/BoundingBox2D" => "Pose2D center\nfloat64 size_x\nfloat64 size_y\n",
        "vision_msgs/BoundingBox2DArray" => "std_msgs/Header header\nBoundingBox2D[] boxes\n",
        "vision_msgs/ObjectHypothesis" => "string class_id\nfloat64 score\n",
        "vision_msgs/ObjectHypothesisWithPose" => {
            "ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose\n"
        }
        "vision_msgs/Detection2D" => {
            "std_msgs/Header header\nObjectHypothesisWithPose[] results\nBoundingBox2D bbox\nstring id\n"
        }
        "vision_msgs/Detection2DArray" => "std_msgs/Header header\nDetection2D[] detections\n",
        "diagnostic_msgs/KeyValue" => "string key\nstring value\n",
        "diagnostic_msgs/DiagnosticStatus" => {
            "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\nstring message\n\
             string hardware_id\nKeyValue[] values\n"
        }
        "diagnostic_msgs/DiagnosticArray" => "std_msgs/Header header\nDiagnosticStatus[] status\n",
        "rosgraph_msgs/Clock" => "builtin_interfaces/Time clock\n",
        "foxglove_msgs/Point2" => "float64 x\nfloat64 y\n",
        "foxglove_msgs/Color" => "float64 r\nfloat64 g\nfloat64 b\nfloat64 a\n",
        "foxglove_msgs/CircleAnnotation" => {
            "builtin_interfaces/Time timestamp\nfoxglove_msgs/Point2 position\nfloat64 diameter\n\
             float64 thickness\nfoxglove_msgs/Color fill_color\nfoxglove_msgs/Color outline_color\n"
        }
        "foxglove_msgs/PointsAnnotation" => {
            "uint8 UNKNOWN=0\nuint8 POINTS=1\nuint8 LINE_LOOP=2\nuint8 LINE_STRIP=3\nuint8 LINE_LIST=4\n\
             builtin_interfaces/Time timestamp\nuint8 type\nfoxglove_msgs/Point2[] points\n\
             foxglove_msgs/Color outline_color\nfoxglove_msgs/Color[] outline_colors\n\
             foxglove_msgs/Color fill_color\nfloat64 thickness\n"
        }
        "foxglove_msgs/TextAnnotation" => {
            "builtin_interfaces/Time timestamp\nfoxglove_msgs/Point2 position\nstring text\n\
             float64 font_size\nfoxglove_msgs/Color text_color\nfoxglove_msgs/Color background_color\n"
        }
        "foxglove_msgs/ImageAnnotations" => {
            "foxglove_msgs/CircleAnnotation[] circles\nfoxglove_msgs/PointsAnnotation[] points\n\
             foxglove_msgs/TextAnnotation[] texts\n"
        }
        "kpe_msgs/RoiEncoding" => include_str!("../../msgs/msg/RoiEncoding.msg"),
        "kpe_msgs/RoiEncodingArray" => include_str!("../../msgs/msg/RoiEncodingArray.msg"),
        _ => return None,
    })
}

/// `pkg/msg/Type` -> `pkg/Type`.
pub fn short_name(type_name: &str) -> String {
    match type_name.split('/').collect::<Vec<_>>()[..] {
        [pkg, "msg", ty] => format!("{pkg}/{ty}"),
        _ => type_name.to_string(),
    }
}

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// One field or constant line of a definition: `(type, name)`, comments and defaults aside.
pub fn fields(definition: &str) -> Vec<(String, String)> {
    definition
        .lines()
        .filter_map(|line| {
            let line = line.split('#').next().unwrap_or("").trim();
            let mut parts = line.split_whitespace();
            let ty = parts.next()?;
            let name = parts.next()?;
            // rosidl's rule: a line is a constant when what follows its type holds an '='.
            if line[ty.len()..].contains('=') {
                return None; // a constant
            }
            Some((ty.to_string(), name.to_string()))
        })
        .collect()
}

/// The non-primitive types a definition refers to, as full `pkg/Type` names.
fn dependencies(package: &str, definition: &str) -> Vec<String> {
    fields(definition)
        .into_iter()
        .filter_map(|(ty, _)| {
            let base = ty.split('[').next().unwrap_or("");
            let base = base.split("<=").next().unwrap_or(base);
            if PRIMITIVES.contains(&base) {
                None
            } else if base.contains('/') {
                Some(short_name(base))
            } else {
                Some(format!("{package}/{base}"))
            }
        })
        .collect()
}

/// The complete `ros2msg` definition of a type (e.g. `kpe_msgs/msg/RoiEncodingArray`):
/// its own text, then every dependency once in depth-first order. `None` for unknown types.
pub fn full_definition(type_name: &str) -> Option<String> {
    let top = short_name(type_name);
    let mut out = definition(&top)?.to_string();
    let mut seen = vec![top.clone()];
    let mut stack: Vec<String> = deps_of(&top).into_iter().rev().collect();
    while let Some(t) = stack.pop() {
        if seen.contains(&t) {
            continue;
        }
        let text = definition(&t)?;
        if !out.ends_with('\n') {
            out.push('\n');
        }
        out.push_str(&"=".repeat(80));
        out.push_str(&format!("\nMSG: {t}\n"));
        out.push_str(text);
        stack.extend(deps_of(&t).into_iter().rev());
        seen.push(t);
    }
    Some(out)
}

fn deps_of(t: &str) -> Vec<String> {
    let package = t.split('/').next().unwrap_or("");
    definition(t)
        .map(|d| dependencies(package, d))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_definition_lists_each_dependency_once() {
        let d = full_definition("kpe_msgs/msg/RoiEncodingArray").unwrap();
        for t in [
            "kpe_msgs/RoiEncoding",
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "sensor_msgs/Image",
        ] {
            assert_eq!(d.matches(&format!("MSG: {t}\n")).count(), 1, "{t}");
        }
        assert!(d.starts_with("# The positional encodings of all boxes"));
        assert!(d.contains(&format!("\n{}\nMSG: std_msgs/Header\n", "=".repeat(80))));
        let v = full_definition("vision_msgs/msg/Detection2DArray").unwrap();
        assert_eq!(v.matches("MSG: ").count(), 12, "{v}");
        assert!(full_definition("nope/msg/Nothing").is_none());
    }
}
