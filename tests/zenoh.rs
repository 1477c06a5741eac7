//! The node on rmw_zenoh's protocol, in the private network namespace, against a peer this
//! project did not write (`tests/peers/zenoh_peer.py`: eclipse-zenoh with zenoh-ros2-sdk's
//! keys, tokens, attachments and hashes, Cyclone's IDL types for CDR) across two linked
//! Zenoh routers: the node on router A, the peer on router B.

mod common;

use common::{in_netns, type_defs};

/// Runs `zenoh_routers.sh` in `mode` and returns its output, failing the test if it failed.
fn routers(mode: &str) -> String {
    let dir = common::temp_dir(&format!("zenoh_{mode}"));
    let defs = dir.join("defs.json");
    std::fs::write(&defs, type_defs::all().to_string()).expect("write defs");
    let defs = defs.to_str().expect("utf8");
    let (ok, out) = in_netns("zenoh_routers.sh", &[("MODE", mode), ("DEFS", defs)]);
    assert!(ok, "{out}");
    out
}

fn line<'a>(out: &'a str, prefix: &str) -> &'a str {
    out.lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no {prefix:?} line in:\n{out}"))
}

#[test]
fn encodings_cross_two_routers_each_once_in_order_and_checked_in_f64() {
    let out = routers("frames");
    let frames = line(&out, "frames: ");
    assert!(frames.contains("30 encodings once and in order"), "{out}");
    assert!(frames.contains("node counted 30 detections"), "{out}");
    assert!(
        line(&out, "graph: ").contains("with the peer's hashes"),
        "{out}"
    );
    assert!(line(&out, "list_parameters: ").contains("names"), "{out}");
    assert!(
        line(&out, "describe_parameters: ").contains("num_frequencies in [1,"),
        "{out}"
    );
    assert!(
        line(&out, "kpe_node: ").contains("30 frames in, 30 encoded, 30 published"),
        "{out}"
    );
    println!("{frames}\n{}", line(&out, "encodings: "));
}

#[test]
fn record_writes_what_crossed_zenoh() {
    let out = routers("record");
    assert!(
        line(&out, "frames: ").contains("30 encodings once and in order"),
        "{out}"
    );
    let json = out
        .lines()
        .find(|l| l.starts_with("{\"counts\""))
        .unwrap_or_else(|| panic!("{out}"));
    let v: serde_json::Value = serde_json::from_str(json).expect("json");
    for topic in ["/camera/camera_info", "/detections", "/kpe/encodings"] {
        assert_eq!(v["counts"][topic], 30, "{topic}: {out}");
        assert_eq!(v["distinct_stamps"][topic], 30, "{topic}: {out}");
    }
}

#[test]
fn replay_publishes_over_zenoh() {
    let out = routers("replay");
    assert!(
        line(&out, "listen: ").contains("30 encodings once and in order"),
        "{out}"
    );
}

#[test]
fn bad_samples_over_zenoh_are_counted_and_dropped() {
    let out = routers("bad");
    let l = line(&out, "bad: ");
    assert!(l.contains("3 bad samples counted and dropped"), "{out}");
    println!("{l}");
}

#[test]
fn lifecycle_transitions_answered_over_zenoh() {
    let out = routers("lifecycle");
    let l = line(&out, "lifecycle: ");
    assert!(l.contains("configured and activated"), "{out}");
    println!("{l}");
}

#[test]
fn router_down_for_five_seconds_the_node_resumes_and_counts_the_loss() {
    let out = routers("outage");
    let l = line(&out, "outage: ");
    let after: f64 = l
        .split("resumed ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{l}"));
    assert!(
        after < 2.0,
        "resumed {after} s after the router's return\n{out}"
    );
    let exit = line(&out, "kpe_node: ");
    let lost = exit
        .split(" input messages lost in transit")
        .next()
        .and_then(|head| head.rsplit(' ').next())
        .and_then(|n| n.parse::<u64>().ok())
        .unwrap_or_else(|| panic!("{exit}"));
    assert!(lost > 0, "the outage cost no input: {out}");
    println!("{l}; node: {lost} input messages lost in transit");
}
