//! `CameraModel`: a validated CameraInfo with `image_geometry` semantics.

use glam::DVec3;
use thiserror::Error;

use super::distortion::{Distortion, Equidistant, RadialTangential};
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

/// Scratch and results of [`CameraModel::rays_row`], reused across rows and frames.
#[derive(Debug, Clone, Default)]
pub struct RayRows {
    /// The guess table's two rows around the current row, blended.
    blend: Vec<[f64; 2]>,
    xd: Vec<f64>,
    yd: Vec<f64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub in_domain: Vec<bool>,
}

impl RayRows {
    /// The per-sample lanes of numbers.
    fn lanes(&mut self) -> [&mut Vec<f64>; 5] {
        [
            &mut self.xd,
            &mut self.yd,
            &mut self.x,
            &mut self.y,
            &mut self.z,
        ]
    }

    /// Room for rows of `n` samples, so that later rows of that size do not allocate.
    pub fn reserve(&mut self, n: usize) {
        for v in self.lanes() {
            v.reserve(n.saturating_sub(v.len()));
        }
        self.in_domain
            .reserve(n.saturating_sub(self.in_domain.len()));
    }

    fn resize(&mut self, n: usize) {
        for v in self.lanes() {
            v.resize(n, 0.0);
        }
        self.in_domain.resize(n, true);
    }
}

/// Finest stride (published pixels) of the table of undistorted points that seeds Newton's
/// method: close enough that one Newton step reaches ~1e-12, so the vectorised dense path
/// usually needs just one.
const MIN_GUESS_STRIDE: f64 = 4.0;
/// The largest distortion coefficient accepted. Real lenses stay within a few hundred even in
/// the rational model; fuzzing found that coefficients near 1e280 make every undistortion
/// crawl through subnormal and overflowing arithmetic (a model took 53 s to build).
pub const MAX_DISTORTION_COEFFICIENT: f64 = 1e6;
/// Largest table (16 bytes a node): 4 MiB, about 40 ms to build once per calibration.
const MAX_GUESS_NODES: f64 = 262_144.0;

/// Caller-owned lanes for [`CameraModel::undistort_points`]: the normalised distorted points
/// (scratch), the rays and whether each is inside the fold, all of one length.
pub struct PointLanes<'a> {
    pub xd: &'a mut [f64],
    pub yd: &'a mut [f64],
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub z: &'a mut [f64],
    pub in_domain: &'a mut [bool],
}

/// The camera of one CameraInfo, mapping published-image pixels to rays.
#[derive(Debug, Clone)]
pub struct CameraModel {
    width: u32,
    height: u32,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    distortion: Distortion,
    distortion_model: String,
    /// Undistorted points on a grid (radial-tangential lenses only): a Newton start within
    /// a few digits of the answer, so each solve takes one or two iterations.
    guess: GuessTable,
}

#[derive(Debug, Clone, Default)]
struct GuessTable {
    stride: f64,
    cols: usize,
    rows: usize,
    /// `(x, y)` per node, NaN where the node is outside the model's domain.
    points: Vec<[f64; 2]>,
}

impl GuessTable {
    /// The cell of `(u, v)` (the nearest one for points outside the table): its top-left
    /// node and the position inside it, in cell units.
    #[inline(always)]
    fn cell(&self, u: f64, v: f64) -> (u32, f64, f64) {
        let (fu, fv) = (u / self.stride, v / self.stride);
        let cmax = self.cols.saturating_sub(2) as f64;
        let rmax = self.rows.saturating_sub(2) as f64;
        // NaN-safe: `max`/`min` return the number, so a NaN pixel lands on cell 0.
        let c = fu.floor().max(0.0).min(cmax);
        let r = fv.floor().max(0.0).min(rmax);
        // In range: the table has at most MAX_GUESS_NODES nodes.
        let cols = u32::try_from(self.cols).unwrap_or(u32::MAX);
        let node = (r as u32).wrapping_mul(cols).wrapping_add(c as u32);
        (node, fu - c, fv - r)
    }

    /// The bilinear blend of the cell at `node` at `(a, b)`; NaN when a corner is beyond the
    /// fold or outside the table.
    #[inline(always)]
    fn blend(&self, node: u32, a: f64, b: f64) -> (f64, f64) {
        let pair = |k: usize| match self.points.get(k..k.saturating_add(2)) {
            Some([p, q]) => [p[0], p[1], q[0], q[1]],
            _ => [f64::NAN; 4],
        };
        let (top, bottom) = (pair(node as usize), pair(node as usize + self.cols));
        let lerp = |k: usize| {
            (1.0 - b) * ((1.0 - a) * top[k] + a * top[k + 2])
                + b * ((1.0 - a) * bottom[k] + a * bottom[k + 2])
        };
        (lerp(0), lerp(1))
    }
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
        let (distortion, distortion_model) = if use_d {
            Self::distortion(info)?
        } else {
            (Distortion::None, String::new())
        };

        let mut model = Self {
            width,
            height,
            fx: fx / bx,
            fy: fy / by,
            cx: (cx - f64::from(roi.x_offset)) / bx,
            cy: (cy - f64::from(roi.y_offset)) / by,
            distortion,
            distortion_model,
            guess: GuessTable::default(),
        };
        model.guess = model.build_guess_table();
        Ok(model)
    }

    fn distortion(info: &CameraInfo) -> Result<(Distortion, String), CalibrationError> {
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
        if d.iter().all(|v| *v == 0.0) {
            // All-zero D is a pinhole camera; report it as such.
            return Ok((Distortion::None, String::new()));
        }
        let distortion = match name {
            "equidistant" | "fisheye" => Distortion::Equidistant(Equidistant::new(d)),
            _ => Distortion::RadialTangential(RadialTangential::new(d)),
        };
        Ok((distortion, name.to_string()))
    }

    fn build_guess_table(&self) -> GuessTable {
        let Distortion::RadialTangential(m) = &self.distortion else {
            return GuessTable::default();
        };
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let stride = MIN_GUESS_STRIDE.max((w * h / MAX_GUESS_NODES).sqrt().ceil());
        let cols = (w / stride).ceil() as usize + 1;
        let rows = (h / stride).ceil() as usize + 1;
        let mut points = Vec::with_capacity(cols * rows);
        for r in 0..rows {
            let mut prev: Option<(f64, f64)> = None;
            for c in 0..cols {
                let (xd, yd) = self.normalise(c as f64 * stride, r as f64 * stride);
                // The neighbour's answer is an excellent start; the solver verifies anyway.
                let u = m.undistort_from(xd, yd, prev);
                prev = u.in_domain.then_some((u.ray[0], u.ray[1]));
                points.push(if u.in_domain {
                    [u.ray[0], u.ray[1]]
                } else {
                    [f64::NAN, f64::NAN]
                });
            }
        }
        GuessTable {
            stride,
            cols,
            rows,
            points,
        }
    }

    /// Bilinear interpolation in the guess table, when the four nodes around `(u, v)` exist.
    #[inline(always)]
    fn guess(&self, u: f64, v: f64) -> Option<(f64, f64)> {
        let g = &self.guess;
        let (fu, fv) = (u / g.stride, v / g.stride);
        let (last_c, last_r) = (g.cols as f64 - 1.0, g.rows as f64 - 1.0);
        let inside = fu >= 0.0 && fv >= 0.0 && fu < last_c && fv < last_r;
        let (x, y) = self.guess_clamped(u, v);
        (inside && x.is_finite() && y.is_finite()).then_some((x, y))
    }

    /// Bilinear interpolation in the guess table, extrapolated from the nearest cell for
    /// points outside it: branch-light, for the many-point path, whose verification catches a
    /// poor start (and a NaN one, from nodes beyond the fold).
    #[inline(always)]
    fn guess_clamped(&self, u: f64, v: f64) -> (f64, f64) {
        let (node, a, b) = self.guess.cell(u, v);
        self.guess.blend(node, a, b)
    }

    /// `guess_clamped` for many points: the cells are found in one loop, which vectorises
    /// (`GuessTable::cell` gives a u32 index, a conversion the vector units have where a
    /// usize one stays scalar), and blended in a second. Same-process timing on the bench's
    /// KITTI boxes: 7-8 % off distorted sparse KPE.
    #[inline(always)]
    fn guess_lanes(&self, us: &[f64], vs: &[f64], x: &mut [f64], y: &mut [f64]) {
        const CHUNK: usize = 64;
        let g = &self.guess;
        let (mut node, mut a, mut b) = ([0u32; CHUNK], [0.0f64; CHUNK], [0.0f64; CHUNK]);
        let lanes = us.chunks(CHUNK).zip(vs.chunks(CHUNK));
        for ((us, vs), (x, y)) in lanes.zip(x.chunks_mut(CHUNK).zip(y.chunks_mut(CHUNK))) {
            // Three arrays, not one of triples, so that the loop vectorises.
            let cells = node.iter_mut().zip(a.iter_mut().zip(b.iter_mut()));
            for ((u, v), (node, (a, b))) in us.iter().zip(vs).zip(cells) {
                (*node, *a, *b) = g.cell(*u, *v);
            }
            let cells = node.iter().zip(a.iter().zip(&b));
            for ((x, y), (node, (a, b))) in x.iter_mut().zip(y.iter_mut()).zip(cells) {
                (*x, *y) = g.blend(*node, *a, *b);
            }
        }
    }

    /// Newton starts for a row: the two table rows around `v` are blended once (over the
    /// columns the row spans), then each pixel interpolates along the blended row. Pixels
    /// without table support start at their distorted position.
    #[inline(always)]
    fn guess_row(&self, us: &[f64], v: f64, rows: &mut RayRows) {
        let RayRows {
            xd,
            yd,
            x,
            y,
            blend,
            ..
        } = rows;
        let g = &self.guess;
        let inv = 1.0 / g.stride;
        let fv = v * inv;
        let r = fv.floor();
        let b = fv - r;
        let table_row = |rr: usize| g.points.get(rr * g.cols..(rr + 1) * g.cols);
        let usable = fv >= 0.0 && (r as usize) + 1 < g.rows;
        let (Some(top), Some(bottom), true) =
            (table_row(r as usize), table_row(r as usize + 1), usable)
        else {
            x.copy_from_slice(xd);
            y.copy_from_slice(yd);
            return;
        };
        // Only the columns this row of samples spans (grid rows are sorted by u).
        let (first, last) = (
            us.first().copied().unwrap_or(0.0),
            us.last().copied().unwrap_or(0.0),
        );
        let lo = (first.min(last) * inv).floor().max(0.0) as usize;
        let hi = ((first.max(last) * inv).floor().max(0.0) as usize + 2).min(g.cols);
        // Room for a whole table row at once: a wider box later must not allocate.
        blend.clear();
        blend.reserve(g.cols);
        if lo < hi {
            blend.extend(
                top[lo..hi]
                    .iter()
                    .zip(&bottom[lo..hi])
                    .map(|(t, bo)| [(1.0 - b) * t[0] + b * bo[0], (1.0 - b) * t[1] + b * bo[1]]),
            );
        }
        for ((((u, x), y), xd), yd) in us
            .iter()
            .zip(x.iter_mut())
            .zip(y.iter_mut())
            .zip(xd.iter())
            .zip(yd.iter())
        {
            let fu = u * inv;
            let c = fu.floor();
            let a = fu - c;
            let node = if fu >= 0.0 && c as usize >= lo {
                blend.get(c as usize - lo..c as usize - lo + 2)
            } else {
                None
            };
            let guess = node.map(|n| {
                (
                    (1.0 - a) * n[0][0] + a * n[1][0],
                    (1.0 - a) * n[0][1] + a * n[1][1],
                )
            });
            // A NaN node (outside the model's domain) falls back to the distorted position.
            (*x, *y) = match guess {
                Some((gx, gy)) if gx.is_finite() && gy.is_finite() => (gx, gy),
                _ => (*xd, *yd),
            };
        }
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
        let und = match &self.distortion {
            Distortion::RadialTangential(m) => m.undistort_from(xd, yd, self.guess(u, v)),
            other => other.undistort(xd, yd),
        };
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
        match &self.distortion {
            Distortion::None => {
                rows.x.copy_from_slice(&rows.xd);
                rows.y.copy_from_slice(&rows.yd);
                rows.z.fill(1.0);
                rows.in_domain.fill(true);
                0
            }
            Distortion::RadialTangential(m) => {
                self.guess_row(us, v, rows);
                rows.z.fill(1.0);
                let RayRows {
                    xd,
                    yd,
                    x,
                    y,
                    in_domain,
                    ..
                } = rows;
                m.undistort_lanes(xd, yd, x, y, in_domain)
            }
            Distortion::Equidistant(m) => {
                let RayRows {
                    xd,
                    yd,
                    x,
                    y,
                    z,
                    in_domain,
                    ..
                } = rows;
                m.undistort_lanes(xd, yd, [x, y, z], in_domain)
            }
        }
    }

    /// The rays `(x[j], y[j], z[j])` of pixels `(us[j], vs[j])` and whether each is inside
    /// the lens's fold, solved together in vectorised Newton steps from a table of starts
    /// (`z` is 1 for a radial-tangential lens, whose `z` lane is left alone; rays are unit
    /// vectors for a fisheye). `None` for a pinhole camera. Returns the points beyond the fold.
    #[inline(always)]
    pub fn undistort_points(&self, us: &[f64], vs: &[f64], out: PointLanes<'_>) -> Option<u32> {
        let PointLanes {
            xd,
            yd,
            x,
            y,
            z,
            in_domain,
        } = out;
        for (((xd, yd), u), v) in xd.iter_mut().zip(yd.iter_mut()).zip(us).zip(vs) {
            (*xd, *yd) = self.normalise(*u, *v);
        }
        match &self.distortion {
            Distortion::None => None,
            Distortion::RadialTangential(m) => {
                self.guess_lanes(us, vs, x, y);
                Some(m.undistort_lanes(xd, yd, x, y, in_domain))
            }
            Distortion::Equidistant(m) => Some(m.undistort_lanes(xd, yd, [x, y, z], in_domain)),
        }
    }

    /// True for a lens with a distortion model (radial-tangential or fisheye).
    pub fn is_distorted(&self) -> bool {
        !matches!(self.distortion, Distortion::None)
    }

    /// True for a fisheye (`equidistant`) lens.
    pub fn is_equidistant(&self) -> bool {
        matches!(self.distortion, Distortion::Equidistant(_))
    }

    /// True when the ray of a pixel depends on `u` through `x` only and on `v` through `y`
    /// only, so dense encodings are separable.
    pub fn is_pinhole(&self) -> bool {
        matches!(self.distortion, Distortion::None)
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
    pub fn distortion_kind(&self) -> &Distortion {
        &self.distortion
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
        m.guess_lanes(&us, &vs, &mut x, &mut y);
        let mut nan = 0;
        for (j, (u, v)) in pts.iter().enumerate() {
            let (gx, gy) = m.guess_clamped(*u, *v);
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
