//! `CameraModel`: a validated CameraInfo with `image_geometry` semantics.

use glam::DVec3;
use thiserror::Error;

use super::lens::{Lens, PointLanes, RayRows};
use crate::msgs::sensor_msgs::CameraInfo;

/// The published image size of a CameraInfo: `roi` size (or the full size when `roi` is
/// zero) divided by binning (0 meaning 1), as image_geometry computes it.
pub fn published_size(info: &CameraInfo) -> (u32, u32) {
    let roi = &info.roi;
    let (w, h) = if roi.width == 0 || roi.height == 0 {
        (info.width, info.height)
    } else {
        (roi.width, roi.height)
    };
    (w / info.binning_x.max(1), h / info.binning_y.max(1))
}

/// How to treat the distortion coefficients (parameter `lens`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LensMode {
    /// Use D when any coefficient is non-zero.
    #[default]
    Auto,
    /// Ignore D: the paper's exact `atan((u - cx) / fx)`.
    Pinhole,
}

/// Why a CameraInfo cannot be used. The frame it belongs to is skipped.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrationError {
    #[error("camera matrix K is all zero (uncalibrated camera)")]
    Uncalibrated,
    #[error("focal length must be finite and positive, got fx={fx}, fy={fy}")]
    BadFocalLength { fx: f64, fy: f64 },
    #[error("principal point must be finite, got cx={cx}, cy={cy}")]
    BadPrincipalPoint { cx: f64, cy: f64 },
    #[error(
        "projection matrix P has no usable focal length (fx={fx}, fy={fy}) but image_is_rectified is set"
    )]
    BadProjection { fx: f64, fy: f64 },
    #[error("distortion coefficient D[{index}] is not finite")]
    NonFiniteDistortion { index: usize },
    #[error(
        "distortion coefficient D[{index}] = {value:e} is beyond ±{MAX_DISTORTION_COEFFICIENT:e}"
    )]
    DistortionOutOfRange { index: usize, value: f64 },
    #[error(
        "unknown distortion model {0:?} (expected plumb_bob, rational_polynomial or equidistant)"
    )]
    UnknownModel(String),
    #[error("distortion model {model} takes {expected} coefficients, got {got}")]
    WrongDistortionLength {
        model: String,
        expected: &'static str,
        got: usize,
    },
    #[error(
        "distortion model {model} with {got} coefficients (thin prism or tilt terms) is not supported: kpe_node takes 4, 5 or 8"
    )]
    UnsupportedCoefficients { model: String, got: usize },
    #[error("image size is zero ({width}x{height} after roi and binning)")]
    EmptyImage { width: u32, height: u32 },
}

/// A viewing ray through a pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Direction in the camera's optical frame (x right, y down, z forward); not normalised.
    pub dir: DVec3,
    /// False when the pixel lies beyond the fold of the distortion model, where the model has no
    /// physical inverse; the ray is then the edge of the modelled field of view.
    pub in_domain: bool,
}

impl Ray {
    /// `(theta_x, theta_y) = (atan2(X, Z), atan2(Y, Z))`.
    #[inline]
    pub fn angles(&self) -> (f64, f64) {
        (self.dir.x.atan2(self.dir.z), self.dir.y.atan2(self.dir.z))
    }
}

/// The largest distortion coefficient accepted. Real lenses stay within a few hundred even in
/// the rational model; fuzzing found that coefficients near 1e280 make every undistortion
/// crawl through subnormal and overflowing arithmetic (a model took 53 s to build).
pub const MAX_DISTORTION_COEFFICIENT: f64 = 1e6;
/// The camera of one CameraInfo, mapping published-image pixels to rays.
#[derive(Debug, Clone)]
pub struct CameraModel {
    width: u32,
    height: u32,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    lens: Lens,
    distortion_model: String,
}

/// `info` with subnormal numbers in K, D, R and P set to zero. No real calibration holds one,
/// but arithmetic on them is about a hundred times slower on x86: fuzzing found a CameraInfo
/// with a 2.5e-321 coefficient that took minutes to build a model from.
fn flush_subnormals(info: &CameraInfo) -> CameraInfo {
    let flush = |v: &mut f64| {
        if v.is_subnormal() {
            *v = 0.0;
        }
    };
    let mut out = info.clone();
    out.k.iter_mut().for_each(flush);
    out.d.iter_mut().for_each(flush);
    out.r.iter_mut().for_each(flush);
    out.p.iter_mut().for_each(flush);
    out
}

impl CameraModel {
    /// Validates `info` and builds the model. `rectified` selects the P path (no distortion).
    pub fn new(
        info: &CameraInfo,
        lens: LensMode,
        rectified: bool,
    ) -> Result<Self, CalibrationError> {
        let flushed = flush_subnormals(info);
        let info = &flushed;
        let bx = f64::from(info.binning_x.max(1));
        let by = f64::from(info.binning_y.max(1));
        let roi = &info.roi;
        let (width, height) = published_size(info);
        if width == 0 || height == 0 {
            return Err(CalibrationError::EmptyImage { width, height });
        }

        let (fx, fy, cx, cy) = if rectified {
            let p = &info.p;
            (p[0], p[5], p[2], p[6])
        } else {
            let k = &info.k;
            if k.iter().all(|v| *v == 0.0) {
                return Err(CalibrationError::Uncalibrated);
            }
            (k[0], k[4], k[2], k[5])
        };
        if !(fx.is_finite() && fy.is_finite() && fx > 0.0 && fy > 0.0) {
            return Err(if rectified {
                CalibrationError::BadProjection { fx, fy }
            } else {
                CalibrationError::BadFocalLength { fx, fy }
            });
        }
        if !(cx.is_finite() && cy.is_finite()) {
            return Err(CalibrationError::BadPrincipalPoint { cx, cy });
        }

        let use_d = !rectified && lens == LensMode::Auto;
        let lens_model = if use_d {
            Self::validated_lens_model(info)?
        } else {
            None
        };
        let mut model = Self {
            width,
            height,
            fx: fx / bx,
            fy: fy / by,
            cx: (cx - f64::from(roi.x_offset)) / bx,
            cy: (cy - f64::from(roi.y_offset)) / by,
            lens: Lens::Pinhole,
            distortion_model: String::new(),
        };
        if let Some(name) = lens_model {
            let (fx, fy, cx, cy) = (model.fx, model.fy, model.cx, model.cy);
            let normalise = |u: f64, v: f64| ((u - cx) / fx, (v - cy) / fy);
            model.lens = Lens::new(name, &info.d, (width, height), normalise);
            model.distortion_model = name.to_string();
        }
        Ok(model)
    }

    /// The distortion model of `info` once its D is checked, `None` for a pinhole camera.
    fn validated_lens_model(info: &CameraInfo) -> Result<Option<&str>, CalibrationError> {
        let d = &info.d;
        if let Some(index) = d.iter().position(|v| !v.is_finite()) {
            return Err(CalibrationError::NonFiniteDistortion { index });
        }
        if let Some((index, &value)) = d
            .iter()
            .enumerate()
            .find(|(_, v)| v.abs() > MAX_DISTORTION_COEFFICIENT)
        {
            return Err(CalibrationError::DistortionOutOfRange { index, value });
        }
        let name = info.distortion_model.as_str();
        // As in OpenCV and image_geometry, the coefficient count decides, not the name (drivers
        // publish rational_polynomial with 5 and plumb_bob with 8); missing ones are zero.
        let radtan = matches!(name, "plumb_bob" | "rational_polynomial");
        if radtan && matches!(d.len(), 12 | 14) {
            return Err(CalibrationError::UnsupportedCoefficients {
                model: name.to_string(),
                got: d.len(),
            });
        }
        let (expected, ok): (&'static str, bool) = match name {
            "plumb_bob" | "rational_polynomial" => ("4, 5 or 8", matches!(d.len(), 0 | 4 | 5 | 8)),
            "equidistant" | "fisheye" => ("4", matches!(d.len(), 0 | 4)),
            "" if d.iter().all(|v| *v == 0.0) => ("0", true),
            _ => return Err(CalibrationError::UnknownModel(name.to_string())),
        };
        if !ok {
            return Err(CalibrationError::WrongDistortionLength {
                model: name.to_string(),
                expected,
                got: d.len(),
            });
        }
        // All-zero D is a pinhole camera; report it as such.
        Ok((!d.iter().all(|v| *v == 0.0)).then_some(name))
    }

    /// Normalised distorted coordinates of a published-image pixel.
    #[inline]
    pub fn normalise(&self, u: f64, v: f64) -> (f64, f64) {
        ((u - self.cx) / self.fx, (v - self.cy) / self.fy)
    }

    /// The viewing ray through published-image pixel `(u, v)`.
    #[inline]
    pub fn ray(&self, u: f64, v: f64) -> Ray {
        let (xd, yd) = self.normalise(u, v);
        let und = self.lens.undistort(xd, yd, u, v);
        Ray {
            dir: DVec3::from_array(und.ray),
            in_domain: und.in_domain,
        }
    }

    /// Rays through the pixels `(us[j], v)` of one row, written as `x[j], y[j], z[j]`
    /// (not normalised); `scratch` holds the row's distorted coordinates. Returns the number
    /// of pixels beyond the distortion model's fold.
    #[inline(always)]
    pub fn rays_row(&self, us: &[f64], v: f64, rows: &mut RayRows) -> u32 {
        rows.resize(us.len());
        let (ix, iy) = (self.inv_fx(), self.inv_fy());
        let yv = (v - self.cy) * iy;
        for ((xd, yd), u) in rows.xd.iter_mut().zip(rows.yd.iter_mut()).zip(us) {
            *xd = (u - self.cx) * ix;
            *yd = yv;
        }
        self.lens.undistort_row(us, v, rows)
    }

    /// The rays `(x[j], y[j], z[j])` of pixels `(us[j], vs[j])` and whether each is inside
    /// the lens's fold, solved together in vectorised Newton steps from a table of starts
    /// (`z` is 1 for a radial-tangential lens, whose `z` lane is left alone; rays are unit
    /// vectors for a fisheye). `None` for a pinhole camera. Returns the points beyond the fold.
    #[inline(always)]
    pub fn undistort_points(&self, us: &[f64], vs: &[f64], out: PointLanes<'_>) -> Option<u32> {
        for (((xd, yd), u), v) in out.xd.iter_mut().zip(out.yd.iter_mut()).zip(us).zip(vs) {
            (*xd, *yd) = self.normalise(*u, *v);
        }
        self.lens.undistort_lanes(us, vs, out)
    }

    /// True for a lens with a distortion model (radial-tangential or fisheye).
    pub fn is_distorted(&self) -> bool {
        !self.lens.is_pinhole()
    }

    /// True when every ray is `(x, y, 1)` (pinhole and radial-tangential lenses), so angles
    /// are `atan(x)`, `atan(y)`; a fisheye's rays need `atan2` against `z`.
    pub fn rays_have_unit_z(&self) -> bool {
        self.lens.rays_have_unit_z()
    }

    /// True when the ray of a pixel depends on `u` through `x` only and on `v` through `y`
    /// only, so dense encodings are separable.
    pub fn is_pinhole(&self) -> bool {
        self.lens.is_pinhole()
    }

    /// Published image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Effective intrinsics of the published image.
    pub fn fx(&self) -> f64 {
        self.fx
    }
    pub fn fy(&self) -> f64 {
        self.fy
    }
    /// `1 / fx` and `1 / fy`, for hot loops.
    #[inline]
    pub fn inv_fx(&self) -> f64 {
        1.0 / self.fx
    }
    #[inline]
    pub fn inv_fy(&self) -> f64 {
        1.0 / self.fy
    }
    pub fn cx(&self) -> f64 {
        self.cx
    }
    pub fn cy(&self) -> f64 {
        self.cy
    }
    /// The distortion model as received, or "" when the pinhole path is used.
    pub fn distortion_model(&self) -> &str {
        &self.distortion_model
    }
    /// The lens, behind its one interface.
    pub fn lens(&self) -> &Lens {
        &self.lens
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn subnormal_calibration_numbers_are_flushed_to_zero() {
        let mut info = crate::msgs::sensor_msgs::CameraInfo {
            d: vec![-0.1, 0.01, 2.53e-321, -1e-310, 1e-300],
            ..Default::default()
        };
        info.k = [500.0, 1e-312, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0];
        info.p[3] = -4e-320;
        info.r[8] = 1.0;
        let f = super::flush_subnormals(&info);
        assert_eq!(f.d, vec![-0.1, 0.01, 0.0, 0.0, 1e-300]);
        assert_eq!(f.k, [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0]);
        assert_eq!((f.p[3], f.r[8]), (0.0, 1.0));
    }
}

#[cfg(test)]
mod range_tests {
    use super::*;

    #[test]
    fn absurd_distortion_coefficients_are_a_bad_calibration() {
        let mut info = CameraInfo {
            width: 640,
            height: 480,
            distortion_model: "plumb_bob".into(),
            d: vec![-0.2, 0.05, 0.0, 0.0, 0.0],
            k: [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        assert!(CameraModel::new(&info, LensMode::Auto, false).is_ok());
        info.d[1] = 4.5e279;
        let e = CameraModel::new(&info, LensMode::Auto, false).err();
        assert!(
            matches!(
                e,
                Some(CalibrationError::DistortionOutOfRange { index: 1, .. })
            ),
            "{e:?}"
        );
    }
}

#[cfg(test)]
mod guess_tests {
    use super::*;

    #[test]
    fn many_point_starts_are_the_one_point_starts_bit_for_bit() {
        // KITTI's strong barrel lens, whose image corners lie beyond the fold (NaN nodes):
        // points inside, on cell edges, outside the table on every side, huge and NaN.
        let info = crate::commands::bench::kitti_camera(true);
        let m = CameraModel::new(&info, LensMode::Auto, false).expect("model");
        let mut pts: Vec<(f64, f64)> = (0..5000)
            .map(|i| {
                let t = f64::from(i);
                ((t * 7.31) % 1300.0 - 30.0, (t * 3.17) % 420.0 - 20.0)
            })
            .collect();
        pts.extend([
            (0.0, 0.0),
            (1242.0, 375.0),
            (4.0, 8.0),
            (1e300, -1e300),
            (-1e30, 5.0),
            (f64::NAN, 3.0),
            (3.0, f64::INFINITY),
        ]);
        let (us, vs): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        let (mut x, mut y) = (vec![0.0; us.len()], vec![0.0; us.len()]);
        let Lens::RadialTangential { guess, .. } = m.lens() else {
            panic!("KITTI's lens is radial-tangential");
        };
        guess.guess_lanes(&us, &vs, &mut x, &mut y);
        let mut nan = 0;
        for (j, (u, v)) in pts.iter().enumerate() {
            let (gx, gy) = guess.guess_clamped(*u, *v);
            assert_eq!(
                (gx.to_bits(), gy.to_bits()),
                (x[j].to_bits(), y[j].to_bits()),
                "({u}, {v})"
            );
            nan += usize::from(gx.is_nan());
        }
        assert!(nan > 0, "no start came from a node beyond the fold");
    }
}
