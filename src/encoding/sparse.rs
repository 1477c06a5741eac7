//! Sparse encodings: the centre and four corners of a box (SPEC §3).

use super::fast_atan::atan2;
use super::sinusoids::{SinCos, ladder};
use super::{EncodeStats, EncodingKind, EncodingParams, OutputLenError, SparsePoints, check_len};
use crate::geometry::{CameraModel, PixelBox};

const ZERO: SinCos = SinCos { sin: 0.0, cos: 1.0 };

/// First-rung sinusoids and angles of the 10 angle slots `[tx_c, ty_c, tx_1, ty_1, ...]`.
struct Slots {
    first: [SinCos; 10],
    angles: [f64; 10],
    stats: EncodeStats,
}

fn angle_slots(model: &CameraModel, b: &PixelBox) -> Slots {
    let pts = b.sparse_points();
    let mut s = Slots {
        first: [ZERO; 10],
        angles: [0.0; 10],
        stats: EncodeStats::default(),
    };
    if model.is_pinhole() {
        // Three distinct columns and three distinct rows: six angles, not ten.
        let xs = [pts[0].0, b.x_min, b.x_max].map(|u| model.normalise(u, 0.0).0);
        let ys = [pts[0].1, b.y_min, b.y_max].map(|v| model.normalise(0.0, v).1);
        let xi = [0usize, 1, 1, 2, 2];
        let yi = [0usize, 1, 2, 1, 2];
        let ax = xs.map(|t| (SinCos::of_slope(t), atan2(t, 1.0)));
        let ay = ys.map(|t| (SinCos::of_slope(t), atan2(t, 1.0)));
        for p in 0..5 {
            (s.first[2 * p], s.angles[2 * p]) = ax[xi[p]];
            (s.first[2 * p + 1], s.angles[2 * p + 1]) = ay[yi[p]];
        }
    } else {
        for (p, &(u, v)) in pts.iter().enumerate() {
            let ray = model.ray(u, v);
            if !ray.in_domain {
                s.stats.points_beyond_fold += 1;
            }
            let d = ray.dir;
            s.first[2 * p] = SinCos::of_direction(d.x, d.z);
            s.first[2 * p + 1] = SinCos::of_direction(d.y, d.z);
            s.angles[2 * p] = atan2(d.x, d.z);
            s.angles[2 * p + 1] = atan2(d.y, d.z);
        }
    }
    s
}

/// Writes the 10 angles `theta_x, theta_y` of centre and corners into `angles`.
pub fn encode_angles(
    model: &CameraModel,
    b: &PixelBox,
    angles: &mut [f32],
) -> Result<EncodeStats, OutputLenError> {
    encode_sparse(model, b, &EncodingParams::default(), angles, &mut [])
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
    let slots = angle_slots(model, b);
    for (dst, a) in angles.iter_mut().zip(slots.angles) {
        *dst = a as f32;
    }
    if sparse.is_empty() {
        return Ok(slots.stats);
    }
    let n_slots = match params.sparse_points {
        SparsePoints::CenterCorners => 10,
        SparsePoints::Center => 2,
    };
    match params.kind {
        EncodingKind::Kpe => write_sinusoids(&slots.first[..n_slots], params, sparse),
        EncodingKind::ImageLocation => {
            let (w, h) = (f64::from(model.width()), f64::from(model.height()));
            let mut first = [ZERO; 10];
            for (p, &(u, v)) in b.sparse_points().iter().take(n_slots / 2).enumerate() {
                first[2 * p] = SinCos::of_angle(image_coord(u, w));
                first[2 * p + 1] = SinCos::of_angle(image_coord(v, h));
            }
            write_sinusoids(&first[..n_slots], params, sparse);
        }
        EncodingKind::Ray => {
            for (p, &(u, v)) in b.sparse_points().iter().take(n_slots / 2).enumerate() {
                let d = model.ray(u, v).dir.normalize();
                sparse[3 * p..3 * p + 3].copy_from_slice(&[d.x as f32, d.y as f32, d.z as f32]);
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

/// `sinusoids(slots[0..2]) ++ sinusoids(slots[2..])` in the paper's order.
fn write_sinusoids(first: &[SinCos], params: &EncodingParams, out: &mut [f32]) {
    let l = params.num_frequencies as usize;
    let mut rungs = [ZERO; 16];
    for (n, f) in first.iter().enumerate() {
        ladder(*f, &mut rungs[..l]);
        // Block 1 holds the centre's two slots (4 values per rung), block 2 the corners' eight.
        let (base, per_rung, j) = if n < 2 { (0, 4, n) } else { (4 * l, 16, n - 2) };
        for (k, r) in rungs[..l].iter().enumerate() {
            let i = base + k * per_rung + 2 * j;
            out[i] = r.sin as f32;
            out[i + 1] = r.cos as f32;
        }
    }
}
