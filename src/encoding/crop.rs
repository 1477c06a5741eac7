//! Resized crops: the image sampled at exactly the dense grid's points (SPEC §3), so crop
//! pixel (i, j) and dense sample (i, j) are the same point of the image.
//!
//! Pixel centres are at integer coordinates (ROS/OpenCV). This file holds the bilinear
//! kernel (the value at `(u, v)` blends the four pixels around it); `crop/resample.rs` holds
//! bicubic and area. Taps outside the image read the border pixel or the pad value
//! ([`Border`]); integer channels round to nearest. Written by hand: no image crate resizes
//! at arbitrary sample points into a caller's buffer with OpenCV's border rules.

mod pixel_taps;
mod resample;
mod rows_first;
mod source;

use pixel_taps::PixelTaps;
pub use resample::Interpolation;
use resample::ResampleScratch;
use rows_first::{RowCache, rows_first_pays};
pub(crate) use source::Tap;
use source::round_bits;
pub use source::{Border, CropError, CropSource, PixelFormat};

use super::dense::sample;
#[cfg(target_arch = "x86_64")]
use super::kernels;
use super::simd::Isa;
use super::{DenseShape, OutputLenError};
use crate::geometry::PixelBox;
use crate::msgs::sensor_msgs::Image;

impl<'a> CropSource<'a> {
    /// Checks the encoding and that `step` and `data` hold every row (padding allowed).
    pub fn new(img: &'a Image) -> Result<Self, CropError> {
        let format = PixelFormat::from_encoding(&img.encoding)
            .ok_or_else(|| CropError::UnsupportedEncoding(img.encoding.clone()))?;
        let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
        let pixel = format.bytes_per_pixel();
        let fits = w > 0
            && h > 0
            && step >= w * pixel
            && (h - 1)
                .checked_mul(step)
                .and_then(|n| n.checked_add(w * pixel))
                .is_some_and(|n| n <= img.data.len());
        if !fits {
            return Err(CropError::BadLayout {
                width: img.width,
                height: img.height,
                step: img.step,
                len: img.data.len(),
                pixel,
            });
        }
        Ok(Self {
            format,
            width: w,
            height: h,
            step,
            big_endian: img.is_bigendian != 0,
            data: &img.data,
        })
    }

    pub fn is_big_endian(&self) -> bool {
        self.big_endian
    }

    /// Bytes of one crop of `shape`.
    pub fn crop_len(&self, shape: &DenseShape) -> usize {
        shape.height as usize * shape.width as usize * self.format.bytes_per_pixel()
    }

    /// Writes the crop of box `b` on the grid `shape` (the crop's pixel grid) into `out`,
    /// row-major, in the source's pixel format (and byte order, for mono16). `scratch` is
    /// reused across calls.
    ///
    /// Separable: each crop row first blends its two source rows over the columns the box
    /// spans (a contiguous, vectorised pass), then each pixel blends two entries of that.
    pub fn crop(
        &self,
        b: &PixelBox,
        shape: &DenseShape,
        out: &mut [u8],
        scratch: &mut CropScratch,
    ) -> Result<(), CropError> {
        self.crop_with_border(b, shape, Border::Replicate, out, scratch)
    }

    /// As [`Self::crop`], with `border` deciding what taps outside the image read.
    pub fn crop_with_border(
        &self,
        b: &PixelBox,
        shape: &DenseShape,
        border: Border,
        out: &mut [u8],
        scratch: &mut CropScratch,
    ) -> Result<(), CropError> {
        self.crop_with(b, shape, Interpolation::Bilinear, border, out, scratch)
    }

    /// As [`Self::crop_with_border`], sampling with `filter` (SPEC §3, "Crops").
    pub fn crop_with(
        &self,
        b: &PixelBox,
        shape: &DenseShape,
        filter: Interpolation,
        border: Border,
        out: &mut [u8],
        scratch: &mut CropScratch,
    ) -> Result<(), CropError> {
        let len = self.crop_len(shape);
        if out.len() != len {
            return Err(OutputLenError {
                expected: len,
                got: out.len(),
            }
            .into());
        }
        crop_for(scratch.isa, self, b, shape, filter, border, out, scratch);
        Ok(())
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn crop_impl(
        this: &CropSource<'_>,
        b: &PixelBox,
        shape: &DenseShape,
        filter: Interpolation,
        border: Border,
        out: &mut [u8],
        scratch: &mut CropScratch,
    ) {
        match filter {
            Interpolation::Bilinear => this.bilinear(b, shape, border, out, scratch),
            _ => this.resample(b, shape, filter, border, out, &mut scratch.resample),
        }
    }

    /// The pad value as the row buffer holds it.
    fn pad(&self, border: Border) -> Option<f32> {
        match border {
            Border::Replicate => None,
            Border::Constant(v) if self.format == PixelFormat::Mono16 => Some(f32::from(v)),
            Border::Constant(v) => Some(f32::from(v.min(255))),
        }
    }

    /// The bilinear crop (the caller checked `out`'s length).
    #[inline(always)]
    fn bilinear(
        &self,
        b: &PixelBox,
        shape: &DenseShape,
        border: Border,
        out: &mut [u8],
        scratch: &mut CropScratch,
    ) {
        let pad = self.pad(border);
        let (lo, hi) = self.column_taps(b, shape, pad.is_some(), &mut scratch.taps);
        let ch = self.format.channels();
        let span = (hi - lo + 1) * ch;
        if pad.is_none() {
            let rows = scratch.rows_first.plan_rows(b, shape, self.height);
            if rows_first_pays(shape, ch, span, rows) {
                let taps = (&scratch.taps[..], lo);
                self.bilinear_rows_first(shape, taps, out, &mut scratch.rows_first);
                return;
            }
        }
        self.bilinear_columns_first(b, shape, pad, (lo, hi), out, scratch);
    }

    /// The bilinear crop along y first: each crop row blends two source rows over the
    /// columns `lo..=hi` the box spans (`scratch.taps` holds the column taps), then samples
    /// that at the columns.
    #[inline(always)]
    fn bilinear_columns_first(
        &self,
        b: &PixelBox,
        shape: &DenseShape,
        pad: Option<f32>,
        (lo, hi): (usize, usize),
        out: &mut [u8],
        scratch: &mut CropScratch,
    ) {
        let CropScratch {
            taps,
            row,
            pixel_taps,
            isa,
            ..
        } = scratch;
        let bpp = self.format.bytes_per_pixel();
        let span = (hi - lo + 1) * self.format.channels();
        // Four spare floats: the vector blend reads four channels from any tap.
        row.resize(span + 4, 0.0);
        let fast = pixel_taps.build(taps, self.format.channels(), row.len(), *isa);
        let hm = (self.height - 1) as f64;
        for (i, out_row) in out.chunks_exact_mut(shape.width as usize * bpp).enumerate() {
            let y = sample(
                b.y_min,
                b.y_max,
                shape.height,
                i as u32,
                shape.align_corners,
            );
            if let Some(pad) = pad {
                self.vertical_pass_padded(Tap::padded(y, self.height), (lo, hi), pad, row);
                if !(fast && pixel_taps.blend(row, out_row)) {
                    self.horizontal_pass(row, taps, out_row);
                }
                continue;
            }
            let t = Tap::new(y, hm);
            let bytes = lo * bpp..(hi + 1) * bpp;
            let (Some(r0), Some(r1)) = (
                self.data
                    .get(t.i0 * self.step..)
                    .and_then(|r| r.get(bytes.clone())),
                self.data.get(t.i1 * self.step..).and_then(|r| r.get(bytes)),
            ) else {
                continue; // unreachable after CropSource::new's checks
            };
            self.vertical_pass(r0, r1, t.w, row);
            if fast && pixel_taps.blend(row, out_row) {
                continue;
            }
            self.horizontal_pass(row, taps, out_row);
        }
    }

    /// The horizontal taps of the crop's columns, relative to the source span they read
    /// (in channel units); returns the span's first and last source column (`padded`: in
    /// the padded coordinates of [`Tap::padded`]).
    #[inline(always)]
    fn column_taps(
        &self,
        b: &PixelBox,
        shape: &DenseShape,
        padded: bool,
        taps: &mut Vec<Tap>,
    ) -> (usize, usize) {
        taps.clear();
        let wm = (self.width - 1) as f64;
        taps.extend((0..shape.width).map(|j| {
            let x = sample(b.x_min, b.x_max, shape.width, j, shape.align_corners);
            if padded {
                Tap::padded(x, self.width)
            } else {
                Tap::new(x, wm)
            }
        }));
        let lo = taps.iter().map(|t| t.i0).min().unwrap_or(0);
        let hi = taps.iter().map(|t| t.i1).max().unwrap_or(0);
        let ch = self.format.channels();
        for t in taps.iter_mut() {
            t.i0 = (t.i0 - lo) * ch;
            t.i1 = (t.i1 - lo) * ch;
        }
        (lo, hi)
    }

    /// Rows `r0` and `r1` blended with weight `w` into `row`, one float per channel.
    #[inline(always)]
    fn vertical_pass(&self, r0: &[u8], r1: &[u8], w: f32, row: &mut [f32]) {
        if self.format == PixelFormat::Mono16 {
            let be = self.big_endian;
            let px = |p: &[u8]| {
                f32::from(if be {
                    u16::from_be_bytes([p[0], p[1]])
                } else {
                    u16::from_le_bytes([p[0], p[1]])
                })
            };
            for ((d, a), b) in row
                .iter_mut()
                .zip(r0.chunks_exact(2))
                .zip(r1.chunks_exact(2))
            {
                let (a, b) = (px(a), px(b));
                *d = a + w * (b - a);
            }
        } else {
            for ((d, a), b) in row.iter_mut().zip(r0).zip(r1) {
                let (a, b) = (f32::from(*a), f32::from(*b));
                *d = a + w * (b - a);
            }
        }
    }

    /// The vertical pass with a constant border: padded columns `lo..=hi` (0 and
    /// `width + 1` are outside the image) of padded rows `t.i0`, `t.i1` (0 and `height + 1`
    /// are outside), pad wherever a tap is outside.
    #[inline(always)]
    fn vertical_pass_padded(&self, t: Tap, (lo, hi): (usize, usize), pad: f32, row: &mut [f32]) {
        let ch = self.format.channels();
        let bpp = self.format.bytes_per_pixel();
        let (c0, c1) = (lo.max(1), hi.min(self.width));
        for e in (lo..=hi).filter(|e| *e < c0 || *e > c1) {
            if let Some(px) = row.get_mut((e - lo) * ch..(e - lo + 1) * ch) {
                px.fill(pad);
            }
        }
        if c0 > c1 {
            return;
        }
        let bytes = (c0 - 1) * bpp..c1 * bpp;
        let source = |r: usize| match r {
            0 => None,
            r if r > self.height => None,
            r => self
                .data
                .get((r - 1) * self.step..)
                .and_then(|s| s.get(bytes.clone())),
        };
        let Some(dst) = row.get_mut((c0 - lo) * ch..(c1 - lo + 1) * ch) else {
            return;
        };
        match (source(t.i0), source(t.i1)) {
            (Some(a), Some(b)) => self.vertical_pass(a, b, t.w, dst),
            (Some(a), None) => self.blend_with_pad(a, pad, t.w, false, dst),
            (None, Some(b)) => self.blend_with_pad(b, pad, t.w, true, dst),
            (None, None) => dst.fill(pad),
        }
    }

    /// One source row blended with a row of padding: `a + w (b - a)` with the pad as `b`
    /// (or, with `pad_first`, as `a`), the same arithmetic as the two-row pass.
    fn blend_with_pad(&self, src: &[u8], pad: f32, w: f32, pad_first: bool, dst: &mut [f32]) {
        let be = self.big_endian;
        let blend = |d: &mut f32, v: f32| {
            let (a, b) = if pad_first { (pad, v) } else { (v, pad) };
            *d = a + w * (b - a);
        };
        if self.format == PixelFormat::Mono16 {
            for (d, p) in dst.iter_mut().zip(src.chunks_exact(2)) {
                let v = if be {
                    u16::from_be_bytes([p[0], p[1]])
                } else {
                    u16::from_le_bytes([p[0], p[1]])
                };
                blend(d, f32::from(v));
            }
        } else {
            for (d, v) in dst.iter_mut().zip(src) {
                blend(d, f32::from(*v));
            }
        }
    }

    /// The blended row sampled at the column taps into one output row.
    #[inline(always)]
    fn horizontal_pass(&self, row: &[f32], taps: &[Tap], out_row: &mut [u8]) {
        match self.format {
            PixelFormat::Mono8 => blend_row::<1>(row, taps, out_row),
            PixelFormat::Rgb8 | PixelFormat::Bgr8 => blend_row_x4::<3>(row, taps, out_row),
            PixelFormat::Rgba8 | PixelFormat::Bgra8 => blend_row_x4::<4>(row, taps, out_row),
            PixelFormat::Mono16 => {
                for (px, t) in out_row.chunks_exact_mut(2).zip(taps.iter()) {
                    let (Some(a), Some(b)) = (row.get(t.i0), row.get(t.i1)) else {
                        continue;
                    };
                    let v = round_bits(a + t.w * (b - a)) as u16;
                    px.copy_from_slice(&if self.big_endian {
                        v.to_be_bytes()
                    } else {
                        v.to_le_bytes()
                    });
                }
            }
        }
    }
}

super::simd::isa_variants! {
    /// `CropSource::crop_impl` compiled for `isa`.
    #[allow(clippy::too_many_arguments, clippy::unused_unit)]
    fn crop_for(
        isa: Isa,
        this: &CropSource<'_>,
        b: &PixelBox,
        shape: &DenseShape,
        filter: Interpolation,
        border: Border,
        out: &mut [u8],
        scratch: &mut CropScratch,
    ) -> () = CropSource::crop_impl;
}

/// Reusable scratch space of [`CropSource::crop`], and the instruction set its crops run
/// with (`Isa::best` by default; `for_isa` to choose).
#[derive(Debug, Clone, Default)]
pub struct CropScratch {
    isa: Isa,
    taps: Vec<Tap>,
    row: Vec<f32>,
    pixel_taps: PixelTaps,
    rows_first: RowCache,
    resample: ResampleScratch,
}

impl CropScratch {
    /// Empty scratch whose crops run with `isa`.
    pub fn for_isa(isa: Isa) -> Self {
        Self {
            isa,
            ..Self::default()
        }
    }
}

/// The horizontal pass for 3- and 4-channel 8-bit formats: SSE2's kernel on x86-64 (the
/// same bytes as `blend_row`), else `blend_row`.
#[inline(always)]
fn blend_row_x4<const C: usize>(row: &[f32], taps: &[Tap], out: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    kernels::sse2::blend_taps::<C>(row, taps, out);
    #[cfg(not(target_arch = "x86_64"))]
    blend_row::<C>(row, taps, out);
}

/// The horizontal pass for 8-bit formats with `C` channels.
#[inline(always)]
fn blend_row<const C: usize>(row: &[f32], taps: &[Tap], out: &mut [u8]) {
    for (px, t) in out.chunks_exact_mut(C).zip(taps) {
        let (Some(a), Some(b)) = (row.get(t.i0..t.i0 + C), row.get(t.i1..t.i1 + C)) else {
            continue;
        };
        for c in 0..C {
            // Inputs are 0..=255 and the weight in [0, 1]: the blend stays in range.
            px[c] = round_bits(a[c] + t.w * (b[c] - a[c])) as u8;
        }
    }
}
