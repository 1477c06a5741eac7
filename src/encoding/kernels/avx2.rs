//! AVX2 kernels; callers hold an `Isa` that has AVX2.

use std::arch::x86_64::*;

/// The horizontal bilinear pass of a 3- or 4-channel row, four output pixels a step: pixel
/// `j` blends the 4 floats at `row[i0[j]..]` and `row[i1[j]..]` with weight `w[4 j]`
/// (repeated over the pixel's four lanes) and stores `ch` bytes at `out[j * ch..]`. Two
/// pixels share a 256-bit vector and four are packed to bytes together; the arithmetic is
/// the scalar pass's (`a + w (b - a)`, no FMA, rounded to nearest even). Returns how many
/// pixels it wrote (a multiple of 4); the caller blends the rest.
///
/// # Safety
/// The CPU has AVX2; `i0.len() == i1.len()`, `w.len() == 4 * i0.len()`; every
/// `i0[j] + 4` and `i1[j] + 4` is at most `row.len()`; `ch` is 3 or 4.
#[target_feature(enable = "avx2")]
pub unsafe fn blend_pixel_taps(
    i0: &[u32],
    i1: &[u32],
    w: &[f32],
    ch: usize,
    row: &[f32],
    out: &mut [u8],
) -> usize {
    let n = i0.len().min(i1.len()).min(w.len() / 4);
    let p = row.as_ptr();
    let mut j = 0;
    // Each step stores 16 bytes, the spare ones overwritten by the next.
    while j + 4 <= n && j * ch + 16 <= out.len() {
        // SAFETY: j + 3 < n indexes the taps and 4 j + 15 < w.len(); every tap's 4-float
        // load is inside `row` (contract); the 16-byte store ends inside `out` (loop
        // condition).
        unsafe {
            let (a0, a1) = (i0.as_ptr().add(j), i1.as_ptr().add(j));
            let at = |v: *const u32, k: usize| p.add(*v.add(k) as usize);
            let lo0 = _mm256_loadu2_m128(at(a0, 1), at(a0, 0));
            let hi0 = _mm256_loadu2_m128(at(a1, 1), at(a1, 0));
            let lo1 = _mm256_loadu2_m128(at(a0, 3), at(a0, 2));
            let hi1 = _mm256_loadu2_m128(at(a1, 3), at(a1, 2));
            let w01 = _mm256_loadu_ps(w.as_ptr().add(4 * j));
            let w23 = _mm256_loadu_ps(w.as_ptr().add(4 * j + 8));
            let v01 = _mm256_add_ps(lo0, _mm256_mul_ps(w01, _mm256_sub_ps(hi0, lo0)));
            let v23 = _mm256_add_ps(lo1, _mm256_mul_ps(w23, _mm256_sub_ps(hi1, lo1)));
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
    j
}
