//! RIHS01 type hashes (REP-2011) of every message type the node embeds, against
//! zenoh-ros2-sdk's implementation (`tests/peers/type_hash_peer.py`), given the same
//! definitions; the Jazzy known answers are unit tests of `msgs::type_hash`.

mod common;

use common::type_defs::{
    self, BOUNDED_SEQUENCES, DESCRIBE_PARAMETERS_JAZZY, GRAPH_MESSAGES, TYPES,
};
use kpe_node::msgs::service_defs::SERVED;
use kpe_node::msgs::type_hash::{service_hash, type_hash};

#[test]
fn type_hashes_of_messages_and_services_agree_with_zenoh_ros2_sdk() {
    let dir = common::temp_dir("type_hashes");
    let path = dir.join("defs.json");
    std::fs::write(&path, type_defs::all().to_string()).expect("write");
    let out = common::run_peer("type_hash_peer.py", &[path.to_str().expect("utf8")]);
    let theirs: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    for t in TYPES.into_iter().chain(GRAPH_MESSAGES.map(|(t, _)| t)) {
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

/// The DDS topics of the node's endpoints, with their types (`pkg/msg/Type` or `pkg/srv/Type`).
const DDS_ENDPOINTS: [(&str, &str); 6] = [
    ("rt/camera/camera_info", "sensor_msgs/msg/CameraInfo"),
    ("rt/detections", "vision_msgs/msg/Detection2DArray"),
    ("rt/kpe/encodings", "kpe_msgs/msg/RoiEncodingArray"),
    ("rt/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
    ("rt/rosout", "rcl_interfaces/msg/Log"),
    (
        "rq/kpe_encoder/list_parametersRequest",
        "rcl_interfaces/srv/ListParameters",
    ),
];

#[test]
fn a_cyclone_peer_reads_the_type_hash_in_each_dds_endpoints_user_data() {
    let topics: Vec<&str> = DDS_ENDPOINTS.iter().map(|(t, _)| *t).collect();
    let (ok, out) = common::in_netns("node_typehash.sh", &[("TOPICS", &topics.join(" "))]);
    assert!(ok, "{out}");
    let json = out
        .lines()
        .find(|l| l.starts_with('{'))
        .unwrap_or_else(|| panic!("{out}"));
    let seen: serde_json::Value = serde_json::from_str(json).expect("json");
    for (topic, ty) in DDS_ENDPOINTS {
        let hash = match ty.contains("/srv/") {
            true => service_hash(ty),
            false => type_hash(ty),
        };
        let want = format!("typehash={};", hash.expect(ty));
        assert_eq!(seen[topic].as_str(), Some(want.as_str()), "{topic}");
        println!("{topic}: {want}");
    }
}
