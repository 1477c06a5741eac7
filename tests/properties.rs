//! Property tests: random cameras of every lens model and random boxes, checked against an
//! f64 evaluation of SPEC §2-§3 written here (direct sin/cos/atan, no ladder, our own
//! inverse by bisection), the exact undistortion round trip, bad calibrations, and no panics.

use kpe_node::encoding::{
    DenseEncoder, DenseLayout, DenseShape, EncodingKind, EncodingParams, SparsePoints,
    encode_sparse, encode_sparse_batch,
};
use kpe_node::geometry::{CalibrationError, CameraModel, LensMode, PixelBox};
use kpe_node::msgs::sensor_msgs::{CameraInfo, RegionOfInterest};
use proptest::prelude::*;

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

    /// The ray by damped fixed-point iteration (radial-tangential) or bisection (fisheye);
    /// `None` where the reference cannot vouch for a unique physical answer.
    fn ray(&self, u: f64, v: f64) -> Option<[f64; 3]> {
        let (xd, yd) = ((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        if self.d.iter().all(|k| *k == 0.0) {
            return Some([xd, yd, 1.0]);
        }
        if self.model == "equidistant" {
            let rd = xd.hypot(yd);
            if rd == 0.0 {
                return Some([0.0, 0.0, 1.0]);
            }
            // Bisection on [0, pi] where theta_d is increasing; give up if it is not monotonic.
            let mut t_max = 0.0;
            while t_max < std::f64::consts::PI
                && self.fisheye_theta_d(t_max + 1e-3) > self.fisheye_theta_d(t_max)
            {
                t_max += 1e-3;
            }
            // Rays end at the backward axis: angles past pi wrap around.
            let t_max = t_max.min(std::f64::consts::PI);
            if self.fisheye_theta_d(t_max) <= rd * (1.0 + 1e-9) {
                return None;
            }
            let (mut lo, mut hi) = (0.0, t_max);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if self.fisheye_theta_d(mid) < rd {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            let t = 0.5 * (lo + hi);
            return Some([t.sin() * xd / rd, t.sin() * yd / rd, t.cos()]);
        }
        // The physical branch ends where the radial profile r * radial(r^2) stops rising.
        let profile = |r: f64| {
            // Tangential terms aside: the radial part alone.
            let mut k = [0.0; 8];
            k[..self.d.len()].copy_from_slice(&self.d);
            let r2 = r * r;
            r * (1.0 + k[0] * r2 + k[1] * r2.powi(2) + k[4] * r2.powi(3))
                / (1.0 + k[5] * r2 + k[6] * r2.powi(2) + k[7] * r2.powi(3))
        };
        let mut r_fold = 0.0;
        while r_fold < 50.0 && profile(r_fold + 1e-4) > profile(r_fold) {
            r_fold += 1e-4;
        }
        let rd = xd.hypot(yd);
        if rd == 0.0 {
            return Some([0.0, 0.0, 1.0]);
        }
        if rd >= profile(r_fold) {
            return None;
        }
        // Bisection for the radial-only answer, then damped fixed-point polishing.
        let (mut lo, mut hi) = (0.0, r_fold);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if profile(mid) < rd {
                lo = mid
            } else {
                hi = mid
            }
        }
        let (mut x, mut y) = (xd * lo / rd, yd * lo / rd);
        for _ in 0..2000 {
            let (dx, dy) = self.distort_radtan(x, y);
            x -= 0.5 * (dx - xd);
            y -= 0.5 * (dy - yd);
        }
        let (dx, dy) = self.distort_radtan(x, y);
        let physical = x.hypot(y) < r_fold * 0.999;
        ((dx - xd).abs() < 1e-12 && (dy - yd).abs() < 1e-12 && physical).then_some([x, y, 1.0])
    }

    fn angles(&self, u: f64, v: f64) -> Option<(f64, f64)> {
        self.ray(u, v).map(|[x, y, z]| (x.atan2(z), y.atan2(z)))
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

/// Checks sparse KPE of one box against the reference; skips boxes whose points the
/// reference cannot invert (beyond the fold).
fn check_sparse(cam: &Cam, fr: (f64, f64, f64, f64), l: u32) -> Result<(), TestCaseError> {
    let model = CameraModel::new(&cam.info, LensMode::Auto, false)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let r = Reference::new(&cam.info);
    prop_assert_eq!(
        (f64::from(model.width()), f64::from(model.height())),
        (r.w, r.h)
    );
    let b = box_in(model.width(), model.height(), fr)
        .validated(model.width(), model.height(), true)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let pts = [
        ((b.x_min + b.x_max) / 2.0, (b.y_min + b.y_max) / 2.0),
        (b.x_min, b.y_min),
        (b.x_min, b.y_max),
        (b.x_max, b.y_min),
        (b.x_max, b.y_max),
    ];
    let mut ang = Vec::new();
    for (u, v) in pts {
        match r.angles(u, v) {
            Some((tx, ty)) => ang.extend([tx, ty]),
            None => return Ok(()),
        }
    }
    let params = EncodingParams {
        num_frequencies: l,
        ..EncodingParams::default()
    };
    let mut angles = [0.0f32; 10];
    let mut sparse = vec![0.0f32; params.sparse_len()];
    encode_sparse(&model, &b, &params, &mut angles, &mut sparse)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    close(&angles, &ang, 2e-6)?;
    let mut want = sinusoids(&ang[..2], l);
    want.extend(sinusoids(&ang[2..], l));
    close(&sparse, &want, tolerance(l))?;
    // The batch path gives the same values.
    let mut angles_b = vec![0.0f32; 20];
    let mut sparse_b = vec![0.0f32; 2 * params.sparse_len()];
    encode_sparse_batch(&model, &[b, b], &params, &mut angles_b, &mut sparse_b)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    close(&angles_b[10..], &ang, 2e-6)?;
    close(&sparse_b[params.sparse_len()..], &want, tolerance(l))?;
    Ok(())
}

fn check_dense(
    cam: &Cam,
    fr: (f64, f64, f64, f64),
    l: u32,
    hgt: u32,
    wid: u32,
    align: bool,
    hwc: bool,
) -> Result<(), TestCaseError> {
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
    let mut want = vec![0.0f64; params.dense_len()];
    for i in 0..h {
        for j in 0..w {
            let Some((tx, ty)) = r.angles(pos(b.x_min, b.x_max, w, j), pos(b.y_min, b.y_max, h, i))
            else {
                return Ok(());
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
    DenseEncoder::new()
        .encode(&model, &b, &params, &mut out)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    close(&out, &want, tolerance(l))
}

/// The exact-inverse requirement: every in-domain pixel's ray re-distorts to the pixel.
fn check_round_trip(cam: &Cam) -> Result<(), TestCaseError> {
    let model = CameraModel::new(&cam.info, LensMode::Auto, false)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let r = Reference::new(&cam.info);
    let (w, h) = (model.width(), model.height());
    for i in 0..=20 {
        for j in 0..=20 {
            let (u, v) = (
                f64::from(w - 1) * j as f64 / 20.0,
                f64::from(h - 1) * i as f64 / 20.0,
            );
            let ray = model.ray(u, v);
            let (xd, yd) = ((u - r.cx) / r.fx, (v - r.cy) / r.fy);
            if !ray.in_domain {
                // Then our reference must not find a physical inverse either.
                prop_assert!(
                    r.ray(u, v).is_none(),
                    "({}, {}) flagged beyond the fold but invertible",
                    u,
                    v
                );
                continue;
            }
            let d = ray.dir;
            let (rx, ry) = if r.model == "equidistant" {
                let theta = (d.z / d.length()).clamp(-1.0, 1.0).acos();
                let rho = d.x.hypot(d.y);
                let td = r.fisheye_theta_d(theta);
                if rho == 0.0 {
                    (0.0, 0.0)
                } else {
                    (td * d.x / rho, td * d.y / rho)
                }
            } else {
                r.distort_radtan(d.x / d.z, d.y / d.z)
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
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn pinhole_sparse_matches_reference(cam in pinhole_cam(), fr in a_box(), l in 1u32..=8) {
        check_sparse(&cam, fr, l)?;
    }

    #[test]
    fn plumb_bob_sparse_matches_reference(cam in plumb_bob_cam(), fr in a_box(), l in 1u32..=8) {
        check_sparse(&cam, fr, l)?;
    }

    #[test]
    fn rational_sparse_matches_reference(cam in rational_cam(), fr in a_box(), l in 1u32..=4) {
        check_sparse(&cam, fr, l)?;
    }

    #[test]
    fn fisheye_sparse_matches_reference(cam in fisheye_cam(), fr in a_box(), l in 1u32..=4) {
        check_sparse(&cam, fr, l)?;
    }

    #[test]
    fn dense_matches_reference(
        which in 0usize..4, pin in pinhole_cam(), pb in plumb_bob_cam(), rat in rational_cam(), fe in fisheye_cam(),
        fr in a_box(), l in 1u32..=6, hgt in 1u32..12, wid in 1u32..12, align in any::<bool>(), hwc in any::<bool>(),
    ) {
        let cam = vec![pin, pb, rat, fe].swap_remove(which);
        check_dense(&cam, fr, l, hgt, wid, align, hwc)?;
    }

    #[test]
    fn undistortion_round_trips(which in 0usize..3, pb in plumb_bob_cam(), rat in rational_cam(), fe in fisheye_cam()) {
        let cam = vec![pb, rat, fe].swap_remove(which);
        check_round_trip(&cam)?;
    }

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
