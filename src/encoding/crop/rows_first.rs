//! Bilinear crops that blend along x first: each source row the crop reads is sampled at
//! the crop's columns once, then every crop row blends two of those rows.
//!
//! The other order (`crop.rs`: blend two source rows over the box's whole width, then
//! sample that) does the x work once per crop row and the y work over the box's width.
//! When the crop has more rows than the box has source rows (it enlarges along y, as most
//! detection boxes do at 224 x 224) or the box is wider than the crop, blending along x
//! first does less of both: each source row is gathered once and reused by the crop rows
//! between it and the next, and the y pass runs over the crop's width, contiguous, straight
//! into the output bytes. [`rows_first_pays`] picks the order per crop from the work each
//! needs. Both orders are the same separable bilinear in f32 (`a + w (b - a)`, no FMA,
//! rounded to nearest even), within a few 1e-5 of a level of each other and of the exact
//! value; the order is a function of the box and the crop, so output stays deterministic.

use super::source::{CropSource, PixelFormat, Tap, round_bits};
use crate::encoding::DenseShape;
use crate::encoding::dense::sample;
#[cfg(target_arch = "x86_64")]
use crate::encoding::kernels;
use crate::geometry::PixelBox;

/// Two source rows already blended along x, tagged with the source row each holds.
#[derive(Debug, Clone, Default)]
pub(super) struct RowCache {
    rows: [Vec<f32>; 2],
    tags: [Option<usize>; 2],
    /// The y taps of the crop's rows.
    y_taps: Vec<Tap>,
    x_taps: XTaps,
}

/// The column taps as the vector gather reads them: per crop column the byte offset of its
/// first pixel and its weight.
#[derive(Debug, Clone, Default)]
struct XTaps {
    offset: Vec<u32>,
    weight: Vec<f32>,
    max_offset: usize,
    /// Every tap's second pixel follows its first, or its weight is zero.
    adjacent: bool,
}

impl XTaps {
    fn build(&mut self, taps: &[Tap], channels: usize) {
        self.offset.clear();
        self.weight.clear();
        self.max_offset = 0;
        self.adjacent = taps.iter().all(|t| {
            (t.i1 == t.i0 + channels || (t.i1 == t.i0 && t.w == 0.0)) && t.i0 <= u32::MAX as usize
        });
        if !self.adjacent {
            return;
        }
        self.offset.extend(taps.iter().map(|t| t.i0 as u32));
        self.weight.extend(taps.iter().map(|t| t.w));
        self.max_offset = taps.iter().map(|t| t.i0).max().unwrap_or(0);
    }
}

/// Relative cost of a channel in each pass, in units of 0.15 ns, from the 32 bench crops of
/// 224 x 224 rgb8 (AMD EPYC, 2026-12-16, each pass timed by skipping the other): a y blend
/// of source bytes (0.45 ns), an x gather into floats (0.6), a y blend of two float rows into
/// bytes (0.29), and the other order's x gather into bytes (0.63). On seven box shapes from
/// 50 x 50 to 100 x 1000 the order they pick was the faster one.
const Y_FROM_SOURCE: usize = 3;
const X_GATHER_ROWS: usize = 4;
const Y_FROM_ROWS: usize = 2;
const X_GATHER_OUT: usize = 4;

/// Whether blending along x first costs less: it gathers `rows` source rows at the crop's
/// columns and blends the crop's rows over its width, where the other order blends every
/// crop row over the box's `span` (channels) and then gathers it.
pub(super) fn rows_first_pays(
    shape: &DenseShape,
    channels: usize,
    span: usize,
    rows: usize,
) -> bool {
    let (h, w) = (shape.height as usize, shape.width as usize * channels);
    let rows_first = (rows.saturating_mul(w).saturating_mul(X_GATHER_ROWS))
        .saturating_add(h.saturating_mul(w).saturating_mul(Y_FROM_ROWS));
    let columns_first = h.saturating_mul(
        (span.saturating_mul(Y_FROM_SOURCE)).saturating_add(w.saturating_mul(X_GATHER_OUT)),
    );
    rows_first < columns_first
}

impl RowCache {
    /// Fills the crop rows' y taps and returns how many distinct source rows they read.
    pub(super) fn plan_rows(&mut self, b: &PixelBox, shape: &DenseShape, height: usize) -> usize {
        let hm = (height - 1) as f64;
        self.y_taps.clear();
        self.y_taps.extend((0..shape.height).map(|i| {
            let y = sample(b.y_min, b.y_max, shape.height, i, shape.align_corners);
            Tap::new(y, hm)
        }));
        // Taps never move up as the crop row moves down: count each new row once. (A box
        // with y_min > y_max would be miscounted, which only sways the order chosen.)
        let mut last = None;
        let mut rows = 0;
        for t in &self.y_taps {
            for r in [t.i0, t.i1] {
                if last.is_none_or(|l| r > l) {
                    rows += 1;
                    last = Some(r);
                }
            }
        }
        rows
    }
}

impl CropSource<'_> {
    /// The bilinear crop along x first, with the border replicated. `taps` are the crop's
    /// column taps relative to source column `lo` (in channels), as `column_taps` makes
    /// them; `cache.plan_rows` has run for this crop. The caller checked `out`'s length.
    #[inline(always)]
    pub(super) fn bilinear_rows_first(
        &self,
        shape: &DenseShape,
        (taps, lo): (&[Tap], usize),
        out: &mut [u8],
        cache: &mut RowCache,
    ) {
        let RowCache {
            rows,
            tags,
            y_taps,
            x_taps,
        } = cache;
        let ch = self.format.channels();
        x_taps.build(taps, ch);
        let width = shape.width as usize * ch;
        // One spare float: a 3-channel pixel is stored as four.
        for r in rows.iter_mut() {
            r.resize(width + 1, 0.0);
        }
        *tags = [None; 2];
        let row_bytes = shape.width as usize * self.format.bytes_per_pixel();
        for (t, out_row) in y_taps.iter().zip(out.chunks_exact_mut(row_bytes)) {
            let x = (taps, &*x_taps, lo);
            let k0 = self.cached_row(t.i0, None, x, rows, tags);
            let k1 = self.cached_row(t.i1, Some(k0), x, rows, tags);
            let (h0, h1) = (&rows[k0][..width], &rows[k1][..width]);
            self.blend_rows_into(h0, h1, t.w, out_row);
        }
    }

    /// The cache slot holding source row `r` blended along x, blending it into the slot
    /// other than `keep` if no slot holds it.
    #[inline(always)]
    fn cached_row(
        &self,
        r: usize,
        keep: Option<usize>,
        taps: (&[Tap], &XTaps, usize),
        rows: &mut [Vec<f32>; 2],
        tags: &mut [Option<usize>; 2],
    ) -> usize {
        if let Some(k) = tags.iter().position(|t| *t == Some(r)) {
            return k;
        }
        let k = if keep == Some(0) { 1 } else { 0 };
        self.blend_source_row(r, taps, &mut rows[k]);
        tags[k] = Some(r);
        k
    }

    /// Source row `r` sampled at the column taps (relative to column `lo`), one float per
    /// channel, into `dst`.
    #[inline(always)]
    fn blend_source_row(&self, r: usize, (taps, x, lo): (&[Tap], &XTaps, usize), dst: &mut [f32]) {
        let bpp = self.format.bytes_per_pixel();
        // To the end of the image: the 4-byte loads of 3-channel pixels read one byte past
        // the pixel (ignored).
        let Some(src) = self.data.get(r * self.step + lo * bpp..) else {
            return; // unreachable after CropSource::new's checks
        };
        // The row two below is read next but one: ask for it now (the hardware prefetcher
        // follows a row, not the jump to the next one).
        let span = (x.max_offset + 2 * bpp).min(src.len());
        prefetch(src.get(2 * self.step..).and_then(|s| s.get(..span)));
        match self.format {
            PixelFormat::Mono8 => gather_scalar::<1>(src, taps, dst),
            PixelFormat::Rgb8 | PixelFormat::Bgr8 => gather_x4::<3>(src, taps, x, dst),
            PixelFormat::Rgba8 | PixelFormat::Bgra8 => gather_x4::<4>(src, taps, x, dst),
            PixelFormat::Mono16 => {
                let be = self.big_endian;
                let px = |i: usize| {
                    let p = [src[2 * i], src[2 * i + 1]];
                    f32::from(if be {
                        u16::from_be_bytes(p)
                    } else {
                        u16::from_le_bytes(p)
                    })
                };
                for (d, t) in dst.iter_mut().zip(taps) {
                    if 2 * t.i0.max(t.i1) + 1 >= src.len() {
                        continue; // unreachable: the taps lie inside the row
                    }
                    let (a, b) = (px(t.i0), px(t.i1));
                    *d = a + t.w * (b - a);
                }
            }
        }
    }

    /// Two rows blended along x, blended along y with weight `w` into one output row.
    #[inline(always)]
    fn blend_rows_into(&self, h0: &[f32], h1: &[f32], w: f32, out_row: &mut [u8]) {
        if self.format == PixelFormat::Mono16 {
            let be = self.big_endian;
            for ((px, a), b) in out_row.chunks_exact_mut(2).zip(h0).zip(h1) {
                let v = round_bits(a + w * (b - a)) as u16;
                px.copy_from_slice(&if be { v.to_be_bytes() } else { v.to_le_bytes() });
            }
        } else {
            // Inputs are 0..=255 and the weight in [0, 1]: the blend stays in range.
            for ((d, a), b) in out_row.iter_mut().zip(h0).zip(h1) {
                *d = round_bits(a + w * (b - a)) as u8;
            }
        }
    }
}

/// The x gather of an 8-bit row with `C` channels, one pixel at a time.
#[inline(always)]
fn gather_scalar<const C: usize>(src: &[u8], taps: &[Tap], dst: &mut [f32]) {
    for (px, t) in dst.chunks_exact_mut(C).zip(taps) {
        let (Some(a), Some(b)) = (src.get(t.i0..t.i0 + C), src.get(t.i1..t.i1 + C)) else {
            continue; // unreachable: the taps lie inside the row
        };
        for c in 0..C {
            let (a, b) = (f32::from(a[c]), f32::from(b[c]));
            px[c] = a + t.w * (b - a);
        }
    }
}

/// The x gather of a 3- or 4-channel 8-bit row. A tap's two pixels are adjacent (or its
/// weight is zero, at the last column, where the second pixel does not count), so one
/// 8-byte load holds both; each is widened to four floats (SSE2, part of every x86-64),
/// blended and stored as four floats (for 3 channels the next pixel overwrites the spare
/// one). The same arithmetic as [`gather_scalar`], which takes a row whose loads would
/// leave the image. Hand-written: the compiler does not vectorise a gather of 3-byte pixels.
#[inline(always)]
fn gather_x4<const C: usize>(src: &[u8], taps: &[Tap], x: &XTaps, dst: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if x.adjacent && src.len() >= x.max_offset + 8 && dst.len() >= x.offset.len() * C + 4 - C {
        // SAFETY: every load ends inside `src` (each offset <= max_offset, checked above),
        // the stores inside `dst` (checked above); offset and weight have one entry a tap.
        unsafe { kernels::sse2::gather_adjacent::<C>(src, &x.offset, &x.weight, dst) };
        return;
    }
    gather_scalar::<C>(src, taps, dst);
}

/// Asks for the cache lines of `bytes` ahead of use (a hint: no effect on results).
#[inline(always)]
fn prefetch(bytes: Option<&[u8]>) {
    #[cfg(target_arch = "x86_64")]
    if let Some(bytes) = bytes {
        kernels::sse2::prefetch(bytes);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = bytes;
}

#[cfg(test)]
mod tests {
    use super::super::{CropScratch, CropSource};
    use super::{Tap, gather_scalar, gather_x4, rows_first_pays};
    use crate::encoding::dense::sample;
    use crate::encoding::{DenseLayout, DenseShape};
    use crate::geometry::PixelBox;
    use crate::msgs::sensor_msgs::Image;

    /// A small deterministic generator (the tests need no statistical quality).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn image(enc: &str, bpp: usize, (w, h): (usize, usize), be: bool, rng: &mut Lcg) -> Image {
        // Row padding of 3 bytes, and no padding after the last row: the vector loads must
        // stay inside the data.
        let step = w * bpp + 3;
        let len = (h - 1) * step + w * bpp;
        Image {
            width: w as u32,
            height: h as u32,
            encoding: enc.into(),
            step: step as u32,
            is_bigendian: u8::from(be),
            data: (0..len).map(|_| (rng.next() * 256.0) as u8).collect(),
            ..Image::default()
        }
    }

    /// Bilinear at `(u, v)` in f64 with the border replicated, written here.
    fn bilinear_f64(
        px: &dyn Fn(usize, usize) -> f64,
        (w, h): (usize, usize),
        u: f64,
        v: f64,
    ) -> f64 {
        let axis = |t: f64, n: usize| {
            let t = t.clamp(0.0, (n - 1) as f64);
            let i0 = t.floor() as usize;
            (i0, (i0 + 1).min(n - 1), t - t.floor())
        };
        let ((x0, x1, wx), (y0, y1, wy)) = (axis(u, w), axis(v, h));
        let row = |y| px(x0, y) * (1.0 - wx) + px(x1, y) * wx;
        row(y0) * (1.0 - wy) + row(y1) * wy
    }

    /// The crop of `b` along x first and along y first.
    fn both_orders(src: &CropSource, b: &PixelBox, shape: &DenseShape) -> [Vec<u8>; 2] {
        let mut scratch = CropScratch::default();
        let (lo, hi) = src.column_taps(b, shape, false, &mut scratch.taps);
        scratch.rows_first.plan_rows(b, shape, src.height);
        let mut rows = vec![0u8; src.crop_len(shape)];
        let taps = scratch.taps.clone();
        src.bilinear_rows_first(shape, (&taps, lo), &mut rows, &mut scratch.rows_first);
        let mut columns = vec![0u8; src.crop_len(shape)];
        src.bilinear_columns_first(b, shape, None, (lo, hi), &mut columns, &mut scratch);
        [rows, columns]
    }

    #[test]
    fn both_orders_match_an_f64_bilinear_in_every_format() {
        let mut rng = Lcg(7);
        let formats = [
            ("mono8", 1, 1, false),
            ("rgb8", 3, 3, false),
            ("bgra8", 4, 4, false),
            ("mono16", 1, 2, false),
            ("mono16", 1, 2, true),
        ];
        let mut checked = 0;
        for (enc, ch, bpp, be) in formats {
            for size in [(1, 1), (1, 9), (9, 1), (37, 23), (64, 48)] {
                let img = image(enc, bpp, size, be, &mut rng);
                let src = CropSource::new(&img).expect("croppable");
                let (w, h) = size;
                for case in 0..12 {
                    // Boxes from a fraction of a pixel to wider than the image, some
                    // reaching outside it; crops that enlarge and shrink.
                    let (bw, bh) = (
                        rng.next() * 1.4 * w as f64 + 0.2,
                        rng.next() * 1.4 * h as f64 + 0.2,
                    );
                    let (x0, y0) = (
                        rng.next() * w as f64 - bw * 0.2,
                        rng.next() * h as f64 - bh * 0.2,
                    );
                    let b = PixelBox::from_corners(x0, y0, x0 + bw, y0 + bh);
                    let shape = DenseShape {
                        height: 1 + (rng.next() * 40.0) as u32,
                        width: 1 + (rng.next() * 40.0) as u32,
                        align_corners: case % 2 == 0,
                        layout: DenseLayout::Chw,
                    };
                    let value = |c: usize| {
                        let data = &img.data;
                        move |x: usize, y: usize| {
                            let at = y * img.step as usize + x * bpp;
                            f64::from(match (bpp, be) {
                                (2, false) => u16::from_le_bytes([data[at], data[at + 1]]),
                                (2, true) => u16::from_be_bytes([data[at], data[at + 1]]),
                                _ => u16::from(data[at + c]),
                            })
                        }
                    };
                    let crops = both_orders(&src, &b, &shape);
                    for (order, out) in crops.iter().enumerate() {
                        for i in 0..shape.height {
                            for j in 0..shape.width {
                                let u =
                                    sample(b.x_min, b.x_max, shape.width, j, shape.align_corners);
                                let v =
                                    sample(b.y_min, b.y_max, shape.height, i, shape.align_corners);
                                for c in 0..ch {
                                    let px = value(c);
                                    let want = bilinear_f64(&px, size, u, v);
                                    let at = (i * shape.width + j) as usize * bpp;
                                    let got = f64::from(match (bpp, be) {
                                        (2, false) => u16::from_le_bytes([out[at], out[at + 1]]),
                                        (2, true) => u16::from_be_bytes([out[at], out[at + 1]]),
                                        _ => u16::from(out[at + c]),
                                    });
                                    let tol = if bpp == 2 { 0.5 + 0.05 } else { 0.5 + 1e-3 };
                                    assert!(
                                        (got - want).abs() <= tol,
                                        "{enc} {size:?} order {order} {b:?} {shape:?} ({i},{j}) c{c}: {got} vs {want}"
                                    );
                                    checked += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 50_000, "{checked}");
    }

    #[test]
    fn hostile_boxes_crop_the_same_in_both_orders() {
        let mut rng = Lcg(5);
        let img = image("rgb8", 3, (17, 11), false, &mut rng);
        let src = CropSource::new(&img).expect("croppable");
        let shape = DenseShape {
            height: 6,
            width: 5,
            align_corners: false,
            layout: DenseLayout::Chw,
        };
        let (big, nan) = (1e300, f64::NAN);
        let boxes = [
            PixelBox::from_corners(-big, -big, big, big),
            PixelBox::from_corners(big, big, big, big),
            PixelBox::from_corners(-big, -big, -big, -big),
            PixelBox::from_corners(nan, nan, nan, nan),
            PixelBox::from_corners(nan, 2.0, 5.0, nan),
        ];
        for b in &boxes {
            // Every tap clamps onto a border pixel with weight zero (NaN reads pixel 0):
            // both orders copy pixels exactly.
            let [rows, columns] = both_orders(&src, b, &shape);
            assert_eq!(rows, columns, "{b:?}");
        }
    }

    #[test]
    fn the_vector_gather_gives_the_scalar_bytes() {
        let mut rng = Lcg(11);
        for ch in [3usize, 4] {
            let width = 50;
            let src: Vec<u8> = (0..width * ch + 8)
                .map(|_| (rng.next() * 256.0) as u8)
                .collect();
            // Taps as `column_taps` makes them: adjacent pixels, the last column clamped
            // with a zero weight.
            let mut taps: Vec<Tap> = (0..40)
                .map(|j| {
                    let x = (j as f64 * 1.23 + rng.next()).min((width - 1) as f64);
                    Tap::new(x, (width - 1) as f64)
                })
                .collect();
            taps.push(Tap::new(1e9, (width - 1) as f64));
            for t in &mut taps {
                t.i0 *= ch;
                t.i1 *= ch;
            }
            let mut x = super::XTaps::default();
            x.build(&taps, ch);
            assert!(x.adjacent);
            let (mut vector, mut scalar) = (
                vec![0f32; taps.len() * ch + 1],
                vec![0f32; taps.len() * ch + 1],
            );
            match ch {
                3 => gather_x4::<3>(&src, &taps, &x, &mut vector),
                _ => gather_x4::<4>(&src, &taps, &x, &mut vector),
            }
            match ch {
                3 => gather_scalar::<3>(&src, &taps, &mut scalar),
                _ => gather_scalar::<4>(&src, &taps, &mut scalar),
            }
            let n = taps.len() * ch;
            let bits = |v: &[f32]| v[..n].iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&vector), bits(&scalar), "{ch} channels");
        }
    }

    #[test]
    fn the_cheaper_order_is_chosen() {
        let shape = DenseShape {
            height: 224,
            width: 224,
            align_corners: false,
            layout: DenseLayout::Chw,
        };
        // A 300 x 180 box read along x first gathers 181 rows; along y first it blends
        // 224 rows of 301 pixels and gathers 224 rows.
        assert!(rows_first_pays(&shape, 3, 301 * 3, 181));
        // A 100 x 1000 box: 448 rows to gather, each blend along y only 101 pixels wide.
        assert!(!rows_first_pays(&shape, 3, 101 * 3, 448));
        // Sizes that would overflow saturate instead (and then keep the other order).
        assert!(!rows_first_pays(&shape, 3, usize::MAX, usize::MAX));
    }
}
