//! Shared-memory output end to end: `replay --publish iceoryx2` to the Python example consumer
//! (iceoryx2 from PyPI) and to a Rust subscriber, both checked against an f64 evaluation; a
//! consumer killed mid-stream and a new one attached later leave the node publishing.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use common::kpe;
use kpe_node::io::iceoryx2::{KPE_MAGIC, ShmSettings, ShmSubscriber};
use kpe_node::io::mcap::{QosProfile, Ros2McapWriter};
use kpe_node::msgs::RosMessage;
use kpe_node::msgs::builtin_interfaces::Time;
use kpe_node::msgs::encode;
use kpe_node::msgs::kpe_msgs::RoiEncodingArray;
use kpe_node::msgs::sensor_msgs::CameraInfo;
use kpe_node::msgs::vision_msgs::{Detection2D, Detection2DArray};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

/// A service name of this test alone, so parallel tests and stale runs do not meet.
fn service(test: &str) -> String {
    format!("kpe_test/{test}/{}", std::process::id())
}

/// A Python process whose stdout lines arrive on a channel.
struct Peer {
    child: Child,
    lines: mpsc::Receiver<String>,
}

impl Peer {
    fn start(script: &Path, args: &[&str]) -> Self {
        let mut child = Command::new(common::python())
            .arg(script)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start python");
        let out = child.stdout.take().expect("stdout");
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Self { child, lines }
    }

    fn line(&self, within: Duration) -> String {
        self.lines
            .recv_timeout(within)
            .expect("a line from the Python peer")
    }
}

/// The frame sequence number of a consumer's summary line (`#<sequence> <stamp> ...`).
fn sequence_of(line: &str) -> u64 {
    line.strip_prefix('#')
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("not a frame line: {line}"))
}

fn example_consumer() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/python/kpe_consumer.py")
}

#[test]
fn python_consumer_receives_every_frame_matching_f64_reference() {
    let dir = common::temp_dir("shm_py");
    let (inp, out) = (dir.join("in.mcap"), dir.join("out.mcap"));
    common::run_peer("make_inputs.py", &[s(&inp)]);
    let svc = service("py");
    let peer = Peer::start(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/peers/check_shm.py"),
        &[s(&inp), &svc, "3", "3", "4", "10"],
    );
    assert_eq!(peer.line(Duration::from_secs(60)), "ready");
    let (code, stdout, err) = kpe(&[
        "replay",
        s(&inp),
        "--out",
        s(&out),
        "--publish",
        "iceoryx2",
        "--delay",
        "0.3",
        "--ros-args",
        "-p",
        &format!("iceoryx2.service:={svc}"),
        "-p",
        "iceoryx2.buffer_size:=64",
        "-p",
        "mode:=both",
        "-p",
        "num_frequencies:=3",
        "-p",
        "dense.height:=3",
        "-p",
        "dense.width:=4",
    ]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(
        stdout.contains("iceoryx2: 10 frames sent, 0 loan failures"),
        "{stdout}"
    );
    let mut peer = peer;
    let verdict = peer.line(Duration::from_secs(120));
    assert!(verdict.starts_with("ok 10 frames"), "{verdict}");
    assert!(peer.child.wait().expect("wait").success());
}

/// A pinhole camera and boxes inside its image, so the test's own f64 evaluation is short.
fn pinhole_log(path: &Path, frames: u32) -> (CameraInfo, Vec<Detection2DArray>) {
    let mut info = CameraInfo {
        width: 1280,
        height: 720,
        k: [910.0, 0.0, 650.5, 0.0, 905.0, 355.25, 0.0, 0.0, 1.0],
        p: [
            910.0, 0.0, 650.5, 0.0, 0.0, 905.0, 355.25, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        ..CameraInfo::default()
    };
    info.header.frame_id = "pinhole_optical".into();
    let mut w = Ros2McapWriter::create(path).expect("create");
    let ci = w
        .add_channel(
            "/camera/camera_info",
            CameraInfo::TYPE_NAME,
            QosProfile::RELIABLE_10,
        )
        .expect("channel");
    let dc = w
        .add_channel(
            "/detections",
            Detection2DArray::TYPE_NAME,
            QosProfile::RELIABLE_10,
        )
        .expect("channel");
    let mut all = Vec::new();
    for f in 0..frames {
        let t = 1_800_000_000_000_000_000u64 + u64::from(f) * 33_000_000;
        let stamp = Time {
            sec: (t / 1_000_000_000) as i32,
            nanosec: (t % 1_000_000_000) as u32,
        };
        info.header.stamp = stamp;
        let mut det = Detection2DArray {
            header: info.header.clone(),
            ..Detection2DArray::default()
        };
        for b in 0..(3 + f % 5) {
            let mut d = Detection2D::default();
            let k = f64::from(f * 7 + b * 13);
            d.bbox.center.position.x = 40.0 + (k * 37.0) % 1200.0;
            d.bbox.center.position.y = 30.0 + (k * 23.0) % 660.0;
            d.bbox.size_x = 10.0 + (k * 3.0) % 60.0;
            d.bbox.size_y = 8.0 + (k * 5.0) % 50.0;
            det.detections.push(d);
        }
        w.write(ci, t, t, &encode(&info).expect("cdr"))
            .expect("write");
        w.write(dc, t + 1000, t + 1000, &encode(&det).expect("cdr"))
            .expect("write");
        all.push(det);
    }
    w.finish().expect("finish");
    (info, all)
}

#[test]
fn rust_subscriber_receives_every_frame_matching_f64_reference() {
    let dir = common::temp_dir("shm_rust");
    let (inp, out) = (dir.join("in.mcap"), dir.join("out.mcap"));
    let (info, dets) = pinhole_log(&inp, 24);
    let svc = service("rust");
    let sub = ShmSubscriber::new(
        &ShmSettings {
            service: svc.clone(),
            max_subscribers: 8,
            buffer_size: 64,
        },
        "kpe_test_subscriber",
    )
    .expect("subscriber");
    // Samples live as long as their publisher, so they are read while the replay runs.
    let replay = Command::new(env!("CARGO_BIN_EXE_kpe_node"))
        .args([
            "replay",
            s(&inp),
            "--out",
            s(&out),
            "--publish",
            "iceoryx2",
            "--rate",
            "4",
            "--ros-args",
            "-p",
            &format!("iceoryx2.service:={svc}"),
            "-p",
            "iceoryx2.buffer_size:=64",
            "-p",
            "mode:=both",
            "-p",
            "num_frequencies:=2",
            "-p",
            "dense.height:=2",
            "-p",
            "dense.width:=3",
            "-p",
            "dense.layout:=hwc",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start replay");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let next = || loop {
        if let Some(f) = sub.receive().expect("receive") {
            return f;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "a frame for every input frame"
        );
        sub.wait(Duration::from_millis(1));
    };

    let (fx, fy, cx, cy) = (info.k[0], info.k[4], info.k[2], info.k[5]);
    let angle = |u: f64, v: f64| [((u - cx) / fx).atan(), ((v - cy) / fy).atan()];
    let sinus = |a: &[f64], out: &mut Vec<f64>| {
        for k in 0..2 {
            for x in a {
                let f = f64::from(1 << k) * x;
                out.extend([f.sin(), f.cos()]);
            }
        }
    };
    let close = |got: &[f32], want: &[f64], what: &str| {
        assert_eq!(got.len(), want.len(), "{what} length");
        for (g, w) in got.iter().zip(want) {
            assert!((f64::from(*g) - w).abs() <= 2e-6, "{what}: {g} vs {w}");
        }
    };
    for (seq, det) in dets.iter().enumerate() {
        let frame = next();
        let h = *frame.header();
        assert_eq!((h.magic, h.version, h.sequence), (KPE_MAGIC, 1, seq as u64));
        assert_eq!(
            (h.stamp_sec, h.stamp_nanosec),
            (det.header.stamp.sec, det.header.stamp.nanosec)
        );
        assert_eq!(&h.frame_id[..15], b"pinhole_optical");
        assert!(h.frame_id[15..].iter().all(|b| *b == 0));
        assert_eq!((h.image_width, h.image_height), (1280, 720));
        assert_eq!((h.fx, h.fy, h.cx, h.cy), (fx, fy, cx, cy));
        assert_eq!(
            (h.num_rois as usize, h.sparse_len, h.flags),
            (det.detections.len(), 40, 1)
        );
        assert_eq!((h.dense_channels, h.dense_height, h.dense_width), (8, 2, 3));
        for off in [
            h.rois_offset,
            h.angles_offset,
            h.sparse_offset,
            h.dense_offset,
            h.crops_offset,
        ] {
            assert_eq!(off % 64, 0);
        }
        let (records, blocks) = frame.blocks().expect("blocks");
        for (i, d) in det.detections.iter().enumerate() {
            let b = &d.bbox;
            let (x0, x1) = (
                b.center.position.x - b.size_x / 2.0,
                b.center.position.x + b.size_x / 2.0,
            );
            let (y0, y1) = (
                b.center.position.y - b.size_y / 2.0,
                b.center.position.y + b.size_y / 2.0,
            );
            let r = records[i];
            assert_eq!(
                (r.x_min, r.y_min, r.x_max, r.y_max, r.flags, r.index),
                (x0, y0, x1, y1, 0, i as u32)
            );
            let pts = [
                ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
                (x0, y0),
                (x0, y1),
                (x1, y0),
                (x1, y1),
            ];
            let ang: Vec<f64> = pts.iter().flat_map(|&(u, v)| angle(u, v)).collect();
            close(&blocks.angles[10 * i..10 * i + 10], &ang, "angles");
            let mut sp = Vec::new();
            sinus(&ang[..2], &mut sp);
            sinus(&ang[2..], &mut sp);
            close(&blocks.sparse[40 * i..40 * i + 40], &sp, "sparse");
            // HWC: for each grid point, the 8 channels [sin, cos] of (x, y) per frequency.
            let mut dense = Vec::new();
            for gy in 0..2 {
                for gx in 0..3 {
                    let u = x0 + (f64::from(gx) + 0.5) * (x1 - x0) / 3.0;
                    let v = y0 + (f64::from(gy) + 0.5) * (y1 - y0) / 2.0;
                    let a = angle(u, v);
                    for k in 0..2 {
                        let f = f64::from(1 << k);
                        dense.extend([
                            (f * a[0]).sin(),
                            (f * a[0]).cos(),
                            (f * a[1]).sin(),
                            (f * a[1]).cos(),
                        ]);
                    }
                }
            }
            close(&blocks.dense[48 * i..48 * i + 48], &dense, "dense");
        }
        assert!(blocks.crops.is_empty());
    }
    let done = replay.wait_with_output().expect("replay");
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        done.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(stdout.contains("iceoryx2: 24 frames sent"), "{stdout}");
    assert!(sub.receive().expect("receive").is_none(), "no extra frame");
}

#[test]
fn killed_consumer_and_late_consumer_leave_the_node_publishing() {
    let dir = common::temp_dir("shm_kill");
    let (inp, out) = (dir.join("in.mcap"), dir.join("out.mcap"));
    let (code, _, err) = kpe(&["synth", "--out", s(&inp), "--frames", "80"]);
    assert_eq!(code, 0, "{err}");
    let svc = service("kill");
    let args = ["--service", svc.as_str(), "--buffer-size", "4"];
    let mut first = Peer::start(&example_consumer(), &args);
    assert!(first.line(Duration::from_secs(60)).starts_with("listening"));

    let replay = Command::new(env!("CARGO_BIN_EXE_kpe_node"))
        .args([
            "replay",
            s(&inp),
            "--out",
            s(&out),
            "--publish",
            "iceoryx2",
            "--rate",
            "2",
            "--ros-args",
            "-p",
            &format!("iceoryx2.service:={svc}"),
            "-p",
            "iceoryx2.buffer_size:=4",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start replay");
    // The first consumer sees frames, then dies without a goodbye (SIGKILL) while it may
    // hold a sample.
    let firsts: Vec<u64> = (0..3)
        .map(|_| sequence_of(&first.line(Duration::from_secs(30))))
        .collect();
    first.child.kill().expect("kill");
    first.child.wait().expect("reap");
    // A new consumer attaches mid-stream and is served: by its own count, every frame from
    // the first it saw to the last (79), once each, in order.
    let mut second = Peer::start(&example_consumer(), &args);
    assert!(
        second
            .line(Duration::from_secs(60))
            .starts_with("listening")
    );
    let mut seen = vec![sequence_of(&second.line(Duration::from_secs(30)))];
    while seen.last() != Some(&79) {
        seen.push(sequence_of(&second.line(Duration::from_secs(30))));
    }
    second.child.kill().expect("stop the second consumer");
    second.child.wait().expect("reap");
    assert_eq!(
        firsts,
        [0, 1, 2],
        "the first consumer from the stream's start"
    );
    assert!(
        seen.iter().zip(&seen[1..]).all(|(a, b)| b == &(a + 1)) && seen[0] > 2,
        "the second consumer missed or repeated frames: {seen:?}"
    );

    let done = replay.wait_with_output().expect("replay");
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        done.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(stdout.contains("80 frames in, 80 encoded"), "{stdout}");
    assert!(
        stdout.contains("iceoryx2: 80 frames sent, 0 loan failures, 0 send failures"),
        "{stdout}"
    );
}

#[test]
fn shared_memory_crops_and_output_file_equal_the_in_process_path() {
    let dir = common::temp_dir("shm_crops");
    let inp = dir.join("in.mcap");
    let (code, _, err) = kpe(&[
        "synth",
        "--out",
        s(&inp),
        "--frames",
        "6",
        "--boxes",
        "5",
        "--camera",
        "nyu",
        "--images",
    ]);
    assert_eq!(code, 0, "{err}");
    let svc = service("crops");
    let params = |svc: &str| {
        vec![
            "--ros-args".to_string(),
            "-p".into(),
            format!("iceoryx2.service:={svc}"),
            "-p".into(),
            "iceoryx2.buffer_size:=16".into(),
            "-p".into(),
            "mode:=both".into(),
            "-p".into(),
            "crops.enabled:=true".into(),
            "-p".into(),
            "crops.height:=24".into(),
            "-p".into(),
            "crops.width:=20".into(),
        ]
    };
    let sub = ShmSubscriber::new(
        &ShmSettings {
            service: svc.clone(),
            max_subscribers: 8,
            buffer_size: 16,
        },
        "kpe_test_crops",
    )
    .expect("subscriber");
    let shm_out = dir.join("shm.mcap");
    let mut args: Vec<String> = [
        "replay",
        s(&inp),
        "--out",
        s(&shm_out),
        "--publish",
        "iceoryx2",
        "--rate",
        "4",
    ]
    .map(String::from)
    .to_vec();
    args.extend(params(&svc));
    let replay = Command::new(env!("CARGO_BIN_EXE_kpe_node"))
        .args(&args)
        .stdout(Stdio::piped())
        .spawn()
        .expect("replay");
    let mut crops: Vec<Vec<u8>> = Vec::new();
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while crops.len() < 6 {
        assert!(std::time::Instant::now() < deadline, "6 frames");
        match sub.receive().expect("receive") {
            Some(f) => {
                let h = *f.header();
                assert_eq!(
                    (h.crop_height, h.crop_width, h.crop_pixel_format),
                    (24, 20, 2)
                );
                let (_, b) = f.blocks().expect("blocks");
                assert_eq!(b.crops.len(), h.num_rois as usize * 24 * 20 * 3);
                crops.push(b.crops.to_vec());
            }
            None => sub.wait(Duration::from_millis(1)),
        }
    }
    assert!(replay.wait_with_output().expect("replay").status.success());

    // The same replay with no shared memory: the pipeline's own blocks.
    let plain_out = dir.join("plain.mcap");
    let mut args: Vec<String> = ["replay", s(&inp), "--out", s(&plain_out)]
        .map(String::from)
        .to_vec();
    args.extend(params("unused"));
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, stdout, err) = kpe(&argv);
    assert_eq!(code, 0, "{stdout}{err}");
    assert_eq!(
        std::fs::read(&shm_out).expect("read"),
        std::fs::read(&plain_out).expect("read"),
        "the output file does not depend on where the encodings were computed"
    );
    let bytes = std::fs::read(&plain_out).expect("read");
    let frames: Vec<RoiEncodingArray> = mcap::MessageStream::new(&bytes)
        .expect("stream")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic == "/kpe/encodings")
        .map(|m| kpe_node::msgs::decode(&m.data).expect("decode"))
        .collect();
    assert_eq!(frames.len(), 6);
    for (f, shm) in frames.iter().zip(&crops) {
        let flat: Vec<u8> = f.rois.iter().flat_map(|r| r.crop.data.clone()).collect();
        assert!(!flat.is_empty());
        assert_eq!(&flat, shm, "shared-memory crops equal the message's");
    }
}

#[test]
fn a_node_killed_with_sigkill_leaves_nothing_that_stops_the_next() {
    let dir = common::temp_dir("shm_stale");
    let inp = dir.join("in.mcap");
    let (code, _, err) = kpe(&["synth", "--out", s(&inp), "--frames", "40"]);
    assert_eq!(code, 0, "{err}");
    let svc = service("stale");
    let replay = |rate: &str| {
        Command::new(env!("CARGO_BIN_EXE_kpe_node"))
            .args([
                "replay",
                s(&inp),
                "--out",
                s(&dir.join(format!("out{rate}.mcap"))),
                "--publish",
                "iceoryx2",
                "--rate",
                rate,
                "--ros-args",
                "-p",
                &format!("iceoryx2.service:={svc}"),
                "-p",
                "iceoryx2.buffer_size:=8",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("replay")
    };
    let sub = ShmSubscriber::new(
        &ShmSettings {
            service: svc.clone(),
            max_subscribers: 8,
            buffer_size: 8,
        },
        "kpe_test_stale",
    )
    .expect("subscriber");
    let wait_frame = |what: &str| {
        let deadline = std::time::Instant::now() + Duration::from_secs(30);
        loop {
            if let Some(f) = sub.receive().expect("receive") {
                return f.header().sequence;
            }
            assert!(std::time::Instant::now() < deadline, "{what}");
            sub.wait(Duration::from_millis(1));
        }
    };
    let mut first = replay("0.5");
    wait_frame("frames from the first node");
    first.kill().expect("SIGKILL");
    first.wait().expect("reap");
    // The dead node's service, publisher and samples are still registered; the next node
    // reclaims them and publishes from sequence 0.
    let second = replay("4");
    let mut seqs = Vec::new();
    while seqs.len() < 40 {
        let seq = wait_frame("frames from the second node");
        if seqs.is_empty() && seq != 0 {
            continue; // a last sample of the first node still in our buffer
        }
        seqs.push(seq);
    }
    assert_eq!(seqs, (0..40).collect::<Vec<u64>>());
    let done = second.wait_with_output().expect("second");
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
}

/// `crops.format: tensor` with the paper's recipe and ImageNet normalisation: the Python
/// consumer's (N, C, H, W) float32 views of every frame (rgb8, bgr8 and mono8 inputs) are
/// numpy's normalisation of the message's crop, and of OpenCV's crop of the same region.
#[test]
fn shared_memory_tensors_are_the_normalised_crops() {
    let dir = common::temp_dir("shm_tensors");
    let (inp, out, saved) = (
        dir.join("in.mcap"),
        dir.join("out.mcap"),
        dir.join("tensors.npz"),
    );
    common::run_peer("crops_opencv.py", &["make", s(&inp), "paper"]);
    let svc = service("tensors");
    let peer = Peer::start(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/peers/save_shm_tensors.py"),
        &[&svc, "12", s(&saved)],
    );
    assert_eq!(peer.line(Duration::from_secs(60)), "ready");
    let service_param = format!("iceoryx2.service:={svc}");
    let mut args = vec!["replay", s(&inp), "--out", s(&out), "--publish", "iceoryx2"];
    args.extend(["--delay", "0.3", "--ros-args", "-p", &service_param]);
    for p in [
        "iceoryx2.buffer_size:=64",
        "crops.enabled:=true",
        "crops.height:=32",
        "crops.width:=32",
        "roi.aspect:=square",
        "roi.scale:=1.5",
        "roi.outside:=paper",
        "crops.interpolation:=bicubic",
        "crops.format:=tensor",
        "crops.mean:=[0.485, 0.456, 0.406]",
        "crops.std:=[0.229, 0.224, 0.225]",
    ] {
        args.extend(["-p", p]);
    }
    let (code, stdout, err) = kpe(&args);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(
        stdout.contains("iceoryx2: 12 frames sent, 0 loan failures"),
        "{stdout}"
    );
    let mut peer = peer;
    let verdict = peer.line(Duration::from_secs(120));
    assert_eq!(verdict, "saved 12 frames (formats [7, 8])");
    assert!(peer.child.wait().expect("wait").success());
    let log = common::run_peer(
        "crops_opencv.py",
        &["check", s(&inp), s(&out), "paper", s(&saved)],
    );
    assert!(
        log.contains("ok paper: ") && log.contains("tensors within"),
        "{log}"
    );
    println!("{}", log.trim());
}

/// `replay --loop` (as `ros2 bag play --loop`): the frames come again from the first after
/// the last, the shared-memory sequence keeps counting, SIGINT ends it with exit 0, and the
/// output file holds one pass, byte for byte what a replay without `--loop` writes.
#[test]
fn replay_loop_plays_again_until_sigint_and_writes_one_pass() {
    let dir = common::temp_dir("shm_loop");
    let (inp, plain, looped) = (
        dir.join("in.mcap"),
        dir.join("plain.mcap"),
        dir.join("loop.mcap"),
    );
    let (_, dets) = pinhole_log(&inp, 6);
    let (code, _, err) = kpe(&["replay", s(&inp), "--out", s(&plain)]);
    assert_eq!(code, 0, "{err}");
    let svc = service("loop");
    let settings = ShmSettings {
        service: svc.clone(),
        max_subscribers: 8,
        buffer_size: 64,
    };
    let sub = ShmSubscriber::new(&settings, "kpe_test_loop").expect("subscriber");
    let replay = Command::new(env!("CARGO_BIN_EXE_kpe_node"))
        .args(["replay", s(&inp), "--out", s(&looped), "--loop"])
        .args(["--publish", "iceoryx2", "--rate", "10", "--ros-args"])
        .args(["-p", &format!("iceoryx2.service:={svc}")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start replay");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let mut got = Vec::new();
    while got.len() < 15 && std::time::Instant::now() < deadline {
        match sub.receive().expect("receive") {
            Some(f) => got.push((
                f.header().sequence,
                f.header().stamp_sec,
                f.header().stamp_nanosec,
            )),
            None => sub.wait(Duration::from_millis(2)),
        }
    }
    let status = Command::new("kill")
        .args(["-INT", &replay.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = replay.wait_with_output().expect("replay ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(got.len(), 15, "frames over two and a half passes: {got:?}");
    for (i, (seq, sec, nsec)) in got.iter().enumerate() {
        let det = &dets[i % dets.len()];
        assert_eq!(*seq, i as u64, "sequence keeps counting across passes");
        assert_eq!(
            (*sec, *nsec),
            (det.header.stamp.sec, det.header.stamp.nanosec)
        );
    }
    let (a, b) = (
        std::fs::read(&plain).expect("plain"),
        std::fs::read(&looped).expect("loop"),
    );
    assert!(a == b, "the looped output differs from one pass");
}
