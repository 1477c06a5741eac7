//! SSE2 kernels (part of every x86-64 CPU, so no `Isa` is needed to run them).

use std::arch::x86_64::*;

/// The x gather of a 3- or 4-channel 8-bit row whose taps' two pixels are adjacent: for
/// each output pixel `j`, the 8 bytes at `offsets[j]` hold both pixels; each is widened to
/// four floats, blended as `a + w (b - a)` and stored as four floats at `dst[j * C..]` (for
/// 3 channels the next pixel overwrites the spare one).
///
/// # Safety
/// Every `offsets[j] + 8 <= src.len()`, `weights.len() >= offsets.len()`, and
/// `dst.len() >= offsets.len() * C + 4 - C`.
#[inline(always)]
pub unsafe fn gather_adjacent<const C: usize>(
    src: &[u8],
    offsets: &[u32],
    weights: &[f32],
    dst: &mut [f32],
) {
    for (j, (&o, &w)) in offsets.iter().zip(weights).enumerate() {
        // SAFETY: the 8-byte load ends inside `src` and the 4-float store inside `dst`
        // (this function's contract); SSE2 is part of the x86-64 baseline.
        unsafe {
            let zero = _mm_setzero_si128();
            let bytes = _mm_loadl_epi64(src.as_ptr().add(o as usize).cast());
            let words = _mm_unpacklo_epi8(bytes, zero);
            let a = _mm_cvtepi32_ps(_mm_unpacklo_epi16(words, zero));
            let b = if C == 3 {
                _mm_srli_si128::<6>(words)
            } else {
                _mm_srli_si128::<8>(words)
            };
            let b = _mm_cvtepi32_ps(_mm_unpacklo_epi16(b, zero));
            let v = _mm_add_ps(a, _mm_mul_ps(_mm_set1_ps(w), _mm_sub_ps(b, a)));
            _mm_storeu_ps(dst.as_mut_ptr().add(j * C), v);
        }
    }
}

/// Asks for the cache lines of `bytes` ahead of use (a hint: no effect on results).
#[inline(always)]
pub fn prefetch(bytes: &[u8]) {
    for line in bytes.chunks(64) {
        // SAFETY: a prefetch of an address inside a live slice; SSE is part of the x86-64
        // baseline.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(line.as_ptr().cast()) };
    }
}
