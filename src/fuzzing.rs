//! Entry points of the fuzz targets (`fuzz/`), kept in the library so that
//! `tests/fuzz_corpora.rs` replays every saved corpus and crash input through exactly the
//! code cargo fuzz ran, on stable Rust, in every CI run. Each takes arbitrary bytes and must
//! return without panicking; what it returns is not the point.

use std::time::Duration;

use crate::commands::replay::{ReplayOptions, replay_log};
use crate::config::{Parameters, RosArgs, parse_calibration, parse_params_file, split_ros_args};
use crate::encoding::encode_sparse;
use crate::encoding::{Interpolation, Outside};
use crate::geometry::{CameraModel, LensMode, PixelBox};
use crate::io::mcap::InputLog;
use crate::msgs;
use crate::msgs::detection_boxes::DetectionBoxes;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use crate::msgs::vision_msgs::Detection2DArray;
use crate::pipeline::{CropFormat, ImageTransport, Input, Pipeline};

/// The pipeline's own reader of detections and the serde decode agree on every input: both
/// refuse it, or both read the same boxes (a disagreement is a crash the fuzzer reports).
fn same_detections_both_ways(data: &[u8]) {
    let mut boxes = DetectionBoxes::default();
    let by_hand = boxes.read_cdr(data).map(|()| &boxes);
    let by_serde = msgs::decode::<Detection2DArray>(data).map(|m| {
        let mut d = DetectionBoxes::default();
        d.fill_from(&m);
        d
    });
    match (by_hand, by_serde) {
        (Ok(a), Ok(b)) => assert!(a.header == b.header && a.len() == b.len()),
        (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
        (a, b) => panic!(
            "the readers disagree: {:?} against {:?}",
            a.is_ok(),
            b.is_ok()
        ),
    }
}

/// Every input type's CDR decoder, then the bytes as each input of a pipeline with crops on.
pub fn cdr_inputs(data: &[u8]) {
    let _ = msgs::decode::<CameraInfo>(data);
    same_detections_both_ways(data);
    let _ = msgs::decode::<Image>(data);
    let _ = msgs::decode::<RoiEncodingArray>(data);
    let _ = msgs::decode::<DiagnosticArray>(data);
    // The first byte picks the crop filter, the region's outside rule and the crop format,
    // so every crop path sees hostile boxes and images.
    let pick = usize::from(data.first().copied().unwrap_or(0));
    let params = Parameters {
        crops_enabled: true,
        crops_height: 8,
        crops_width: 8,
        crops_interpolation: [
            Interpolation::Bilinear,
            Interpolation::Bicubic,
            Interpolation::Area,
        ][pick % 3],
        roi_outside: [Outside::Clip, Outside::Keep, Outside::Paper][pick / 3 % 3],
        crops_format: [CropFormat::Image, CropFormat::Tensor][pick / 9 % 2],
        ..Parameters::default()
    };
    let mut p = Pipeline::new(&params.pipeline_config());
    // A valid camera first, so the detections (if they decode) reach the encoders.
    p.push_camera_info(fuzz_camera());
    p.push(Input::CameraInfo, data, 0);
    p.push(Input::Image, data, 0);
    p.push(Input::Detections, data, 1);
    p.finish();
    while p.next_frame().is_some() {}
}

fn fuzz_camera() -> CameraInfo {
    CameraInfo {
        width: 640,
        height: 480,
        distortion_model: "plumb_bob".into(),
        d: vec![-0.2, 0.05, 0.001, -0.001, 0.0],
        k: [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0],
        p: [
            500.0, 0.0, 320.0, 0.0, 0.0, 500.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        ..CameraInfo::default()
    }
}

/// Format strings the compressed-image target picks from (the first byte).
const FORMATS: [&str; 6] = [
    "jpeg",
    "png",
    "rgb8; jpeg compressed bgr8",
    "mono16; png compressed mono16",
    "bgra8; png compressed bgra8",
    "mono8; jpeg compressed mono8",
];

/// The bytes after the first as a compressed image (the first picks its format string and
/// the crop filter), through a pipeline with crops on: decoded only as the frame is
/// emitted, bounded by small limits so hostile headers meet them.
pub fn compressed_image(data: &[u8]) {
    let (pick, image) = match data.split_first() {
        Some((p, rest)) => (usize::from(*p), rest),
        None => (0, data),
    };
    let params = Parameters {
        crops_enabled: true,
        crops_height: 8,
        crops_width: 8,
        crops_interpolation: [Interpolation::Bilinear, Interpolation::Bicubic][pick / 8 % 2],
        image_transport: ImageTransport::Compressed,
        max_image_pixels: 1 << 20,
        ..Parameters::default()
    };
    let mut p = Pipeline::new(&params.pipeline_config());
    let camera = fuzz_camera();
    p.push_camera_info(camera.clone());
    p.push_compressed_image(CompressedImage {
        header: camera.header.clone(),
        format: FORMATS[pick % FORMATS.len()].to_string(),
        data: image.to_vec(),
    });
    let mut det = Detection2DArray::default();
    let mut d = crate::msgs::vision_msgs::Detection2D::default();
    (d.bbox.center.position.x, d.bbox.center.position.y) = (100.0, 80.0);
    (d.bbox.size_x, d.bbox.size_y) = (60.0, 40.0);
    det.detections.push(d);
    p.push_detections(det, 1);
    p.finish();
    while p.next_frame().is_some() {}
}

/// An MCAP input (as `replay` reads it) through the pipeline, no output file.
pub fn mcap_input(data: &[u8]) {
    let params = Parameters {
        crops_enabled: true,
        crops_height: 4,
        crops_width: 4,
        ..Parameters::default()
    };
    let log = InputLog::from_bytes("fuzz.mcap", data.to_vec(), 1 << 20);
    let opts = ReplayOptions {
        rate: None,
        delay: Duration::ZERO,
        passthrough: false,
        progress: false,
        publish: Default::default(),
        publish_inputs: false,
        output: Default::default(),
        start_offset: Default::default(),
        topics: Vec::new(),
        clock_hz: None,
        loop_until: None,
    };
    let _ = replay_log(&log, None, &params, &RosArgs::default(), &opts);
}

/// A ROS 2 parameter file, for the default node name and for a namespaced one.
pub fn params_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for (node, ns) in [("kpe_encoder", ""), ("kpe_encoder", "/cam")] {
        let mut p = Parameters::default();
        if parse_params_file(text, "fuzz.yaml", node, ns, &mut p).is_ok() {
            let _ = p.validate();
        }
    }
}

/// A command line: NUL-separated arguments through `--ros-args` parsing and parameter setting.
pub fn ros_args(data: &[u8]) {
    let argv: Vec<String> = data
        .split(|b| *b == 0)
        .map(|a| String::from_utf8_lossy(a).into_owned())
        .collect();
    if let Ok((_, ros)) = split_ros_args(&argv) {
        let mut p = Parameters::default();
        for (name, value) in &ros.params {
            let _ = p.set_from_str(name, value);
        }
        let _ = p.validate();
        for (from, _) in &ros.remaps {
            let _ = ros.remap(from);
        }
    }
}

/// A calibration YAML, and when it parses, a camera model and one encoded box.
pub fn calibration(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(info) = parse_calibration(text, "fuzz.yaml") else {
        return;
    };
    for lens in [LensMode::Auto, LensMode::Pinhole] {
        if let Ok(model) = CameraModel::new(&info, lens, false) {
            let (w, h) = (f64::from(model.width()), f64::from(model.height()));
            let b = PixelBox::from_corners(w * 0.1, h * 0.1, w * 0.6, h * 0.7);
            if let Ok(valid) = b.validated(model.width(), model.height(), true) {
                let params = crate::encoding::EncodingParams::default();
                let mut angles = [0.0f32; 10];
                let mut sparse = vec![0.0f32; params.sparse_len()];
                let _ = encode_sparse(&model, &valid, &params, &mut angles, &mut sparse);
            }
        }
    }
}
