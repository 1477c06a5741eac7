//! Foxglove annotations (`/kpe/annotations`, `foxglove_msgs/msg/ImageAnnotations`): on by
//! default for `replay` and `demo`, decoded by `mcap-ros2-support` from the file's own schema
//! and checked against the encodings; `annotations.enabled:=false` leaves them out.

mod common;

use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

fn topics(path: &Path) -> String {
    let (code, out, err) = common::kpe(&["inspect", s(path)]);
    assert_eq!(code, 0, "{out}{err}");
    out
}

#[test]
fn replay_and_demo_write_annotations_that_outline_every_roi() {
    let dir = common::temp_dir("annotations");
    let (inp, out, off) = (
        dir.join("in.mcap"),
        dir.join("out.mcap"),
        dir.join("off.mcap"),
    );
    common::run_peer("make_inputs.py", &[s(&inp)]);
    let (code, stdout, err) = common::kpe(&["replay", s(&inp), "--out", s(&out)]);
    assert_eq!(code, 0, "{stdout}{err}");
    let log = common::run_peer("check_annotations.py", &[s(&out)]);
    assert!(log.starts_with("ok "), "{log}");
    println!("{}", log.trim());
    let args = ["replay", s(&inp), "--out", s(&off), "--ros-args", "-p"];
    let (code, stdout, err) = common::kpe(&[&args[..], &["annotations.enabled:=false"]].concat());
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(!topics(&off).contains("/kpe/annotations"));
    assert!(topics(&out).contains("foxglove_msgs/msg/ImageAnnotations"));
    // The demo's log carries them too, next to its images.
    let demo = dir.join("demo");
    let (code, stdout, err) = common::kpe(&["demo", "--out", s(&demo)]);
    assert_eq!(code, 0, "{stdout}{err}");
    let log = common::run_peer("check_annotations.py", &[s(&demo.join("demo.mcap"))]);
    assert!(log.starts_with("ok "), "{log}");
}
