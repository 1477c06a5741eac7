//! `kpe_node replay` end to end: inputs written by Python's mcap-ros2-support, outputs decoded
//! by mcap-ros2-support and rosbags against an f64 reference; every bad-input class;
//! determinism; rosbag2 folders.

mod common;

use common::kpe;

use std::path::{Path, PathBuf};

use kpe_node::io::mcap::{QosProfile, Ros2McapWriter};
use kpe_node::msgs::RosMessage;
use kpe_node::msgs::kpe_msgs::RoiEncodingArray;
use kpe_node::msgs::sensor_msgs::{CameraInfo, Image};
use kpe_node::msgs::vision_msgs::Detection2DArray;
use kpe_node::msgs::{decode, encode};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

/// `(frames in, frames encoded, ROIs)` from replay's summary line.
fn summary_numbers(stdout: &str) -> (u64, u64, u64) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("replayed"))
        .expect("summary line");
    let nums: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|t| !t.is_empty())
        .filter_map(|t| t.parse().ok())
        .collect();
    // replayed M messages in S.SSS s: F frames in, E encoded, R ROIs (...)
    (nums[3], nums[4], nums[5])
}

/// The `/kpe/encodings` messages of an output file.
fn encodings(path: &Path) -> Vec<RoiEncodingArray> {
    let bytes = std::fs::read(path).expect("read output");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    assert!(summary.stats.is_some(), "statistics record");
    assert!(!summary.chunk_indexes.is_empty(), "chunk indexes");
    mcap::MessageStream::new(&bytes)
        .expect("stream")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic == "/kpe/encodings")
        .map(|m| decode::<RoiEncodingArray>(&m.data).expect("decode"))
        .collect()
}

#[test]
fn replay_matches_reference_in_both_python_decoders() {
    let dir = common::temp_dir("replay_py");
    let (inp, out) = (dir.join("in.mcap"), dir.join("out.mcap"));
    common::run_peer("make_inputs.py", &[s(&inp)]);
    let (code, stdout, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&out),
        "--ros-args",
        "-p",
        "mode:=both",
        "-p",
        "dense.height:=3",
        "-p",
        "dense.width:=4",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary_numbers(&stdout), (12, 10, 50), "{stdout}");
    assert!(stdout.contains("2 bad calibration"), "{stdout}");
    let log = common::run_peer("check_replay.py", &[s(&inp), s(&out), "4", "3", "4"]);
    assert!(log.starts_with("ok 10 frames"), "{log}");
    // Passthrough: the input channels are in the output too, with QoS metadata.
    let bytes = std::fs::read(&out).expect("out");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("summary");
    let topics: Vec<&str> = summary
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    for t in ["/camera/camera_info", "/detections", "/kpe/encodings"] {
        assert!(topics.contains(&t), "{topics:?}");
    }
    for c in summary.channels.values() {
        assert!(
            c.metadata.contains_key("offered_qos_profiles"),
            "{}",
            c.topic
        );
        assert_eq!(c.message_encoding, "cdr");
        assert_eq!(c.schema.as_ref().expect("schema").encoding, "ros2msg");
    }
    let header = mcap::read::LinearReader::new(&bytes)
        .expect("reader")
        .next()
        .expect("record")
        .expect("header");
    assert!(matches!(header, mcap::records::Record::Header(h) if h.profile == "ros2"));
}

/// A log with the given messages: `(topic, type, log time, payload)`.
fn write_log(path: &Path, msgs: &[(&str, &str, u64, Vec<u8>)]) {
    write_log_chunked(path, msgs, None)
}

/// As [`write_log`], with chunks of `chunk_size` bytes (`Some(1)`: one message per chunk).
fn write_log_chunked(path: &Path, msgs: &[(&str, &str, u64, Vec<u8>)], chunk_size: Option<u64>) {
    let mut w = Ros2McapWriter::create_with_chunk_size(path, chunk_size).expect("create");
    let mut ids = std::collections::BTreeMap::new();
    for (topic, ty, t, data) in msgs {
        let id = *ids.entry(topic.to_string()).or_insert_with(|| {
            w.add_channel(topic, ty, QosProfile::SENSOR_DATA)
                .expect("channel")
        });
        w.write(id, *t, *t, data).expect("write");
    }
    w.finish().expect("finish");
}

fn frame_msgs(i: u64, info: &CameraInfo) -> Vec<(&'static str, &'static str, u64, Vec<u8>)> {
    let mut info = info.clone();
    let mut det = common::detections();
    let stamp = kpe_node::msgs::builtin_interfaces::Time {
        sec: 100 + i as i32,
        nanosec: 0,
    };
    info.header.stamp = stamp;
    det.header.stamp = stamp;
    let t = (100 + i) * 1_000_000_000;
    vec![
        (
            "/camera/camera_info",
            CameraInfo::TYPE_NAME,
            t,
            encode(&info).expect("info"),
        ),
        (
            "/detections",
            Detection2DArray::TYPE_NAME,
            t + 1,
            encode(&det).expect("det"),
        ),
    ]
}

fn good_info() -> CameraInfo {
    let mut i = common::camera_info();
    i.binning_x = 1;
    i.binning_y = 1;
    i.roi = Default::default();
    i
}

#[test]
fn bad_calibrations_and_payloads_skip_only_their_frames() {
    let dir = common::temp_dir("replay_bad");
    let inp = dir.join("in.mcap");
    let mut bad_k = good_info();
    bad_k.k = [0.0; 9];
    let mut bad_model = good_info();
    bad_model.distortion_model = "kannala_brandt".into();
    let mut msgs = Vec::new();
    msgs.extend(frame_msgs(0, &good_info()));
    msgs.extend(frame_msgs(1, &bad_k));
    msgs.extend(frame_msgs(2, &good_info()));
    msgs.extend(frame_msgs(3, &bad_model));
    let mut garbage = frame_msgs(4, &good_info());
    garbage[1].3 = vec![0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff, 7];
    msgs.extend(garbage);
    let mut bad_info_payload = frame_msgs(5, &good_info());
    bad_info_payload[0].3.truncate(30);
    msgs.extend(bad_info_payload);
    msgs.extend(frame_msgs(6, &good_info()));
    write_log(&inp, &msgs);
    let out = dir.join("out.mcap");
    let (code, stdout, err) = kpe(&["replay", s(&inp), "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    // Frame 5's camera info is undecodable, so it uses the latest good one (frame 4's).
    assert_eq!(summary_numbers(&stdout), (7, 4, 12), "{stdout}");
    assert!(
        stdout.contains("2 bad calibration") && stdout.contains("1 undecodable detections"),
        "{stdout}"
    );
    assert!(
        stdout.contains("1 undecodable camera info/image"),
        "{stdout}"
    );
    let enc = encodings(&out);
    let secs: Vec<i32> = enc.iter().map(|e| e.header.stamp.sec).collect();
    assert_eq!(secs, vec![100, 102, 105, 106]);
}

#[test]
fn no_camera_info_means_every_frame_skipped_and_exit_0() {
    let dir = common::temp_dir("replay_noinfo");
    let inp = dir.join("in.mcap");
    let msgs: Vec<_> = (0..5)
        .map(|i| frame_msgs(i, &good_info()).remove(1))
        .collect();
    write_log(&inp, &msgs);
    let out = dir.join("out.mcap");
    let (code, stdout, err) = kpe(&["replay", s(&inp), "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary_numbers(&stdout), (5, 0, 0));
    assert!(stdout.contains("5 no camera info"), "{stdout}");
    assert!(encodings(&out).is_empty());
}

#[test]
fn truncated_input_gives_a_complete_output() {
    let dir = common::temp_dir("replay_trunc");
    let full = dir.join("full.mcap");
    let (code, _, err) = kpe(&[
        "synth",
        "--out",
        s(&full),
        "--frames",
        "400",
        "--images",
        "--camera",
        "nyu",
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&full).expect("full");
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).expect("cut");
    let out = dir.join("out.mcap");
    let (code, stdout, err) = kpe(&["replay", s(&cut), "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("input ended early"), "{stdout}");
    let (_, encoded, _) = summary_numbers(&stdout);
    assert!(encoded > 50 && encoded < 400, "{stdout}");
    assert_eq!(encodings(&out).len() as u64, encoded);
    // And an independent reader takes the output whole.
    let log = common::run_peer("count_topics.py", &[s(&out)]);
    assert!(log.contains(&format!("/kpe/encodings {encoded}")), "{log}");
}

#[test]
fn a_record_over_limits_max_message_bytes_stops_reading_with_the_reason() {
    let dir = common::temp_dir("replay_limit");
    let inp = dir.join("in.mcap");
    let mut msgs = Vec::new();
    for i in 0..3 {
        msgs.extend(frame_msgs(i, &good_info()));
    }
    // A 100 kB record (an image topic; its content does not matter, its length does).
    msgs.push((
        "/camera/image_raw",
        Image::TYPE_NAME,
        103_000_000_000,
        vec![7u8; 100_000],
    ));
    for i in 3..6 {
        msgs.extend(frame_msgs(i, &good_info()));
    }
    // One message per chunk, so that the big record's chunk holds nothing else.
    write_log_chunked(&inp, &msgs, Some(1));
    let out = dir.join("out.mcap");

    // The default limit (256 MiB) reads everything.
    let (code, stdout, err) = kpe(&["replay", s(&inp), "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary_numbers(&stdout).1, 6, "{stdout}");
    assert!(!stdout.contains("input ended early"), "{stdout}");

    // 64 KiB: the frames before the big record are encoded; the reason names the parameter.
    let limit = ["--ros-args", "-p", "limits.max_message_bytes:=65536"];
    let mut args = vec!["replay", s(&inp), "--out", s(&out)];
    args.extend(limit);
    let (code, stdout, err) = kpe(&args);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("input ended early"), "{stdout}");
    assert!(
        stdout.contains("larger than limits.max_message_bytes (65536)"),
        "{stdout}"
    );
    assert_eq!(summary_numbers(&stdout).1, 3, "{stdout}");
    let secs: Vec<i32> = encodings(&out).iter().map(|e| e.header.stamp.sec).collect();
    assert_eq!(secs, vec![100, 101, 102]);

    let mut args = vec!["inspect", s(&inp)];
    args.extend(limit);
    let (code, stdout, err) = kpe(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("larger than limits.max_message_bytes (65536)")
            && stdout.contains("recovered 6 messages"),
        "{stdout}"
    );

    // Below the parameter's range: a usage error naming it.
    let (code, _, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&out),
        "--ros-args",
        "-p",
        "limits.max_message_bytes:=10",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("limits.max_message_bytes"), "{err}");
}

#[test]
fn wrong_type_on_a_topic_names_topic_and_type() {
    let dir = common::temp_dir("replay_type");
    let inp = dir.join("in.mcap");
    write_log(
        &inp,
        &[(
            "/detections",
            Image::TYPE_NAME,
            1,
            encode(&common::image()).expect("img"),
        )],
    );
    let (code, _, err) = kpe(&["replay", s(&inp), "--out", s(&dir.join("o.mcap"))]);
    assert_eq!(code, 1);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("/detections") && err.contains("sensor_msgs/msg/Image"),
        "{err}"
    );
}

#[test]
fn empty_missing_and_non_mcap_inputs_are_one_line_exit_1() {
    let dir = common::temp_dir("replay_empty");
    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").expect("empty");
    let text = dir.join("text.mcap");
    std::fs::write(&text, b"this is not an mcap file at all").expect("text");
    let missing = dir.join("missing.mcap");
    let nometa = dir.join("bag_without_metadata");
    std::fs::create_dir_all(&nometa).expect("dir");
    for p in [&empty, &text, &missing, &nometa] {
        let (code, _, err) = kpe(&["replay", s(p), "--out", s(&dir.join("o.mcap"))]);
        assert_eq!(code, 1, "{}: {err}", p.display());
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn replay_is_deterministic_and_reads_rosbag2_folders() {
    let dir = common::temp_dir("replay_det");
    let bag = dir.join("bag");
    std::fs::create_dir_all(&bag).expect("bag dir");
    let inp = bag.join("bag_0.mcap");
    let (code, _, err) = kpe(&[
        "synth",
        "--out",
        s(&inp),
        "--frames",
        "60",
        "--camera",
        "fisheye",
        "--boxes",
        "20",
    ]);
    assert_eq!(code, 0, "{err}");
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  relative_file_paths:\n    - bag_0.mcap\n",
    )
    .expect("metadata");
    let outs: Vec<PathBuf> = (0..2).map(|i| dir.join(format!("out{i}.mcap"))).collect();
    for o in &outs {
        let (code, _, err) = kpe(&[
            "replay",
            s(&bag),
            "--out",
            s(o),
            "--ros-args",
            "-p",
            "mode:=both",
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let a = std::fs::read(&outs[0]).expect("a");
    assert_eq!(a, std::fs::read(&outs[1]).expect("b"), "two replays differ");
    assert_eq!(encodings(&outs[0]).len(), 60);
    // The file input gives the same output as the folder.
    let o3 = dir.join("out3.mcap");
    let (code, _, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&o3),
        "--ros-args",
        "-p",
        "mode:=both",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(a, std::fs::read(&o3).expect("c"));
}

#[test]
fn write_cdr_is_byte_identical_to_serde() {
    use kpe_node::config::Parameters;
    use kpe_node::pipeline::Pipeline;
    let mut p = Parameters::default();
    p.set_from_str("mode", "both").expect("mode");
    let mut pipe = Pipeline::new(&p.pipeline_config());
    pipe.push_camera_info(good_info());
    pipe.push_detections(common::detections(), 7);
    let frame = pipe.next_frame().expect("frame");
    let mut buf = Vec::new();
    frame.write_cdr(&mut buf);
    assert_eq!(buf, encode(&frame.to_message()).expect("serde"));
    assert_eq!(
        decode::<RoiEncodingArray>(&buf).expect("decode"),
        frame.to_message()
    );
}

#[test]
fn rate_and_delay_pace_by_log_time() {
    let dir = common::temp_dir("replay_rate");
    let inp = dir.join("in.mcap");
    // 20 frames at 10 Hz: 1.9 s of log time.
    let (code, _, err) = kpe(&["synth", "--out", s(&inp), "--frames", "20"]);
    assert_eq!(code, 0, "{err}");
    let t = std::time::Instant::now();
    let (code, _, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&dir.join("o.mcap")),
        "--rate",
        "10",
        "--delay",
        "0.2",
    ]);
    assert_eq!(code, 0, "{err}");
    // Paced: at least the delay plus log time / rate (a lower bound only; never an upper one).
    assert!(
        t.elapsed().as_secs_f64() >= 0.2 + 1.93 / 10.0,
        "{:?}",
        t.elapsed()
    );
    let (code, _, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&dir.join("o.mcap")),
        "--rate",
        "0",
    ]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn replay_with_crops_fills_them_and_counts_frames_without_images() {
    let dir = common::temp_dir("replay_crops");
    let (with, without) = (dir.join("with.mcap"), dir.join("without.mcap"));
    for (p, images) in [(&with, true), (&without, false)] {
        let mut args = vec![
            "synth",
            "--out",
            s(p),
            "--frames",
            "5",
            "--camera",
            "nyu",
            "--boxes",
            "4",
        ];
        if images {
            args.push("--images");
        }
        let (code, _, err) = kpe(&args);
        assert_eq!(code, 0, "{err}");
    }
    let crops = [
        "--ros-args",
        "-p",
        "crops.enabled:=true",
        "-p",
        "crops.height:=16",
        "-p",
        "crops.width:=24",
    ];
    let out = dir.join("o1.mcap");
    let mut args = vec!["replay", s(&with), "--out", s(&out)];
    args.extend(crops);
    let (code, stdout, err) = kpe(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary_numbers(&stdout).1, 5, "{stdout}");
    let frames = encodings(&out);
    assert_eq!(frames.len(), 5);
    assert_eq!(frames.iter().map(|e| e.rois.len()).sum::<usize>(), 5 * 4);
    for e in frames {
        for r in &e.rois {
            assert_eq!(
                (r.crop.height, r.crop.width, r.crop.encoding.as_str()),
                (16, 24, "rgb8")
            );
            assert_eq!(r.crop.data.len(), 16 * 24 * 3);
        }
    }
    let out2 = dir.join("o2.mcap");
    let mut args = vec!["replay", s(&without), "--out", s(&out2)];
    args.extend(crops);
    let (code, stdout, err) = kpe(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("frames without crops: 5 no matching image"),
        "{stdout}"
    );
    let frames = encodings(&out2);
    assert_eq!(frames.len(), 5);
    assert_eq!(frames.iter().map(|e| e.rois.len()).sum::<usize>(), 5 * 4);
    assert!(
        frames
            .iter()
            .all(|e| e.rois.iter().all(|r| r.crop.data.is_empty()))
    );
}

/// Peak resident memory of one `kpe_node` run, in KiB, and its exit code. Read from the
/// child's own `VmHWM` while it runs: `wait4`'s `ru_maxrss` would also count pages the child
/// shared with this (large, multi-threaded) test process between fork and exec.
fn peak_rss_kib(args: &[&str]) -> (i32, i64) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_kpe_node"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let status_path = format!("/proc/{}/status", child.id());
    let mut peak = 0i64;
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            return (status.code().unwrap_or(-1), peak);
        }
        let hwm = std::fs::read_to_string(&status_path)
            .ok()
            .and_then(|t| {
                let line = t.lines().find(|l| l.starts_with("VmHWM:"))?.to_string();
                line.split_whitespace().nth(1)?.parse::<i64>().ok()
            })
            .unwrap_or(0);
        peak = peak.max(hwm);
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

#[test]
fn replay_streams_the_input_so_memory_does_not_grow_with_the_file() {
    let dir = common::temp_dir("replay_rss");
    let (small, big) = (dir.join("small.mcap"), dir.join("big.mcap"));
    for (path, frames) in [(&small, "150"), (&big, "1500")] {
        let args = ["synth", "--out", s(path), "--frames", frames, "--images"];
        let (code, _, err) = kpe(&args);
        assert_eq!(code, 0, "{err}");
    }
    let big_len = std::fs::metadata(&big).expect("big").len() as i64;
    let out = dir.join("out.mcap");
    let crops = ["--ros-args", "-p", "crops.enabled:=true"];
    let mut rss = Vec::new();
    for path in [&small, &big] {
        let mut args = vec!["replay", s(path), "--out", s(&out)];
        args.extend(crops);
        let (code, kib) = peak_rss_kib(&args);
        assert_eq!(code, 0);
        rss.push(kib);
    }
    // Ten times the input, about the same memory; and well under the input's size.
    assert!(rss.iter().all(|&kib| kib > 4096), "peak {rss:?} KiB");
    assert!(big_len > 50 << 20, "input of {big_len} bytes");
    assert!(
        rss[1] * 1024 < big_len / 2,
        "peak {} KiB for {big_len} bytes",
        rss[1]
    );
    assert!(rss[1] < rss[0] + 8 * 1024, "peak {rss:?} KiB (small, big)");
}

#[test]
fn compression_options_change_only_the_chunks() {
    let dir = common::temp_dir("replay_compression");
    let inp = dir.join("in.mcap");
    let (code, _, err) = kpe(&["synth", "--out", s(&inp), "--frames", "40"]);
    assert_eq!(code, 0, "{err}");
    let run = |name: &str, extra: &[&str]| -> serde_json::Value {
        let out = dir.join(format!("{name}.mcap"));
        let mut args = vec!["replay", s(&inp), "--out", s(&out)];
        args.extend(extra);
        let (code, stdout, err) = kpe(&args);
        assert_eq!(code, 0, "{name}: {stdout}{err}");
        let json = common::run_peer("mcap_payloads.py", &[s(&out)]);
        serde_json::from_str(json.trim()).expect("json")
    };
    let zstd = run("zstd", &[]);
    let cases = [
        ("lz4", vec!["--compression", "lz4"], "lz4"),
        ("none", vec!["--compression", "none"], ""),
        (
            "zstd19",
            vec!["--compression", "zstd", "--compression-level", "19"],
            "zstd",
        ),
        (
            "lz4_9",
            vec!["--compression", "lz4", "--compression-level", "9"],
            "lz4",
        ),
    ];
    assert_eq!(zstd["compressions"], serde_json::json!(["zstd"]), "{zstd}");
    // 40 camera infos, 40 detections, 40 encodings, 40 annotations.
    assert_eq!(zstd["messages"], 160, "{zstd}");
    for (name, args, kind) in &cases {
        let v = run(name, args);
        assert_eq!(v["compressions"], serde_json::json!([kind]), "{name}: {v}");
        assert_eq!(v["messages"], zstd["messages"], "{name}");
        assert_eq!(v["sha256"], zstd["sha256"], "{name}: the same messages");
    }
    // Deterministic for each option.
    let again = dir.join("lz4_again.mcap");
    let (code, _, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&again),
        "--compression",
        "lz4",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(&again).expect("read"),
        std::fs::read(dir.join("lz4.mcap")).expect("read")
    );
    // Levels a compression does not have are usage errors, one line each.
    for bad in [
        vec!["--compression", "none", "--compression-level", "3"],
        vec!["--compression-level", "23"],
        vec!["--compression", "lz4", "--compression-level", "17"],
    ] {
        let out = dir.join("bad.mcap");
        let mut args = vec!["replay", s(&inp), "--out", s(&out)];
        args.extend(&bad);
        let (code, _, err) = kpe(&args);
        assert_eq!(code, 2, "{bad:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("--compression-level"), "{err}");
    }
}

#[test]
fn compression_workers_do_not_change_a_byte() {
    // 400 frames of 30 boxes: about 15 MB out, so many 1 MiB chunks are in flight at once.
    let dir = common::temp_dir("replay_workers");
    let inp = dir.join("in.mcap");
    let (code, _, err) = kpe(&[
        "synth",
        "--out",
        s(&inp),
        "--frames",
        "400",
        "--boxes",
        "30",
    ]);
    assert_eq!(code, 0, "{err}");
    for compression in ["zstd", "lz4", "none"] {
        let mut files = Vec::new();
        // 0: compressed on the writer's thread as the messages come, as before the pool.
        for workers in ["0", "1", "2", "4"] {
            let out = dir.join(format!("{compression}_{workers}.mcap"));
            let (code, stdout, err) = kpe(&[
                "replay",
                s(&inp),
                "--out",
                s(&out),
                "--compression",
                compression,
                "--compression-workers",
                workers,
            ]);
            assert_eq!(code, 0, "{compression} {workers}: {stdout}{err}");
            files.push((workers, std::fs::read(&out).expect("read")));
        }
        let (_, first) = &files[0];
        for (workers, bytes) in &files[1..] {
            assert!(
                bytes == first,
                "{compression}: {workers} workers give {} bytes, none give {}",
                bytes.len(),
                first.len()
            );
        }
        let chunks = mcap::Summary::read(first)
            .expect("summary")
            .expect("a summary")
            .chunk_indexes
            .len();
        assert!(chunks >= 8, "{compression}: {chunks} chunks");
    }
    let (code, _, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&dir.join("x.mcap")),
        "--compression-workers",
        "65",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--compression-workers"), "{err}");
}

#[test]
fn a_log_without_the_detections_topic_is_one_line_listing_its_topics_and_exit_1() {
    let dir = common::temp_dir("replay_no_detections");
    let inp = dir.join("in.mcap");
    let (code, _, err) = kpe(&["synth", "--out", s(&inp), "--frames", "3"]);
    assert_eq!(code, 0, "{err}");
    // Remapped away: the log's /detections is not the topic the node reads.
    let out = dir.join("out.mcap");
    let (code, stdout, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&out),
        "--ros-args",
        "-r",
        "/detections:=/front/detections",
    ]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    for want in [
        "no /front/detections topic",
        "/camera/camera_info (sensor_msgs/msg/CameraInfo)",
        "/detections (vision_msgs/msg/Detection2DArray)",
    ] {
        assert!(err.contains(want), "{want}: {err}");
    }
    assert!(!out.exists(), "no output file is left behind");
}

/// The synthetic cameras are realistic lenses whose whole image lies inside their model's
/// fold; `fisheye-fold` is the one labelled case whose fold lies inside the image.
#[test]
fn synthetic_cameras_fold_only_where_labelled() {
    let dir = common::temp_dir("synth_folds");
    for camera in [
        "kitti",
        "nuscenes",
        "nyu",
        "fisheye",
        "binned",
        "fisheye-fold",
    ] {
        let (inp, out) = (
            dir.join(format!("{camera}.mcap")),
            dir.join(format!("{camera}.out.mcap")),
        );
        let args = [
            "synth",
            "--out",
            s(&inp),
            "--frames",
            "40",
            "--camera",
            camera,
            "--boxes",
            "30",
        ];
        let (code, _, err) = kpe(&args);
        assert_eq!(code, 0, "{err}");
        let (code, stdout, err) = kpe(&[
            "replay",
            s(&inp),
            "--out",
            s(&out),
            "--ros-args",
            "-p",
            "mode:=both",
        ]);
        assert_eq!(code, 0, "{stdout}{err}");
        let folded = stdout.contains("past the lens's fold");
        assert_eq!(folded, camera == "fisheye-fold", "{camera}: {stdout}");
    }
}

/// `--start-offset` and `--topics` select messages as `ros2 bag play` does: the offset from
/// the log's first log time, the topics by their names in the log; a selection without the
/// detections topic is the one-line error.
#[test]
fn start_offset_and_topics_select_what_is_played() {
    let dir = common::temp_dir("replay_select");
    let inp = dir.join("in.mcap");
    // 50 frames at 10 Hz: log times 0.0 .. 4.9 s after the first.
    let (code, _, err) = kpe(&["synth", "--out", s(&inp), "--frames", "50"]);
    assert_eq!(code, 0, "{err}");
    let counts = |out: &Path| common::run_peer("count_topics.py", &[s(out)]);
    let out = dir.join("offset.mcap");
    let (code, stdout, err) = kpe(&["replay", s(&inp), "--out", s(&out), "--start-offset", "2"]);
    assert_eq!(code, 0, "{stdout}{err}");
    let c = counts(&out);
    assert!(
        c.contains("/kpe/encodings 30") && c.contains("/detections 30"),
        "{c}"
    );
    let out = dir.join("topics.mcap");
    let args = [
        "replay",
        s(&inp),
        "--out",
        s(&out),
        "--topics",
        "/camera/camera_info",
        "/detections",
    ];
    let (code, stdout, err) = kpe(&args);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(counts(&out).contains("/kpe/encodings 50"));
    let (code, _, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&out),
        "--topics",
        "/camera/camera_info",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("among the topics --topics selects") && err.lines().count() == 1,
        "{err}"
    );
    let (code, _, err) = kpe(&["replay", s(&inp), "--out", s(&out), "--start-offset", "-1"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn several_inputs_with_jobs_give_each_output_the_bytes_of_a_replay_alone() {
    let dir = common::temp_dir("replay_jobs");
    let cameras = ["kitti", "fisheye", "nyu"];
    let mut inputs = Vec::new();
    for (i, cam) in cameras.iter().enumerate() {
        let input = dir.join(format!("log_{cam}.mcap"));
        let seed = (i + 7).to_string();
        let (code, _, err) = kpe(&[
            "synth",
            "--out",
            s(&input),
            "--camera",
            cam,
            "--frames",
            "40",
            "--seed",
            &seed,
        ]);
        assert_eq!(code, 0, "{err}");
        inputs.push(input);
    }
    let params = [
        "--ros-args",
        "-p",
        "mode:=both",
        "-p",
        "dense.height:=3",
        "-p",
        "dense.width:=3",
    ];
    let alone: Vec<Vec<u8>> = inputs
        .iter()
        .map(|input| {
            let out = dir.join("alone.mcap");
            let mut args = vec!["replay", s(input), "--out", s(&out)];
            args.extend(params);
            let (code, _, err) = kpe(&args);
            assert_eq!(code, 0, "{err}");
            std::fs::read(&out).expect("the output")
        })
        .collect();
    let out_dir = dir.join("outs");
    let mut args = vec!["replay"];
    args.extend(inputs.iter().map(|p| s(p)));
    args.extend(["--out", s(&out_dir), "--jobs", "2"]);
    args.extend(params);
    let (code, stdout, err) = kpe(&args);
    assert_eq!(code, 0, "{err}");
    for (cam, want) in cameras.iter().zip(&alone) {
        let got =
            std::fs::read(out_dir.join(format!("log_{cam}.mcap"))).expect("an output per input");
        assert!(
            got == *want,
            "{cam}: --jobs 2 wrote other bytes than a replay alone"
        );
        assert!(stdout.contains(&format!("log_{cam}.mcap -> ")), "{stdout}");
    }
    assert_eq!(
        stdout.matches("40 frames in, 40 encoded").count(),
        3,
        "{stdout}"
    );
    // Two inputs of one name, and --publish with several: usage errors, nothing written.
    let twice = [s(&inputs[0]), s(&inputs[0])];
    let (code, _, err) = kpe(&["replay", twice[0], twice[1], "--out", s(&dir.join("x"))]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("two inputs are named log_kitti"), "{err}");
    let (code, _, err) = kpe(&[
        "replay",
        twice[0],
        s(&inputs[1]),
        "--out",
        s(&dir.join("y")),
        "--publish",
        "iceoryx2",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--publish takes one input"), "{err}");
    let (code, _, err) = kpe(&[
        "replay",
        twice[0],
        "--out",
        s(&dir.join("z.mcap")),
        "--jobs",
        "0",
    ]);
    assert_eq!(code, 2, "{err}");
}
