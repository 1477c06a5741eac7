//! Dense encodings: an `H x W` grid of samples over a box (SPEC §3).
//!
//! Where a channel depends on the column only (or the row only) — every channel of a pinhole
//! camera, and the image-location and Cam-Conv baselines always — it is computed once per
//! column (row) and then broadcast, which turns most of the work into memory writes. Other
//! cameras are sampled point by point, with Newton's method seeded from the model's table.

use super::outcome::check_len;
use super::sinusoids::{SinCos, inv_sqrt, ladder};
use super::sparse::image_coord;
use super::{DenseLayout, EncodeStats, EncodingKind, EncodingParams, OutputLenError};
use crate::geometry::{CameraModel, PixelBox, RayRows};

const ZERO: SinCos = SinCos { sin: 0.0, cos: 1.0 };

/// Reusable scratch space for dense encodings; holds no per-frame state, so one per thread.
#[derive(Debug, Default, Clone)]
pub struct DenseEncoder {
    /// Per column: the column-dependent channel values.
    cols: Vec<f32>,
    /// Per row: the row-dependent channel values.
    rows: Vec<f32>,
    /// Sample columns of the box, and per-row rays and sinusoids (non-separable path).
    us: Vec<f64>,
    rays: RayRows,
    sx: Vec<f64>,
    cx: Vec<f64>,
    sy: Vec<f64>,
    cy: Vec<f64>,
}

/// Position of sample `i` of `n` along a grid axis over `[lo, hi]` (SPEC §3); crops use the
/// same function, so crop pixels and dense samples are the same points.
#[inline]
pub fn sample(lo: f64, hi: f64, n: u32, i: u32, align_corners: bool) -> f64 {
    if align_corners {
        if n == 1 {
            (lo + hi) / 2.0
        } else {
            lo + f64::from(i) * (hi - lo) / f64::from(n - 1)
        }
    } else {
        lo + (f64::from(i) + 0.5) * (hi - lo) / f64::from(n)
    }
}

impl DenseEncoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Sizes the scratch space for grids of `p`, so that no frame of those settings
    /// allocates, whichever thread's encoder a frame's ROIs happen to go to (two threads
    /// share big frames ROI by ROI, so an encoder may see its first ROI in any frame).
    pub fn reserve(&mut self, p: &EncodingParams) {
        let (h, w) = (p.dense.height as usize, p.dense.width as usize);
        let per_axis = p.dense_channels().div_ceil(2).max(3);
        let n = w.max(h);
        reserve_to(&mut self.cols, per_axis * w);
        reserve_to(&mut self.rows, per_axis * h);
        for v in [
            &mut self.us,
            &mut self.sx,
            &mut self.cx,
            &mut self.sy,
            &mut self.cy,
        ] {
            reserve_to(v, n);
        }
        self.rays.reserve(w);
    }

    /// Fills `out` (`params.dense_len()` values) with the dense encoding of box `b`.
    pub fn encode(
        &mut self,
        model: &CameraModel,
        b: &PixelBox,
        params: &EncodingParams,
        out: &mut [f32],
    ) -> Result<EncodeStats, OutputLenError> {
        dense_for(params.isa, self, model, b, params, out)
    }

    #[inline(always)]
    fn encode_impl(
        this: &mut Self,
        model: &CameraModel,
        b: &PixelBox,
        params: &EncodingParams,
        out: &mut [f32],
    ) -> Result<EncodeStats, OutputLenError> {
        check_len(out, params.dense_len())?;
        let separable = match params.kind {
            EncodingKind::Kpe => model.is_pinhole(),
            EncodingKind::ImageLocation | EncodingKind::Camconv => true,
            EncodingKind::Ray => false,
        };
        if separable {
            this.separable(model, b, params, out);
            Ok(EncodeStats::default())
        } else {
            Ok(this.pointwise(model, b, params, out))
        }
    }

    #[inline(always)]
    fn separable(
        &mut self,
        model: &CameraModel,
        b: &PixelBox,
        p: &EncodingParams,
        out: &mut [f32],
    ) {
        let d = p.dense;
        if p.kind == EncodingKind::Kpe && d.layout == DenseLayout::Chw {
            self.pinhole_chw(model, b, p, out);
            return;
        }
        let (h, w) = (d.height as usize, d.width as usize);
        let c = p.dense_channels();
        // Channel indices fed by the column (x) and by the row (y).
        let half = c / 2;
        let x_channel = |n: usize| match p.kind {
            EncodingKind::Camconv => 2 * n,
            _ => 4 * (n / 2) + n % 2,
        };
        let y_channel = |n: usize| {
            x_channel(n)
                + if p.kind == EncodingKind::Camconv {
                    1
                } else {
                    2
                }
        };

        self.cols.clear();
        self.rows.clear();
        for j in 0..d.width {
            let u = sample(b.x_min, b.x_max, d.width, j, d.align_corners);
            axis_values(model, p, u, 0, &mut self.cols);
        }
        for i in 0..d.height {
            let v = sample(b.y_min, b.y_max, d.height, i, d.align_corners);
            axis_values(model, p, v, 1, &mut self.rows);
        }

        match d.layout {
            DenseLayout::Chw => {
                let plane = h * w;
                for n in 0..half {
                    let xs = &mut out[x_channel(n) * plane..][..plane];
                    for (dst, src) in xs.iter_mut().zip(self.cols.iter().skip(n).step_by(half)) {
                        *dst = *src;
                    }
                    repeat_first_row(xs, w);
                    let ys = &mut out[y_channel(n) * plane..][..plane];
                    for (row, val) in ys
                        .chunks_exact_mut(w)
                        .zip(self.rows.iter().skip(n).step_by(half))
                    {
                        row.fill(*val);
                    }
                }
            }
            DenseLayout::Hwc => {
                for (row, yv) in out
                    .chunks_exact_mut(w * c)
                    .zip(self.rows.chunks_exact(half))
                {
                    for (px, xv) in row.chunks_exact_mut(c).zip(self.cols.chunks_exact(half)) {
                        for n in 0..half {
                            px[x_channel(n)] = xv[n];
                            px[y_channel(n)] = yv[n];
                        }
                    }
                }
            }
        }
    }

    /// Pinhole KPE in the default CHW layout, the commonest dense request. Each axis's
    /// sinusoids are computed in lanes (the same IEEE operations, in the same order, as
    /// [`axis_values`], so the bytes do not change), rung-major, so that each channel's source
    /// is one contiguous row. An x channel is that row repeated down the plane, a y channel one
    /// value per row; both are written by [`repeat_row`] and [`fill_rows`] with
    /// the stores inline, since a `memcpy` call per 32-float row cost more than the row.
    #[inline(always)]
    fn pinhole_chw(
        &mut self,
        model: &CameraModel,
        b: &PixelBox,
        p: &EncodingParams,
        out: &mut [f32],
    ) {
        let d = p.dense;
        let (h, w) = (d.height as usize, d.width as usize);
        let l = p.num_frequencies as usize;
        let plane = h * w;
        let span = |lo, hi, n, c, f| AxisSpan {
            lo,
            hi,
            n,
            align: d.align_corners,
            c,
            f,
        };
        let columns = span(b.x_min, b.x_max, d.width, model.cx(), model.fx());
        let rows = span(b.y_min, b.y_max, d.height, model.cy(), model.fy());
        axis_rungs(columns, l, &mut self.sx, &mut self.cx, &mut self.cols);
        axis_rungs(rows, l, &mut self.sx, &mut self.cx, &mut self.rows);
        // Rung k's channels: 4k sin x, 4k + 1 cos x, 4k + 2 sin y, 4k + 3 cos y.
        let planes = out.chunks_exact_mut(plane.max(1)).take(4 * l);
        for (ch, dst) in planes.enumerate() {
            let (k, part) = (ch / 4, ch % 4);
            let row = 2 * k + part % 2;
            if part < 2 {
                repeat_row(dst, &self.cols[row * w..][..w]);
            } else {
                fill_rows(dst, &self.rows[row * h..][..h], w);
            }
        }
    }

    /// Row by row: the rays of a row in one call (vectorised Newton for radial-tangential
    /// lenses), then each rung of the ladder over the whole row, stored as channel rows.
    #[inline(always)]
    fn pointwise(
        &mut self,
        model: &CameraModel,
        b: &PixelBox,
        p: &EncodingParams,
        out: &mut [f32],
    ) -> EncodeStats {
        let d = p.dense;
        let (h, w) = (d.height as usize, d.width as usize);
        let c = p.dense_channels();
        let plane = h * w;
        let l = p.num_frequencies as usize;
        let mut stats = EncodeStats::default();
        self.us.clear();
        self.us
            .extend((0..d.width).map(|j| sample(b.x_min, b.x_max, d.width, j, d.align_corners)));
        for v in [&mut self.sx, &mut self.cx, &mut self.sy, &mut self.cy] {
            v.resize(w, 0.0);
        }
        for i in 0..h {
            let v = sample(b.y_min, b.y_max, d.height, i as u32, d.align_corners);
            stats.points_beyond_fold += model.rays_row(&self.us, v, &mut self.rays);
            let r = &self.rays;
            let (sx, cx, sy, cy) = (&mut self.sx, &mut self.cx, &mut self.sy, &mut self.cy);
            if p.kind == EncodingKind::Ray {
                for ((((x, y), z), (sx, sy)), cx) in
                    r.x.iter()
                        .zip(&r.y)
                        .zip(&r.z)
                        .zip(sx.iter_mut().zip(sy.iter_mut()))
                        .zip(cx.iter_mut())
                {
                    let inv = 1.0 / (x * x + y * y + z * z).sqrt();
                    (*sx, *sy, *cx) = (x * inv, y * inv, z * inv);
                }
                for (ch, src) in [&*sx, &*sy, &*cx].into_iter().enumerate() {
                    store_channel(out, d.layout, c, plane, w, i, ch, src);
                }
                continue;
            }
            if d.layout == DenseLayout::Chw {
                kpe_row_chw(r, l, plane, i * w, out);
                continue;
            }
            for ((((x, y), z), (sx, cx)), (sy, cy)) in
                r.x.iter()
                    .zip(&r.y)
                    .zip(&r.z)
                    .zip(sx.iter_mut().zip(cx.iter_mut()))
                    .zip(sy.iter_mut().zip(cy.iter_mut()))
            {
                let ix = inv_sqrt(x * x + z * z);
                let iy = inv_sqrt(y * y + z * z);
                (*sx, *cx) = (x * ix, z * ix);
                (*sy, *cy) = (y * iy, z * iy);
            }
            for k in 0..l {
                store_channel(out, d.layout, c, plane, w, i, 4 * k, sx);
                store_channel(out, d.layout, c, plane, w, i, 4 * k + 1, cx);
                store_channel(out, d.layout, c, plane, w, i, 4 * k + 2, sy);
                store_channel(out, d.layout, c, plane, w, i, 4 * k + 3, cy);
                if k + 1 < l {
                    double_angles(sx, cx);
                    double_angles(sy, cy);
                }
            }
        }
        stats
    }
}

super::simd::isa_variants! {
    /// `DenseEncoder::encode_impl` compiled for `isa`.
    fn dense_for(
        isa: Isa,
        this: &mut DenseEncoder,
        model: &CameraModel,
        b: &PixelBox,
        params: &EncodingParams,
        out: &mut [f32],
    ) -> Result<EncodeStats, OutputLenError> = DenseEncoder::encode_impl;
}

/// Room for `n` elements in `v` in all.
fn reserve_to<T>(v: &mut Vec<T>, n: usize) {
    v.reserve(n.saturating_sub(v.len()));
}

/// Fills every row of `plane` (rows of `w`) with its first row, doubling the filled part each
/// step: a handful of large copies instead of one small `memcpy` call per row, whose call
/// overhead was most of the time for grids of 32 columns.
#[inline(always)]
fn repeat_first_row(plane: &mut [f32], w: usize) {
    let mut filled = w.min(plane.len());
    while filled < plane.len() {
        let n = filled.min(plane.len() - filled);
        plane.copy_within(..n, filled);
        filled += n;
    }
}

/// The KPE channels of one grid row (its first sample at `base` in every plane) from the
/// row's rays, in CHW: four samples at a time, the ladder kept in registers and each rung
/// stored straight to its four planes. The same IEEE operations as the per-channel loops of
/// the HWC path, so the same bits. Those loops, sixteen short ones a rung for a 32-column
/// row, cost more in fixed overheads than in work: this way the whole 32 x 32 path takes a
/// seventh less time.
#[inline(always)]
fn kpe_row_chw(r: &RayRows, l: usize, plane: usize, base: usize, out: &mut [f32]) {
    let n = r.x.len().min(r.y.len()).min(r.z.len());
    let (x, y, z) = (&r.x[..n], &r.y[..n], &r.z[..n]);
    let (xb, x1) = x.as_chunks::<4>();
    let (yb, y1) = y.as_chunks::<4>();
    let (zb, z1) = z.as_chunks::<4>();
    for (j, ((x, y), z)) in xb.iter().zip(yb).zip(zb).enumerate() {
        kpe_block(x, y, z, l, plane, base + 4 * j, out);
    }
    let tail = base + 4 * xb.len();
    for (j, ((x, y), z)) in x1.iter().zip(y1).zip(z1).enumerate() {
        kpe_block(&[*x], &[*y], &[*z], l, plane, tail + j, out);
    }
}

/// [`kpe_row_chw`] for `B` adjacent samples starting at offset `at` of each plane.
#[inline(always)]
fn kpe_block<const B: usize>(
    x: &[f64; B],
    y: &[f64; B],
    z: &[f64; B],
    l: usize,
    plane: usize,
    at: usize,
    out: &mut [f32],
) {
    let (mut sx, mut cx, mut sy, mut cy) = ([0.0; B], [0.0; B], [0.0; B], [0.0; B]);
    for q in 0..B {
        let ix = inv_sqrt(x[q] * x[q] + z[q] * z[q]);
        let iy = inv_sqrt(y[q] * y[q] + z[q] * z[q]);
        (sx[q], cx[q]) = (x[q] * ix, z[q] * ix);
        (sy[q], cy[q]) = (y[q] * iy, z[q] * iy);
    }
    for k in 0..l {
        for (part, v) in [&sx, &cx, &sy, &cy].into_iter().enumerate() {
            if let Some(dst) = out
                .get_mut((4 * k + part) * plane + at..)
                .and_then(|o| o.first_chunk_mut::<B>())
            {
                *dst = v.map(|v| v as f32);
            }
        }
        if k + 1 < l {
            double_angles(&mut sx, &mut cx);
            double_angles(&mut sy, &mut cy);
        }
    }
}

/// One axis of a grid: `n` samples over `[lo, hi]`, and the camera's centre and focal length
/// along it.
#[derive(Clone, Copy)]
struct AxisSpan {
    lo: f64,
    hi: f64,
    n: u32,
    align: bool,
    c: f64,
    f: f64,
}

/// The pinhole KPE sinusoids of every sample of an axis into `dst`, rung-major: rung k's sines
/// of all samples, then its cosines. `s` and `co` are scratch.
#[inline(always)]
fn axis_rungs(a: AxisSpan, l: usize, s: &mut Vec<f64>, co: &mut Vec<f64>, dst: &mut Vec<f32>) {
    let n = a.n as usize;
    s.clear();
    s.extend((0..a.n).map(|i| (sample(a.lo, a.hi, a.n, i, a.align) - a.c) / a.f));
    co.clear();
    co.resize(n, 0.0);
    // SinCos::of_slope, in lanes.
    for (t, h) in s.iter_mut().zip(co.iter_mut()) {
        *h = 1.0 / (1.0 + *t * *t).sqrt();
        *t *= *h;
    }
    dst.clear();
    for k in 0..l {
        dst.extend(s.iter().map(|v| *v as f32));
        dst.extend(co.iter().map(|v| *v as f32));
        if k + 1 < l {
            double_angles(s, co);
        }
    }
}

/// Every row of `plane` (rows of `row.len()`) set to `row`. The row is copied in blocks of
/// eight through a barrier, so the loop is not turned back into one `memcpy` call per row.
#[inline(always)]
fn repeat_row(plane: &mut [f32], row: &[f32]) {
    let w = row.len();
    match w {
        16 => return repeat_fixed::<16>(plane, row),
        32 => return repeat_fixed::<32>(plane, row),
        64 => return repeat_fixed::<64>(plane, row),
        0 => return,
        _ => {}
    }
    let (blocks, tail) = row.as_chunks::<8>();
    for dst in plane.chunks_exact_mut(w) {
        let (dst_blocks, dst_tail) = dst.as_chunks_mut::<8>();
        for (d, s) in dst_blocks.iter_mut().zip(std::hint::black_box(blocks)) {
            *d = *s;
        }
        for (d, s) in dst_tail.iter_mut().zip(tail) {
            *d = *s;
        }
    }
}

/// [`repeat_row`] for a common width: the row is held in registers and stored as a whole.
#[inline(always)]
fn repeat_fixed<const N: usize>(plane: &mut [f32], row: &[f32]) {
    let Ok(r) = <[f32; N]>::try_from(row) else {
        return;
    };
    for dst in plane.as_chunks_mut::<N>().0 {
        *dst = r;
    }
}

/// Row `i` of `plane` (rows of `w`) filled with `values[i]`.
#[inline(always)]
fn fill_rows(plane: &mut [f32], values: &[f32], w: usize) {
    match w {
        16 => return fill_fixed::<16>(plane, values),
        32 => return fill_fixed::<32>(plane, values),
        64 => return fill_fixed::<64>(plane, values),
        _ => {}
    }
    for (dst, v) in plane.chunks_exact_mut(w.max(1)).zip(values) {
        let (blocks, tail) = dst.as_chunks_mut::<8>();
        let block = [*v; 8];
        for d in blocks.iter_mut() {
            *d = block;
        }
        tail.fill(*v);
    }
}

/// [`fill_rows`] for a common width.
#[inline(always)]
fn fill_fixed<const N: usize>(plane: &mut [f32], values: &[f32]) {
    for (dst, v) in plane.as_chunks_mut::<N>().0.iter_mut().zip(values) {
        *dst = [*v; N];
    }
}

/// `(sin a, cos a) -> (sin 2a, cos 2a)` over a row.
#[inline(always)]
fn double_angles(s: &mut [f64], c: &mut [f64]) {
    for (s, c) in s.iter_mut().zip(c.iter_mut()) {
        let (a, b) = (*s, *c);
        *s = 2.0 * a * b;
        *c = (b - a) * (b + a);
    }
}

/// Stores one channel of grid row `i` (values per column in `src`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn store_channel(
    out: &mut [f32],
    layout: DenseLayout,
    c: usize,
    plane: usize,
    w: usize,
    i: usize,
    ch: usize,
    src: &[f64],
) {
    match layout {
        DenseLayout::Chw => {
            for (d, s) in out[ch * plane + i * w..][..w].iter_mut().zip(src) {
                *d = *s as f32;
            }
        }
        DenseLayout::Hwc => {
            for (px, s) in out[i * w * c..][..w * c].chunks_exact_mut(c).zip(src) {
                px[ch] = *s as f32;
            }
        }
    }
}

/// Appends the values of the channels that depend on one axis coordinate `t` (a column's `u`
/// for axis 0, a row's `v` for axis 1), in channel order.
#[inline(always)]
fn axis_values(model: &CameraModel, p: &EncodingParams, t: f64, axis: usize, dst: &mut Vec<f32>) {
    let l = p.num_frequencies as usize;
    let (size, f, c) = if axis == 0 {
        (model.width(), model.fx(), model.cx())
    } else {
        (model.height(), model.fy(), model.cy())
    };
    let first = match p.kind {
        EncodingKind::Camconv => {
            dst.extend_from_slice(&[
                ((t - c) / p.camconv_scale) as f32,
                ((t - c) / f).atan() as f32,
                image_coord(t, f64::from(size)) as f32,
            ]);
            return;
        }
        EncodingKind::ImageLocation => SinCos::of_angle(image_coord(t, f64::from(size))),
        _ => SinCos::of_slope((t - c) / f),
    };
    let mut rungs = [ZERO; 16];
    ladder(first, &mut rungs[..l]);
    for r in &rungs[..l] {
        dst.extend_from_slice(&[r.sin as f32, r.cos as f32]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoding::DenseLayout;
    use crate::geometry::LensMode;
    use crate::msgs::sensor_msgs::CameraInfo;

    /// The CHW paths compute their sinusoids apart from the HWC ones ([`axis_values`] for a
    /// pinhole camera, per-channel loops through a lens): both layouts must hold the same
    /// bits, whatever the camera, the grid, the ladder and the alignment.
    #[test]
    fn chw_holds_the_bits_of_hwc() {
        let (f, cx, cy) = (721.5377, 609.5593, 172.854);
        let mut info = CameraInfo {
            width: 1242,
            height: 375,
            k: [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
            p: [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            ..CameraInfo::default()
        };
        let pinhole = CameraModel::new(&info, LensMode::Auto, false).expect("pinhole model");
        info.distortion_model = "plumb_bob".into();
        info.d = vec![
            -0.3691481,
            0.1968681,
            0.001353473,
            0.0005677587,
            -0.06770705,
        ];
        let lens = CameraModel::new(&info, LensMode::Auto, false).expect("KITTI raw lens");
        assert!(lens.is_distorted() && pinhole.is_pinhole());
        for model in [&pinhole, &lens] {
            chw_and_hwc_agree(model);
        }
    }

    fn chw_and_hwc_agree(model: &CameraModel) {
        let b = PixelBox::from_corners(-40.5, 3.25, 1100.0, 390.0);
        let mut enc = DenseEncoder::new();
        for (h, w) in [
            (1, 1),
            (3, 5),
            (4, 7),
            (3, 6),
            (7, 9),
            (5, 16),
            (32, 32),
            (17, 64),
            (2, 33),
        ] {
            for l in [1u32, 3, 4, 6] {
                for align in [false, true] {
                    let mut p = EncodingParams::default();
                    (p.dense.height, p.dense.width) = (h as u32, w as u32);
                    p.num_frequencies = l;
                    p.dense.align_corners = align;
                    let c = p.dense_channels();
                    let mut chw = vec![f32::NAN; p.dense_len()];
                    enc.encode(model, &b, &p, &mut chw).expect("chw");
                    p.dense.layout = DenseLayout::Hwc;
                    let mut hwc = vec![f32::NAN; p.dense_len()];
                    enc.encode(model, &b, &p, &mut hwc).expect("hwc");
                    for (k, v) in chw.iter().enumerate() {
                        let (ch, i, j) = (k / (h * w), k / w % h, k % w);
                        let want = hwc[(i * w + j) * c + ch];
                        assert_eq!(v.to_bits(), want.to_bits(), "{h}x{w} L{l} {ch},{i},{j}");
                    }
                }
            }
        }
    }

    #[test]
    fn every_row_becomes_the_first_whatever_the_row_count() {
        for (w, h) in [(1, 1), (3, 1), (3, 2), (4, 5), (7, 7), (2, 33), (32, 32)] {
            let mut plane = vec![-1.0f32; w * h];
            for (j, v) in plane[..w].iter_mut().enumerate() {
                *v = j as f32 * 0.5;
            }
            repeat_first_row(&mut plane, w);
            for (i, row) in plane.chunks_exact(w).enumerate() {
                for (j, v) in row.iter().enumerate() {
                    assert_eq!(*v, j as f32 * 0.5, "{w} x {h}: row {i} column {j}");
                }
            }
        }
    }
}
