//! The ROS 2 node against a Cyclone DDS peer (Python `cyclonedds`, types declared as IDL
//! dataclasses with rmw's DDS type names), every test inside a private network namespace
//! with loopback alone (`tests/scripts/netns.sh`), so nothing leaves the machine.

mod common;

use common::in_netns;

/// The parameter table as the peer checks the node's services against it: every name, and
/// for each start-up parameter a valid value other than the one the node runs with
/// (`node_interop.sh` starts it with `-p qos.input:=reliable`).
fn parameter_table_json() -> String {
    use kpe_node::config::{Kind, PARAMETERS, Parameters, TextRule};
    let mut d = Parameters::default();
    d.set_from_str("qos.input", "reliable").expect("valid");
    let start_up: Vec<serde_json::Value> = PARAMETERS
        .iter()
        .filter(|s| s.startup_only)
        .map(|s| {
            let v = (s.field)(&d).to_yaml();
            let other = match s.kind {
                Kind::Bool => serde_json::json!(!v.as_bool().expect("bool")),
                Kind::Int { min, max } => {
                    serde_json::json!(if v.as_u64() == Some(min) { max } else { min })
                }
                Kind::Float { .. } => serde_json::json!(v.as_f64().expect("number") + 1.5),
                Kind::Triple { .. } => serde_json::json!([0.25, 0.5, 2.0]),
                Kind::Choice => {
                    let c = (s.field)(&d).choices();
                    serde_json::json!(c.into_iter().find(|c| Some(*c) != v.as_str()))
                }
                Kind::Text(TextRule::Topic) => serde_json::json!("/kpe_probe"),
                Kind::Text(_) => serde_json::json!("file:///kpe/probe"),
            };
            serde_json::json!({"name": s.name, "value": other})
        })
        .collect();
    let mut names: Vec<String> = PARAMETERS.iter().map(|s| s.name.to_string()).collect();
    names.extend(qos_override_names());
    serde_json::json!({"names": names, "start_up": start_up}).to_string()
}

/// The `qos_overrides.*` a node of default topics declares without crops: its two input
/// subscriptions and its output publisher, four policies each.
fn qos_override_names() -> Vec<String> {
    use kpe_node::config::{Endpoint, POLICIES, override_name};
    let endpoints = [
        ("/camera/camera_info", Endpoint::Subscription),
        ("/detections", Endpoint::Subscription),
        ("/kpe/encodings", Endpoint::Publisher),
    ];
    endpoints
        .iter()
        .flat_map(|(t, e)| POLICIES.iter().map(|p| override_name(t, *e, p)))
        .collect()
}

#[test]
fn node_serves_a_cyclone_peer_parameters_encodings_and_diagnostics() {
    let dir = common::temp_dir("ros2_params");
    let table = dir.join("parameters.json");
    std::fs::write(&table, parameter_table_json()).expect("write");
    let (ok, out) = in_netns(
        "node_interop.sh",
        &[("KPE_PARAM_TABLE", table.to_str().expect("utf8"))],
    );
    assert!(ok, "{out}");
    let refusals = kpe_node::config::PARAMETERS
        .iter()
        .filter(|s| s.startup_only)
        .count();
    assert!(
        out.contains(&format!(
            "parameter table: {} names, {refusals} start-up refusals",
            kpe_node::config::PARAMETERS.len() + qos_override_names().len()
        )),
        "{out}"
    );
    assert!(out.contains("ok 40 frames"), "{out}");
    assert!(
        out.contains("kpe_node: 40 frames in, 40 encoded, 40 published"),
        "{out}"
    );
}

/// The listener's "C of N ROIs checked against f64": N as expected, and all but the few
/// with a point beyond KITTI's raw lens fold (which the Python reference leaves out) checked.
fn assert_rois_checked(out: &str, rois: u64) {
    let line = out
        .lines()
        .find(|l| l.contains("ROIs checked against f64"))
        .unwrap_or_else(|| panic!("no listener line: {out}"));
    let tail = line.rsplit(';').next().unwrap_or_default();
    let n: Vec<u64> = tail
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|t| t.parse().ok())
        .collect();
    assert_eq!(n.get(1), Some(&rois), "{line}");
    assert!(n[0] * 10 >= rois * 9, "{line}");
}

/// `(frames in, encoded, published)` from the node's last line.
fn node_counts(out: &str) -> (u64, u64, u64) {
    let line = out
        .lines()
        .find(|l| l.starts_with("kpe_node: ") && l.contains("frames in"))
        .expect("node summary line");
    let n: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|t| t.parse().ok())
        .collect();
    (n[0], n[1], n[2])
}

#[test]
fn sigint_mid_stream_loses_no_received_frame_and_record_keeps_every_message() {
    let dir = common::temp_dir("ros2_record");
    let file = dir.join("rec.mcap");
    let path = file.to_str().expect("utf8");
    let (ok, out) = in_netns("record_sigint.sh", &[("OUT", path)]);
    assert!(ok, "{out}");
    let (rx, encoded, published) = node_counts(&out);
    assert!(rx > 0 && rx < 150, "SIGINT came mid-stream: {out}");
    assert_eq!((encoded, published), (rx, rx), "{out}");
    // An independent listener got exactly the frames the node received, each checked.
    assert!(
        out.contains(&format!(
            "received {rx} encodings, 150 detections, 150 camera infos;"
        )),
        "{out}"
    );
    assert_rois_checked(&out, 20 * rx);

    // Read back by rosbags and mcap-ros2-support (which must agree).
    let json = common::run_peer("check_record.py", &[path]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).expect("json");
    let count = |t: &str| v["counts"][t].as_u64().unwrap_or(0);
    assert_eq!(count("/camera/camera_info"), 150, "{json}");
    assert_eq!(count("/detections"), 150, "{json}");
    assert_eq!(count("/kpe/encodings"), published, "{json}");
    assert_eq!(
        v["distinct_stamps"]["/kpe/encodings"].as_u64(),
        Some(published)
    );

    // And by kpe_node itself.
    let (code, stdout, err) = common::kpe(&["inspect", path]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("/kpe/encodings"), "{stdout}");
}

#[test]
fn replay_publishes_encodings_and_inputs_over_ros2() {
    let dir = common::temp_dir("ros2_replay");
    let (ok, out) = in_netns("replay_ros2.sh", &[("DIR", dir.to_str().expect("utf8"))]);
    assert!(ok, "{out}");
    // The peer's count: every encoding and every republished input (camera infos too), each
    // encoding checked in f64 against the camera info and detections of its stamp.
    assert!(
        out.contains("received 30 encodings, 30 detections, 30 camera infos"),
        "{out}"
    );
    assert_rois_checked(&out, 360);
    assert!(
        out.contains(
            "ros2: 30 encodings published, 60 input messages republished, 0 not republished"
        ),
        "{out}"
    );
    assert!(out.contains("iceoryx2: 30 frames sent"), "{out}");
    // ... and the shared-memory consumer received each of them, checked in f64.
    assert!(out.contains("ok 30 frames"), "{out}");
}

#[test]
fn a_peer_that_leaves_and_returns_is_served_again() {
    let (ok, out) = in_netns("faults_dds.sh", &[]);
    assert!(ok, "{out}");
    assert!(
        out.contains("first peer left") && out.contains("second peer left"),
        "{out}"
    );
    // The peer's own count: frames 0..79, each once, in order, their ROIs checked in f64.
    assert!(
        out.contains("received 80 encodings, 80 detections, 80 camera infos;"),
        "{out}"
    );
    assert_rois_checked(&out, 80 * 20);
    assert!(
        out.contains("kpe_node: 80 frames in, 80 encoded, 80 published"),
        "{out}"
    );
}

#[test]
fn record_killed_with_sigkill_leaves_a_recoverable_file() {
    let dir = common::temp_dir("ros2_kill");
    let file = dir.join("killed.mcap");
    let path = file.to_str().expect("utf8");
    let (ok, out) = in_netns("record_kill.sh", &[("OUT", path)]);
    assert!(ok, "{out}");
    assert!(out.contains("record exit 137"), "killed by SIGKILL: {out}");
    let (code, stdout, err) = common::kpe(&["inspect", path]);
    assert_eq!(code, 0, "{err}");
    let line = stdout
        .lines()
        .find(|l| l.contains("recovered"))
        .unwrap_or_else(|| panic!("{stdout}"));
    // "...: recovered M messages in C complete chunks; the rest is lost"
    let recovered = line.rsplit("recovered").next().unwrap_or_default();
    let n: Vec<u64> = recovered
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|t| t.parse().ok())
        .collect();
    assert_eq!(n.len(), 2, "{line}");
    assert!(
        n[0] > 0 && n[1] > 0,
        "messages and chunks recovered: {stdout}"
    );
    // Every complete chunk, as the Python mcap library counts them in the same file.
    let json = common::run_peer("count_chunks.py", &[path]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).expect("json");
    assert_eq!(
        (v["messages"].as_u64(), v["chunks"].as_u64()),
        (Some(n[0]), Some(n[1])),
        "{stdout}"
    );
    // The peer sent 400 frames (a camera info and detections each); the kill came before
    // the end, so fewer were kept, and the recorder had been writing for seconds.
    assert!(out.contains("sent 400"), "{out}");
    assert!(n[0] < 800 && n[0] >= 100, "{stdout}");
    // replay reads what was recovered and writes a finalised file.
    let fixed = dir.join("fixed.mcap");
    let (code, stdout, err) =
        common::kpe(&["replay", path, "--out", fixed.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("input ended early"), "{stdout}");
    let (code, stdout, _) = common::kpe(&["inspect", fixed.to_str().expect("utf8")]);
    assert_eq!(code, 0);
    assert!(stdout.contains("/kpe/encodings"), "{stdout}");
}

/// `replay --clock 20 --rate 1` publishes `/clock` (`rosgraph_msgs/msg/Clock`, best effort)
/// at log time, twenty times a second of wall time: a Cyclone subscriber counts it.
#[test]
fn replay_clock_reaches_a_cyclone_subscriber_at_the_asked_rate() {
    let dir = common::temp_dir("replay_clock");
    let (ok, out) = in_netns("replay_clock.sh", &[("DIR", dir.to_str().expect("utf8"))]);
    assert!(ok, "{out}");
    // 3.9 s of log from the first message at 0.05 s a tick: 79 ticks.
    assert!(out.contains(", 79 /clock messages"), "{out}");
    let line = out
        .lines()
        .find(|l| l.starts_with("clock "))
        .expect("the peer's line");
    let words: Vec<&str> = line.split_whitespace().collect();
    let (n, hz): (u32, f64) = (
        words[1].parse().expect("count"),
        words[4].parse().expect("rate"),
    );
    // Best effort on loopback: a lost datagram is possible, not many.
    assert!((75..=79).contains(&n), "{line}");
    assert!((17.0..=23.0).contains(&hz), "{line}");
}

/// `use_sim_time: true`: the node's own `/clock` subscription (`rosgraph_msgs/msg/Clock`)
/// stamps its diagnostics; before the first clock message the diagnostics say so.
#[test]
fn sim_time_diagnostics_follow_a_cyclone_clock() {
    let (ok, out) = in_netns("node_simtime.sh", &[]);
    assert!(ok, "{out}");
    assert!(out.contains("simtime "), "{out}");
    println!(
        "{}",
        out.lines().find(|l| l.starts_with("simtime")).unwrap_or("")
    );
}

/// `run --lifecycle` as `ros2 lifecycle set` drives it, with both service layouts:
/// rmw_fastrtps_cpp's (identity in inline QoS) and rmw_cyclonedds_cpp's (a 16-byte header
/// in the payload, chosen by the node from `RMW_IMPLEMENTATION`).
#[test]
fn node_serves_peers_on_cyclone_0_10_from_debian() {
    // The peers above run Cyclone DDS 11 (PyPI); these run Debian's 0.10, the Cyclone of
    // ROS 2 Humble's rmw_cyclonedds_cpp, through its own Python binding.
    let py10 = common::cyclone_010_python();
    let (ok, out) = in_netns("node_cyclone010.sh", &[("PY10", py10.as_str())]);
    assert!(ok, "{out}");
    assert!(out.contains("peer: Cyclone DDS 0.10"), "{out}");
    assert!(
        out.contains("received 30 encodings, 30 detections, 30 camera infos;"),
        "{out}"
    );
    let checked = common::number_after(&out, "30 camera infos; ");
    assert!(checked >= 540, "{out}");
    assert!(
        out.contains("kpe_node: 30 frames in, 30 encoded, 30 published"),
        "{out}"
    );
    println!("{}", common::peer_line(&out));
}

#[test]
fn a_frame_goes_out_when_its_camera_info_completes_it() {
    // Detections first, camera info 50 ms later (camera_info_policy exact): before the fix
    // the node sent a frame only with the next detections, so the last one waited until
    // shutdown (found by the Fast DDS peer, whose two writers' samples come in either order).
    let (ok, out) = in_netns("node_info_after.sh", &[]);
    assert!(ok, "{out}");
    assert!(out.contains("arrived 5 encodings, 5 distinct"), "{out}");
    assert!(
        common::number_after(&out, "5 camera infos; ") >= 90,
        "{out}"
    );
}

#[test]
fn node_serves_a_fast_dds_peer_with_ros2_type_and_topic_names() {
    // Fast DDS is the DDS of rmw_fastrtps_cpp, ROS 2's default RMW: a C++ peer on Debian's
    // libfastrtps (2.9) publishes under `sensor_msgs::msg::dds_::CameraInfo_` on
    // `rt/camera/camera_info` and the like, and receives the encodings.
    let peer = common::fastdds_peer();
    let (ok, out) = in_netns("node_fastdds.sh", &[("PEER", peer.as_str()), ("N", "30")]);
    assert!(ok, "{out}");
    assert!(out.contains("peer: Fast DDS 2.9"), "{out}");
    assert!(out.contains("received 30 encodings"), "{out}");
    assert!(
        out.contains("ok 30 frames from Fast DDS, once and in order,"),
        "{out}"
    );
    assert!(
        common::number_after(&out, "once and in order, ") >= 540,
        "{out}"
    );
    // Besides the 30, the node encoded those of the peer's warm-up frames that reached it
    // (sent one by one until an encoding came back; the first may precede the node's match).
    let warm_up = common::number_after(&out, "an encoding came back after ");
    let frames_in = common::number_after(&out, "kpe_node: ");
    assert!(
        (31..=30 + warm_up).contains(&frames_in)
            && out.contains(&format!(
                "kpe_node: {frames_in} frames in, {frames_in} encoded, {frames_in} published"
            )),
        "{out}"
    );
    println!("{}", common::peer_line(&out));
}

#[test]
fn parameter_and_lifecycle_services_answer_fast_dds_requests_with_their_identity() {
    // rmw_fastrtps_cpp's layout for real: the Fast DDS peer's requests carry a related
    // sample identity (the client's reply reader), and every reply must name the request's
    // own identity; all six parameter services, then the five lifecycle ones.
    let peer = common::fastdds_peer();
    for (which, calls, services) in [("params", 9, 6), ("lifecycle", 9, 5)] {
        let (ok, out) = in_netns(
            "node_fastdds_services.sh",
            &[("PEER", peer.as_str()), ("WHICH", which)],
        );
        assert!(ok, "{which}: {out}");
        assert!(
            out.contains(&format!(
                "answered {calls} calls, 0 with a wrong related sample identity"
            )),
            "{out}"
        );
        assert!(
            out.contains(&format!(
                "fastdds {which}: {calls} calls to {services} services"
            )),
            "{out}"
        );
    }
}

#[test]
fn parameter_services_answer_a_cyclone_peer_in_both_service_layouts() {
    // ros2 param on rmw_cyclonedds_cpp puts a 16-byte header before the request; on
    // rmw_fastrtps_cpp the identity rides in inline QoS. The node answers the layout its
    // RMW_IMPLEMENTATION names (vendor/patches/ros2-client/KPE_PATCHES.md).
    // The table's parameters and the four QoS overrides of each endpoint: camera info and
    // detections (no image without crops) and the output.
    let n = (kpe_node::config::PARAMETERS.len() + 3 * 4).to_string();
    for layout in ["enhanced", "cyclone"] {
        let (ok, out) = in_netns("node_params.sh", &[("LAYOUT", layout), ("N", n.as_str())]);
        assert!(ok, "{layout}: {out}");
        assert!(
            out.contains(&format!(
                "{layout}: {n} names, get, set, describe, types, an atomic set and refused sets answered"
            )),
            "{out}"
        );
    }
}

#[test]
fn lifecycle_driven_by_a_cyclone_peer_in_both_service_layouts() {
    for layout in ["enhanced", "cyclone"] {
        let (ok, out) = in_netns("node_lifecycle.sh", &[("LAYOUT", layout)]);
        assert!(ok, "{layout}: {out}");
        let line = out.lines().find(|l| l.starts_with("lifecycle "));
        assert!(line.is_some(), "{out}");
        println!("{}", line.unwrap_or(""));
    }
}

#[test]
fn qos_overrides_from_a_parameter_file_shape_the_subscriptions() {
    let (ok, out) = in_netns("node_qos_overrides.sh", &[]);
    assert!(ok, "{out}");
    let line = out.lines().find(|l| l.starts_with("qos overrides: "));
    assert!(
        line.is_some_and(|l| l.contains("used by 10 frames")),
        "{out}"
    );
    println!("{}", line.unwrap_or(""));
}

#[test]
fn record_keeps_compressed_images_as_they_came() {
    let dir = common::temp_dir("ros2_record_compressed");
    let (file, sent) = (dir.join("rec.mcap"), dir.join("sent"));
    std::fs::create_dir_all(&sent).expect("sent dir");
    let (path, sent) = (file.to_str().expect("utf8"), sent.to_str().expect("utf8"));
    let (ok, out) = in_netns("record_compressed.sh", &[("OUT", path), ("SENT", sent)]);
    assert!(ok, "{out}");
    let log = common::run_peer("compressed_record_peer.py", &["check", path, sent]);
    assert!(
        log.contains("recorded 6 compressed images, bytes as sent"),
        "{log}"
    );
}
