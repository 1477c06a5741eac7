//! RIHS01 type hashes (REP-2011) of every message type the node embeds, against
//! zenoh-ros2-sdk's implementation (`tests/peers/type_hash_peer.py`), given the same
//! definitions; the Jazzy known answers are unit tests of `msgs::type_hash`.

mod common;

use kpe_node::msgs::schema::{definition, full_definition, short_name};
use kpe_node::msgs::type_hash::type_hash;

/// Every message type the node reads, writes or records, with what it refers to.
const TYPES: [&str; 9] = [
    "sensor_msgs/msg/CameraInfo",
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/CompressedImage",
    "vision_msgs/msg/Detection2DArray",
    "kpe_msgs/msg/RoiEncodingArray",
    "diagnostic_msgs/msg/DiagnosticArray",
    "rosgraph_msgs/msg/Clock",
    "foxglove_msgs/msg/ImageAnnotations",
    "std_msgs/msg/Header",
];

/// `{pkg/msg/Type: definition}` of `t` and of each type its full definition names.
fn definitions(t: &str) -> serde_json::Map<String, serde_json::Value> {
    let full = full_definition(t).unwrap_or_else(|| panic!("{t}"));
    let mut names = vec![short_name(t)];
    names.extend(
        full.lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .map(str::to_string),
    );
    names
        .iter()
        .map(|n| {
            let (pkg, ty) = n.split_once('/').expect("pkg/Type");
            let text = definition(n).unwrap_or_else(|| panic!("{n}"));
            (
                format!("{pkg}/msg/{ty}"),
                serde_json::Value::String(text.to_string()),
            )
        })
        .collect()
}

#[test]
fn type_hashes_agree_with_zenoh_ros2_sdk() {
    let dir = common::temp_dir("type_hashes");
    let defs: serde_json::Map<String, serde_json::Value> = TYPES
        .iter()
        .map(|t| (t.to_string(), serde_json::Value::Object(definitions(t))))
        .collect();
    let path = dir.join("defs.json");
    std::fs::write(&path, serde_json::Value::Object(defs).to_string()).expect("write");
    let out = common::run_peer("type_hash_peer.py", &[path.to_str().expect("utf8")]);
    let theirs: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    for t in TYPES {
        let ours = type_hash(t).unwrap_or_else(|| panic!("{t}"));
        assert_eq!(Some(ours.as_str()), theirs[t].as_str(), "{t}");
        println!("{t}: {ours}");
    }
}
