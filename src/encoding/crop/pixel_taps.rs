//! The horizontal pass of bilinear crops for 3- and 4-channel 8-bit images, four output
//! pixels a step with AVX2.
//!
//! A pixel's two taps are contiguous runs of channels in the blended row, so each is one
//! 4-float load; two pixels share a 256-bit vector and four are packed to bytes together.
//! (AVX2 gathers, eight output bytes each, were 1.8x slower than one pixel per SSE step on
//! the AMD EPYC machine of 2026-12-16, and this is 1.4x faster than that.) The arithmetic is the scalar pass's, `a + w (b - a)`
//! without FMA and rounded to nearest even, so every path gives the same bytes.

use super::source::{Tap, round_bits};
#[cfg(target_arch = "x86_64")]
use crate::encoding::kernels;
use crate::encoding::simd::Isa;

/// Per output pixel: the row offsets of its two taps and its weight, repeated over the four
/// lanes of a pixel.
#[derive(Debug, Clone, Default)]
pub(super) struct PixelTaps {
    i0: Vec<u32>,
    i1: Vec<u32>,
    w: Vec<f32>,
    channels: usize,
    /// The row length every tap's 4-float load was checked against.
    row_len: usize,
    /// The crop's instruction set has AVX2 (set by `build`).
    avx2: bool,
}

impl PixelTaps {
    /// Expands `taps` for a row of `row_len` floats; false (use the portable pass) without
    /// AVX2, for other channel counts, or if a 4-float load could leave the row.
    pub(super) fn build(
        &mut self,
        taps: &[Tap],
        channels: usize,
        row_len: usize,
        isa: Isa,
    ) -> bool {
        self.avx2 = isa.has_avx2();
        if !self.avx2 || !(channels == 3 || channels == 4) || row_len > u32::MAX as usize {
            return false;
        }
        self.channels = channels;
        self.row_len = row_len;
        self.i0.clear();
        self.i1.clear();
        self.w.clear();
        for t in taps {
            if t.i0.max(t.i1) + 4 > row_len {
                return false;
            }
            self.i0.push(t.i0 as u32);
            self.i1.push(t.i1 as u32);
            self.w.extend([t.w; 4]);
        }
        true
    }

    /// Blends one output row; false if it could not (then nothing was written).
    pub(super) fn blend(&self, row: &[f32], out: &mut [u8]) -> bool {
        let n = self.i0.len();
        if out.len() != n * self.channels || !self.avx2 {
            return false;
        }
        if row.len() < self.row_len {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: AVX2 is in the crop's `Isa` (checked in `build`); `build` checked every
            // 4-float load against `row_len`, `row` is no shorter, and the taps' vectors
            // have one entry (four weights) a pixel and 3 or 4 channels.
            let done = unsafe {
                kernels::avx2::blend_pixel_taps(
                    &self.i0,
                    &self.i1,
                    &self.w,
                    self.channels,
                    row,
                    out,
                )
            };
            self.blend_rest(done, row, out);
            true
        }
        #[cfg(not(target_arch = "x86_64"))]
        false
    }

    /// The pixels from `start` on, one at a time (the portable twin of the kernel).
    fn blend_rest(&self, start: usize, row: &[f32], out: &mut [u8]) {
        let ch = self.channels;
        let pixels = self.i0.iter().zip(&self.i1).zip(self.w.chunks_exact(4));
        for (px, ((&i0, &i1), w)) in out.chunks_exact_mut(ch).zip(pixels).skip(start) {
            let (Some(a), Some(b)) = (row.get(i0 as usize..), row.get(i1 as usize..)) else {
                continue;
            };
            for ((d, a), b) in px.iter_mut().zip(a).zip(b) {
                *d = round_bits(a + w[0] * (b - a)) as u8;
            }
        }
    }
}
