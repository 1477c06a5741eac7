//! `EncodedFrame`: one frame's encodings in flat, reusable blocks (the layout shared memory
//! wants), and their ROS message form, written as CDR straight from the blocks.

use crate::encoding::{DenseLayout, EncodingKind, PixelFormat, tensor_channels, tensor_code};
use crate::geometry::PixelBox;
use crate::msgs::kpe_msgs::{RoiEncoding, RoiEncodingArray};
use crate::msgs::sensor_msgs::Image;
use crate::msgs::std_msgs::Header;

use super::cdr_writer::CdrWriter;

/// One encoded box.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoiRecord {
    pub id: String,
    /// Index of the box in its Detection2DArray.
    pub index: u32,
    pub x_min: f64,
    pub y_min: f64,
    pub x_max: f64,
    pub y_max: f64,
    pub clipped: bool,
    /// The crop reaches past the image (shared-memory ROI flag bit 1).
    pub beyond_image: bool,
}

/// A frame's output. Blocks hold `num_rois` entries each; buffers keep their capacity from
/// frame to frame, so a warm pipeline allocates nothing here.
#[derive(Debug, Clone, Default)]
pub struct EncodedFrame {
    pub header: Header,
    /// Log time (ns) of the detections this frame came from.
    pub log_time: u64,
    pub image_width: u32,
    pub image_height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub distortion_model: String,
    pub encoding: EncodingKind,
    pub layout: DenseLayout,
    pub num_frequencies: u32,
    /// f32 per ROI in `sparse` (0 when sparse is off).
    pub sparse_len: usize,
    /// Dense shape per ROI (all 0 when dense is off).
    pub dense_channels: u32,
    pub dense_height: u32,
    pub dense_width: u32,
    pub(crate) records: Vec<RoiRecord>,
    pub(crate) num_rois: usize,
    /// The blocks when the pipeline encoded into its own memory (`Pipeline::next_frame`);
    /// empty when the caller supplied the blocks.
    pub(crate) owned: OwnedBlocks,
    /// `owned` holds this frame's encodings. Its vectors keep their length between frames,
    /// so a frame of the same shape is not zeroed before being overwritten.
    pub(crate) owned_valid: bool,
    /// Crop format; `None` when crops are off or missing this frame.
    pub crop_format: Option<PixelFormat>,
    /// The image's encoding name as received, and its byte order (mono16).
    pub crop_encoding: String,
    pub crop_big_endian: bool,
    pub crop_height: u32,
    pub crop_width: u32,
    /// Shared memory carries the crops as tensors (`crops.format: tensor`); the image
    /// crops the messages carry are then kept in `image_crops`.
    pub crop_tensor: bool,
    pub(crate) image_crops: Vec<u8>,
}

/// Lengths of a frame's blocks: f32 for angles, sparse, dense and tensors, bytes for
/// crops. A frame has crops or tensors, not both.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BlockSizes {
    pub angles: usize,
    pub sparse: usize,
    pub dense: usize,
    pub crops: usize,
    pub tensors: usize,
}

/// Where `Pipeline::encode_prepared` writes a frame: four caller-owned slices.
#[derive(Debug)]
pub struct FrameBlocks<'a> {
    pub angles: &'a mut [f32],
    pub sparse: &'a mut [f32],
    pub dense: &'a mut [f32],
    pub crops: &'a mut [u8],
    pub tensors: &'a mut [f32],
}

impl FrameBlocks<'_> {
    pub fn sizes(&self) -> BlockSizes {
        BlockSizes {
            angles: self.angles.len(),
            sparse: self.sparse.len(),
            dense: self.dense.len(),
            crops: self.crops.len(),
            tensors: self.tensors.len(),
        }
    }
}

/// A frame's encoded blocks, read-only, wherever they live.
#[derive(Debug, Clone, Copy)]
pub struct BlockView<'a> {
    pub angles: &'a [f32],
    pub sparse: &'a [f32],
    pub dense: &'a [f32],
    pub crops: &'a [u8],
    pub tensors: &'a [f32],
}

/// Blocks in the pipeline's own memory; capacity is kept from frame to frame.
#[derive(Debug, Clone, Default)]
pub struct OwnedBlocks {
    angles: Vec<f32>,
    sparse: Vec<f32>,
    dense: Vec<f32>,
    crops: Vec<u8>,
    tensors: Vec<f32>,
}

impl OwnedBlocks {
    pub(crate) fn resize(&mut self, s: &BlockSizes) {
        self.angles.resize(s.angles, 0.0);
        self.sparse.resize(s.sparse, 0.0);
        self.dense.resize(s.dense, 0.0);
        self.crops.resize(s.crops, 0);
        self.tensors.resize(s.tensors, 0.0);
    }
    pub(crate) fn as_mut(&mut self) -> FrameBlocks<'_> {
        FrameBlocks {
            angles: &mut self.angles,
            sparse: &mut self.sparse,
            dense: &mut self.dense,
            crops: &mut self.crops,
            tensors: &mut self.tensors,
        }
    }
}

impl EncodedFrame {
    /// Appends the record of an accepted box (its id, or its index as text when empty),
    /// reusing the record's buffers from earlier frames.
    pub(crate) fn push_record(&mut self, index: usize, id: &str, b: &PixelBox, beyond: bool) {
        if self.records.len() <= self.num_rois {
            self.records.push(RoiRecord::default());
        }
        let Some(r) = self.records.get_mut(self.num_rois) else {
            return;
        };
        r.id.clear();
        if id.is_empty() {
            use std::fmt::Write;
            let _ = write!(r.id, "{index}");
        } else {
            r.id.push_str(id);
        }
        r.index = index as u32;
        (r.x_min, r.y_min, r.x_max, r.y_max, r.clipped) =
            (b.x_min, b.y_min, b.x_max, b.y_max, b.clipped);
        r.beyond_image = beyond;
        self.num_rois += 1;
    }

    pub fn rois(&self) -> &[RoiRecord] {
        &self.records[..self.num_rois]
    }

    pub fn num_rois(&self) -> usize {
        self.num_rois
    }

    /// The lengths the frame's blocks must have.
    pub fn block_sizes(&self) -> BlockSizes {
        let n = self.num_rois;
        BlockSizes {
            angles: 10 * n,
            sparse: self.sparse_len * n,
            dense: self.dense_len() * n,
            crops: if self.crop_tensor {
                0
            } else {
                self.crop_len() * n
            },
            tensors: self.tensor_len() * n,
        }
    }

    /// The blocks `Pipeline::next_frame` encoded into; empty when the frame was encoded
    /// into blocks the caller supplied.
    pub fn blocks(&self) -> BlockView<'_> {
        let s = self.block_sizes();
        let o = &self.owned;
        match (
            self.owned_valid,
            o.angles.get(..s.angles),
            o.sparse.get(..s.sparse),
            o.dense.get(..s.dense),
            o.crops.get(..s.crops),
            o.tensors.get(..s.tensors),
        ) {
            (true, Some(angles), Some(sparse), Some(dense), Some(crops), Some(tensors)) => {
                BlockView {
                    angles,
                    sparse,
                    dense,
                    crops,
                    tensors,
                }
            }
            _ => BlockView {
                angles: &[],
                sparse: &[],
                dense: &[],
                crops: &[],
                tensors: &[],
            },
        }
    }

    pub(crate) fn clear_blocks(&mut self) {
        self.owned_valid = false;
    }

    /// Bytes per ROI of the crops block (0 without crops).
    pub fn crop_len(&self) -> usize {
        self.crop_format.map_or(0, |f| {
            self.crop_height as usize * self.crop_width as usize * f.bytes_per_pixel()
        })
    }

    /// f32 per ROI of the tensors block (0 unless crops are tensors).
    pub fn tensor_len(&self) -> usize {
        match self.crop_format {
            Some(f) if self.crop_tensor => {
                self.crop_height as usize * self.crop_width as usize * tensor_channels(f)
            }
            _ => 0,
        }
    }

    /// The shared-memory `crop_pixel_format` (SPEC §6): 0 without crops, 7 or 8 for tensors.
    pub fn crop_code(&self) -> u32 {
        match self.crop_format {
            Some(f) if self.crop_tensor => tensor_code(f),
            Some(f) => f.code(),
            None => 0,
        }
    }

    /// The image crops of every ROI: in the blocks, or the frame's own with tensors.
    fn crop_bytes<'a>(&'a self, b: &BlockView<'a>) -> &'a [u8] {
        if self.crop_tensor {
            &self.image_crops
        } else {
            b.crops
        }
    }

    /// The crop of ROI `i` as a sensor_msgs/Image (empty without crops).
    fn crop_image(&self, b: &BlockView<'_>, i: usize) -> Image {
        let n = self.crop_len();
        match self.crop_format {
            Some(f) if n > 0 => Image {
                header: self.header.clone(),
                height: self.crop_height,
                width: self.crop_width,
                encoding: self.crop_encoding.clone(),
                is_bigendian: u8::from(self.crop_big_endian),
                step: self.crop_width * f.bytes_per_pixel() as u32,
                data: part(self.crop_bytes(b), i, n).to_vec(),
            },
            _ => Image::default(),
        }
    }

    pub fn dense_len(&self) -> usize {
        (self.dense_channels * self.dense_height * self.dense_width) as usize
    }

    /// The ROS message (allocates; the hot path uses [`Self::write_cdr`]).
    pub fn to_message(&self) -> RoiEncodingArray {
        self.to_message_with(self.blocks())
    }

    /// The ROS message of this frame's metadata with blocks `b`.
    pub fn to_message_with(&self, b: BlockView<'_>) -> RoiEncodingArray {
        let d = self.dense_len();
        RoiEncodingArray {
            header: self.header.clone(),
            image_width: self.image_width,
            image_height: self.image_height,
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            distortion_model: self.distortion_model.clone(),
            encoding: self.encoding.as_str().into(),
            dense_layout: self.layout.as_str().into(),
            num_frequencies: self.num_frequencies as u8,
            rois: self
                .rois()
                .iter()
                .enumerate()
                .map(|(i, r)| RoiEncoding {
                    id: r.id.clone(),
                    x_min: r.x_min,
                    y_min: r.y_min,
                    x_max: r.x_max,
                    y_max: r.y_max,
                    clipped: r.clipped,
                    angles: part(b.angles, i, 10).to_vec(),
                    sparse: part(b.sparse, i, self.sparse_len).to_vec(),
                    dense_channels: self.dense_channels,
                    dense_height: self.dense_height,
                    dense_width: self.dense_width,
                    dense: part(b.dense, i, d).to_vec(),
                    crop: self.crop_image(&b, i),
                })
                .collect(),
        }
    }

    /// Writes the frame as a CDR `kpe_msgs/msg/RoiEncodingArray` (with encapsulation header)
    /// into `buf`, which is cleared first. Byte-identical to `msgs::encode(&self.to_message())`
    /// (a test checks), but float blocks are copied whole instead of element by element
    /// through serde.
    pub fn write_cdr(&self, buf: &mut Vec<u8>) {
        self.write_cdr_with(self.blocks(), buf);
    }

    /// As [`Self::write_cdr`], with the blocks `b` (of [`Self::block_sizes`]) given.
    pub fn write_cdr_with(&self, b: BlockView<'_>, buf: &mut Vec<u8>) {
        let mut w = CdrWriter::start(buf);
        w.header(&self.header);
        w.u32(self.image_width);
        w.u32(self.image_height);
        for v in [self.fx, self.fy, self.cx, self.cy] {
            w.f64(v);
        }
        w.string(&self.distortion_model);
        w.string(self.encoding.as_str());
        w.string(self.layout.as_str());
        w.u8(self.num_frequencies as u8);
        w.u32(self.num_rois as u32);
        let d = self.dense_len();
        for (i, r) in self.rois().iter().enumerate() {
            w.string(&r.id);
            for v in [r.x_min, r.y_min, r.x_max, r.y_max] {
                w.f64(v);
            }
            w.u8(u8::from(r.clipped));
            w.f32s(part(b.angles, i, 10));
            w.f32s(part(b.sparse, i, self.sparse_len));
            w.u32(self.dense_channels);
            w.u32(self.dense_height);
            w.u32(self.dense_width);
            w.f32s(part(b.dense, i, d));
            // The crop as a sensor_msgs/Image (empty: 0 x 0, "", no data).
            let n = self.crop_len();
            match self.crop_format {
                Some(f) if n > 0 => {
                    w.header(&self.header);
                    w.u32(self.crop_height);
                    w.u32(self.crop_width);
                    w.string(&self.crop_encoding);
                    w.u8(u8::from(self.crop_big_endian));
                    w.u32(self.crop_width * f.bytes_per_pixel() as u32);
                    w.bytes(part(self.crop_bytes(&b), i, n));
                }
                _ => {
                    w.header(&Header::default());
                    w.u32(0);
                    w.u32(0);
                    w.string("");
                    w.u8(0);
                    w.u32(0);
                    w.u32(0);
                }
            }
        }
    }
}

/// Entry `i` of `n`-element entries in `v`, or nothing if `v` is too short (blocks of
/// the wrong size are a caller's bug; they give empty entries rather than a panic).
fn part<T>(v: &[T], i: usize, n: usize) -> &[T] {
    v.get(i * n..(i + 1) * n).unwrap_or(&[])
}
