//! Sparse encodings: the centre and four corners of a box (SPEC §3).
//!
//! The ten angle slots `[tx_c, ty_c, tx_1, ty_1, ..., tx_4, ty_4]` are held as plain arrays
//! (sines, cosines, angles) so the ladder and the stores vectorise; for a pinhole camera only
//! six of them are distinct (three columns, three rows) and only those are evaluated.

use super::fast_atan::{atan_unit, atan_unit_f32, atan2};
use super::outcome::check_len;
use super::{EncodeStats, EncodingKind, EncodingParams, OutputLenError, SparsePoints};
use crate::geometry::{CameraModel, PixelBox, PointLanes};

/// Sines, cosines and angles of the ten slots.
struct Slots {
    sin: [f64; 10],
    cos: [f64; 10],
    angle: [f64; 10],
    stats: EncodeStats,
}

/// Which of the three distinct columns (rows) each point uses: centre, x0/y0, x1/y1.
const X_OF_POINT: [usize; 5] = [0, 1, 1, 2, 2];
const Y_OF_POINT: [usize; 5] = [0, 1, 2, 1, 2];

fn angle_slots(model: &CameraModel, b: &PixelBox) -> Slots {
    let mut s = Slots {
        sin: [0.0; 10],
        cos: [0.0; 10],
        angle: [0.0; 10],
        stats: EncodeStats::default(),
    };
    if model.is_pinhole() {
        let mut t = [0.0; 6];
        pinhole_slopes(model, b, &mut t);
        let mut sin = [0.0; 6];
        let mut cos = [0.0; 6];
        let mut ang = [0.0; 6];
        slope_sinusoids(&t, &mut sin, &mut cos, &mut ang);
        gather_pinhole(&sin, &cos, &ang, &mut s);
    } else {
        for (p, &(u, v)) in b.sparse_points().iter().enumerate() {
            let ray = model.ray(u, v);
            if !ray.in_domain {
                s.stats.points_beyond_fold += 1;
            }
            let d = ray.dir;
            let nx = (d.x * d.x + d.z * d.z).sqrt();
            let ny = (d.y * d.y + d.z * d.z).sqrt();
            s.sin[2 * p] = d.x / nx;
            s.cos[2 * p] = d.z / nx;
            s.sin[2 * p + 1] = d.y / ny;
            s.cos[2 * p + 1] = d.z / ny;
            s.angle[2 * p] = atan2(d.x, d.z);
            s.angle[2 * p + 1] = atan2(d.y, d.z);
        }
    }
    s
}

/// The six distinct slopes `(u - cx) / fx` (centre, x0, x1) and `(v - cy) / fy` of a box.
#[inline(always)]
fn pinhole_slopes(model: &CameraModel, b: &PixelBox, t: &mut [f64]) {
    // Multiplying by the reciprocal focal length (one rounding more than dividing, 1e-16
    // relative) keeps the divider free for the square roots.
    let (ix, iy, cx, cy) = (model.inv_fx(), model.inv_fy(), model.cx(), model.cy());
    t.copy_from_slice(&[
        ((b.x_min + b.x_max) * 0.5 - cx) * ix,
        (b.x_min - cx) * ix,
        (b.x_max - cx) * ix,
        ((b.y_min + b.y_max) * 0.5 - cy) * iy,
        (b.y_min - cy) * iy,
        (b.y_max - cy) * iy,
    ]);
}

/// `sin`, `cos` and the angle of `atan(t)` for many slopes, with one square root and one
/// division each: with `r = sqrt(1 + t^2)`, `cos = 1/r`, `sin = t/r`, and the angle is
/// `2 atan(t / (1 + r))`, whose argument stays inside (-1, 1) so no range reduction is needed.
#[inline(always)]
fn slope_sinusoids(t: &[f64], sin: &mut [f64], cos: &mut [f64], ang: &mut [f64]) {
    for (((t, s), c), a) in t
        .iter()
        .zip(sin.iter_mut())
        .zip(cos.iter_mut())
        .zip(ang.iter_mut())
    {
        let r = (1.0 + t * t).sqrt();
        let inv = 1.0 / (r * (1.0 + r));
        *c = (1.0 + r) * inv;
        *s = t * *c;
        *a = 2.0 * atan_unit(t * r * inv);
    }
}

fn gather_pinhole(sin: &[f64], cos: &[f64], ang: &[f64], s: &mut Slots) {
    for p in 0..5 {
        let (xi, yi) = (X_OF_POINT[p], 3 + Y_OF_POINT[p]);
        s.sin[2 * p] = sin[xi];
        s.cos[2 * p] = cos[xi];
        s.angle[2 * p] = ang[xi];
        s.sin[2 * p + 1] = sin[yi];
        s.cos[2 * p + 1] = cos[yi];
        s.angle[2 * p + 1] = ang[yi];
    }
}

/// ROIs per batch of the pinhole fast path: enough independent work to fill the pipeline.
const BATCH: usize = 8;
const N: usize = 6 * BATCH;

/// Encodes many boxes: `angles` holds 10 values per box and `sparse` (empty, or
/// `params.sparse_len()` per box) the sparse encodings, in box order.
///
/// For pinhole KPE a batch of boxes runs as structure-of-arrays loops over the six distinct
/// slopes of each box (three columns, three rows): square root, division, angle and the
/// double-angle ladder vectorise across boxes, and each rung is stored as (sin, cos) pairs.
/// The angle output uses an f32 polynomial (within 2.5e-7 rad); the sinusoids stay f64.
pub fn encode_sparse_batch(
    model: &CameraModel,
    boxes: &[PixelBox],
    params: &EncodingParams,
    angles: &mut [f32],
    sparse: &mut [f32],
) -> Result<EncodeStats, OutputLenError> {
    sparse_batch_for(params.isa, model, boxes, params, angles, sparse)
}

super::simd::isa_variants! {
    /// `sparse_batch` compiled for `isa`.
    fn sparse_batch_for(
        isa: Isa,
        model: &CameraModel,
        boxes: &[PixelBox],
        params: &EncodingParams,
        angles: &mut [f32],
        sparse: &mut [f32],
    ) -> Result<EncodeStats, OutputLenError> = sparse_batch;
}

#[inline(always)]
fn sparse_batch(
    model: &CameraModel,
    boxes: &[PixelBox],
    params: &EncodingParams,
    angles: &mut [f32],
    sparse: &mut [f32],
) -> Result<EncodeStats, OutputLenError> {
    let len = params.sparse_len();
    check_len(angles, 10 * boxes.len())?;
    if !sparse.is_empty() {
        check_len(sparse, len * boxes.len())?;
    }
    if params.kind == EncodingKind::Kpe && model.is_distorted() {
        return sparse_batch_lens(model, boxes, params, angles, sparse);
    }
    if !(model.is_pinhole() && params.kind == EncodingKind::Kpe) {
        return sparse_each(model, boxes, params, angles, sparse);
    }
    let corners = params.sparse_points == SparsePoints::CenterCorners;
    let l = params.num_frequencies as usize;
    let mut t = [0.0f64; N];
    let mut sin = [0.0f64; N];
    // (unused lanes of a short last batch compute on zeros)
    let mut cos = [0.0f64; N];
    let mut q = [0.0f32; N];
    let mut angle_chunks = angles.chunks_exact_mut(10);
    let want_sparse = !sparse.is_empty();
    let mut sparse_chunks = sparse.chunks_exact_mut(len.max(1));
    for group in boxes.chunks(BATCH) {
        for (b, tt) in group.iter().zip(t.chunks_exact_mut(6)) {
            pinhole_slopes(model, b, tt);
        }
        pinhole_lanes(&t, &mut q, &mut sin, &mut cos);
        for (a, ang) in q
            .chunks_exact(6)
            .zip(angle_chunks.by_ref())
            .take(group.len())
        {
            ang.copy_from_slice(&[a[0], a[3], a[1], a[4], a[1], a[5], a[2], a[4], a[2], a[5]]);
        }
        if !want_sparse {
            continue;
        }
        for (r, out) in (0..group.len()).zip(sparse_chunks.by_ref()) {
            let lane = 6 * r;
            let mut sv: [f64; 6] = [0.0; 6];
            let mut cv: [f64; 6] = [0.0; 6];
            sv.copy_from_slice(&sin[lane..lane + 6]);
            cv.copy_from_slice(&cos[lane..lane + 6]);
            write_pinhole_rungs(&mut sv, &mut cv, l, corners, out);
        }
    }
    Ok(EncodeStats::default())
}

/// Points per batch of the lens path (five per box).
const LENS_POINTS: usize = 5 * BATCH;
/// Angle slots per batch of that path: ten per box, in slot order.
const LENS_SLOTS: usize = 10 * BATCH;

/// Sparse KPE through a distorted lens. The batch's 40 points are undistorted together
/// (a table start, vectorised Newton steps, each lane verified), then every slot's sine,
/// cosine and angle is computed in lanes. A radial-tangential ray is `(x, y, 1)`, so its
/// angles are `atan x` and `atan y`, slopes as for a pinhole but ten per box (x depends on v
/// too); a fisheye ray may point backwards, so its angles are `atan2(x, z)`, `atan2(y, z)`.
#[inline(always)]
fn sparse_batch_lens(
    model: &CameraModel,
    boxes: &[PixelBox],
    params: &EncodingParams,
    angles: &mut [f32],
    sparse: &mut [f32],
) -> Result<EncodeStats, OutputLenError> {
    let len = params.sparse_len();
    let corners = params.sparse_points == SparsePoints::CenterCorners;
    let want_sparse = !sparse.is_empty();
    let mut stats = EncodeStats::default();
    let mut pts = LensPoints::default();
    let (mut sin, mut cos) = ([0.0f64; LENS_SLOTS], [0.0f64; LENS_SLOTS]);
    let mut q = [0.0f32; LENS_SLOTS];
    let mut angle_chunks = angles.chunks_exact_mut(10);
    let mut sparse_chunks = sparse.chunks_exact_mut(len.max(1));
    for group in boxes.chunks(BATCH) {
        stats.points_beyond_fold += pts.undistort(model, group);
        let (mut a, mut z) = ([0.0f64; LENS_SLOTS], [1.0f64; LENS_SLOTS]);
        for (p, (a2, z2)) in a.chunks_exact_mut(2).zip(z.chunks_exact_mut(2)).enumerate() {
            a2.copy_from_slice(&[pts.x[p], pts.y[p]]);
            z2.fill(pts.z[p]);
        }
        if model.rays_have_unit_z() {
            pinhole_lanes(&a, &mut q, &mut sin, &mut cos);
        } else {
            ray_lanes(&a, &z, &mut q, &mut sin, &mut cos);
        }
        for (a, out) in q
            .chunks_exact(10)
            .zip(angle_chunks.by_ref())
            .take(group.len())
        {
            out.copy_from_slice(a);
        }
        if !want_sparse {
            continue;
        }
        let per_box = sin.as_chunks::<10>().0.iter().zip(cos.as_chunks::<10>().0);
        for ((sv, cv), out) in per_box.zip(sparse_chunks.by_ref()).take(group.len()) {
            write_sinusoids(sv, cv, params, corners, out);
        }
    }
    Ok(stats)
}

/// The five points of up to `BATCH` boxes and their rays.
struct LensPoints {
    us: [f64; LENS_POINTS],
    vs: [f64; LENS_POINTS],
    xd: [f64; LENS_POINTS],
    yd: [f64; LENS_POINTS],
    x: [f64; LENS_POINTS],
    y: [f64; LENS_POINTS],
    z: [f64; LENS_POINTS],
    in_domain: [bool; LENS_POINTS],
}

impl Default for LensPoints {
    fn default() -> Self {
        let zero = [0.0; LENS_POINTS];
        Self {
            us: zero,
            vs: zero,
            xd: zero,
            yd: zero,
            x: zero,
            y: zero,
            z: [1.0; LENS_POINTS],
            in_domain: [true; LENS_POINTS],
        }
    }
}

impl LensPoints {
    /// Undistorts the points of `group` (at most `BATCH` boxes); returns how many lie beyond
    /// the fold. Lanes past the group keep their last values and are never read.
    #[inline(always)]
    fn undistort(&mut self, model: &CameraModel, group: &[PixelBox]) -> u32 {
        let n = (5 * group.len()).min(LENS_POINTS);
        let points = self.us.chunks_exact_mut(5).zip(self.vs.chunks_exact_mut(5));
        for (b, (u5, v5)) in group.iter().zip(points) {
            for ((u, v), p) in u5.iter_mut().zip(v5.iter_mut()).zip(b.sparse_points()) {
                (*u, *v) = p;
            }
        }
        model
            .undistort_points(
                &self.us[..n],
                &self.vs[..n],
                PointLanes {
                    xd: &mut self.xd[..n],
                    yd: &mut self.yd[..n],
                    x: &mut self.x[..n],
                    y: &mut self.y[..n],
                    z: &mut self.z[..n],
                    in_domain: &mut self.in_domain[..n],
                },
            )
            .unwrap_or(0)
    }
}

/// Each slot's ray components `(a, z)` (x or y, with z) to the f64 sine and cosine of its
/// angle `atan2(a, z)`, and the angle in f32, in a loop the compiler vectorises.
#[inline(always)]
fn ray_lanes<const M: usize>(
    a: &[f64; M],
    z: &[f64; M],
    q: &mut [f32; M],
    sin: &mut [f64; M],
    cos: &mut [f64; M],
) {
    for i in 0..M {
        let n = (a[i] * a[i] + z[i] * z[i]).sqrt();
        sin[i] = a[i] / n;
        cos[i] = z[i] / n;
        q[i] = atan2(a[i], z[i]) as f32;
    }
}

/// Every box through the general path (distortion, or another encoding).
#[inline(always)]
fn sparse_each(
    model: &CameraModel,
    boxes: &[PixelBox],
    params: &EncodingParams,
    angles: &mut [f32],
    sparse: &mut [f32],
) -> Result<EncodeStats, OutputLenError> {
    let len = params.sparse_len();
    let mut stats = EncodeStats::default();
    for (i, b) in boxes.iter().enumerate() {
        let sp = if sparse.is_empty() {
            &mut [][..]
        } else {
            &mut sparse[i * len..][..len]
        };
        stats.add(encode_sparse(
            model,
            b,
            params,
            &mut angles[i * 10..][..10],
            sp,
        )?);
    }
    Ok(stats)
}

/// Each lane's slope `t` to its f32 half-angle argument `q` (then its angle), and the f64
/// sine and cosine of `atan t`, in loops the compiler vectorises.
#[inline(always)]
fn pinhole_lanes<const M: usize>(
    t: &[f64; M],
    q: &mut [f32; M],
    sin: &mut [f64; M],
    cos: &mut [f64; M],
) {
    for i in 0..M {
        // The angle in f32 (its output type): r = sqrt(1 + t^2), angle = 2 atan(t / (1 + r)).
        let t32 = t[i] as f32;
        let r32 = (1.0 + t32 * t32).sqrt();
        q[i] = t32 / (1.0 + r32);
        // cos(atan t) = 1/r in f64: the f32 reciprocal refined by two Newton steps for
        // 1/sqrt(x), each squaring the relative error (1e-7 -> 1e-14 -> f64 rounding).
        let x = 1.0 + t[i] * t[i];
        let mut h = f64::from(1.0 / r32);
        h *= 1.5 - 0.5 * x * h * h;
        h *= 1.5 - 0.5 * x * h * h;
        cos[i] = h;
        sin[i] = t[i] * h;
    }
    // All lanes' angles in one vectorisable loop, then gathered per box.
    for qi in q.iter_mut() {
        *qi = 2.0 * atan_unit_f32(*qi);
    }
}

/// The ladder of one pinhole box's six distinct slopes `[xc, x0, x1, yc, y0, y1]`, kept in
/// registers, written rung by rung as the paper's layout.
#[inline(always)]
fn write_pinhole_rungs(
    sv: &mut [f64; 6],
    cv: &mut [f64; 6],
    l: usize,
    corners: bool,
    out: &mut [f32],
) {
    let (center_out, corner_out) = out.split_at_mut(4 * l);
    let mut corner_rungs = corner_out.chunks_exact_mut(16);
    for center in center_out.chunks_exact_mut(4) {
        let p = |i: usize| [sv[i] as f32, cv[i] as f32];
        let [xc, x0, x1, yc, y0, y1] = [p(0), p(1), p(2), p(3), p(4), p(5)];
        center.copy_from_slice(&[xc[0], xc[1], yc[0], yc[1]]);
        if corners && let Some(rung) = corner_rungs.next() {
            rung.copy_from_slice(&[
                x0[0], x0[1], y0[0], y0[1], x0[0], x0[1], y1[0], y1[1], x1[0], x1[1], y0[0], y0[1],
                x1[0], x1[1], y1[0], y1[1],
            ]);
        }
        for i in 0..6 {
            let (s, c) = (sv[i], cv[i]);
            sv[i] = 2.0 * s * c;
            cv[i] = (c - s) * (c + s);
        }
    }
}

/// Writes the 10 angles into `angles` and the sparse encoding into `sparse` (which is either
/// empty, when the sparse encoding is not wanted, or `params.sparse_len()` long).
pub fn encode_sparse(
    model: &CameraModel,
    b: &PixelBox,
    params: &EncodingParams,
    angles: &mut [f32],
    sparse: &mut [f32],
) -> Result<EncodeStats, OutputLenError> {
    check_len(angles, 10)?;
    if !sparse.is_empty() {
        check_len(sparse, params.sparse_len())?;
    }
    let mut slots = angle_slots(model, b);
    let _ = &mut slots;
    for (dst, a) in angles.iter_mut().zip(slots.angle) {
        *dst = a as f32;
    }
    if sparse.is_empty() {
        return Ok(slots.stats);
    }
    let corners = params.sparse_points == SparsePoints::CenterCorners;
    let n_points = if corners { 5 } else { 1 };
    match params.kind {
        EncodingKind::Kpe => write_sinusoids(&slots.sin, &slots.cos, params, corners, sparse),
        EncodingKind::ImageLocation => {
            let (w, h) = (f64::from(model.width()), f64::from(model.height()));
            for (p, &(u, v)) in b.sparse_points().iter().enumerate() {
                (slots.sin[2 * p], slots.cos[2 * p]) = image_coord(u, w).sin_cos();
                (slots.sin[2 * p + 1], slots.cos[2 * p + 1]) = image_coord(v, h).sin_cos();
            }
            write_sinusoids(&slots.sin, &slots.cos, params, corners, sparse);
        }
        EncodingKind::Ray => {
            for (p, (&(u, v), dst)) in b
                .sparse_points()
                .iter()
                .zip(sparse.chunks_exact_mut(3))
                .enumerate()
            {
                if p >= n_points {
                    break;
                }
                let d = model.ray(u, v).dir.normalize();
                dst.copy_from_slice(&[d.x as f32, d.y as f32, d.z as f32]);
            }
        }
        EncodingKind::Camconv => {}
    }
    Ok(slots.stats)
}

/// `2u / (size - 1) - 1`, the normalised image coordinate of the image-location baseline.
#[inline]
pub(super) fn image_coord(u: f64, size: f64) -> f64 {
    if size > 1.0 {
        2.0 * u / (size - 1.0) - 1.0
    } else {
        0.0
    }
}

/// `sinusoids(slots[0..2]) ++ sinusoids(slots[2..10])` in the paper's order: rung k of the
/// centre is `out[4k..4k+4]`, of the corners `out[4L + 16k..][..16]`.
///
/// The slots are kept interleaved, `[s0, c0, s1, c1, ...]`, which is exactly the order of the
/// output within a rung, so each rung is two contiguous f64-to-f32 conversions.
#[inline(always)]
fn write_sinusoids(
    sin: &[f64; 10],
    cos: &[f64; 10],
    params: &EncodingParams,
    corners: bool,
    out: &mut [f32],
) {
    let l = params.num_frequencies as usize;
    let mut v = [0.0f64; 20];
    for j in 0..10 {
        v[2 * j] = sin[j];
        v[2 * j + 1] = cos[j];
    }
    let (center_out, corner_out) = out.split_at_mut(4 * l);
    let mut corner_rungs = corner_out.chunks_exact_mut(16);
    for center_rung in center_out.chunks_exact_mut(4) {
        for (d, s) in center_rung.iter_mut().zip(&v[..4]) {
            *d = *s as f32;
        }
        if corners && let Some(rung) = corner_rungs.next() {
            for (d, s) in rung.iter_mut().zip(&v[4..]) {
                *d = *s as f32;
            }
        }
        // Double-angle step to the next frequency.
        for pair in v.chunks_exact_mut(2) {
            let (s, c) = (pair[0], pair[1]);
            pair[0] = 2.0 * s * c;
            pair[1] = (c - s) * (c + s);
        }
    }
}
