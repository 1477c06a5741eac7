//! The horizontal pass of bilinear crops for 3- and 4-channel 8-bit images, four output
//! pixels a step with AVX2.
//!
//! A pixel's two taps are contiguous runs of channels in the blended row, so each is one
//! 4-float load; two pixels share a 256-bit vector and four are packed to bytes together.
//! (AVX2 gathers, eight output bytes each, were 1.8x slower than one pixel per SSE step on
//! the AMD EPYC machine of 2026-12-16, and this is 1.4x faster than that.) The arithmetic is the scalar pass's, `a + w (b - a)`
//! without FMA and rounded to nearest even, so every path gives the same bytes.

use super::Tap;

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
    /// The CPU has AVX2 (checked once per crop; std caches the answer).
    avx2: bool,
}

impl PixelTaps {
    /// Expands `taps` for a row of `row_len` floats; false (use the portable pass) without
    /// AVX2, for other channel counts, or if a 4-float load could leave the row.
    pub(super) fn build(&mut self, taps: &[Tap], channels: usize, row_len: usize) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            self.avx2 = super::super::simd::avx2();
        }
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
            // SAFETY: AVX2 is present (checked in `build`); `build` checked every 4-float
            // load against `row_len` and `row` is no shorter; the lengths of `out` and the
            // taps agree, checked just above.
            unsafe { self.blend_avx2(row, out) };
            true
        }
        #[cfg(not(target_arch = "x86_64"))]
        false
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn blend_avx2(&self, row: &[f32], out: &mut [u8]) {
        use std::arch::x86_64::*;
        let (n, ch) = (self.i0.len(), self.channels);
        let p = row.as_ptr();
        let mut j = 0;
        // Four pixels a step; each step stores 16 bytes, the spare ones overwritten next.
        while j + 4 <= n && j * ch + 16 <= out.len() {
            // SAFETY: j + 3 < n indexes the taps; every tap's 4-float load is inside `row`
            // (see `blend`); the 16-byte store ends inside `out` (loop condition).
            unsafe {
                let (i0, i1) = (self.i0.as_ptr().add(j), self.i1.as_ptr().add(j));
                let at = |v: *const u32, k: usize| p.add(*v.add(k) as usize);
                let a01 = _mm256_loadu2_m128(at(i0, 1), at(i0, 0));
                let b01 = _mm256_loadu2_m128(at(i1, 1), at(i1, 0));
                let a23 = _mm256_loadu2_m128(at(i0, 3), at(i0, 2));
                let b23 = _mm256_loadu2_m128(at(i1, 3), at(i1, 2));
                let w01 = _mm256_loadu_ps(self.w.as_ptr().add(4 * j));
                let w23 = _mm256_loadu_ps(self.w.as_ptr().add(4 * j + 8));
                let v01 = _mm256_add_ps(a01, _mm256_mul_ps(w01, _mm256_sub_ps(b01, a01)));
                let v23 = _mm256_add_ps(a23, _mm256_mul_ps(w23, _mm256_sub_ps(b23, a23)));
                // i16 lanes [p0 p2 | p1 p3], bytes [p0 p2 p0 p2 | p1 p3 p1 p3] (4 each).
                let s16 = _mm256_packs_epi32(_mm256_cvtps_epi32(v01), _mm256_cvtps_epi32(v23));
                let s8 = _mm256_packus_epi16(s16, s16);
                let order = _mm256_setr_epi32(0, 4, 1, 5, 0, 0, 0, 0);
                let mut px = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(s8, order));
                if ch == 3 {
                    let drop_4th =
                        _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
                    px = _mm_shuffle_epi8(px, drop_4th);
                }
                _mm_storeu_si128(out.as_mut_ptr().add(j * ch).cast(), px);
            }
            j += 4;
        }
        let pixels = self.i0.iter().zip(&self.i1).zip(self.w.chunks_exact(4));
        for (px, ((&i0, &i1), w)) in out.chunks_exact_mut(ch).zip(pixels).skip(j) {
            let (Some(a), Some(b)) = (row.get(i0 as usize..), row.get(i1 as usize..)) else {
                continue;
            };
            for ((d, a), b) in px.iter_mut().zip(a).zip(b) {
                *d = super::round_bits(a + w[0] * (b - a)) as u8;
            }
        }
    }
}
