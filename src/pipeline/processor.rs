//! `Pipeline`: raw inputs in, `EncodedFrame`s out, with counters. The one code path that
//! replay, the ROS 2 node and shared memory share.

use std::sync::Arc;

use super::assembler::{AssembledFrame, FrameAssembler};
use super::counters::Counters;
use super::encoded_frame::{EncodedFrame, RoiRecord};
use crate::config::Parameters;
use crate::encoding::{CropScratch, CropSource, DenseEncoder, EncodingParams, encode_sparse_batch};
use crate::geometry::{BoxError, CalibrationError, CameraModel, LensMode, PixelBox};
use crate::msgs::sensor_msgs::{CameraInfo, Image};
use crate::msgs::vision_msgs::Detection2DArray;
use crate::msgs::{self, CdrError};

/// Camera models of the last few distinct calibrations (headers aside), so a latched or
/// repeated CameraInfo costs one comparison, not a rebuild.
#[derive(Debug, Default)]
pub struct CameraModelCache {
    entries: Vec<(Arc<CameraInfo>, ModelResult)>,
}

type ModelResult = Result<Arc<CameraModel>, CalibrationError>;

const CACHE_SIZE: usize = 4;

fn same_calibration(a: &CameraInfo, b: &CameraInfo) -> bool {
    a.width == b.width
        && a.height == b.height
        && a.distortion_model == b.distortion_model
        && a.d
            .iter()
            .map(|v| v.to_bits())
            .eq(b.d.iter().map(|v| v.to_bits()))
        && a.k
            .iter()
            .map(|v| v.to_bits())
            .eq(b.k.iter().map(|v| v.to_bits()))
        && a.p
            .iter()
            .map(|v| v.to_bits())
            .eq(b.p.iter().map(|v| v.to_bits()))
        && a.binning_x == b.binning_x
        && a.binning_y == b.binning_y
        && a.roi == b.roi
}

impl CameraModelCache {
    pub fn get(
        &mut self,
        info: &Arc<CameraInfo>,
        lens: LensMode,
        rectified: bool,
    ) -> Result<Arc<CameraModel>, CalibrationError> {
        if let Some(i) = self
            .entries
            .iter()
            .position(|(k, _)| Arc::ptr_eq(k, info) || same_calibration(k, info))
        {
            let hit = self.entries.remove(i);
            let result = hit.1.clone();
            self.entries.insert(0, hit);
            return result;
        }
        let result = CameraModel::new(info, lens, rectified).map(Arc::new);
        self.entries.insert(0, (info.clone(), result.clone()));
        self.entries.truncate(CACHE_SIZE);
        result
    }
}

/// The node's processing, without I/O.
#[derive(Debug)]
pub struct Pipeline {
    params: Parameters,
    enc: EncodingParams,
    assembler: FrameAssembler,
    cache: CameraModelCache,
    dense: DenseEncoder,
    crop_scratch: CropScratch,
    boxes: Vec<PixelBox>,
    frame: EncodedFrame,
    counters: Counters,
    /// The last reason a frame was skipped, for diagnostics.
    pub last_problem: Option<String>,
}

impl Pipeline {
    pub fn new(params: &Parameters) -> Self {
        Self {
            params: params.clone(),
            enc: params.encoding_params(),
            assembler: FrameAssembler::new(
                params.camera_info_policy,
                params.sync_slop_ms,
                params.sync_queue_size,
                params.crops_enabled,
            ),
            cache: CameraModelCache::default(),
            dense: DenseEncoder::new(),
            crop_scratch: CropScratch::default(),
            boxes: Vec::new(),
            frame: EncodedFrame::default(),
            counters: Counters::default(),
            last_problem: None,
        }
    }

    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    pub fn params(&self) -> &Parameters {
        &self.params
    }

    /// Calibration used until a CameraInfo arrives (`camera_info_url`).
    pub fn set_fallback_camera_info(&mut self, info: CameraInfo) {
        self.assembler.set_fallback_camera_info(info);
    }

    fn bad_payload(&mut self, what: &str, e: CdrError) {
        self.last_problem = Some(format!("undecodable {what}: {e}"));
    }

    /// A CDR `sensor_msgs/CameraInfo`.
    pub fn push_camera_info_cdr(&mut self, bytes: &[u8]) {
        match msgs::decode::<CameraInfo>(bytes) {
            Ok(info) => self.push_camera_info(info),
            Err(e) => {
                self.counters.inputs_bad_payload += 1;
                self.bad_payload("camera info", e);
            }
        }
    }

    pub fn push_camera_info(&mut self, info: CameraInfo) {
        self.counters.camera_infos_in += 1;
        self.assembler.push_camera_info(info, &mut self.counters);
    }

    /// A CDR `vision_msgs/Detection2DArray` with its log time (ns).
    pub fn push_detections_cdr(&mut self, bytes: &[u8], log_time: u64) {
        match msgs::decode::<Detection2DArray>(bytes) {
            Ok(d) => self.push_detections(d, log_time),
            Err(e) => {
                self.counters.frames_in += 1;
                self.counters.skipped_bad_payload += 1;
                self.bad_payload("detections", e);
            }
        }
    }

    pub fn push_detections(&mut self, det: Detection2DArray, log_time: u64) {
        self.counters.frames_in += 1;
        self.assembler
            .push_detections(det, log_time, &mut self.counters);
    }

    /// A CDR `sensor_msgs/Image`; only decoded when crops are on (otherwise not needed).
    pub fn push_image_cdr(&mut self, bytes: &[u8]) {
        self.counters.images_in += 1;
        if !self.params.crops_enabled {
            return;
        }
        match msgs::decode::<Image>(bytes) {
            Ok(img) => self.assembler.push_image(img, &mut self.counters),
            Err(e) => {
                self.counters.inputs_bad_payload += 1;
                self.bad_payload("image", e);
            }
        }
    }

    /// No more input will come: waiting frames are released or dropped by the next calls.
    pub fn finish(&mut self) {
        self.assembler.finish();
    }

    /// Encodes the next complete frame, if any. Frames that cannot be encoded (bad
    /// calibration) are counted and skipped.
    pub fn next_frame(&mut self) -> Option<&EncodedFrame> {
        loop {
            let frame = self.assembler.pop_ready(&mut self.counters)?;
            if self.encode(&frame) {
                return Some(&self.frame);
            }
        }
    }

    /// Crops of every ROI, when crops are on and the frame has an image that can be cropped.
    fn crops(&mut self, f: &AssembledFrame) {
        let out = &mut self.frame;
        out.crop_format = None;
        out.crops.clear();
        (out.crop_height, out.crop_width) = (0, 0);
        if !self.params.crops_enabled {
            return;
        }
        let Some(img) = &f.image else { return };
        let src = match CropSource::new(img) {
            Ok(s) => s,
            Err(e) => {
                self.counters.crops_failed += 1;
                self.last_problem = Some(format!("no crops: {e}"));
                return;
            }
        };
        let shape = self.params.dense_shape();
        let n = src.crop_len(&shape);
        out.crops.resize(n * self.boxes.len(), 0);
        for (b, chunk) in self.boxes.iter().zip(out.crops.chunks_exact_mut(n.max(1))) {
            if let Err(e) = src.crop(b, &shape, chunk, &mut self.crop_scratch) {
                self.counters.crops_failed += 1;
                self.last_problem = Some(format!("no crops: {e}"));
                out.crops.clear();
                return;
            }
        }
        out.crop_format = Some(src.format);
        out.crop_encoding.clear();
        out.crop_encoding.push_str(&img.encoding);
        out.crop_big_endian = src.is_big_endian();
        (out.crop_height, out.crop_width) = (shape.height, shape.width);
    }

    fn encode(&mut self, f: &AssembledFrame) -> bool {
        let model = match self.cache.get(
            &f.camera_info,
            self.params.lens,
            self.params.image_is_rectified,
        ) {
            Ok(m) => m,
            Err(e) => {
                self.counters.skipped_bad_calibration += 1;
                self.last_problem = Some(format!("bad calibration: {e}"));
                return false;
            }
        };
        let p = &self.params;
        let enc = &self.enc;
        let sparse_len = if p.mode.sparse() { enc.sparse_len() } else { 0 };
        let dense_len = if p.mode.dense() { enc.dense_len() } else { 0 };
        let crop_shape = p.dense_shape();
        let crop_max = if p.crops_enabled {
            4 * u64::from(crop_shape.height) * u64::from(crop_shape.width)
        } else {
            0
        };
        let per_roi_bytes = 4 * (10 + sparse_len + dense_len) as u64 + crop_max + 96;

        // Boxes: validated, clipped, capped.
        self.boxes.clear();
        let out = &mut self.frame;
        out.num_rois = 0;
        for (index, d) in f.detections.detections.iter().enumerate() {
            let b = &d.bbox;
            let pb = PixelBox::from_center_size(
                b.center.position.x,
                b.center.position.y,
                b.size_x,
                b.size_y,
                b.center.theta,
            );
            match pb.validated(model.width(), model.height(), p.clip_boxes) {
                Ok(valid) => {
                    let bytes = (self.boxes.len() as u64 + 1) * per_roi_bytes;
                    if self.boxes.len() >= p.max_rois as usize || bytes > p.max_frame_bytes {
                        self.counters.boxes_over_limit += 1;
                        continue;
                    }
                    if out.records.len() <= out.num_rois {
                        out.records.push(RoiRecord::default());
                    }
                    let r = &mut out.records[out.num_rois];
                    r.id.clear();
                    if d.id.is_empty() {
                        use std::fmt::Write;
                        let _ = write!(r.id, "{index}");
                    } else {
                        r.id.push_str(&d.id);
                    }
                    r.index = index as u32;
                    (r.x_min, r.y_min, r.x_max, r.y_max, r.clipped) = (
                        valid.x_min,
                        valid.y_min,
                        valid.x_max,
                        valid.y_max,
                        valid.clipped,
                    );
                    out.num_rois += 1;
                    self.boxes.push(valid);
                }
                Err(BoxError::NonFinite) => self.counters.boxes_invalid_nonfinite += 1,
                Err(BoxError::Empty) => self.counters.boxes_invalid_empty += 1,
            }
        }
        let n = self.boxes.len();

        // Field by field: a derived `clone_from` would allocate a new frame_id every frame.
        out.header.stamp = f.detections.header.stamp;
        out.header
            .frame_id
            .clone_from(&f.detections.header.frame_id);
        out.log_time = f.log_time;
        out.image_width = model.width();
        out.image_height = model.height();
        (out.fx, out.fy, out.cx, out.cy) = (model.fx(), model.fy(), model.cx(), model.cy());
        out.distortion_model.clear();
        out.distortion_model.push_str(model.distortion_model());
        out.encoding = enc.kind;
        out.layout = enc.dense.layout;
        out.num_frequencies = enc.num_frequencies;
        out.sparse_len = sparse_len;
        (out.dense_channels, out.dense_height, out.dense_width) = if p.mode.dense() {
            (
                enc.dense_channels() as u32,
                enc.dense.height,
                enc.dense.width,
            )
        } else {
            (0, 0, 0)
        };
        out.angles.resize(10 * n, 0.0);
        out.sparse.resize(sparse_len * n, 0.0);
        out.dense.resize(dense_len * n, 0.0);

        let mut fold = 0u64;
        // Sizes were set just above, so these cannot fail; a failure would be a bug, and it
        // skips the frame rather than panicking.
        match encode_sparse_batch(&model, &self.boxes, enc, &mut out.angles, &mut out.sparse) {
            Ok(s) => fold += u64::from(s.points_beyond_fold),
            Err(e) => {
                self.last_problem = Some(format!("internal: {e}"));
                return false;
            }
        }
        if dense_len > 0 {
            for (b, chunk) in self.boxes.iter().zip(out.dense.chunks_exact_mut(dense_len)) {
                match self.dense.encode(&model, b, enc, chunk) {
                    Ok(s) => fold += u64::from(s.points_beyond_fold),
                    Err(e) => {
                        self.last_problem = Some(format!("internal: {e}"));
                        return false;
                    }
                }
            }
        }
        self.counters.points_beyond_fold += fold;
        self.crops(f);
        self.counters.frames_out += 1;
        self.counters.rois_encoded += n as u64;
        true
    }
}
