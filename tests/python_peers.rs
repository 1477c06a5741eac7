//! Cross-language checks against independent implementations (Python `rosbags` and
//! `mcap-ros2-support`): kpe_node's bytes and schemas decode there to the same values, their
//! encodings decode here to the same values and re-encode byte for byte, and the `.msg`
//! files parse to SPEC §4's fields.

mod common;

use kpe_node::msgs::{RosMessage, decode, encode, schema};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}

fn case<T: RosMessage + Serialize>(v: &T) -> Value {
    json!({
        "type": T::TYPE_NAME,
        "schema": schema::full_definition(T::TYPE_NAME).expect("schema"),
        "cdr": hex(&encode(v).expect("encode")),
        "values": serde_json::to_value(v).expect("json"),
    })
}

/// Decodes a peer's encoding, compares with the values, and re-encodes byte for byte.
fn check_back<T: RosMessage + Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(
    c: &Value,
) {
    let bytes = unhex(c["cdr"].as_str().expect("cdr"));
    let decoded: T = decode(&bytes).expect("decode peer bytes");
    let want: T = serde_json::from_value(c["values"].clone()).expect("values");
    assert_eq!(decoded, want, "{}", T::TYPE_NAME);
    assert_eq!(
        encode(&decoded).expect("encode"),
        bytes,
        "{} re-encoded",
        T::TYPE_NAME
    );
}

#[test]
fn cdr_and_schemas_agree_with_python_decoders() {
    use kpe_node::msgs::{diagnostic_msgs as d, kpe_msgs as k, sensor_msgs as s, vision_msgs as v};
    let cases = vec![
        case(&common::roi_array()),
        case(&common::roi_encoding()),
        case(&common::camera_info()),
        case(&common::image()),
        case(&common::detections()),
        case(&common::detection(1)),
        case(&v::BoundingBox2DArray {
            header: common::header("b"),
            boxes: vec![common::detection(2).bbox],
        }),
        case(&common::diagnostics()),
        case(&common::header("h")),
    ];
    let dir = common::temp_dir("cdr_peer");
    let (inp, out) = (dir.join("cases.json"), dir.join("back.json"));
    std::fs::write(&inp, serde_json::to_vec(&cases).expect("json")).expect("write");
    let log = common::run_peer(
        "cdr_peer.py",
        &[inp.to_str().expect("utf8"), out.to_str().expect("utf8")],
    );
    assert_eq!(log.matches("ok ").count(), cases.len(), "{log}");
    // The standard messages were decoded by rosbags' own definitions, not kpe_node's text.
    for ty in [
        s::CameraInfo::TYPE_NAME,
        s::Image::TYPE_NAME,
        d::DiagnosticArray::TYPE_NAME,
    ] {
        assert!(
            log.lines()
                .any(|l| l.starts_with(&format!("ok {ty}:")) && l.contains("built-in")),
            "{ty}: {log}"
        );
    }
    let back: Vec<Value> =
        serde_json::from_slice(&std::fs::read(&out).expect("read")).expect("json");
    assert_eq!(back.len(), cases.len());
    for c in &back {
        match c["type"].as_str().expect("type") {
            k::RoiEncodingArray::TYPE_NAME => check_back::<k::RoiEncodingArray>(c),
            k::RoiEncoding::TYPE_NAME => check_back::<k::RoiEncoding>(c),
            s::CameraInfo::TYPE_NAME => check_back::<s::CameraInfo>(c),
            s::Image::TYPE_NAME => check_back::<s::Image>(c),
            v::Detection2DArray::TYPE_NAME => check_back::<v::Detection2DArray>(c),
            v::Detection2D::TYPE_NAME => check_back::<v::Detection2D>(c),
            v::BoundingBox2DArray::TYPE_NAME => check_back::<v::BoundingBox2DArray>(c),
            d::DiagnosticArray::TYPE_NAME => check_back::<d::DiagnosticArray>(c),
            kpe_node::msgs::std_msgs::Header::TYPE_NAME => {
                check_back::<kpe_node::msgs::std_msgs::Header>(c)
            }
            other => panic!("unexpected type {other}"),
        }
    }
}

#[test]
fn msg_files_parse_to_spec_fields() {
    let dir = format!("{}/msgs/msg", env!("CARGO_MANIFEST_DIR"));
    let log = common::run_peer("msg_files.py", &[&dir]);
    assert_eq!(log.matches("ok ").count(), 2, "{log}");
}
