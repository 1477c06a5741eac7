//! Inputs that misbehave, through the sans-I/O pipeline: a calibration that changes
//! mid-stream, stamps out of order and jumping, bursts larger than the queues.

mod common;

use kpe_node::config::{CameraInfoPolicy, Parameters};
use kpe_node::msgs::builtin_interfaces::Time;
use kpe_node::msgs::sensor_msgs::CameraInfo;
use kpe_node::msgs::vision_msgs::Detection2DArray;
use kpe_node::pipeline::{Input, Pipeline};

fn pinhole(fx: f64) -> CameraInfo {
    CameraInfo {
        width: 640,
        height: 480,
        k: [fx, 0.0, 320.0, 0.0, fx, 240.0, 0.0, 0.0, 1.0],
        p: [fx, 0.0, 320.0, 0.0, 0.0, fx, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    }
}

fn dets(sec: i32) -> Detection2DArray {
    let mut d = common::detections();
    d.header.stamp = Time { sec, nanosec: 0 };
    d
}

/// `(stamp sec, fx)` of every frame the pipeline has ready.
fn drain(p: &mut Pipeline) -> Vec<(i32, f64)> {
    let mut out = Vec::new();
    while let Some(f) = p.next_frame() {
        out.push((f.header.stamp.sec, f.fx));
    }
    out
}

#[test]
fn a_new_calibration_is_used_from_the_next_frame() {
    let mut p = Pipeline::new(&Parameters::default().pipeline_config());
    p.push_camera_info(pinhole(500.0));
    p.push_detections(dets(1), 1);
    p.push_detections(dets(2), 2);
    assert_eq!(drain(&mut p), vec![(1, 500.0), (2, 500.0)]);
    p.push_camera_info(pinhole(800.0));
    p.push_detections(dets(3), 3);
    assert_eq!(drain(&mut p), vec![(3, 800.0)]);
    // A bad one in between skips its frames, counted; a good one after it recovers.
    p.push_camera_info(pinhole(0.0));
    p.push_detections(dets(4), 4);
    assert!(drain(&mut p).is_empty());
    assert_eq!(p.counters().skipped_bad_calibration, 1);
    p.push_camera_info(pinhole(600.0));
    p.push_detections(dets(5), 5);
    assert_eq!(drain(&mut p), vec![(5, 600.0)]);
}

#[test]
fn stamps_out_of_order_or_jumping_are_counted_not_fatal() {
    let mut p = Pipeline::new(&Parameters::default().pipeline_config());
    p.push_camera_info(pinhole(500.0));
    for s in [10, 11, 12] {
        p.push_detections(dets(s), s as u64);
    }
    assert_eq!(drain(&mut p).len(), 3);
    // Backwards: older than a frame already out.
    p.push_detections(dets(11), 99);
    p.push_detections(dets(0), 99);
    p.push_detections(dets(i32::MIN), 99);
    assert!(drain(&mut p).is_empty());
    assert_eq!(p.counters().out_of_order, 3);
    // A jump forward to the end of time, then on from there.
    p.push_detections(dets(i32::MAX - 1), 100);
    p.push_detections(dets(i32::MAX), 101);
    assert_eq!(
        drain(&mut p).iter().map(|f| f.0).collect::<Vec<_>>(),
        vec![i32::MAX - 1, i32::MAX]
    );
    let c = p.counters();
    assert_eq!((c.frames_in, c.frames_out, c.out_of_order), (8, 5, 3));
}

#[test]
fn a_burst_larger_than_the_queues_is_bounded_and_counted() {
    // Exact policy and no camera info: every frame waits, so the queue fills.
    let params = Parameters {
        camera_info_policy: CameraInfoPolicy::Exact,
        sync_queue_size: 10,
        ..Parameters::default()
    };
    let mut p = Pipeline::new(&params.pipeline_config());
    let mut longest = 0;
    for s in 0..10_000 {
        p.push_detections(dets(s), s as u64);
        assert!(p.next_frame().is_none());
        let q = p.queue_lengths();
        assert!(q.detections <= 10, "{q:?}");
        longest = longest.max(q.detections);
    }
    assert_eq!(longest, 10, "the queue filled to its bound");
    let c = p.counters().clone();
    assert_eq!(c.frames_in, 10_000);
    assert_eq!(
        c.queue_drops,
        10_000 - 10,
        "all but a queue's worth dropped, each counted"
    );
    // The frames still queued are the newest; their calibrations arrive now.
    for s in 9_990..10_000 {
        let mut info = pinhole(500.0);
        info.header.stamp = Time { sec: s, nanosec: 0 };
        p.push_camera_info(info);
    }
    let out = drain(&mut p);
    assert_eq!(out.first().map(|f| f.0), Some(9_990));
    assert_eq!(out.len(), 10);

    // Images and camera infos (exact policy) that no detections claim: bounded the same way.
    let mut params = params;
    params.crops_enabled = true;
    let mut p = Pipeline::new(&params.pipeline_config());
    let (mut images, mut infos) = (0, 0);
    for s in 0..1_000 {
        let stamp = Time { sec: s, nanosec: 0 };
        let mut info = pinhole(500.0);
        info.header.stamp = stamp;
        p.push_camera_info(info);
        let mut img = common::image();
        img.header.stamp = stamp;
        p.push_image(img);
        let q = p.queue_lengths();
        assert!(q.images <= 10 && q.camera_infos <= 10, "{q:?}");
        (images, infos) = (images.max(q.images), infos.max(q.camera_infos));
    }
    assert_eq!(
        (images, infos),
        (10, 10),
        "both queues filled to their bound"
    );
}

#[test]
fn frames_waiting_for_images_that_never_come_still_go_out() {
    let params = Parameters {
        crops_enabled: true,
        crops_height: 8,
        crops_width: 8,
        sync_queue_size: 5,
        ..Parameters::default()
    };
    let mut p = Pipeline::new(&params.pipeline_config());
    p.push_camera_info(pinhole(500.0));
    let mut out = 0;
    for s in 0..1000 {
        p.push_detections(dets(s), s as u64);
        out += drain(&mut p).len();
    }
    // Each frame waits while the queue has room, then goes out without crops.
    assert_eq!(out, 1000 - 5);
    p.finish();
    out += drain(&mut p).len();
    let c = p.counters();
    assert_eq!(
        (out, c.frames_out, c.crops_no_image, c.queue_drops),
        (1000, 1000, 1000, 0)
    );
}

#[test]
fn messages_over_limits_max_message_bytes_are_skipped_and_counted() {
    let params = Parameters {
        crops_enabled: true,
        crops_height: 8,
        crops_width: 8,
        max_message_bytes: 4096,
        ..Parameters::default()
    };
    let mut p = Pipeline::new(&params.pipeline_config());
    p.push_camera_info(pinhole(500.0));
    // A 640x480 rgb8 image (921 600 bytes), as a DDS subscription would hand it over.
    let mut big = common::image();
    (big.width, big.height, big.step) = (640, 480, 1920);
    big.data = vec![9; 1920 * 480];
    big.header.stamp = Time { sec: 1, nanosec: 0 };
    p.push_image(big.clone());
    assert_eq!(p.counters().inputs_bad_payload, 1);
    let problem = p
        .last_problem
        .as_ref()
        .map(ToString::to_string)
        .unwrap_or_default();
    assert!(
        problem.contains("image of 921600 bytes") && problem.contains("limits.max_message_bytes"),
        "{problem}"
    );
    // The same image as CDR, and an oversized detections payload: skipped and counted too.
    p.push(
        Input::Image,
        &kpe_node::msgs::encode(&big).expect("encode"),
        0,
    );
    p.push(Input::Detections, &vec![0u8; 5000], 0);
    let c = p.counters();
    assert_eq!((c.inputs_bad_payload, c.skipped_bad_payload), (2, 1));
    // The frame of stamp 1 still goes out (without crops: its image was refused).
    p.push_detections(dets(1), 1);
    p.finish();
    assert_eq!(drain(&mut p), vec![(1, 500.0)]);
    assert_eq!(p.counters().crops_no_image, 1);
}
