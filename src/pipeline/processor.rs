//! `Pipeline`: raw inputs in, `EncodedFrame`s out, with counters. The one code path that
//! replay, the ROS 2 node and shared memory share.

use std::sync::Arc;

use super::assembler::{AssembledFrame, FrameAssembler};
use super::compressed::{DecodeLimits, ImageDecoder};
use super::config::PipelineConfig;
use super::counters::Counters;
use super::encoded_frame::{BlockSizes, EncodedFrame, FrameBlocks};
use super::inputs::{HeldImage, ImageError, input_row};
use super::problem::{Input, Problem};
use crate::encoding::second_core::{HalfPanicked, SPLIT_MIN_BYTES, SecondCore, split_rois};
use crate::encoding::{
    Border, CropScratch, CropSource, DenseEncoder, EncodingParams, OutputLenError, Outside,
    TensorWriter, encode_sparse_batch,
};
use crate::geometry::{BoxError, CalibrationError, CameraModel, LensMode, PixelBox};
use crate::msgs;
use crate::msgs::CdrError;
use crate::msgs::detection_boxes::DetectionBoxes;
use crate::msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use crate::msgs::vision_msgs::Detection2DArray;
use thiserror::Error;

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
    config: PipelineConfig,
    enc: EncodingParams,
    assembler: FrameAssembler,
    cache: CameraModelCache,
    dense: DenseEncoder,
    crop_scratch: CropScratch,
    /// The second core's scratch, and the core itself (`None` until a frame is big enough to
    /// split; then `Some(None)` on a one-core machine).
    dense_second: DenseEncoder,
    crop_scratch_second: CropScratch,
    second_core: Option<Option<SecondCore>>,
    /// Compressed images' decoder, with its buffers.
    decoder: ImageDecoder,
    /// Crops to tensors, when `crops.format` is tensor.
    tensors: Option<TensorWriter>,
    /// The regions the encodings describe, one per ROI.
    boxes: Vec<PixelBox>,
    /// The regions the crops show (with `roi.outside: keep | paper`, past the image too).
    crop_boxes: Vec<PixelBox>,
    frame: EncodedFrame,
    prepared: Option<Prepared>,
    counters: Counters,
    /// The last reason a frame was skipped, for diagnostics.
    pub last_problem: Option<Problem>,
}

impl Pipeline {
    pub fn new(config: &PipelineConfig) -> Self {
        let mut p = Self {
            config: config.clone(),
            enc: config.encoding,
            assembler: FrameAssembler::new(
                config.camera_info_policy,
                config.sync_slop_ms,
                config.sync_queue_size,
                config.crops_enabled(),
            ),
            cache: CameraModelCache::default(),
            dense: DenseEncoder::new(),
            crop_scratch: CropScratch::for_isa(config.encoding.isa),
            dense_second: DenseEncoder::new(),
            decoder: ImageDecoder::default(),
            crop_scratch_second: CropScratch::for_isa(config.encoding.isa),
            second_core: None,
            tensors: config.crop_tensor.map(TensorWriter::new),
            boxes: Vec::new(),
            crop_boxes: Vec::new(),
            frame: EncodedFrame::default(),
            prepared: None,
            counters: Counters::default(),
            last_problem: None,
        };
        p.reserve_scratch();
        p
    }

    /// Sizes both dense encoders for the current settings (see [`DenseEncoder::reserve`]).
    fn reserve_scratch(&mut self) {
        self.dense.reserve(&self.enc);
        self.dense_second.reserve(&self.enc);
    }

    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// What the frame assembler's queues hold now.
    pub fn queue_lengths(&self) -> super::QueueLengths {
        self.assembler.queue_lengths()
    }

    pub fn config(&self) -> &PipelineConfig {
        &self.config
    }

    /// New encoding settings for the frames after this call (the ROS 2 parameter
    /// services). Start-up-only settings (queues, sync, crops on/off) are not re-read.
    pub fn set_config(&mut self, config: &PipelineConfig) {
        let crops = self.config.crops.is_some();
        self.config = config.clone();
        // Crops stay on or off as at start-up: the image subscription was made for that.
        if crops != config.crops.is_some() {
            self.config.crops = if crops {
                Some(config.encoding.dense)
            } else {
                None
            };
        }
        // The instruction set stays the one chosen when the pipeline was made.
        self.enc = EncodingParams {
            isa: self.enc.isa,
            ..config.encoding
        };
        self.config.encoding.isa = self.enc.isa;
        self.reserve_scratch();
        if self.tensors.as_ref().map(TensorWriter::norm) != config.crop_tensor {
            self.tensors = config.crop_tensor.map(TensorWriter::new);
        }
        // The models depend on `lens` and `image_is_rectified`.
        self.cache = CameraModelCache::default();
    }

    /// An input that arrived but could not be decoded (by a transport's own decoder).
    pub fn note_undecodable(&mut self, input: Input, reason: String) {
        self.refuse(input);
        self.last_problem = Some(Problem::Undecodable { input, reason });
    }

    /// Calibration used until a CameraInfo arrives (`camera_info_url`).
    pub fn set_fallback_camera_info(&mut self, info: CameraInfo) {
        self.assembler.set_fallback_camera_info(info);
    }

    fn bad_payload(&mut self, input: Input, e: impl std::fmt::Display) {
        self.last_problem = Some(Problem::Undecodable {
            input,
            reason: e.to_string(),
        });
    }

    /// Whether a message of `len` bytes is within `limits.max_message_bytes`; if not, the
    /// problem is noted (the caller counts it).
    fn fits(&mut self, input: Input, len: usize) -> bool {
        let limit = self.config.max_message_bytes;
        if len as u64 <= limit {
            return true;
        }
        self.last_problem = Some(Problem::TooLarge { input, len, limit });
        false
    }

    /// One input message as CDR (encapsulation header included), from a log or a transport
    /// that hands over bytes, with its log time (ns). The one path every input takes: too
    /// large or undecodable, it is counted and noted (the detections as a skipped frame) and
    /// nothing else changes. An image is only read as far as its header, and decoded when a
    /// frame that needs it is emitted; without crops it is counted and set aside.
    pub fn push(&mut self, input: Input, bytes: &[u8], log_time: u64) {
        if matches!(input, Input::Image | Input::CompressedImage) {
            self.counters.images_in += 1;
            // Crops off, or images of the other transport (`image_transport`).
            if !input_row(input).is_some_and(|r| (r.wanted)(&self.config)) {
                return;
            }
        }
        if !self.fits(input, bytes.len()) {
            self.refuse(input);
            return;
        }
        let pushed = match input {
            Input::CameraInfo => msgs::decode(bytes).map(|m| self.push_camera_info(m)),
            Input::Detections => self.push_detections_cdr(bytes, log_time),
            Input::Image => HeldImage::from_cdr(bytes)
                .map(|image| self.assembler.push_image(image, &mut self.counters)),
            Input::CompressedImage => msgs::decode(bytes).map(|image| {
                let held = HeldImage::Compressed(image);
                self.assembler.push_image(held, &mut self.counters)
            }),
            // Not the pipeline's: the ROS 2 front end reads `/clock` itself.
            Input::Clock => Ok(()),
        };
        if let Err(e) = pushed {
            self.refuse(input);
            self.bad_payload(input, e);
        }
    }

    /// Counts a message that did not reach the assembler: detections are a frame skipped.
    fn refuse(&mut self, input: Input) {
        if input == Input::Detections {
            self.counters.frames_in += 1;
            self.counters.skipped_bad_payload += 1;
        } else {
            self.counters.inputs_bad_payload += 1;
        }
    }

    /// A camera info decoded by a transport.
    pub fn push_camera_info(&mut self, info: CameraInfo) {
        self.counters.camera_infos_in += 1;
        self.assembler.push_camera_info(info, &mut self.counters);
    }

    /// Detections decoded by a transport, with their log time (ns).
    pub fn push_detections(&mut self, det: Detection2DArray, log_time: u64) {
        let mut boxes = self.assembler.spare_detections();
        boxes.fill_from(&det);
        self.counters.frames_in += 1;
        self.assembler
            .push_detections(boxes, log_time, &mut self.counters);
    }

    /// Detections as CDR, read into buffers of an earlier frame (no allocation once warm).
    fn push_detections_cdr(&mut self, bytes: &[u8], log_time: u64) -> Result<(), CdrError> {
        let mut boxes = self.assembler.spare_detections();
        if let Err(e) = boxes.read_cdr(bytes) {
            self.assembler.give_back(boxes);
            return Err(e);
        }
        self.counters.frames_in += 1;
        self.assembler
            .push_detections(boxes, log_time, &mut self.counters);
        Ok(())
    }

    /// An image decoded by a transport (used only when crops are on).
    pub fn push_image(&mut self, img: Image) {
        self.counters.images_in += 1;
        if !self.fits(Input::Image, img.data.len()) {
            self.refuse(Input::Image);
            return;
        }
        if self.config.crops_enabled() {
            let held = HeldImage::Decoded(img);
            self.assembler.push_image(held, &mut self.counters);
        }
    }

    /// A compressed image decoded from CDR by a transport (its pixels are decoded when a
    /// frame that needs them is emitted).
    pub fn push_compressed_image(&mut self, img: CompressedImage) {
        self.counters.images_in += 1;
        if !self.fits(Input::CompressedImage, img.data.len()) {
            self.refuse(Input::CompressedImage);
            return;
        }
        if self.config.crops_enabled() {
            let held = HeldImage::Compressed(img);
            self.assembler.push_image(held, &mut self.counters);
        }
    }

    /// No more input will come: waiting frames are released or dropped by the next calls.
    pub fn finish(&mut self) {
        self.assembler.finish();
    }

    /// The input starts over (`replay --loop`): an empty assembler, counters kept.
    pub fn restart(&mut self) {
        self.assembler.restart();
    }

    /// Encodes the next complete frame into the pipeline's own blocks, if any. Frames that
    /// cannot be encoded (bad calibration) are counted and skipped.
    pub fn next_frame(&mut self) -> Option<&EncodedFrame> {
        loop {
            self.prepare_next()?;
            if self.encode_prepared_owned().is_ok() {
                return Some(&self.frame);
            }
        }
    }

    /// Encodes the prepared frame into the pipeline's own blocks ([`EncodedFrame::blocks`]).
    pub fn encode_prepared_owned(&mut self) -> Result<&EncodedFrame, EncodeError> {
        let sizes = self.frame.block_sizes();
        let mut blocks = std::mem::take(&mut self.frame.owned);
        blocks.resize(&sizes);
        let ok = self.encode_prepared(blocks.as_mut());
        self.frame.owned = blocks;
        self.frame.owned_valid = ok.is_ok();
        ok.map(|()| &self.frame)
    }

    /// The frame last prepared or encoded.
    pub fn frame(&self) -> &EncodedFrame {
        &self.frame
    }

    /// Assembles the next complete frame and fills in everything but its encodings: the
    /// header, intrinsics, ROI records, and block sizes ([`EncodedFrame::block_sizes`]). The
    /// caller then hands [`Self::encode_prepared`] blocks of those sizes, wherever they live
    /// (a shared-memory sample, say), so the encodings are written once, in place.
    pub fn prepare_next(&mut self) -> Option<&EncodedFrame> {
        loop {
            let frame = self.assembler.pop_ready(&mut self.counters)?;
            self.frame.log_time = frame.log_time;
            if self.prepare(frame) {
                return Some(&self.frame);
            }
        }
    }

    /// Computes the prepared frame's encodings (and crops) into `blocks`, whose lengths must
    /// be [`EncodedFrame::block_sizes`] of the prepared frame.
    pub fn encode_prepared(&mut self, blocks: FrameBlocks<'_>) -> Result<(), EncodeError> {
        let Some(prepared) = self.prepared.take() else {
            return Err(EncodeError::NothingPrepared);
        };
        let sizes = self.frame.block_sizes();
        if blocks.sizes() != sizes {
            return Err(EncodeError::BlockSizes {
                expected: sizes,
                got: blocks.sizes(),
            });
        }
        let model = &prepared.model;
        let mut fold = 0u64;
        match encode_sparse_batch(model, &self.boxes, &self.enc, blocks.angles, blocks.sparse) {
            Ok(s) => fold += u64::from(s.points_beyond_fold),
            Err(e) => return Err(self.internal(e.to_string())),
        }
        let dense_len = self.frame.dense_len();
        if dense_len > 0 {
            let core = second_core(&mut self.second_core, blocks.dense.len() * 4);
            let enc = &self.enc;
            let work = |d: &mut DenseEncoder, boxes: &[PixelBox], out: &mut [f32]| {
                let mut fold = 0u64;
                for (b, chunk) in boxes.iter().zip(out.chunks_exact_mut(dense_len)) {
                    fold += u64::from(d.encode(model, b, enc, chunk)?.points_beyond_fold);
                }
                Ok::<u64, OutputLenError>(fold)
            };
            let scratch = (&mut self.dense, &mut self.dense_second);
            let sum = |a: Result<u64, _>, b: Result<u64, _>| Ok(a? + b?);
            match split_rois(
                core,
                &self.boxes,
                blocks.dense,
                dense_len,
                scratch,
                work,
                sum,
            ) {
                Ok(Ok(f)) => fold += f,
                Ok(Err(e)) => return Err(self.internal(e.to_string())),
                Err(HalfPanicked) => return Err(self.internal("a dense half panicked".into())),
            }
        }
        self.counters.points_beyond_fold += fold;
        if let Some(img) = &prepared.image {
            if self.frame.crop_tensor {
                // The message's crops live in the frame; the tensors go to the blocks.
                let mut crops = std::mem::take(&mut self.frame.image_crops);
                crops.resize(self.frame.crop_len() * self.boxes.len(), 0);
                self.crops(img, &mut crops);
                self.frame.image_crops = crops;
                self.tensors_of_crops(blocks.tensors);
            } else {
                self.crops(img, blocks.crops);
            }
        }
        if let Some(img) = prepared.image {
            self.decoder.give_back(img);
        }
        self.counters.frames_out += 1;
        self.counters.rois_encoded += self.boxes.len() as u64;
        Ok(())
    }

    fn internal(&mut self, e: String) -> EncodeError {
        self.last_problem = Some(Problem::Internal(e.clone()));
        EncodeError::Internal(e)
    }

    /// The tensors of the frame's image crops into `out`.
    fn tensors_of_crops(&mut self, out: &mut [f32]) {
        let (f, n, t) = (&self.frame, self.frame.crop_len(), self.frame.tensor_len());
        let (Some(writer), Some(format)) = (&self.tensors, f.crop_format) else {
            return;
        };
        if n == 0 || t == 0 {
            return;
        }
        for (crop, chunk) in f.image_crops.chunks_exact(n).zip(out.chunks_exact_mut(t)) {
            if let Err(e) = writer.write(format, f.crop_big_endian, crop, chunk) {
                // Cannot happen: both lengths come from the same frame shape.
                chunk.fill(0.0);
                self.counters.crops_failed += 1;
                self.last_problem = Some(Problem::NoCrops(e.into()));
            }
        }
    }

    /// Crops of every ROI into `out` (prepare checked that the image can be cropped).
    fn crops(&mut self, img: &Image, out: &mut [u8]) {
        let n = self.frame.crop_len();
        if n == 0 {
            return;
        }
        let Ok(src) = CropSource::new(img) else {
            return;
        };
        let shape = self.enc.dense;
        let border = match self.config.region.outside {
            Outside::Clip => Border::Replicate,
            Outside::Keep | Outside::Paper => Border::Constant(self.config.pad_value),
        };
        let filter = self.config.crop_filter;
        let core = second_core(&mut self.second_core, out.len());
        let work = |scratch: &mut CropScratch, boxes: &[PixelBox], out: &mut [u8]| {
            let mut failed = (0u64, None);
            for (b, chunk) in boxes.iter().zip(out.chunks_exact_mut(n)) {
                if let Err(e) = src.crop_with(b, &shape, filter, border, chunk, scratch) {
                    // Cannot happen after prepare's checks; a zeroed crop is the safe answer.
                    chunk.fill(0);
                    failed = (failed.0 + 1, Some(e));
                }
            }
            failed
        };
        let scratch = (&mut self.crop_scratch, &mut self.crop_scratch_second);
        let sum = |a: (u64, Option<_>), b: (u64, Option<_>)| (a.0 + b.0, b.1.or(a.1));
        match split_rois(core, &self.crop_boxes, out, n, scratch, work, sum) {
            Ok((count, e)) => {
                self.counters.crops_failed += count;
                if let Some(e) = e {
                    self.last_problem = Some(Problem::NoCrops(e));
                }
            }
            Err(HalfPanicked) => self.counters.crops_failed += 1,
        }
    }

    /// Sets the frame's crop format when crops are on and the image can be cropped.
    fn prepare_crops(&mut self, image: Option<&Image>) -> bool {
        let out = &mut self.frame;
        out.crop_format = None;
        out.crop_tensor = false;
        (out.crop_height, out.crop_width) = (0, 0);
        let Some(shape) = self.config.crops else {
            return false;
        };
        let Some(img) = image else { return false };
        let src = match CropSource::new(img) {
            Ok(s) => s,
            Err(e) => {
                self.counters.crops_failed += 1;
                self.last_problem = Some(Problem::NoCrops(e));
                return false;
            }
        };
        out.crop_format = Some(src.format);
        out.crop_encoding.clear();
        out.crop_encoding.push_str(&img.encoding);
        out.crop_big_endian = src.is_big_endian();
        out.crop_tensor = self.tensors.is_some();
        (out.crop_height, out.crop_width) = (shape.height, shape.width);
        true
    }

    fn prepare(&mut self, f: AssembledFrame) -> bool {
        self.prepared = None;
        let model = match self.cache.get(
            &f.camera_info,
            self.config.lens,
            self.config.image_is_rectified,
        ) {
            Ok(m) => m,
            Err(e) => {
                self.counters.skipped_bad_calibration += 1;
                self.last_problem = Some(Problem::BadCalibration(e));
                self.assembler.give_back(f.detections);
                return false;
            }
        };
        self.collect_boxes(&f.detections, &model);
        self.fill_frame_header(&f.detections, &model);
        self.assembler.give_back(f.detections);
        self.frame.clear_blocks();
        let image = f.image.and_then(|held| self.decode_held(held));
        let croppable = self.prepare_crops(image.as_ref());
        self.prepared = Some(Prepared {
            model,
            image: if croppable { image } else { None },
        });
        true
    }

    /// The frame's image, decoded now; one that does not decode is counted (an undecodable
    /// input, and a frame without crops) and the frame goes out without crops.
    fn decode_held(&mut self, held: HeldImage) -> Option<Image> {
        let input = match held {
            HeldImage::Compressed(_) => Input::CompressedImage,
            _ => Input::Image,
        };
        let limits = DecodeLimits {
            max_pixels: self.config.max_image_pixels,
            max_bytes: self.config.max_message_bytes,
        };
        match held.into_image(&mut self.decoder, limits) {
            Ok(image) => Some(image),
            Err(e) => {
                self.counters.inputs_bad_payload += 1;
                self.counters.crops_failed += 1;
                if matches!(e, ImageError::Decode(_)) {
                    self.counters.images_undecodable += 1;
                }
                self.bad_payload(input, e);
                None
            }
        }
    }

    /// Output bytes one ROI takes at most, for `limits.max_frame_bytes`.
    fn per_roi_bytes(&self) -> u64 {
        let (p, enc) = (&self.config, &self.enc);
        let sparse_len = if p.mode.sparse() { enc.sparse_len() } else { 0 };
        let dense_len = if p.mode.dense() { enc.dense_len() } else { 0 };
        // Up to 4 bytes a pixel; tensors add 12 (three f32) to the image crop kept for messages.
        let per_pixel = if p.crop_tensor.is_some() { 16 } else { 4 };
        let crop_max = p
            .crops
            .map_or(0, |s| per_pixel * u64::from(s.height) * u64::from(s.width));
        4 * (10 + sparse_len + dense_len) as u64 + crop_max + 96
    }

    /// The frame's boxes: validated, clipped, capped by the limits; each drop counted.
    fn collect_boxes(&mut self, detections: &DetectionBoxes, model: &CameraModel) {
        let per_roi_bytes = self.per_roi_bytes();
        let p = &self.config;
        let grid = (p.encoding.dense.width, p.encoding.dense.height);
        let image = (model.width(), model.height());
        self.boxes.clear();
        self.crop_boxes.clear();
        self.frame.num_rois = 0;
        for (index, (b, id)) in detections.iter().enumerate() {
            let pb = PixelBox::from_center_size(
                b.center.position.x,
                b.center.position.y,
                b.size_x,
                b.size_y,
                b.center.theta,
            );
            match p.region.region(&pb, grid, image) {
                Ok(region) => {
                    let bytes = (self.boxes.len() as u64 + 1) * per_roi_bytes;
                    if self.boxes.len() >= p.max_rois as usize || bytes > p.max_frame_bytes {
                        self.counters.boxes_over_limit += 1;
                        continue;
                    }
                    self.frame
                        .push_record(index, id, &region.encoded, region.beyond_image);
                    self.boxes.push(region.encoded);
                    self.crop_boxes.push(region.cropped);
                }
                Err(BoxError::NonFinite) => self.counters.boxes_invalid_nonfinite += 1,
                Err(BoxError::Empty) => self.counters.boxes_invalid_empty += 1,
            }
        }
    }

    /// Header, intrinsics and block shapes of the frame being prepared.
    fn fill_frame_header(&mut self, detections: &DetectionBoxes, model: &CameraModel) {
        let (p, enc, out) = (&self.config, &self.enc, &mut self.frame);
        // Field by field: a derived `clone_from` would allocate a new frame_id every frame.
        out.header.stamp = detections.header.stamp;
        out.header.frame_id.clone_from(&detections.header.frame_id);
        out.image_width = model.width();
        out.image_height = model.height();
        (out.fx, out.fy, out.cx, out.cy) = (model.fx(), model.fy(), model.cx(), model.cy());
        out.distortion_model.clear();
        out.distortion_model.push_str(model.distortion_model());
        out.encoding = enc.kind;
        out.layout = enc.dense.layout;
        out.num_frequencies = enc.num_frequencies;
        out.sparse_len = if p.mode.sparse() { enc.sparse_len() } else { 0 };
        (out.dense_channels, out.dense_height, out.dense_width) = if p.mode.dense() {
            (
                enc.dense_channels() as u32,
                enc.dense.height,
                enc.dense.width,
            )
        } else {
            (0, 0, 0)
        };
    }
}

/// What `prepare` leaves for `encode_prepared`.
#[derive(Debug)]
struct Prepared {
    model: Arc<CameraModel>,
    image: Option<Image>,
}

/// Why `encode_prepared` did not encode.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EncodeError {
    #[error("no frame is prepared")]
    NothingPrepared,
    #[error("block sizes {got:?} do not match the prepared frame's {expected:?}")]
    BlockSizes {
        expected: BlockSizes,
        got: BlockSizes,
    },
    #[error("internal: {0}")]
    Internal(String),
}

/// The second core for a frame part of `bytes`, started the first time one is big enough to
/// split.
fn second_core(slot: &mut Option<Option<SecondCore>>, bytes: usize) -> Option<&SecondCore> {
    if slot.is_none() && bytes >= 2 * SPLIT_MIN_BYTES {
        *slot = Some(SecondCore::start());
    }
    slot.as_ref().and_then(Option::as_ref)
}
