//! A frame whose dense output is big enough is split over two cores; each ROI is still
//! encoded exactly as an encoder alone encodes it, so the bytes do not depend on the split.

mod common;

use kpe_node::config::Parameters;
use kpe_node::encoding::DenseEncoder;
use kpe_node::geometry::{CameraModel, LensMode, PixelBox};
use kpe_node::pipeline::Pipeline;

#[test]
fn a_split_frame_has_the_bytes_of_one_encoder_per_roi() {
    let mut p = Parameters::default();
    p.set_from_str("mode", "dense").expect("mode");
    p.set_from_str("dense.height", "64").expect("height");
    p.set_from_str("dense.width", "64").expect("width");
    let config = p.pipeline_config();
    let mut pipe = Pipeline::new(&config);
    let mut info = common::camera_info();
    info.roi = Default::default();
    let mut det = common::detections();
    // Enough ROIs that the frame (256 KiB of dense output each) is split.
    let more = det.detections.to_vec();
    det.detections.extend(more.iter().cloned());
    det.detections.extend(more);
    info.header.stamp = det.header.stamp;
    pipe.push_camera_info(info.clone());
    pipe.push_detections(det, 0);
    let frame = pipe.next_frame().expect("frame");
    let rois = frame.rois().to_vec();
    let got = frame.blocks().dense.to_vec();
    assert!(
        rois.len() >= 6 && got.len() * 4 >= 6 * 256 * 1024,
        "{}",
        rois.len()
    );

    let model = CameraModel::new(&info, LensMode::Auto, false).expect("model");
    let per = config.encoding.dense_len();
    let mut want = vec![0.0f32; per * rois.len()];
    let mut enc = DenseEncoder::new();
    for (r, chunk) in rois.iter().zip(want.chunks_exact_mut(per)) {
        let b = PixelBox::from_corners(r.x_min, r.y_min, r.x_max, r.y_max);
        enc.encode(&model, &b, &config.encoding, chunk)
            .expect("encode");
    }
    assert_eq!(got.len(), want.len());
    let same = got
        .iter()
        .zip(&want)
        .all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same, "the split frame differs from one encoder's");
}
