//! RIHS01 type hashes (REP-2011) of every message type the node embeds, against
//! zenoh-ros2-sdk's implementation (`tests/peers/type_hash_peer.py`), given the same
//! definitions; the Jazzy known answers are unit tests of `msgs::type_hash`.

mod common;

use kpe_node::msgs::schema::{definition, full_definition, short_name};
use kpe_node::msgs::service_defs::{self, SERVED};
use kpe_node::msgs::type_hash::{service_hash, type_hash};

/// The one served service with bounded sequences (ParameterDescriptor's ranges), and its
/// hash as Jazzy publishes it.
const BOUNDED_SEQUENCES: &str = "rcl_interfaces/srv/DescribeParameters";
const DESCRIBE_PARAMETERS_JAZZY: &str =
    "RIHS01_845b484d71eb0673dae682f2e3ba3c4851a65a3dcfb97bddd82c5b57e91e4cff";

/// The message types the served services use, as `pkg/msg/Type`.
const SERVICE_MESSAGES: [&str; 11] = [
    "rcl_interfaces/ParameterValue",
    "rcl_interfaces/Parameter",
    "rcl_interfaces/SetParametersResult",
    "rcl_interfaces/ListParametersResult",
    "rcl_interfaces/ParameterDescriptor",
    "rcl_interfaces/FloatingPointRange",
    "rcl_interfaces/IntegerRange",
    "lifecycle_msgs/State",
    "lifecycle_msgs/Transition",
    "lifecycle_msgs/TransitionDescription",
    "builtin_interfaces/Time",
];

/// The peer's input for the served services: each one's request and response, and every
/// message type they may use.
fn service_definitions() -> serde_json::Value {
    let deps: serde_json::Map<String, serde_json::Value> = SERVICE_MESSAGES
        .iter()
        .map(|n| {
            let text = service_defs::message(n).or_else(|| definition(n)).expect(n);
            let (pkg, ty) = n.split_once('/').expect("pkg/Type");
            (format!("{pkg}/msg/{ty}"), serde_json::json!(text))
        })
        .collect();
    SERVED
        .iter()
        .map(|s| {
            let (request, response) = service_defs::service(s).expect(s);
            let entry = serde_json::json!({"request": request, "response": response, "deps": deps});
            (s.to_string(), entry)
        })
        .collect::<serde_json::Map<_, _>>()
        .into()
}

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
fn type_hashes_of_messages_and_services_agree_with_zenoh_ros2_sdk() {
    let dir = common::temp_dir("type_hashes");
    let defs: serde_json::Map<String, serde_json::Value> = TYPES
        .iter()
        .map(|t| (t.to_string(), serde_json::Value::Object(definitions(t))))
        .collect();
    let path = dir.join("defs.json");
    let all = serde_json::json!({"messages": defs, "services": service_definitions()});
    std::fs::write(&path, all.to_string()).expect("write");
    let out = common::run_peer("type_hash_peer.py", &[path.to_str().expect("utf8")]);
    let theirs: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    for t in TYPES {
        let ours = type_hash(t).unwrap_or_else(|| panic!("{t}"));
        assert_eq!(Some(ours.as_str()), theirs[t].as_str(), "{t}");
        println!("{t}: {ours}");
    }
    for srv in SERVED {
        let ours = service_hash(srv).unwrap_or_else(|| panic!("{srv}"));
        if srv == BOUNDED_SEQUENCES {
            // zenoh-ros2-sdk 0.1.8 reads `IntegerRange[<=1]` as a type named so (it has no
            // bounded sequences), so it differs here; ours is Jazzy's published hash.
            assert_ne!(
                Some(ours.as_str()),
                theirs[srv].as_str(),
                "{srv}: the peer learnt them"
            );
            assert_eq!(ours, DESCRIBE_PARAMETERS_JAZZY, "{srv}");
        } else {
            assert_eq!(Some(ours.as_str()), theirs[srv].as_str(), "{srv}");
        }
        println!("{srv}: {ours}");
    }
}
