//! Bicubic and area crops (SPEC §3, "Crops"): one separable resampler whose taps are
//! worked out once per crop and axis, then applied as a vertical pass (source rows blended
//! into one row of floats, contiguous and vectorised) and a horizontal pass (that row
//! sampled at the column taps).
//!
//! Taps are stored per output sample with a variable count, and the part of an area
//! footprint that lies outside the image is merged into one tap (the border pixel or the
//! pad value), so a hostile box a million pixels wide costs taps in proportion to the
//! image, not to the box. Bilinear crops keep their own, faster kernel in `crop.rs`.

use super::source::{Border, CropSource, PixelFormat, round_bits};
use crate::encoding::DenseShape;
use crate::encoding::dense::sample;
#[cfg(target_arch = "x86_64")]
use crate::encoding::kernels;
use crate::geometry::PixelBox;

/// The filter a crop samples the image with (`crops.interpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Two taps per axis (today's crops).
    #[default]
    Bilinear,
    /// Keys' cubic convolution with a = -0.75 (OpenCV's `INTER_CUBIC`), four taps per axis.
    Bicubic,
    /// The box filter over each output pixel's footprint where it covers more than one
    /// source pixel, bilinear where it does not (OpenCV's `INTER_AREA` when shrinking).
    Area,
}

/// A tap index that reads the constant border instead of a pixel.
const PAD: usize = usize::MAX;

/// Keys' parameter, as OpenCV's `INTER_CUBIC`.
const KEYS_A: f64 = -0.75;

/// The four Keys weights of taps `floor(u) - 1 .. floor(u) + 2` for fraction `t`; the last
/// is one minus the others, so the weights sum to one and flat areas stay flat.
fn keys_weights(t: f64) -> [f64; 4] {
    let a = KEYS_A;
    let near = |x: f64| ((a + 2.0) * x - (a + 3.0)) * x * x + 1.0;
    let far = |x: f64| ((a * x - 5.0 * a) * x + 8.0 * a) * x - 4.0 * a;
    let w0 = far(1.0 + t);
    let w1 = near(t);
    let w2 = near(1.0 - t);
    [w0, w1, w2, 1.0 - w0 - w1 - w2]
}

/// The taps of one axis of a crop: output sample `i` reads `index[start[i]..start[i + 1]]`
/// (source pixels, or [`PAD`]) with the matching weights.
#[derive(Debug, Clone, Default)]
pub(super) struct AxisTaps {
    start: Vec<usize>,
    index: Vec<usize>,
    weight: Vec<f32>,
    /// The largest index after [`Self::relative`].
    max_index: usize,
    /// The taps again with the same count `k` for every sample (short ones padded with
    /// zero weights, which add exactly nothing), when that costs little: the horizontal
    /// pass then runs without per-sample bookkeeping.
    uniform: Option<usize>,
    flat_index: Vec<usize>,
    flat_weight: Vec<f32>,
}

/// What one axis of a crop is: the region's extent, the output count, the source size.
struct Axis {
    lo: f64,
    hi: f64,
    n_out: u32,
    align_corners: bool,
    n_src: usize,
}

impl AxisTaps {
    /// The taps of `axis` for `filter`; `constant` makes taps outside the image [`PAD`]
    /// (else they read the nearest border pixel).
    fn build(&mut self, filter: Interpolation, axis: &Axis, constant: bool) {
        self.start.clear();
        self.index.clear();
        self.weight.clear();
        let footprint = (axis.hi - axis.lo) / f64::from(axis.n_out);
        for i in 0..axis.n_out {
            self.start.push(self.index.len());
            let u = sample(axis.lo, axis.hi, axis.n_out, i, axis.align_corners);
            match filter {
                Interpolation::Bicubic => self.cubic(u, axis.n_src, constant),
                Interpolation::Area if footprint > 1.0 => {
                    self.area(u, footprint, axis.n_src, constant)
                }
                _ => self.linear(u, axis.n_src, constant),
            }
        }
        self.start.push(self.index.len());
    }

    /// Pushes pixel `k` (any integer, as f64) with weight `w`, applying the border rule.
    fn push(&mut self, k: f64, w: f64, n_src: usize, constant: bool) {
        let last = (n_src - 1) as f64;
        let index = if (0.0..=last).contains(&k) {
            k as usize
        } else if constant {
            PAD
        } else if k < 0.0 {
            0
        } else {
            n_src - 1
        };
        self.index.push(index);
        self.weight.push(w as f32);
    }

    fn cubic(&mut self, u: f64, n_src: usize, constant: bool) {
        let f = u.floor();
        for (d, w) in keys_weights(u - f).into_iter().enumerate() {
            self.push(f - 1.0 + d as f64, w, n_src, constant);
        }
    }

    fn linear(&mut self, u: f64, n_src: usize, constant: bool) {
        let f = u.floor();
        let t = u - f;
        self.push(f, 1.0 - t, n_src, constant);
        self.push(f + 1.0, t, n_src, constant);
    }

    /// Source pixel `k` covers `[k - 0.5, k + 0.5]`; the footprint `[u - s/2, u + s/2]`
    /// weights each by the length it covers, over `s`. The parts before the first pixel
    /// and after the last are one tap each.
    fn area(&mut self, u: f64, s: f64, n_src: usize, constant: bool) {
        let (a, b) = (u - s / 2.0, u + s / 2.0);
        let (first, last) = (-0.5, n_src as f64 - 0.5);
        if a < first {
            self.push(-1.0, (b.min(first) - a) / s, n_src, constant);
        }
        let k0 = (a.max(first) + 0.5).floor().max(0.0);
        let k1 = (b.min(last) - 0.5).ceil().min((n_src - 1) as f64);
        let mut k = k0;
        while k <= k1 {
            let len = b.min(k + 0.5) - a.max(k - 0.5);
            if len > 0.0 {
                self.push(k, len / s, n_src, constant);
            }
            k += 1.0;
        }
        if b > last {
            self.push(n_src as f64, (b - a.max(last)) / s, n_src, constant);
        }
    }

    #[inline(always)]
    fn taps(&self, i: usize) -> impl Iterator<Item = (usize, f32)> + '_ {
        let (index, weight) = self.slices(i);
        index.iter().copied().zip(weight.iter().copied())
    }

    /// The indices and weights of output sample `i` (empty past the end).
    #[inline(always)]
    fn slices(&self, i: usize) -> (&[usize], &[f32]) {
        let (Some(&s), Some(&e)) = (self.start.get(i), self.start.get(i + 1)) else {
            return (&[], &[]);
        };
        match (self.index.get(s..e), self.weight.get(s..e)) {
            (Some(k), Some(w)) => (k, w),
            _ => (&[], &[]),
        }
    }

    /// The first and last source pixel any tap reads (none if every tap is padding).
    fn span(&self) -> Option<(usize, usize)> {
        let real = self.index.iter().copied().filter(|&k| k != PAD);
        Some((real.clone().min()?, real.max()?))
    }

    /// Indices rewritten relative to `lo`, in channel units; [`PAD`] becomes `pad_at`.
    fn relative(&mut self, lo: usize, ch: usize, pad_at: usize) {
        for k in &mut self.index {
            *k = if *k == PAD { pad_at } else { (*k - lo) * ch };
        }
        self.max_index = self.index.iter().copied().max().unwrap_or(0);
        self.flatten();
    }

    /// Fills the uniform layout when padding adds at most a few times the taps.
    fn flatten(&mut self) {
        let n = self.start.len().saturating_sub(1);
        let k = self
            .start
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0);
        self.uniform = None;
        if k == 0 || n * k > 4 * self.index.len() + 1024 {
            return;
        }
        self.flat_index.clear();
        self.flat_weight.clear();
        for w in self.start.windows(2) {
            let (Some(index), Some(weight)) =
                (self.index.get(w[0]..w[1]), self.weight.get(w[0]..w[1]))
            else {
                return;
            };
            self.flat_index.extend_from_slice(index);
            self.flat_weight.extend_from_slice(weight);
            let filler = index.first().copied().unwrap_or(0);
            for _ in index.len()..k {
                self.flat_index.push(filler);
                self.flat_weight.push(0.0);
            }
        }
        self.uniform = Some(k);
    }
}

/// Horizontally resampled source rows kept for the output rows that share them (a
/// bicubic output row reads four, an area row as many as its footprint covers).
const SLOTS: usize = 8;
const EMPTY: usize = usize::MAX;

/// Reusable scratch space of the resampler.
#[derive(Debug, Clone, Default)]
pub(super) struct ResampleScratch {
    rows: AxisTaps,
    cols: AxisTaps,
    /// One source row's columns as floats, one pixel of padding, four spare floats.
    source: Vec<f32>,
    /// `SLOTS` resampled rows of `out_len + 4` floats; `tags` says which source row each
    /// holds.
    cache: Vec<f32>,
    tags: [usize; SLOTS],
    /// The output row being summed.
    acc: Vec<f32>,
    /// The first and last source column the crop reads.
    span: (usize, usize),
}

impl CropSource<'_> {
    /// The crop of `b` on `shape` with `filter` (bicubic or area) into `out`, which the
    /// caller checked holds one crop. Horizontal pass first: each source row the crop reads
    /// is resampled to the crop's width once, then each output row sums its rows' results
    /// (contiguous, vectorised), rounds and saturates.
    #[inline(always)]
    pub(super) fn resample(
        &self,
        b: &PixelBox,
        shape: &DenseShape,
        filter: Interpolation,
        border: Border,
        out: &mut [u8],
        s: &mut ResampleScratch,
    ) {
        let pad = self.pad(border);
        let axis = |lo, hi, n_out, n_src| Axis {
            lo,
            hi,
            n_out,
            align_corners: shape.align_corners,
            n_src,
        };
        let (rows_axis, cols_axis) = (
            axis(b.y_min, b.y_max, shape.height, self.height),
            axis(b.x_min, b.x_max, shape.width, self.width),
        );
        s.rows.build(filter, &rows_axis, pad.is_some());
        s.cols.build(filter, &cols_axis, pad.is_some());
        let ch = self.format.channels();
        let (lo, hi) = s.cols.span().unwrap_or((0, 0));
        s.span = (lo, hi);
        let span = (hi - lo + 1) * ch;
        s.cols.relative(lo, ch, span);
        let pad = pad.unwrap_or(0.0);
        s.source.clear();
        s.source.resize(span + ch + 4, 0.0);
        s.source[span..span + ch].fill(pad);
        let out_len = shape.width as usize * ch;
        let stride = out_len + 4;
        s.cache.clear();
        s.cache.resize(SLOTS * stride, 0.0);
        s.tags = [EMPTY; SLOTS];
        s.acc.clear();
        s.acc.resize(out_len, 0.0);
        let row_bytes = shape.width as usize * self.format.bytes_per_pixel();
        // Out of `s` while its taps are read, so the rest of `s` can be written.
        let rows = std::mem::take(&mut s.rows);
        for (i, out_row) in out.chunks_exact_mut(row_bytes).enumerate() {
            let (index, weight) = rows.slices(i);
            for &r in index {
                let slot = r % SLOTS;
                if r != PAD && s.tags[slot] != r {
                    let h = &mut s.cache[slot * stride..(slot + 1) * stride];
                    self.load_row(r, (lo, hi), &mut s.source[..span]);
                    horizontal(ch, &s.source, &s.cols, h);
                    s.tags[slot] = r;
                }
            }
            // Four rows all held at once (bicubic inside the image): one fused pass.
            let fused = match (index, weight) {
                (&[r0, r1, r2, r3], &[w0, w1, w2, w3])
                    if self.format != PixelFormat::Mono16
                        && [r0, r1, r2, r3]
                            .iter()
                            .all(|&r| r != PAD && s.tags[r % SLOTS] == r) =>
                {
                    let row = |r: usize| &s.cache[(r % SLOTS) * stride..][..out_len];
                    let (a, b, c, d) = (row(r0), row(r1), row(r2), row(r3));
                    for (k, o) in out_row.iter_mut().enumerate().take(out_len) {
                        let v = ((w0 * a[k] + w1 * b[k]) + w2 * c[k]) + w3 * d[k];
                        *o = round_bits(v.clamp(0.0, 255.0)) as u8;
                    }
                    true
                }
                _ => false,
            };
            if !fused {
                self.sum_rows(index, weight, (pad, stride), s, out_row);
            }
        }
        s.rows = rows;
    }

    /// An output row from its taps one at a time (padding, repeated or evicted rows).
    #[inline(always)]
    fn sum_rows(
        &self,
        index: &[usize],
        weight: &[f32],
        (pad, stride): (f32, usize),
        s: &mut ResampleScratch,
        out_row: &mut [u8],
    ) {
        let out_len = s.acc.len();
        let ch = self.format.channels();
        s.acc.fill(0.0);
        for (&r, &w) in index.iter().zip(weight) {
            if r == PAD {
                s.acc.iter_mut().for_each(|a| *a += w * pad);
                continue;
            }
            let slot = r % SLOTS;
            let h = &mut s.cache[slot * stride..(slot + 1) * stride];
            if s.tags[slot] != r {
                // Only when an area footprint spans more rows than there are slots.
                let n = s.source.len().saturating_sub(ch + 4);
                if let Some(src) = s.source.get_mut(..n) {
                    let (lo, hi) = s.span;
                    self.load_row(r, (lo, hi), src);
                }
                horizontal(ch, &s.source, &s.cols, h);
                s.tags[slot] = r;
            }
            for (a, v) in s.acc.iter_mut().zip(&h[..out_len]) {
                *a += w * v;
            }
        }
        self.write_row(&s.acc, out_row);
    }

    /// Source row `r`'s columns `lo..=hi` as floats, one per channel.
    #[inline(always)]
    fn load_row(&self, r: usize, (lo, hi): (usize, usize), dst: &mut [f32]) {
        let bpp = self.format.bytes_per_pixel();
        let Some(src) = self
            .data
            .get(r * self.step..)
            .and_then(|row| row.get(lo * bpp..(hi + 1) * bpp))
        else {
            return; // unreachable after CropSource::new's checks
        };
        if self.format == PixelFormat::Mono16 {
            let be = self.big_endian;
            for (d, p) in dst.iter_mut().zip(src.chunks_exact(2)) {
                *d = f32::from(if be {
                    u16::from_be_bytes([p[0], p[1]])
                } else {
                    u16::from_le_bytes([p[0], p[1]])
                });
            }
        } else {
            for (d, v) in dst.iter_mut().zip(src) {
                *d = f32::from(*v);
            }
        }
    }

    /// One summed output row, rounded to nearest even and saturated, as pixels.
    #[inline(always)]
    fn write_row(&self, acc: &[f32], out_row: &mut [u8]) {
        if self.format == PixelFormat::Mono16 {
            for (px, v) in out_row.chunks_exact_mut(2).zip(acc) {
                let v = round_bits(v.clamp(0.0, 65535.0)) as u16;
                px.copy_from_slice(&if self.big_endian {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                });
            }
        } else {
            for (o, v) in out_row.iter_mut().zip(acc) {
                *o = round_bits(v.clamp(0.0, 255.0)) as u8;
            }
        }
    }
}

/// A source row (floats, padding pixel at its end) sampled at the column taps into `out`
/// (`width * ch` floats and four spare).
#[inline(always)]
fn horizontal(ch: usize, row: &[f32], cols: &AxisTaps, out: &mut [f32]) {
    match ch {
        3 => horizontal_x4::<3>(row, cols, out),
        4 => horizontal_x4::<4>(row, cols, out),
        _ => horizontal_scalar::<1>(row, cols, out),
    }
}

/// The horizontal pass, one channel at a time (any layout of taps).
#[inline(always)]
fn horizontal_scalar<const C: usize>(row: &[f32], cols: &AxisTaps, out: &mut [f32]) {
    let pixels = cols.start.len().saturating_sub(1);
    for (j, px) in out.chunks_exact_mut(C).enumerate().take(pixels) {
        let mut acc = [0.0f32; C];
        for (k, w) in cols.taps(j) {
            let Some(p) = row.get(k..k + C) else { continue };
            for c in 0..C {
                acc[c] += w * p[c];
            }
        }
        px.copy_from_slice(&acc);
    }
}

/// The horizontal pass for 3- and 4-channel pixels: one pixel's channels as one 4-lane
/// vector (SSE2, part of every x86-64), four pixels at a time over the uniform taps so four
/// independent sums hide the adds' latency. Each pixel's sum runs in the same order as in
/// [`horizontal_scalar`] (a padded tap adds an exact zero), so both give the same floats.
#[inline(always)]
fn horizontal_x4<const C: usize>(row: &[f32], cols: &AxisTaps, out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        let pixels = cols.start.len().saturating_sub(1);
        let Some(k) = cols.uniform else {
            return horizontal_scalar::<C>(row, cols, out);
        };
        // Every 4-float load lies inside the row (it carries four spare floats past the
        // last index `relative` gives) and every 4-float store inside `out` (four spare):
        // true by construction, checked here once per row rather than per tap.
        if cols.max_index + 4 > row.len()
            || cols.flat_index.len() < pixels * k
            || cols.flat_weight.len() < pixels * k
            || pixels * C + 4 > out.len()
        {
            return horizontal_scalar::<C>(row, cols, out);
        }
        let taps = (&cols.flat_index[..], &cols.flat_weight[..], k);
        // SAFETY: the kernel's contract, checked just above.
        unsafe { kernels::sse2::weighted_sums::<C>(row, taps, pixels, out) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    horizontal_scalar::<C>(row, cols, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(lo: f64, hi: f64, n_out: u32, n_src: usize) -> Axis {
        Axis {
            lo,
            hi,
            n_out,
            align_corners: false,
            n_src,
        }
    }

    fn weights_sum_to_one(t: &AxisTaps, n: usize) {
        for i in 0..n {
            let s: f32 = t.taps(i).map(|(_, w)| w).sum();
            assert!((s - 1.0).abs() < 1e-6, "sample {i}: {s}");
        }
    }

    #[test]
    fn the_vector_horizontal_pass_gives_the_scalar_bytes() {
        let row: Vec<f32> = (0..400).map(|i| ((i * 37) % 301) as f32 - 20.0).collect();
        for filter in [Interpolation::Bicubic, Interpolation::Area] {
            for (lo, hi, n) in [(-3.0, 95.0, 33), (2.5, 40.0, 7), (-50.0, 150.0, 13)] {
                let mut cols = AxisTaps::default();
                cols.build(filter, &axis(lo, hi, n, 96), true);
                let pad_at = 96 * 3;
                cols.relative(0, 3, pad_at);
                let (mut a, mut b) = (
                    vec![0f32; n as usize * 3 + 4],
                    vec![0f32; n as usize * 3 + 4],
                );
                horizontal_x4::<3>(&row, &cols, &mut a);
                horizontal_scalar::<3>(&row, &cols, &mut b);
                a.truncate(n as usize * 3);
                b.truncate(n as usize * 3);
                assert_eq!(a, b, "{filter:?} {lo}..{hi} x{n}");
                assert!(cols.uniform.is_some());
            }
        }
    }

    #[test]
    fn keys_weights_interpolate_and_sum_to_one() {
        assert_eq!(keys_weights(0.0), [0.0, 1.0, 0.0, 0.0]);
        let w = keys_weights(0.5);
        // Keys at distances 1.5 and 0.5 with a = -0.75: -0.09375 and 0.59375.
        assert!((w[0] + 0.09375).abs() < 1e-12 && (w[1] - 0.59375).abs() < 1e-12);
        assert!((w[0] - w[3]).abs() < 1e-12 && (w[1] - w[2]).abs() < 1e-12);
    }

    #[test]
    fn area_taps_cover_the_footprint_and_merge_the_outside() {
        let mut t = AxisTaps::default();
        // 10 source pixels, the region [-0.5, 9.5] to 4 outputs: footprint 2.5.
        t.build(Interpolation::Area, &axis(-0.5, 9.5, 4, 10), false);
        weights_sum_to_one(&t, 4);
        let first: Vec<_> = t.taps(0).collect();
        assert_eq!(first, vec![(0, 0.4), (1, 0.4), (2, 0.2)]);
        // A region a million pixels wide: two outside taps and the image's pixels at most.
        t.build(Interpolation::Area, &axis(-5e5, 5e5, 3, 10), true);
        weights_sum_to_one(&t, 3);
        assert!(t.index.len() <= 3 * 2 + 10, "{}", t.index.len());
        assert!(t.taps(0).all(|(k, _)| k == PAD));
    }

    #[test]
    fn bicubic_taps_replicate_or_pad_outside() {
        let mut t = AxisTaps::default();
        t.build(Interpolation::Bicubic, &axis(-1.0, 1.0, 2, 5), false);
        let idx: Vec<_> = t.taps(0).map(|(k, _)| k).collect();
        assert_eq!(idx, vec![0, 0, 0, 1]); // u = -0.5: taps -2, -1, 0, 1
        t.build(Interpolation::Bicubic, &axis(-1.0, 1.0, 2, 5), true);
        let idx: Vec<_> = t.taps(0).map(|(k, _)| k).collect();
        assert_eq!(idx, vec![PAD, PAD, 0, 1]);
        weights_sum_to_one(&t, 2);
    }
}
