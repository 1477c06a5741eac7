//! The definitions of every type kpe_node uses, as the hash peers read them
//! (`tests/peers/type_hash_peer.py`, `zenoh_peer.py`): `{"messages": {type: {pkg/msg/Type:
//! definition}}, "services": {pkg/srv/Name: {"request", "response", "deps"}}}`.

use kpe_node::msgs::schema::{definition, full_definition, short_name};
use kpe_node::msgs::service_defs::{self, SERVED};

/// The one served service with bounded sequences (ParameterDescriptor's ranges), and its
/// hash as Jazzy publishes it: zenoh-ros2-sdk 0.1.8 has no bounded sequences, so the peers
/// are given this one.
pub const BOUNDED_SEQUENCES: &str = "rcl_interfaces/srv/DescribeParameters";
pub const DESCRIBE_PARAMETERS_JAZZY: &str =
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
pub fn service_definitions() -> serde_json::Value {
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
pub const TYPES: [&str; 9] = [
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
pub fn definitions(t: &str) -> serde_json::Map<String, serde_json::Value> {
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

/// What a node publishes besides its own topics, with the types each one uses.
pub const GRAPH_MESSAGES: [(&str, &[&str]); 3] = [
    ("rcl_interfaces/msg/Log", &["builtin_interfaces/Time"]),
    (
        "rcl_interfaces/msg/ParameterEvent",
        &[
            "builtin_interfaces/Time",
            "rcl_interfaces/Parameter",
            "rcl_interfaces/ParameterValue",
        ],
    ),
    (
        "lifecycle_msgs/msg/TransitionEvent",
        &["lifecycle_msgs/Transition", "lifecycle_msgs/State"],
    ),
];

/// `{pkg/msg/Type: definition}` of a graph message and the types it uses.
fn graph_definitions(t: &str, uses: &[&str]) -> serde_json::Map<String, serde_json::Value> {
    std::iter::once(short_name(t))
        .chain(uses.iter().map(|u| u.to_string()))
        .map(|n| {
            let text = service_defs::message(&n)
                .or_else(|| definition(&n))
                .expect("defined");
            let (pkg, ty) = n.split_once('/').expect("pkg/Type");
            (format!("{pkg}/msg/{ty}"), serde_json::json!(text))
        })
        .collect()
}

/// The whole file the peers read.
pub fn all() -> serde_json::Value {
    let mut defs: serde_json::Map<String, serde_json::Value> = TYPES
        .iter()
        .map(|t| (t.to_string(), serde_json::Value::Object(definitions(t))))
        .collect();
    for (t, uses) in GRAPH_MESSAGES {
        defs.insert(t.to_string(), graph_definitions(t, uses).into());
    }
    serde_json::json!({
        "messages": defs,
        "services": service_definitions(),
        "jazzy_hashes": {BOUNDED_SEQUENCES: DESCRIBE_PARAMETERS_JAZZY},
    })
}
