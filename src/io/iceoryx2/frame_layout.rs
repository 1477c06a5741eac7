//! SPEC §6's shared-memory frame: the `KpeFrameHeader` user header, the 40-byte ROI record,
//! and where each block sits in the payload. A public interface: consumers in other
//! languages read these bytes, so sizes and offsets are checked at compile time.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use thiserror::Error;

use crate::encoding::DenseLayout;
use crate::pipeline::{BlockSizes, BlockView, EncodedFrame, FrameBlocks};

/// "KPE0", little endian.
pub const KPE_MAGIC: u32 = 0x3045_504B;
pub const KPE_VERSION: u32 = 1;
/// Every block starts at a multiple of this (and the service aligns the payload to it).
pub const BLOCK_ALIGN: usize = 64;
/// `flags` bit 0: the dense block is HWC.
pub const FLAG_DENSE_HWC: u32 = 1;
/// ROI record `flags` bit 0: the box was clipped to the image.
pub const ROI_CLIPPED: u32 = 1;
/// ROI record flag: the crop reaches past the image (`roi.outside: keep | paper`).
pub const ROI_BEYOND_IMAGE: u32 = 2;

/// The iceoryx2 user header of every frame (SPEC §6).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("KpeFrameHeader")]
#[repr(C)]
pub struct KpeFrameHeader {
    pub magic: u32,
    pub version: u32,
    pub sequence: u64,
    pub stamp_sec: i32,
    pub stamp_nanosec: u32,
    pub image_width: u32,
    pub image_height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub num_rois: u32,
    pub num_frequencies: u32,
    pub encoding: u32,
    pub flags: u32,
    pub sparse_len: u32,
    pub dense_channels: u32,
    pub dense_height: u32,
    pub dense_width: u32,
    pub crop_height: u32,
    pub crop_width: u32,
    pub crop_pixel_format: u32,
    pub reserved: u32,
    pub rois_offset: u64,
    pub angles_offset: u64,
    pub sparse_offset: u64,
    pub dense_offset: u64,
    pub crops_offset: u64,
    pub frame_id: [u8; 64],
}

impl Default for KpeFrameHeader {
    fn default() -> Self {
        Zeroable::zeroed()
    }
}

/// One ROI in the `rois` block.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("KpeRoiRecord")]
#[repr(C)]
pub struct KpeRoiRecord {
    pub x_min: f64,
    pub y_min: f64,
    pub x_max: f64,
    pub y_max: f64,
    pub flags: u32,
    /// The box's index in its Detection2DArray.
    pub index: u32,
}

// The layout is a public interface: any change here must be a new `version`.
const _: () = {
    use std::mem::{align_of, offset_of, size_of};
    assert!(size_of::<KpeFrameHeader>() == 216);
    assert!(align_of::<KpeFrameHeader>() == 8);
    assert!(offset_of!(KpeFrameHeader, sequence) == 8);
    assert!(offset_of!(KpeFrameHeader, stamp_sec) == 16);
    assert!(offset_of!(KpeFrameHeader, image_width) == 24);
    assert!(offset_of!(KpeFrameHeader, fx) == 32);
    assert!(offset_of!(KpeFrameHeader, cy) == 56);
    assert!(offset_of!(KpeFrameHeader, num_rois) == 64);
    assert!(offset_of!(KpeFrameHeader, encoding) == 72);
    assert!(offset_of!(KpeFrameHeader, sparse_len) == 80);
    assert!(offset_of!(KpeFrameHeader, dense_width) == 92);
    assert!(offset_of!(KpeFrameHeader, crop_pixel_format) == 104);
    assert!(offset_of!(KpeFrameHeader, reserved) == 108);
    assert!(offset_of!(KpeFrameHeader, rois_offset) == 112);
    assert!(offset_of!(KpeFrameHeader, crops_offset) == 144);
    assert!(offset_of!(KpeFrameHeader, frame_id) == 152);
    assert!(size_of::<KpeRoiRecord>() == 40);
    assert!(offset_of!(KpeRoiRecord, flags) == 32);
    assert!(offset_of!(KpeRoiRecord, index) == 36);
};

fn align_up(n: usize) -> usize {
    n.div_ceil(BLOCK_ALIGN) * BLOCK_ALIGN
}

/// Byte offsets and lengths of the five blocks in one payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameLayout {
    pub num_rois: usize,
    pub sizes: BlockSizes,
    pub rois_offset: usize,
    pub angles_offset: usize,
    pub sparse_offset: usize,
    pub dense_offset: usize,
    pub crops_offset: usize,
    /// Payload bytes.
    pub total: usize,
}

/// Why a received payload does not match its header.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LayoutError {
    #[error("bad magic {0:#010x} (not a kpe_node frame)")]
    BadMagic(u32),
    #[error("frame version {0}, this reader knows 1")]
    BadVersion(u32),
    #[error("block sizes overflow")]
    Overflow,
    #[error("{block} block at {offset} is not a multiple of 64")]
    Misaligned { block: &'static str, offset: u64 },
    #[error("{block} block ({offset}+{len}) runs past the {payload}-byte payload")]
    OutOfBounds {
        block: &'static str,
        offset: u64,
        len: u64,
        payload: usize,
    },
    #[error("payload is not 64-byte aligned in memory")]
    PayloadMisaligned,
}

impl FrameLayout {
    /// The layout of a prepared frame: blocks in SPEC order, each 64-aligned.
    pub fn of(frame: &EncodedFrame) -> Self {
        let n = frame.num_rois();
        let sizes = frame.block_sizes();
        let rois_offset = 0;
        let angles_offset = align_up(rois_offset + n * size_of::<KpeRoiRecord>());
        let sparse_offset = align_up(angles_offset + 4 * sizes.angles);
        let dense_offset = align_up(sparse_offset + 4 * sizes.sparse);
        let crops_offset = align_up(dense_offset + 4 * sizes.dense);
        // Crops or tensors (one of them is empty) share the last block.
        let total = align_up(crops_offset + sizes.crops + 4 * sizes.tensors).max(BLOCK_ALIGN);
        Self {
            num_rois: n,
            sizes,
            rois_offset,
            angles_offset,
            sparse_offset,
            dense_offset,
            crops_offset,
            total,
        }
    }

    /// The user header of `frame` with this layout.
    pub fn header(&self, frame: &EncodedFrame, sequence: u64) -> KpeFrameHeader {
        let mut frame_id = [0u8; 64];
        // Truncated at a UTF-8 boundary so a reader never sees half a character.
        let id = &frame.header.frame_id;
        let mut cut = id.len().min(63);
        while !id.is_char_boundary(cut) {
            cut -= 1;
        }
        frame_id[..cut].copy_from_slice(&id.as_bytes()[..cut]);
        KpeFrameHeader {
            magic: KPE_MAGIC,
            version: KPE_VERSION,
            sequence,
            stamp_sec: frame.header.stamp.sec,
            stamp_nanosec: frame.header.stamp.nanosec,
            image_width: frame.image_width,
            image_height: frame.image_height,
            fx: frame.fx,
            fy: frame.fy,
            cx: frame.cx,
            cy: frame.cy,
            num_rois: self.num_rois as u32,
            num_frequencies: frame.num_frequencies,
            encoding: frame.encoding.code(),
            flags: if frame.layout == DenseLayout::Hwc && frame.dense_width > 0 {
                FLAG_DENSE_HWC
            } else {
                0
            },
            sparse_len: frame.sparse_len as u32,
            dense_channels: frame.dense_channels,
            dense_height: frame.dense_height,
            dense_width: frame.dense_width,
            crop_height: frame.crop_height,
            crop_width: frame.crop_width,
            crop_pixel_format: frame.crop_code(),
            reserved: 0,
            rois_offset: self.rois_offset as u64,
            angles_offset: self.angles_offset as u64,
            sparse_offset: self.sparse_offset as u64,
            dense_offset: self.dense_offset as u64,
            crops_offset: self.crops_offset as u64,
            frame_id,
        }
    }

    /// Every block fits between its offset and the next (a layout from `of` always does;
    /// one built by hand, or from a received header, must too before slices are cut).
    fn check_spans(&self) -> Result<(), LayoutError> {
        let s = &self.sizes;
        let spans = [
            (
                self.rois_offset,
                self.angles_offset,
                self.num_rois.saturating_mul(40),
            ),
            (
                self.angles_offset,
                self.sparse_offset,
                s.angles.saturating_mul(4),
            ),
            (
                self.sparse_offset,
                self.dense_offset,
                s.sparse.saturating_mul(4),
            ),
            (
                self.dense_offset,
                self.crops_offset,
                s.dense.saturating_mul(4),
            ),
            (
                self.crops_offset,
                self.total,
                s.tensors.saturating_mul(4).saturating_add(s.crops),
            ),
        ];
        if self.rois_offset != 0
            || spans
                .iter()
                .any(|&(start, end, len)| end < start || end - start < len)
        {
            return Err(LayoutError::Overflow);
        }
        Ok(())
    }

    /// Splits a payload of `self.total` bytes (64-aligned) into the ROI records and the
    /// encoder's blocks, zeroing the padding between them so every byte sent is defined.
    pub fn split<'a>(
        &self,
        payload: &'a mut [u8],
    ) -> Result<(&'a mut [KpeRoiRecord], FrameBlocks<'a>), LayoutError> {
        if payload.len() < self.total {
            return Err(LayoutError::OutOfBounds {
                block: "payload",
                offset: 0,
                len: self.total as u64,
                payload: payload.len(),
            });
        }
        if !(payload.as_ptr() as usize).is_multiple_of(BLOCK_ALIGN) {
            return Err(LayoutError::PayloadMisaligned);
        }
        self.check_spans()?;
        let s = &self.sizes;
        let (rois, rest) = payload.split_at_mut(self.angles_offset);
        let (angles, rest) = rest.split_at_mut(self.sparse_offset - self.angles_offset);
        let (sparse, rest) = rest.split_at_mut(self.dense_offset - self.sparse_offset);
        let (dense, rest) = rest.split_at_mut(self.crops_offset - self.dense_offset);
        let crops = &mut rest[..self.total - self.crops_offset];
        let roi_bytes = self.num_rois * size_of::<KpeRoiRecord>();
        rois[roi_bytes..].fill(0);
        angles[4 * s.angles..].fill(0);
        sparse[4 * s.sparse..].fill(0);
        dense[4 * s.dense..].fill(0);
        let (crops, tensors) = crops.split_at_mut(s.crops);
        let (tensors, tail) = tensors.split_at_mut(4 * s.tensors);
        tail.fill(0);
        // Offsets are multiples of 64 from a 64-aligned start, so these casts cannot fail.
        let cast = |b: &'a mut [u8]| -> Result<&'a mut [f32], LayoutError> {
            bytemuck::try_cast_slice_mut(b).map_err(|_| LayoutError::PayloadMisaligned)
        };
        let records = bytemuck::try_cast_slice_mut(&mut rois[..roi_bytes])
            .map_err(|_| LayoutError::PayloadMisaligned)?;
        Ok((
            records,
            FrameBlocks {
                angles: cast(&mut angles[..4 * s.angles])?,
                sparse: cast(&mut sparse[..4 * s.sparse])?,
                dense: cast(&mut dense[..4 * s.dense])?,
                crops,
                tensors: cast(tensors)?,
            },
        ))
    }

    /// Reads the layout a received header describes, checking every block against the
    /// payload: a reader must not trust a header it did not write.
    pub fn from_header(h: &KpeFrameHeader, payload_len: usize) -> Result<Self, LayoutError> {
        if h.magic != KPE_MAGIC {
            return Err(LayoutError::BadMagic(h.magic));
        }
        if h.version != KPE_VERSION {
            return Err(LayoutError::BadVersion(h.version));
        }
        let n = u64::from(h.num_rois);
        let mul = |a: u64, b: u64| a.checked_mul(b).ok_or(LayoutError::Overflow);
        let dense = mul(
            mul(u64::from(h.dense_channels), u64::from(h.dense_height))?,
            u64::from(h.dense_width),
        )?;
        // Bytes per pixel, and whether the block holds f32 tensors.
        let (bpp, tensor) = match h.crop_pixel_format {
            0 => (0, false),
            1 => (1, false),
            2 | 3 => (3, false),
            4 | 5 => (4, false),
            6 => (2, false),
            7 => (12, true),
            8 => (4, true),
            _ => return Err(LayoutError::Overflow),
        };
        let crop = mul(mul(u64::from(h.crop_height), u64::from(h.crop_width))?, bpp)?;
        let blocks = [
            ("rois", h.rois_offset, mul(n, 40)?),
            ("angles", h.angles_offset, mul(n, 40)?),
            (
                "sparse",
                h.sparse_offset,
                mul(mul(n, u64::from(h.sparse_len))?, 4)?,
            ),
            ("dense", h.dense_offset, mul(mul(n, dense)?, 4)?),
            ("crops", h.crops_offset, mul(n, crop)?),
        ];
        for (block, offset, len) in blocks {
            if !offset.is_multiple_of(BLOCK_ALIGN as u64) {
                return Err(LayoutError::Misaligned { block, offset });
            }
            let end = offset.checked_add(len).ok_or(LayoutError::Overflow)?;
            if end > payload_len as u64 {
                return Err(LayoutError::OutOfBounds {
                    block,
                    offset,
                    len,
                    payload: payload_len,
                });
            }
        }
        let to = |v: u64| usize::try_from(v).map_err(|_| LayoutError::Overflow);
        Ok(Self {
            num_rois: to(n)?,
            sizes: BlockSizes {
                angles: to(n * 10)?,
                sparse: to(n * u64::from(h.sparse_len))?,
                dense: to(n * dense)?,
                crops: if tensor { 0 } else { to(n * crop)? },
                tensors: if tensor { to(n * crop / 4)? } else { 0 },
            },
            rois_offset: to(h.rois_offset)?,
            angles_offset: to(h.angles_offset)?,
            sparse_offset: to(h.sparse_offset)?,
            dense_offset: to(h.dense_offset)?,
            crops_offset: to(h.crops_offset)?,
            total: payload_len,
        })
    }

    /// The blocks of a payload this layout describes (checked by [`Self::from_header`]
    /// or produced by [`Self::of`]), read-only.
    pub fn view<'a>(
        &self,
        payload: &'a [u8],
    ) -> Result<(&'a [KpeRoiRecord], BlockView<'a>), LayoutError> {
        let s = &self.sizes;
        let get = |block: &'static str, offset: usize, len: usize| {
            payload
                .get(offset..offset.checked_add(len).ok_or(LayoutError::Overflow)?)
                .ok_or(LayoutError::OutOfBounds {
                    block,
                    offset: offset as u64,
                    len: len as u64,
                    payload: payload.len(),
                })
        };
        let floats = |block, offset, n: usize| -> Result<&'a [f32], LayoutError> {
            bytemuck::try_cast_slice(get(block, offset, 4 * n)?)
                .map_err(|_| LayoutError::PayloadMisaligned)
        };
        let records = bytemuck::try_cast_slice(get("rois", self.rois_offset, 40 * self.num_rois)?)
            .map_err(|_| LayoutError::PayloadMisaligned)?;
        Ok((
            records,
            BlockView {
                angles: floats("angles", self.angles_offset, s.angles)?,
                sparse: floats("sparse", self.sparse_offset, s.sparse)?,
                dense: floats("dense", self.dense_offset, s.dense)?,
                crops: get("crops", self.crops_offset, s.crops)?,
                tensors: floats("tensors", self.crops_offset, s.tensors)?,
            },
        ))
    }
}

/// Fills the ROI records of `frame`.
pub fn write_records(frame: &EncodedFrame, out: &mut [KpeRoiRecord]) {
    for (r, o) in frame.rois().iter().zip(out.iter_mut()) {
        *o = KpeRoiRecord {
            x_min: r.x_min,
            y_min: r.y_min,
            x_max: r.x_max,
            y_max: r.y_max,
            flags: if r.clipped { ROI_CLIPPED } else { 0 }
                | if r.beyond_image { ROI_BEYOND_IMAGE } else { 0 },
            index: r.index,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roi_flags_say_clipped_and_beyond_the_image() {
        let mut frame = EncodedFrame::default();
        let b = |x0, x1, clipped| crate::geometry::PixelBox {
            x_min: x0,
            y_min: 0.0,
            x_max: x1,
            y_max: 5.0,
            clipped,
        };
        frame.push_record(0, "a", &b(0.0, 9.0, false), false);
        frame.push_record(1, "", &b(0.0, 9.0, true), true);
        frame.push_record(2, "c", &b(-4.0, 9.0, false), true);
        let mut out = [KpeRoiRecord::default(); 3];
        write_records(&frame, &mut out);
        let flags: Vec<u32> = out.iter().map(|r| r.flags).collect();
        assert_eq!(flags, [0, ROI_CLIPPED | ROI_BEYOND_IMAGE, ROI_BEYOND_IMAGE]);
        assert_eq!(out[2].x_min, -4.0);
        assert_eq!((out[1].index, frame.rois()[1].id.as_str()), (1, "1"));
    }

    #[test]
    fn received_headers_are_checked_against_the_payload() {
        let h = KpeFrameHeader {
            magic: KPE_MAGIC,
            version: KPE_VERSION,
            num_rois: 3,
            sparse_len: 80,
            dense_channels: 16,
            dense_height: 7,
            dense_width: 7,
            angles_offset: 128,
            sparse_offset: 256,
            dense_offset: 1280,
            crops_offset: 1280 + 3 * 16 * 49 * 4,
            ..KpeFrameHeader::default()
        };
        let need = h.crops_offset as usize;
        assert!(FrameLayout::from_header(&h, need).is_ok());
        assert!(matches!(
            FrameLayout::from_header(&h, need - 1),
            Err(LayoutError::OutOfBounds { block: "dense", .. })
        ));
        let mut bad = h;
        bad.sparse_offset = 260;
        assert!(matches!(
            FrameLayout::from_header(&bad, need),
            Err(LayoutError::Misaligned { .. })
        ));
        let mut bad = h;
        bad.magic = 0;
        assert_eq!(
            FrameLayout::from_header(&bad, need),
            Err(LayoutError::BadMagic(0))
        );
        let mut bad = h;
        bad.num_rois = u32::MAX;
        bad.dense_width = u32::MAX;
        bad.dense_height = u32::MAX;
        assert!(FrameLayout::from_header(&bad, need).is_err());
        let mut bad = h;
        bad.crop_pixel_format = 9;
        assert!(FrameLayout::from_header(&bad, need).is_err());
        let mut bad = h;
        bad.crops_offset = u64::MAX - 63;
        bad.crop_pixel_format = 1;
        bad.crop_height = 2;
        bad.crop_width = 2;
        assert!(FrameLayout::from_header(&bad, need).is_err());
    }

    #[test]
    fn split_refuses_a_layout_that_does_not_fit() {
        let mut f = EncodedFrame::default();
        f.header.frame_id = "cam".into();
        let good = FrameLayout::of(&f);
        let mut buf = vec![0u64; 64]; // 512 bytes, 8-aligned; used from a 64-aligned start
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut buf);
        let start = bytes.as_ptr().align_offset(BLOCK_ALIGN);
        let payload = &mut bytes[start..start + 256];
        assert!(good.split(payload).is_ok());
        let mut bad = good;
        bad.angles_offset = 128;
        bad.sparse_offset = 64; // before angles
        assert!(bad.split(payload).is_err());
        let mut bad = good;
        bad.num_rois = usize::MAX;
        assert!(bad.split(payload).is_err());
    }

    #[test]
    fn frame_id_is_truncated_on_a_character_boundary() {
        let mut f = EncodedFrame::default();
        f.header.frame_id = "é".repeat(40); // 80 bytes
        let l = FrameLayout::of(&f);
        let h = l.header(&f, 7);
        let end = h.frame_id.iter().position(|b| *b == 0).expect("NUL");
        assert_eq!(end, 62);
        assert!(std::str::from_utf8(&h.frame_id[..end]).is_ok());
        assert_eq!((h.sequence, l.total), (7, BLOCK_ALIGN));
    }
}
