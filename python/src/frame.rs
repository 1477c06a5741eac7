//! One frame through the node's pipeline: the camera info, the boxes as the detections the
//! node would receive, the image for crops; the encodings land in vectors that become numpy
//! arrays without a copy. A pipeline is made per call and dropped at its end, so no helper
//! thread outlives a call (safe across `fork` in DataLoader workers).

use kpe_node::config::Parameters;
use kpe_node::msgs::builtin_interfaces::Time;
use kpe_node::msgs::sensor_msgs::{CameraInfo, Image};
use kpe_node::msgs::std_msgs::Header;
use kpe_node::msgs::vision_msgs::{BoundingBox2D, Detection2D, Detection2DArray, Point2D, Pose2D};
use kpe_node::pipeline::{FrameBlocks, Pipeline};

/// How the caller's boxes are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxFormat {
    /// `x0, y0, x1, y1` (the paper's loaders).
    Xyxy,
    /// `cx, cy, w, h`: exactly a Detection2D's `bbox` (bit for bit with the node).
    Cxcywh,
}

/// What one frame produced, in the pipeline's flat blocks.
#[derive(Debug, Default)]
pub struct FrameOut {
    pub rois: usize,
    /// The input row of each encoded box (boxes the node drops are missing).
    pub index: Vec<u32>,
    /// `x_min, y_min, x_max, y_max` of each box used.
    pub regions: Vec<f64>,
    pub clipped: Vec<bool>,
    pub beyond_image: Vec<bool>,
    pub angles: Vec<f32>,
    pub sparse: Vec<f32>,
    pub sparse_len: usize,
    pub dense: Vec<f32>,
    pub dense_shape: [usize; 3],
    pub dense_hwc: bool,
    pub crops: Vec<u8>,
    pub crop_shape: [usize; 3],
    pub crop_bytes_per_channel: usize,
    pub crop_big_endian: bool,
    pub tensors: Vec<f32>,
    pub tensor_channels: usize,
    pub points_beyond_fold: u64,
    pub boxes_dropped: u64,
}

fn detections(boxes: &[[f64; 4]], format: BoxFormat, stamp: Time) -> Detection2DArray {
    let header = Header {
        stamp,
        frame_id: String::new(),
    };
    let detections = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let (cx, cy, w, h) = match format {
                BoxFormat::Cxcywh => (b[0], b[1], b[2], b[3]),
                BoxFormat::Xyxy => (
                    0.5 * (b[0] + b[2]),
                    0.5 * (b[1] + b[3]),
                    b[2] - b[0],
                    b[3] - b[1],
                ),
            };
            Detection2D {
                header: header.clone(),
                bbox: BoundingBox2D {
                    center: Pose2D {
                        position: Point2D { x: cx, y: cy },
                        theta: 0.0,
                    },
                    size_x: w,
                    size_y: h,
                },
                id: i.to_string(),
                ..Detection2D::default()
            }
        })
        .collect();
    Detection2DArray { header, detections }
}

/// Runs one frame; `Err` is the node's one-line reason the frame was skipped.
pub fn run(
    params: &Parameters,
    info: &CameraInfo,
    boxes: &[[f64; 4]],
    format: BoxFormat,
    image: Option<Image>,
) -> Result<FrameOut, String> {
    let stamp = Time { sec: 1, nanosec: 0 };
    let mut pipeline = Pipeline::new(&params.pipeline_config());
    let mut info = info.clone();
    info.header.stamp = stamp;
    pipeline.push_camera_info(info);
    if let Some(mut img) = image {
        img.header.stamp = stamp;
        pipeline.push_image(img);
    }
    pipeline.push_detections(detections(boxes, format, stamp), 0);
    pipeline.finish();
    let mut out = FrameOut::default();
    let Some(frame) = pipeline.prepare_next() else {
        return Err(pipeline
            .last_problem
            .as_ref()
            .map_or("the frame was not encoded".to_string(), ToString::to_string));
    };
    let sizes = frame.block_sizes();
    out.rois = frame.num_rois();
    for r in frame.rois() {
        out.index.push(r.index);
        out.regions.extend([r.x_min, r.y_min, r.x_max, r.y_max]);
        out.clipped.push(r.clipped);
        out.beyond_image.push(r.beyond_image);
    }
    out.sparse_len = frame.sparse_len;
    out.dense_shape =
        [frame.dense_channels, frame.dense_height, frame.dense_width].map(|v| v as usize);
    out.dense_hwc = frame.layout == kpe_node::encoding::DenseLayout::Hwc;
    out.crop_shape = [frame.crop_height as usize, frame.crop_width as usize, 0];
    if let Some(f) = frame.crop_format {
        out.crop_shape[2] = f.channels();
        out.crop_bytes_per_channel = f.bytes_per_pixel() / f.channels().max(1);
    }
    out.crop_big_endian = frame.crop_big_endian;
    out.tensor_channels = frame
        .crop_format
        .filter(|_| frame.crop_tensor)
        .map_or(0, kpe_node::encoding::tensor_channels);
    (out.angles, out.sparse, out.dense) = (
        vec![0.0; sizes.angles],
        vec![0.0; sizes.sparse],
        vec![0.0; sizes.dense],
    );
    (out.crops, out.tensors) = (vec![0; sizes.crops], vec![0.0; sizes.tensors]);
    let blocks = FrameBlocks {
        angles: &mut out.angles,
        sparse: &mut out.sparse,
        dense: &mut out.dense,
        crops: &mut out.crops,
        tensors: &mut out.tensors,
    };
    pipeline
        .encode_prepared(blocks)
        .map_err(|e| e.to_string())?;
    let c = pipeline.counters();
    out.points_beyond_fold = c.points_beyond_fold;
    out.boxes_dropped = c.boxes_invalid_nonfinite + c.boxes_invalid_empty + c.boxes_over_limit;
    Ok(out)
}
