//! SSE2 kernels (part of every x86-64 CPU, so no `Isa` is needed to run them).

use std::arch::x86_64::*;

use crate::encoding::crop::Tap;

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

/// The horizontal bilinear pass of a 3- or 4-channel 8-bit row: one pixel's channels as one
/// 4-lane vector, `a + w (b - a)` rounded to nearest even and saturated to 0..=255 (the bytes
/// of the scalar pass). A tap whose 4-float loads would leave `row` is skipped (the caller's
/// row carries four spare floats, so none is).
#[inline(always)]
pub fn blend_taps<const C: usize>(row: &[f32], taps: &[Tap], out: &mut [u8]) {
    let n = out.len();
    for (j, t) in taps.iter().enumerate().take(n / C) {
        if t.i0.max(t.i1) + 4 > row.len() {
            continue; // cannot happen: the row carries four spare floats
        }
        // SAFETY: both 4-float loads are inside `row`, checked just above; SSE2 is part
        // of the x86-64 baseline.
        let bytes = unsafe {
            let a = _mm_loadu_ps(row.as_ptr().add(t.i0));
            let b = _mm_loadu_ps(row.as_ptr().add(t.i1));
            let v = _mm_add_ps(a, _mm_mul_ps(_mm_set1_ps(t.w), _mm_sub_ps(b, a)));
            let i = _mm_cvtps_epi32(v);
            let p = _mm_packus_epi16(_mm_packs_epi32(i, i), _mm_setzero_si128());
            _mm_cvtsi128_si32(p).to_le_bytes()
        };
        // A whole 4-byte store where it fits (the next pixel overwrites the spare byte).
        let at = j * C;
        match out.get_mut(at..at + 4) {
            Some(dst) => dst.copy_from_slice(&bytes),
            None => out[at..at + C].copy_from_slice(&bytes[..C]),
        }
    }
}

/// The horizontal pass of resampled crops for 3- and 4-channel pixels: pixel `j`'s value is
/// the sum over its `k` taps `t` of `weight[j k + t] * row[index[j k + t]..][..4]`, one pixel's
/// channels as one 4-lane vector, four pixels at a time so four independent sums hide the
/// adds' latency; each sum runs in tap order, as the scalar pass adds them. Pixel `j` is
/// stored as 4 floats at `out[j C..]` (the next pixel overwrites the spare one).
///
/// # Safety
/// `index.len()` and `weight.len()` are at least `pixels * k`; every `index[i] + 4` is at
/// most `row.len()`; `pixels * C + 4 <= out.len()`.
#[inline(always)]
pub unsafe fn weighted_sums<const C: usize>(
    row: &[f32],
    (index, weight, k): (&[usize], &[f32], usize),
    pixels: usize,
    out: &mut [f32],
) {
    let (base, idx, wts) = (row.as_ptr(), index.as_ptr(), weight.as_ptr());
    let dst = out.as_mut_ptr();
    // SAFETY (closures and loops): tap t of pixel j is at j * k + t < pixels * k, inside
    // both flat vectors; loads and stores are inside `row` and `out` (checked above);
    // SSE2 is part of the x86-64 baseline.
    let tap = |j: usize, t: usize| unsafe {
        let at = j * k + t;
        _mm_mul_ps(
            _mm_set1_ps(*wts.add(at)),
            _mm_loadu_ps(base.add(*idx.add(at))),
        )
    };
    // Pixel j's four lanes; the next pixel overwrites the spare one.
    let store = |j: usize, v: __m128| unsafe { _mm_storeu_ps(dst.add(j * C), v) };
    let mut j = 0;
    while j + 4 <= pixels {
        let mut acc = unsafe { [_mm_setzero_ps(); 4] };
        for t in 0..k {
            for (q, a) in acc.iter_mut().enumerate() {
                *a = unsafe { _mm_add_ps(*a, tap(j + q, t)) };
            }
        }
        for (q, a) in acc.into_iter().enumerate() {
            store(j + q, a);
        }
        j += 4;
    }
    for j in j..pixels {
        let mut a = unsafe { _mm_setzero_ps() };
        for t in 0..k {
            a = unsafe { _mm_add_ps(a, tap(j, t)) };
        }
        store(j, a);
    }
}
