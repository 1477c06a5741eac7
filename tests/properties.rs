//! Property tests: random cameras of every lens model and random boxes, checked against an
//! f64 evaluation of SPEC §2-§3 written here (direct sin/cos/atan, no ladder, our own
//! inverse by bisection), the exact undistortion round trip, bad calibrations, and no panics.

use glam::DVec3;
use kpe_node::encoding::{
    DenseEncoder, DenseLayout, DenseShape, EncodingKind, EncodingParams, SparsePoints,
    encode_sparse, encode_sparse_batch,
};
use kpe_node::geometry::{CalibrationError, CameraModel, LensMode, PixelBox, PointLanes, RayRows};
use kpe_node::msgs::sensor_msgs::{CameraInfo, RegionOfInterest};
use proptest::prelude::*;
use proptest::test_runner::TestRunner;

#[derive(Debug, Clone)]
struct Cam {
    info: CameraInfo,
}

#[allow(clippy::too_many_arguments)]
fn info(
    w: u32,
    h: u32,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    model: &str,
    d: Vec<f64>,
) -> CameraInfo {
    CameraInfo {
        width: w,
        height: h,
        distortion_model: model.into(),
        d,
        k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        p: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    }
}

/// Random pinhole-ish intrinsics, optional binning and roi.
fn base() -> impl Strategy<Value = (u32, u32, f64, f64, f64, f64, u32, u32, bool)> {
    (
        64u32..3000,
        64u32..2000,
        0.3f64..2.0,
        0.9f64..1.1,
        0.35f64..0.65,
        0.35f64..0.65,
        1u32..4,
        1u32..4,
        any::<bool>(),
    )
        .prop_map(|(w, h, fscale, aspect, cxr, cyr, bx, by, roi)| {
            let fx = fscale * f64::from(w);
            (
                w,
                h,
                fx,
                fx * aspect,
                cxr * f64::from(w),
                cyr * f64::from(h),
                bx,
                by,
                roi,
            )
        })
}

fn with_binning(mut i: CameraInfo, bx: u32, by: u32, roi: bool) -> CameraInfo {
    i.binning_x = bx;
    i.binning_y = by;
    if roi {
        i.roi = RegionOfInterest {
            x_offset: i.width / 8,
            y_offset: i.height / 8,
            width: i.width / 2,
            height: i.height / 2,
            do_rectify: false,
        };
    }
    i
}

fn pinhole_cam() -> impl Strategy<Value = Cam> {
    base().prop_map(|(w, h, fx, fy, cx, cy, bx, by, roi)| Cam {
        info: with_binning(
            info(w, h, fx, fy, cx, cy, "plumb_bob", vec![0.0; 5]),
            bx,
            by,
            roi,
        ),
    })
}

fn plumb_bob_cam() -> impl Strategy<Value = Cam> {
    (
        base(),
        -0.45f64..0.2,
        -0.1f64..0.25,
        -2e-3f64..2e-3,
        -2e-3f64..2e-3,
        -0.05f64..0.05,
    )
        .prop_map(
            |((w, h, fx, fy, cx, cy, bx, by, roi), k1, k2, p1, p2, k3)| Cam {
                info: with_binning(
                    info(w, h, fx, fy, cx, cy, "plumb_bob", vec![k1, k2, p1, p2, k3]),
                    bx,
                    by,
                    roi,
                ),
            },
        )
}

fn rational_cam() -> impl Strategy<Value = Cam> {
    (
        base(),
        -0.5f64..0.5,
        -0.1f64..0.1,
        -1e-3f64..1e-3,
        -1e-3f64..1e-3,
        -0.01f64..0.01,
        0.0f64..0.8,
        -0.05f64..0.05,
        -0.01f64..0.01,
    )
        .prop_map(
            |((w, h, fx, fy, cx, cy, bx, by, roi), k1, k2, p1, p2, k3, k4, k5, k6)| Cam {
                info: with_binning(
                    info(
                        w,
                        h,
                        fx,
                        fy,
                        cx,
                        cy,
                        "rational_polynomial",
                        vec![k1, k2, p1, p2, k3, k4, k5, k6],
                    ),
                    bx,
                    by,
                    roi,
                ),
            },
        )
}

fn fisheye_cam() -> impl Strategy<Value = Cam> {
    (
        64u32..2000,
        64u32..2000,
        0.15f64..0.5,
        -0.05f64..0.08,
        -0.02f64..0.02,
        -0.005f64..0.005,
        -5e-4f64..5e-4,
    )
        .prop_map(|(w, h, fs, k1, k2, k3, k4)| {
            let f = fs * f64::from(w.min(h));
            Cam {
                info: info(
                    w,
                    h,
                    f,
                    f,
                    f64::from(w) / 2.0,
                    f64::from(h) / 2.0,
                    "equidistant",
                    vec![k1, k2, k3, k4],
                ),
            }
        })
}

/// A box inside a `w x h` image, from fractions.
fn a_box() -> impl Strategy<Value = (f64, f64, f64, f64)> {
    (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0)
}

fn box_in(w: u32, h: u32, f: (f64, f64, f64, f64)) -> PixelBox {
    let (wm, hm) = (f64::from(w - 1), f64::from(h - 1));
    let (x0, x1) = (f.0.min(f.1) * wm, f.0.max(f.1) * wm);
    let (y0, y1) = (f.2.min(f.3) * hm, f.2.max(f.3) * hm);
    PixelBox::from_corners(x0, y0, x1.max(x0 + 1.0).min(wm), y1.max(y0 + 1.0).min(hm))
}

// ---- The reference: SPEC §2 in f64, written independently of the library ----

struct Reference {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    model: String,
    d: Vec<f64>,
    w: f64,
    h: f64,
}

impl Reference {
    /// From the raw CameraInfo by SPEC §2's full-resolution mapping.
    fn new(i: &CameraInfo) -> Self {
        let bx = f64::from(i.binning_x.max(1));
        let by = f64::from(i.binning_y.max(1));
        let (fw, fh) = if i.roi.width == 0 {
            (i.width, i.height)
        } else {
            (i.roi.width, i.roi.height)
        };
        Self {
            fx: i.k[0] / bx,
            fy: i.k[4] / by,
            cx: (i.k[2] - f64::from(i.roi.x_offset)) / bx,
            cy: (i.k[5] - f64::from(i.roi.y_offset)) / by,
            model: i.distortion_model.clone(),
            d: i.d.clone(),
            w: f64::from(fw / i.binning_x.max(1)),
            h: f64::from(fh / i.binning_y.max(1)),
        }
    }

    fn distort_radtan(&self, x: f64, y: f64) -> (f64, f64) {
        let mut k = [0.0; 8];
        k[..self.d.len()].copy_from_slice(&self.d);
        let r2 = x * x + y * y;
        let radial = (1.0 + k[0] * r2 + k[1] * r2.powi(2) + k[4] * r2.powi(3))
            / (1.0 + k[5] * r2 + k[6] * r2.powi(2) + k[7] * r2.powi(3));
        (
            x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
            y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y,
        )
    }

    fn fisheye_theta_d(&self, t: f64) -> f64 {
        let k = &self.d;
        t * (1.0 + k[0] * t.powi(2) + k[1] * t.powi(4) + k[2] * t.powi(6) + k[3] * t.powi(8))
    }

    /// The radial profile `r * radial(r^2)` (tangential terms aside), its numerator and
    /// denominator polynomials in `s = r^2` with their derivatives.
    fn radial_parts(&self, r: f64) -> (f64, f64, f64, f64) {
        let mut k = [0.0; 8];
        k[..self.d.len()].copy_from_slice(&self.d);
        let s = r * r;
        let n = 1.0 + k[0] * s + k[1] * s * s + k[4] * s * s * s;
        let d = 1.0 + k[5] * s + k[6] * s * s + k[7] * s * s * s;
        let dn = k[0] + 2.0 * k[1] * s + 3.0 * k[4] * s * s;
        let dd = k[5] + 2.0 * k[6] * s + 3.0 * k[7] * s * s;
        (n, d, dn, dd)
    }

    fn profile(&self, r: f64) -> f64 {
        let (n, d, _, _) = self.radial_parts(r);
        r * n / d
    }

    /// SPEC §2's fold: the first `r` in (0, 100] where the profile's slope
    /// `(N D + 2 s (N' D - N D')) / D^2` is <= 0 or the denominator is <= 0; infinity if none.
    /// A scan, then bisection to f64 resolution.
    fn r_fold(&self) -> f64 {
        let bad = |r: f64| {
            let (n, d, dn, dd) = self.radial_parts(r);
            let s = r * r;
            d <= 0.0 || n * d + 2.0 * s * (dn * d - n * dd) <= 0.0
        };
        let step = 1e-3;
        let mut r = step;
        while r <= 100.0 && !bad(r) {
            r += step;
        }
        if r > 100.0 {
            return f64::INFINITY;
        }
        let (mut lo, mut hi) = (r - step, r);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if bad(mid) { hi = mid } else { lo = mid }
        }
        // The last good point: at a vanishing denominator the profile is still finite there
        // (it grows without bound towards the fold).
        lo
    }

    /// SPEC §2's fisheye fold: the first theta in (0, pi] where d theta_d / d theta <= 0.
    fn theta_fold(&self) -> f64 {
        let k = &self.d;
        let bad = |t: f64| {
            let t2 = t * t;
            1.0 + 3.0 * k[0] * t2
                + 5.0 * k[1] * t2 * t2
                + 7.0 * k[2] * t2.powi(3)
                + 9.0 * k[3] * t2.powi(4)
                <= 0.0
        };
        let pi = std::f64::consts::PI;
        let step = 1e-3;
        let mut t = step;
        while t < pi && !bad(t) {
            t += step;
        }
        if t >= pi {
            return pi;
        }
        let (mut lo, mut hi) = (t - step, t);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if bad(mid) { hi = mid } else { lo = mid }
        }
        hi
    }

    /// The ray of pixel `(u, v)` by SPEC §2: the physical inverse (bisection for the fisheye,
    /// bisection then damped fixed-point iteration for radial-tangential), or the fold's edge
    /// in the point's direction beyond it; `Unsure` where this reference cannot vouch for
    /// either (within a hair of the fold, or where its own iteration does not settle).
    fn ray(&self, u: f64, v: f64) -> RefRay {
        let (xd, yd) = ((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        let rd = xd.hypot(yd);
        if self.d.iter().all(|k| *k == 0.0) {
            return RefRay::Physical([xd, yd, 1.0]);
        }
        if rd == 0.0 {
            return RefRay::Physical([0.0, 0.0, 1.0]);
        }
        if self.model == "equidistant" {
            return self.fisheye_ray(xd, yd, rd);
        }
        let r_fold = self.r_fold();
        let rd_fold = if r_fold.is_finite() {
            self.profile(r_fold)
        } else {
            f64::INFINITY
        };
        if rd >= rd_fold * (1.0 + 1e-9) {
            return RefRay::BeyondFold([xd * r_fold / rd, yd * r_fold / rd, 1.0]);
        }
        if rd >= rd_fold * (1.0 - 1e-6) {
            return RefRay::Unsure;
        }
        let (mut lo, mut hi) = (0.0, r_fold.min(100.0));
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.profile(mid) < rd {
                lo = mid
            } else {
                hi = mid
            }
        }
        let (x, y) = self.newton(xd, yd, xd * lo / rd, yd * lo / rd);
        let (dx, dy) = self.distort_radtan(x, y);
        let settled = (dx - xd).abs() < 1e-12 && (dy - yd).abs() < 1e-12;
        if settled && x.hypot(y) < r_fold * (1.0 - 1e-6) {
            RefRay::Physical([x, y, 1.0])
        } else {
            RefRay::Unsure
        }
    }

    /// Damped Newton iterations for `distort(x, y) = (xd, yd)` from `(x, y)`, with a
    /// central-difference Jacobian and step halving while the residual does not shrink.
    fn newton(&self, xd: f64, yd: f64, mut x: f64, mut y: f64) -> (f64, f64) {
        let res = |x: f64, y: f64| {
            let (dx, dy) = self.distort_radtan(x, y);
            (dx - xd, dy - yd)
        };
        for _ in 0..200 {
            let (fx, fy) = res(x, y);
            let norm = fx.hypot(fy);
            if norm < 1e-15 {
                break;
            }
            let h = 1e-7 * (1.0 + x.hypot(y));
            let (ax, ay) = res(x + h, y);
            let (bx, by) = res(x - h, y);
            let (cx, cy) = res(x, y + h);
            let (ex, ey) = res(x, y - h);
            let (j11, j21) = ((ax - bx) / (2.0 * h), (ay - by) / (2.0 * h));
            let (j12, j22) = ((cx - ex) / (2.0 * h), (cy - ey) / (2.0 * h));
            let det = j11 * j22 - j12 * j21;
            if det == 0.0 || !det.is_finite() {
                break;
            }
            let (sx, sy) = ((j22 * fx - j12 * fy) / det, (j11 * fy - j21 * fx) / det);
            let mut step = 1.0;
            while step > 1e-6 {
                let (nx, ny) = (x - step * sx, y - step * sy);
                let (gx, gy) = res(nx, ny);
                if gx.hypot(gy) < norm {
                    (x, y) = (nx, ny);
                    break;
                }
                step *= 0.5;
            }
            if step <= 1e-6 {
                break;
            }
        }
        (x, y)
    }

    fn fisheye_ray(&self, xd: f64, yd: f64, rd: f64) -> RefRay {
        let t_fold = self.theta_fold();
        let td_fold = self.fisheye_theta_d(t_fold);
        let along = |t: f64| [t.sin() * xd / rd, t.sin() * yd / rd, t.cos()];
        if rd >= td_fold * (1.0 + 1e-9) {
            return RefRay::BeyondFold(along(t_fold));
        }
        if rd >= td_fold * (1.0 - 1e-6) {
            return RefRay::Unsure;
        }
        let (mut lo, mut hi) = (0.0, t_fold);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.fisheye_theta_d(mid) < rd {
                lo = mid
            } else {
                hi = mid
            }
        }
        RefRay::Physical(along(0.5 * (lo + hi)))
    }
}

/// What the reference says of a pixel's ray.
#[derive(Debug, Clone, Copy, PartialEq)]
enum RefRay {
    /// The physical inverse.
    Physical([f64; 3]),
    /// Beyond the fold: SPEC's fold edge in the point's direction.
    BeyondFold([f64; 3]),
    /// Too close to the fold to vouch for either.
    Unsure,
}

impl RefRay {
    fn dir(self) -> Option<[f64; 3]> {
        match self {
            RefRay::Physical(d) | RefRay::BeyondFold(d) => Some(d),
            RefRay::Unsure => None,
        }
    }
}

fn sinusoids(a: &[f64], l: u32) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 0..l {
        for x in a {
            let f = f64::from(1u32 << k) * x;
            out.push(f.sin());
            out.push(f.cos());
        }
    }
    out
}

fn tolerance(l: u32) -> f64 {
    if l <= 4 { 2e-6 } else { 2e-5 }
}

fn close(got: &[f32], want: &[f64], tol: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        prop_assert!(
            (f64::from(*g) - w).abs() <= tol,
            "index {}: got {}, want {}",
            i,
            g,
            w
        );
    }
    Ok(())
}

/// How many cases (boxes, or dense samples) a check compared, of how many it drew.
#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    checked: u64,
    drawn: u64,
    beyond_fold: u64,
}

impl Tally {
    fn add(&mut self, o: Tally) {
        self.checked += o.checked;
        self.drawn += o.drawn;
        self.beyond_fold += o.beyond_fold;
    }
}

/// Sparse KPE of distinct boxes, one at a time and as one batch, against the reference.
/// Points beyond the fold are checked against SPEC's fold-edge rule and counted; a box with
/// a point the reference cannot vouch for is drawn but not checked.
fn check_sparse(cam: &Cam, frs: &[(f64, f64, f64, f64)], l: u32) -> Result<Tally, TestCaseError> {
    let model = CameraModel::new(&cam.info, LensMode::Auto, false)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let r = Reference::new(&cam.info);
    prop_assert_eq!(
        (f64::from(model.width()), f64::from(model.height())),
        (r.w, r.h)
    );
    let params = EncodingParams {
        num_frequencies: l,
        ..EncodingParams::default()
    };
    let n = params.sparse_len();
    let boxes: Vec<PixelBox> = frs
        .iter()
        .map(|fr| {
            box_in(model.width(), model.height(), *fr).validated(
                model.width(),
                model.height(),
                true,
            )
        })
        .collect::<Result<_, _>>()
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let mut batch_angles = vec![0.0f32; 10 * boxes.len()];
    let mut batch_sparse = vec![0.0f32; n * boxes.len()];
    let batch_stats = encode_sparse_batch(
        &model,
        &boxes,
        &params,
        &mut batch_angles,
        &mut batch_sparse,
    )
    .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let mut tally = Tally {
        drawn: boxes.len() as u64,
        ..Tally::default()
    };
    let mut fold_points = 0u64;
    for (i, b) in boxes.iter().enumerate() {
        let pts = [
            ((b.x_min + b.x_max) / 2.0, (b.y_min + b.y_max) / 2.0),
            (b.x_min, b.y_min),
            (b.x_min, b.y_max),
            (b.x_max, b.y_min),
            (b.x_max, b.y_max),
        ];
        let rays: Vec<RefRay> = pts.iter().map(|(u, v)| r.ray(*u, *v)).collect();
        let mut angles = [0.0f32; 10];
        let mut sparse = vec![0.0f32; n];
        let stats = encode_sparse(&model, b, &params, &mut angles, &mut sparse)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        fold_points += u64::from(stats.points_beyond_fold);
        if rays.contains(&RefRay::Unsure) {
            continue;
        }
        let beyond = rays
            .iter()
            .filter(|x| matches!(x, RefRay::BeyondFold(_)))
            .count() as u64;
        prop_assert_eq!(
            u64::from(stats.points_beyond_fold),
            beyond,
            "points beyond the fold"
        );
        let ang: Vec<f64> = rays
            .iter()
            .filter_map(|x| x.dir())
            .flat_map(|[x, y, z]| [x.atan2(z), y.atan2(z)])
            .collect();
        close(&angles, &ang, 2e-6)?;
        let mut want = sinusoids(&ang[..2], l);
        want.extend(sinusoids(&ang[2..], l));
        close(&sparse, &want, tolerance(l))?;
        // The batch path gives the same values for this box among the others.
        close(&batch_angles[10 * i..10 * (i + 1)], &ang, 2e-6)?;
        close(&batch_sparse[n * i..n * (i + 1)], &want, tolerance(l))?;
        tally.checked += 1;
        tally.beyond_fold += beyond;
    }
    prop_assert_eq!(
        u64::from(batch_stats.points_beyond_fold),
        fold_points,
        "batch fold count"
    );
    Ok(tally)
}

fn check_dense(
    cam: &Cam,
    fr: (f64, f64, f64, f64),
    l: u32,
    hgt: u32,
    wid: u32,
    align: bool,
    hwc: bool,
) -> Result<Tally, TestCaseError> {
    let model = CameraModel::new(&cam.info, LensMode::Auto, false)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let r = Reference::new(&cam.info);
    let b = box_in(model.width(), model.height(), fr);
    let params = EncodingParams {
        num_frequencies: l,
        dense: DenseShape {
            height: hgt,
            width: wid,
            align_corners: align,
            layout: if hwc {
                DenseLayout::Hwc
            } else {
                DenseLayout::Chw
            },
        },
        ..EncodingParams::default()
    };
    let (h, w, c) = (hgt as usize, wid as usize, params.dense_channels());
    let pos = |lo: f64, hi: f64, n: usize, i: usize| {
        if align {
            if n == 1 {
                (lo + hi) / 2.0
            } else {
                lo + i as f64 * (hi - lo) / (n - 1) as f64
            }
        } else {
            lo + (i as f64 + 0.5) * (hi - lo) / n as f64
        }
    };
    // NaN marks a sample the reference cannot vouch for (next to the fold): not compared.
    let mut want = vec![0.0f64; params.dense_len()];
    let mut tally = Tally {
        drawn: (h * w) as u64,
        ..Tally::default()
    };
    for i in 0..h {
        for j in 0..w {
            let ray = r.ray(pos(b.x_min, b.x_max, w, j), pos(b.y_min, b.y_max, h, i));
            let (tx, ty) = match ray.dir() {
                Some([x, y, z]) => {
                    tally.checked += 1;
                    tally.beyond_fold += u64::from(matches!(ray, RefRay::BeyondFold(_)));
                    (x.atan2(z), y.atan2(z))
                }
                None => (f64::NAN, f64::NAN),
            };
            for k in 0..l as usize {
                let f = (1u32 << k) as f64;
                let vals = [
                    (f * tx).sin(),
                    (f * tx).cos(),
                    (f * ty).sin(),
                    (f * ty).cos(),
                ];
                for (m, v) in vals.iter().enumerate() {
                    let ch = 4 * k + m;
                    let idx = if hwc {
                        (i * w + j) * c + ch
                    } else {
                        ch * h * w + i * w + j
                    };
                    want[idx] = *v;
                }
            }
        }
    }
    let mut out = vec![0.0f32; params.dense_len()];
    let stats = DenseEncoder::new()
        .encode(&model, &b, &params, &mut out)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    if tally.checked == tally.drawn {
        prop_assert_eq!(
            u64::from(stats.points_beyond_fold),
            tally.beyond_fold,
            "dense points beyond the fold"
        );
    }
    let (got, want): (Vec<f32>, Vec<f64>) = out
        .iter()
        .zip(&want)
        .filter(|(_, w)| !w.is_nan())
        .map(|(g, w)| (*g, *w))
        .unzip();
    prop_assert_eq!(got.len() as u64, tally.checked * 4 * u64::from(l));
    close(&got, &want, tolerance(l))?;
    Ok(tally)
}

/// The exact-inverse requirement: every in-domain pixel's ray re-distorts to the pixel and
/// lies on the physical branch (inside the fold); every pixel flagged beyond the fold is,
/// by the reference, and its ray is SPEC's fold edge in the pixel's direction.
/// The three ways the pipeline undistorts: one pixel (`CameraModel::ray`), a row
/// (`rays_row`, dense grids) and lanes of points (`undistort_points`, sparse boxes).
#[derive(Debug, Clone, Copy, PartialEq)]
enum RayPath {
    Scalar,
    Rows,
    Lanes,
}

/// The round-trip grid of `check_round_trip`: 21 x 21 pixels over the image.
fn round_trip_grid(w: u32, h: u32) -> Vec<(f64, f64)> {
    (0..=20)
        .flat_map(|i| {
            (0..=20).map(move |j| {
                (
                    f64::from(w - 1) * j as f64 / 20.0,
                    f64::from(h - 1) * i as f64 / 20.0,
                )
            })
        })
        .collect()
}

/// The ray (unit) and in-domain flag of every grid pixel, through `path`.
fn grid_rays(model: &CameraModel, grid: &[(f64, f64)], path: RayPath) -> Vec<(DVec3, bool)> {
    let unit = |x: f64, y: f64, z: f64, ok: bool| {
        let d = DVec3::new(x, y, z);
        (d / d.length(), ok)
    };
    match path {
        RayPath::Scalar => grid
            .iter()
            .map(|&(u, v)| {
                let r = model.ray(u, v);
                (r.dir / r.dir.length(), r.in_domain)
            })
            .collect(),
        RayPath::Rows => {
            let mut rows = RayRows::default();
            grid.chunks(21)
                .flat_map(|row| {
                    let us: Vec<f64> = row.iter().map(|p| p.0).collect();
                    model.rays_row(&us, row[0].1, &mut rows);
                    (0..us.len())
                        .map(|j| unit(rows.x[j], rows.y[j], rows.z[j], rows.in_domain[j]))
                        .collect::<Vec<_>>()
                })
                .collect()
        }
        RayPath::Lanes => {
            let n = grid.len();
            let (us, vs): (Vec<f64>, Vec<f64>) = grid.iter().copied().unzip();
            let (mut xd, mut yd, mut x, mut y) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut z, mut ok) = (vec![1.0; n], vec![true; n]);
            let lanes = PointLanes {
                xd: &mut xd,
                yd: &mut yd,
                x: &mut x,
                y: &mut y,
                z: &mut z,
                in_domain: &mut ok,
            };
            let _ = model.undistort_points(&us, &vs, lanes);
            (0..n).map(|k| unit(x[k], y[k], z[k], ok[k])).collect()
        }
    }
}

fn check_round_trip(cam: &Cam, path: RayPath) -> Result<Tally, TestCaseError> {
    let model = CameraModel::new(&cam.info, LensMode::Auto, false)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let grid = round_trip_grid(model.width(), model.height());
    let rays = grid_rays(&model, &grid, path);
    if path != RayPath::Scalar {
        // Each lane decides in-domain exactly as the scalar path does.
        for (k, (scalar, lane)) in grid_rays(&model, &grid, RayPath::Scalar)
            .iter()
            .zip(&rays)
            .enumerate()
        {
            prop_assert_eq!(
                scalar.1,
                lane.1,
                "{:?}: pixel {:?} in-domain differs from the scalar path",
                path,
                grid[k]
            );
        }
    }
    let r = Reference::new(&cam.info);
    let fisheye = r.model == "equidistant";
    let (r_fold, t_fold) = if fisheye {
        (f64::INFINITY, r.theta_fold())
    } else {
        (r.r_fold(), std::f64::consts::PI)
    };
    let mut tally = Tally::default();
    {
        for (&(u, v), &(d, in_domain)) in grid.iter().zip(&rays) {
            tally.drawn += 1;
            let want = r.ray(u, v);
            if let RefRay::Unsure = want {
                continue;
            }
            tally.checked += 1;
            if !in_domain {
                let RefRay::BeyondFold(e) = want else {
                    return Err(TestCaseError::fail(format!(
                        "({u}, {v}) flagged beyond the fold but invertible"
                    )));
                };
                let n = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
                let gap = (d.x - e[0] / n)
                    .abs()
                    .max((d.y - e[1] / n).abs())
                    .max((d.z - e[2] / n).abs());
                prop_assert!(
                    gap <= 1e-9,
                    "({}, {}): fold edge {:?}, want {:?}",
                    u,
                    v,
                    d,
                    e
                );
                tally.beyond_fold += 1;
                continue;
            }
            prop_assert!(
                matches!(want, RefRay::Physical(_)),
                "({}, {}) in the domain, but the reference puts it beyond the fold",
                u,
                v
            );
            let (xd, yd) = ((u - r.cx) / r.fx, (v - r.cy) / r.fy);
            let (rx, ry) = if fisheye {
                let theta = d.z.clamp(-1.0, 1.0).acos();
                prop_assert!(
                    theta <= t_fold * (1.0 + 1e-12),
                    "theta {} past the fold {}",
                    theta,
                    t_fold
                );
                let rho = d.x.hypot(d.y);
                let td = r.fisheye_theta_d(theta);
                if rho == 0.0 {
                    (0.0, 0.0)
                } else {
                    (td * d.x / rho, td * d.y / rho)
                }
            } else {
                let (x, y) = (d.x / d.z, d.y / d.z);
                prop_assert!(
                    x.hypot(y) <= r_fold * (1.0 + 1e-12),
                    "radius {} past the fold {}",
                    x.hypot(y),
                    r_fold
                );
                r.distort_radtan(x, y)
            };
            prop_assert!(
                (rx - xd).abs() <= 1e-9 && (ry - yd).abs() <= 1e-9,
                "({}, {}): {} {} vs {} {}",
                u,
                v,
                rx,
                ry,
                xd,
                yd
            );
        }
    }
    Ok(tally)
}

/// Runs `check` on `cases` cases of `strategy` (seeded from `PROPTEST_RNG_SEED` when set,
/// as `.ci/run` does) and adds up what each compared.
fn counted<S: Strategy>(
    name: &str,
    cases: u32,
    strategy: S,
    check: impl Fn(S::Value) -> Result<Tally, TestCaseError>,
) -> Tally {
    let mut runner = TestRunner::new(ProptestConfig {
        cases,
        ..ProptestConfig::default()
    });
    let total = std::cell::Cell::new(Tally::default());
    let result = runner.run(&strategy, |v| {
        let t = check(v)?;
        let mut sum = total.get();
        sum.add(t);
        total.set(sum);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    let t = total.get();
    println!(
        "{name}: {} of {} cases checked ({:.1} %), {} beyond the fold",
        t.checked,
        t.drawn,
        100.0 * t.checked as f64 / t.drawn.max(1) as f64,
        t.beyond_fold
    );
    t
}

/// At least 95 % of what was drawn was checked.
fn assert_share(name: &str, t: Tally) {
    assert!(t.drawn > 0, "{name}: nothing drawn");
    assert!(
        t.checked as f64 >= 0.95 * t.drawn as f64,
        "{name}: only {} of {} cases checked",
        t.checked,
        t.drawn
    );
}

fn boxes_strategy() -> impl Strategy<Value = Vec<(f64, f64, f64, f64)>> {
    proptest::collection::vec(a_box(), 1..20)
}

#[test]
fn pinhole_sparse_matches_reference() {
    let t = counted(
        "pinhole sparse",
        96,
        (pinhole_cam(), boxes_strategy(), 1u32..=8),
        |(c, b, l)| check_sparse(&c, &b, l),
    );
    assert_eq!(t.checked, t.drawn, "a pinhole camera has no fold");
}

#[test]
fn plumb_bob_sparse_matches_reference() {
    let t = counted(
        "plumb_bob sparse",
        96,
        (plumb_bob_cam(), boxes_strategy(), 1u32..=8),
        |(c, b, l)| check_sparse(&c, &b, l),
    );
    assert_share("plumb_bob sparse", t);
}

#[test]
fn rational_sparse_matches_reference() {
    let t = counted(
        "rational sparse",
        96,
        (rational_cam(), boxes_strategy(), 1u32..=4),
        |(c, b, l)| check_sparse(&c, &b, l),
    );
    assert_share("rational sparse", t);
}

#[test]
fn fisheye_sparse_matches_reference() {
    let t = counted(
        "fisheye sparse",
        96,
        (fisheye_cam(), boxes_strategy(), 1u32..=4),
        |(c, b, l)| check_sparse(&c, &b, l),
    );
    assert_share("fisheye sparse", t);
    assert!(
        t.beyond_fold > 0,
        "no fisheye point beyond its fold was drawn"
    );
}

fn dense_case() -> impl Strategy<Value = ((f64, f64, f64, f64), u32, u32, u32, bool, bool)> {
    (
        a_box(),
        1u32..=6,
        1u32..12,
        1u32..12,
        any::<bool>(),
        any::<bool>(),
    )
}

#[test]
fn dense_matches_reference() {
    let run = |name: &str, cam: BoxedStrategy<Cam>| {
        let t = counted(
            name,
            48,
            (cam, dense_case()),
            |(c, (fr, l, hgt, wid, align, hwc))| check_dense(&c, fr, l, hgt, wid, align, hwc),
        );
        assert_share(name, t);
        t
    };
    let pin = run("pinhole dense", pinhole_cam().boxed());
    assert_eq!(pin.checked, pin.drawn);
    run("plumb_bob dense", plumb_bob_cam().boxed());
    run("rational dense", rational_cam().boxed());
    run("fisheye dense", fisheye_cam().boxed());
}

#[test]
fn undistortion_round_trips_on_the_physical_branch() {
    let mut beyond = 0;
    for (name, cam) in [
        ("plumb_bob", plumb_bob_cam().boxed()),
        ("rational", rational_cam().boxed()),
        ("fisheye", fisheye_cam().boxed()),
    ] {
        for path in [RayPath::Scalar, RayPath::Rows, RayPath::Lanes] {
            let t = counted(
                &format!("{name} round trip, {path:?}"),
                48,
                cam.clone(),
                |c| check_round_trip(&c, path),
            );
            assert_share(name, t);
            beyond += t.beyond_fold;
        }
    }
    assert!(beyond > 0, "no pixel beyond a fold was drawn");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn nothing_panics_on_arbitrary_input(
        k in proptest::array::uniform9(prop_oneof![any::<f64>(), -2000.0f64..2000.0]),
        d in proptest::collection::vec(prop_oneof![any::<f64>(), -1.0f64..1.0], 0..10),
        model in prop_oneof![Just("plumb_bob"), Just("rational_polynomial"), Just("equidistant"), Just(""), Just("weird")],
        w in 0u32..5000, h in 0u32..5000, bx in 0u32..5, by in 0u32..5,
        bb in proptest::array::uniform4(prop_oneof![any::<f64>(), -3000.0f64..3000.0]),
        theta in any::<f64>(), clip in any::<bool>(), kind in 0usize..4, l in 1u32..=16,
    ) {
        let mut i = info(w, h, 1.0, 1.0, 0.0, 0.0, model, d);
        i.k = k;
        i.binning_x = bx;
        i.binning_y = by;
        for rectified in [false, true] {
            let Ok(m) = CameraModel::new(&i, LensMode::Auto, rectified) else { continue };
            let boxes = [PixelBox::from_corners(bb[0], bb[1], bb[2], bb[3]), PixelBox::from_center_size(bb[0], bb[1], bb[2], bb[3], theta)];
            for b in boxes {
                let Ok(b) = b.validated(m.width(), m.height(), clip) else { continue };
                let kind = [EncodingKind::Kpe, EncodingKind::ImageLocation, EncodingKind::Camconv, EncodingKind::Ray][kind];
                let p = EncodingParams { kind, num_frequencies: l, dense: DenseShape { height: 3, width: 4, ..DenseShape::default() }, sparse_points: SparsePoints::CenterCorners, ..EncodingParams::default() };
                let mut a = [0.0f32; 10];
                let mut s = vec![0.0f32; p.sparse_len()];
                let _ = encode_sparse(&m, &b, &p, &mut a, &mut s);
                let mut dn = vec![0.0f32; p.dense_len()];
                let _ = DenseEncoder::new().encode(&m, &b, &p, &mut dn);
                // Wrong buffer sizes are errors, not panics.
                prop_assert!(encode_sparse(&m, &b, &p, &mut a[..3], &mut s).is_err());
                prop_assert!(DenseEncoder::new().encode(&m, &b, &p, &mut dn[1..]).is_err());
            }
        }
    }
}

#[test]
fn every_bad_calibration_class_is_an_error() {
    let good = info(
        640,
        480,
        500.0,
        500.0,
        320.0,
        240.0,
        "plumb_bob",
        vec![0.1, 0.0, 0.0, 0.0, 0.0],
    );
    assert!(CameraModel::new(&good, LensMode::Auto, false).is_ok());
    let bad = |f: &dyn Fn(&mut CameraInfo)| {
        let mut i = good.clone();
        f(&mut i);
        CameraModel::new(&i, LensMode::Auto, false).unwrap_err()
    };
    assert_eq!(bad(&|i| i.k = [0.0; 9]), CalibrationError::Uncalibrated);
    assert!(matches!(
        bad(&|i| i.k[0] = 0.0),
        CalibrationError::BadFocalLength { .. }
    ));
    assert!(matches!(
        bad(&|i| i.k[4] = -3.0),
        CalibrationError::BadFocalLength { .. }
    ));
    assert!(matches!(
        bad(&|i| i.k[0] = f64::NAN),
        CalibrationError::BadFocalLength { .. }
    ));
    assert!(matches!(
        bad(&|i| i.k[0] = f64::INFINITY),
        CalibrationError::BadFocalLength { .. }
    ));
    assert!(matches!(
        bad(&|i| i.k[2] = f64::NAN),
        CalibrationError::BadPrincipalPoint { .. }
    ));
    assert!(matches!(
        bad(&|i| i.d[1] = f64::NAN),
        CalibrationError::NonFiniteDistortion { index: 1 }
    ));
    assert!(matches!(
        bad(&|i| i.distortion_model = "kannala".into()),
        CalibrationError::UnknownModel(_)
    ));
    assert!(matches!(
        bad(&|i| i.d = vec![0.1; 7]),
        CalibrationError::WrongDistortionLength { .. }
    ));
    // The coefficient count decides (SPEC §2): either radial-tangential name takes 4, 5 or
    // 8, and 12 or 14 (thin prism, tilt) are unsupported, said so.
    for (model, n) in [
        ("plumb_bob", 8),
        ("rational_polynomial", 5),
        ("rational_polynomial", 4),
    ] {
        let mut i = good.clone();
        i.distortion_model = model.into();
        i.d = (0..n).map(|k| 0.01 / (k + 1) as f64).collect();
        let m = CameraModel::new(&i, LensMode::Auto, false).expect(model);
        // The same lens as the 8 coefficients with the missing ones zero.
        let mut padded = i.clone();
        padded.d.resize(8, 0.0);
        padded.distortion_model = "rational_polynomial".into();
        let p = CameraModel::new(&padded, LensMode::Auto, false).expect("padded");
        assert_eq!(
            m.ray(600.0, 450.0).dir,
            p.ray(600.0, 450.0).dir,
            "{model} {n}"
        );
    }
    for n in [12, 14] {
        let e = bad(&|i| i.d = vec![0.01; n]);
        assert!(
            matches!(e, CalibrationError::UnsupportedCoefficients { got, .. } if got == n),
            "{e}"
        );
        assert!(e.to_string().contains("not supported"), "{e}");
    }
    assert!(matches!(
        bad(&|i| {
            i.distortion_model = "equidistant".into();
            i.d = vec![0.1; 5];
        }),
        CalibrationError::WrongDistortionLength { .. }
    ));
    assert!(matches!(
        bad(&|i| i.width = 0),
        CalibrationError::EmptyImage { .. }
    ));
    let mut rect = good.clone();
    rect.p = [0.0; 12];
    assert!(matches!(
        CameraModel::new(&rect, LensMode::Auto, true).unwrap_err(),
        CalibrationError::BadProjection { .. }
    ));
    // lens: pinhole ignores D entirely, even a broken one.
    let mut nan_d = good.clone();
    nan_d.d[0] = f64::NAN;
    assert!(CameraModel::new(&nan_d, LensMode::Pinhole, false).is_ok());
}

/// The pipeline's `points_beyond_fold` counter: for a wide fisheye whose fold lies inside the
/// image, it equals the number of sample points (sparse and dense) the reference puts beyond
/// the fold, and the encodings there follow SPEC's fold-edge rule.
#[test]
fn the_pipeline_counts_points_beyond_the_fold() {
    use kpe_node::config::Parameters;
    use kpe_node::msgs::vision_msgs::{Detection2D, Detection2DArray};
    use kpe_node::pipeline::Pipeline;
    // theta_d = theta (1 - 0.12 theta^2) folds at theta = 1.667 (95.5 degrees off axis).
    let mut cam = info(
        1000,
        800,
        200.0,
        200.0,
        500.0,
        400.0,
        "equidistant",
        vec![-0.12, 0.0, 0.0, 0.0],
    );
    cam.header.stamp.sec = 7;
    let r = Reference::new(&cam);
    let mut p = Parameters::default();
    for (k, v) in [
        ("mode", "both"),
        ("dense.height", "8"),
        ("dense.width", "8"),
    ] {
        p.set_from_str(k, v).expect(k);
    }
    let mut pipe = Pipeline::new(&p.pipeline_config());
    pipe.push_camera_info(cam);
    let mut det = Detection2D::default();
    (det.bbox.center.position.x, det.bbox.center.position.y) = (499.5, 399.5);
    (det.bbox.size_x, det.bbox.size_y) = (999.0, 799.0);
    let mut dets = Detection2DArray {
        detections: vec![det],
        ..Detection2DArray::default()
    };
    dets.header.stamp.sec = 7;
    pipe.push_detections(dets, 0);
    let frame = pipe.next_frame().expect("a frame").to_message();
    assert_eq!(frame.rois.len(), 1);
    let roi = &frame.rois[0];
    let (x0, y0, x1, y1) = (roi.x_min, roi.y_min, roi.x_max, roi.y_max);
    let mut points = vec![
        ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
        (x0, y0),
        (x0, y1),
        (x1, y0),
        (x1, y1),
    ];
    for i in 0..8 {
        for j in 0..8 {
            points.push((
                x0 + (j as f64 + 0.5) * (x1 - x0) / 8.0,
                y0 + (i as f64 + 0.5) * (y1 - y0) / 8.0,
            ));
        }
    }
    let rays: Vec<RefRay> = points.iter().map(|(u, v)| r.ray(*u, *v)).collect();
    assert!(!rays.contains(&RefRay::Unsure));
    let beyond = rays
        .iter()
        .filter(|x| matches!(x, RefRay::BeyondFold(_)))
        .count() as u64;
    assert!(
        beyond >= 4,
        "the corners at least lie beyond the fold: {beyond}"
    );
    assert_eq!(pipe.counters().points_beyond_fold, beyond);
    // The corner angles are the fold edge's in each corner's direction.
    for (k, ray) in rays[1..5].iter().enumerate() {
        let Some([x, y, z]) = ray.dir() else {
            panic!("corner {k}")
        };
        let (tx, ty) = (x.atan2(z), y.atan2(z));
        let got = (
            f64::from(roi.angles[2 + 2 * k]),
            f64::from(roi.angles[3 + 2 * k]),
        );
        assert!(
            (got.0 - tx).abs() <= 2e-6 && (got.1 - ty).abs() <= 2e-6,
            "corner {k}: {got:?} vs ({tx}, {ty})"
        );
    }
}

/// Calibrations of real devices (their published numbers): an OAK-D's factory rational
/// model at 250 x 250 and a ZED's rational model, plus the coefficient counts drivers
/// publish under the other name (rational_polynomial with 5, plumb_bob with 8). Boxes on a
/// grid over each image, against the f64 reference and SPEC §2's fold rule.
#[test]
fn real_device_calibrations_encode_as_the_reference() {
    let oak_d = [-3.475, -38.57, 0.0, 0.0, 286.44, -3.641, -36.69, 279.05];
    let zed = [-4.262, 46.50, 0.0, 0.0, -23.26, -4.168, 46.08, -19.76];
    let cams = [
        (
            "OAK-D",
            info(
                250,
                250,
                202.6,
                202.6,
                125.3,
                124.8,
                "rational_polynomial",
                oak_d.to_vec(),
            ),
        ),
        (
            "ZED",
            info(
                1280,
                720,
                528.9,
                528.9,
                645.2,
                361.7,
                "rational_polynomial",
                zed.to_vec(),
            ),
        ),
        // A phone driver's rational_polynomial with only the plumb_bob five.
        (
            "rational with 5",
            info(
                640,
                480,
                500.0,
                500.0,
                320.0,
                240.0,
                "rational_polynomial",
                vec![-0.2, 0.05, 1e-3, -1e-3, 0.0],
            ),
        ),
        (
            "plumb_bob with 8",
            info(
                640,
                480,
                500.0,
                500.0,
                320.0,
                240.0,
                "plumb_bob",
                oak_d.to_vec(),
            ),
        ),
    ];
    let grid: Vec<(f64, f64, f64, f64)> = (0..6)
        .flat_map(|i| {
            (0..6).map(move |j| {
                (
                    i as f64 / 6.0,
                    j as f64 / 6.0,
                    0.1 + i as f64 / 8.0,
                    0.1 + j as f64 / 9.0,
                )
            })
        })
        .collect();
    for (name, info) in cams {
        let cam = Cam { info };
        let mut t = Tally::default();
        for frs in grid.chunks(9) {
            match check_sparse(&cam, frs, 4) {
                Ok(x) => t.add(x),
                Err(e) => panic!("{name}: {e}"),
            }
        }
        // A box is skipped only when the reference cannot vouch for a point (a hair from
        // the fold); nearly all must be compared.
        assert!(
            t.checked + 2 >= t.drawn,
            "{name}: {} of {} boxes compared",
            t.checked,
            t.drawn
        );
        println!(
            "{name}: {} of {} boxes compared, {} points beyond the fold",
            t.checked, t.drawn, t.beyond_fold
        );
    }
    // 12 and 14 coefficients (thin prism, tilt) are a clear "unsupported", not a guess.
    for n in [12, 14] {
        let i = info(
            640,
            480,
            500.0,
            500.0,
            320.0,
            240.0,
            "rational_polynomial",
            vec![0.01; n],
        );
        let e = kpe_node::geometry::CameraModel::new(&i, kpe_node::geometry::LensMode::Auto, false)
            .expect_err("unsupported");
        assert!(e.to_string().contains("not supported"), "{e}");
    }
}
