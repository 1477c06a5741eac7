//! `EncodedFrame`: one frame's encodings in flat, reusable blocks (the layout shared memory
//! wants), and their ROS message form, written as CDR straight from the blocks.

use crate::encoding::{DenseLayout, EncodingKind, PixelFormat};
use crate::msgs::kpe_msgs::{RoiEncoding, RoiEncodingArray};
use crate::msgs::sensor_msgs::Image;
use crate::msgs::std_msgs::Header;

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
    /// 10 angles per ROI.
    pub angles: Vec<f32>,
    pub sparse: Vec<f32>,
    pub dense: Vec<f32>,
    /// Crops, `crop_len()` bytes per ROI; empty when crops are off or missing this frame.
    pub crops: Vec<u8>,
    pub crop_format: Option<PixelFormat>,
    /// The image's encoding name as received, and its byte order (mono16).
    pub crop_encoding: String,
    pub crop_big_endian: bool,
    pub crop_height: u32,
    pub crop_width: u32,
}

impl EncodedFrame {
    pub fn rois(&self) -> &[RoiRecord] {
        &self.records[..self.num_rois]
    }

    /// Bytes per ROI of the crops block (0 without crops).
    pub fn crop_len(&self) -> usize {
        self.crop_format.map_or(0, |f| {
            self.crop_height as usize * self.crop_width as usize * f.bytes_per_pixel()
        })
    }

    /// The crop of ROI `i` as a sensor_msgs/Image (empty without crops).
    fn crop_image(&self, i: usize) -> Image {
        let n = self.crop_len();
        match self.crop_format {
            Some(f) if n > 0 => Image {
                header: self.header.clone(),
                height: self.crop_height,
                width: self.crop_width,
                encoding: self.crop_encoding.clone(),
                is_bigendian: u8::from(self.crop_big_endian),
                step: self.crop_width * f.bytes_per_pixel() as u32,
                data: self.crops[i * n..(i + 1) * n].to_vec(),
            },
            _ => Image::default(),
        }
    }

    pub fn dense_len(&self) -> usize {
        (self.dense_channels * self.dense_height * self.dense_width) as usize
    }

    /// The ROS message (allocates; the hot path uses [`Self::write_cdr`]).
    pub fn to_message(&self) -> RoiEncodingArray {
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
                    angles: self.angles[10 * i..10 * i + 10].to_vec(),
                    sparse: self.sparse[i * self.sparse_len..(i + 1) * self.sparse_len].to_vec(),
                    dense_channels: self.dense_channels,
                    dense_height: self.dense_height,
                    dense_width: self.dense_width,
                    dense: self.dense[i * d..(i + 1) * d].to_vec(),
                    crop: self.crop_image(i),
                })
                .collect(),
        }
    }

    /// Writes the frame as a CDR `kpe_msgs/msg/RoiEncodingArray` (with encapsulation header)
    /// into `buf`, which is cleared first. Byte-identical to `msgs::encode(&self.to_message())`
    /// (a test checks), but float blocks are copied whole instead of element by element
    /// through serde.
    pub fn write_cdr(&self, buf: &mut Vec<u8>) {
        buf.clear();
        buf.extend_from_slice(&[0, 1, 0, 0]);
        let mut w = CdrWriter { buf };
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
            w.f32s(&self.angles[10 * i..10 * i + 10]);
            w.f32s(&self.sparse[i * self.sparse_len..(i + 1) * self.sparse_len]);
            w.u32(self.dense_channels);
            w.u32(self.dense_height);
            w.u32(self.dense_width);
            w.f32s(&self.dense[i * d..(i + 1) * d]);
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
                    w.bytes(&self.crops[i * n..(i + 1) * n]);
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

/// Little-endian CDR primitives, aligned relative to the payload after the 4-byte
/// encapsulation header. Hand-written for bulk float copies; `msgs::cdr` covers the rest.
struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl CdrWriter<'_> {
    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - 4;
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }
    fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    fn bytes(&mut self, v: &[u8]) {
        self.u32(v.len() as u32);
        self.buf.extend_from_slice(v);
    }
    fn f32s(&mut self, v: &[f32]) {
        self.u32(v.len() as u32);
        self.buf.reserve(4 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
    fn header(&mut self, h: &Header) {
        self.i32(h.stamp.sec);
        self.u32(h.stamp.nanosec);
        self.string(&h.frame_id);
    }
}
