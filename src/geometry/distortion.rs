//! Lens distortion models and their exact inverses.
//!
//! OpenCV's radial-tangential (`plumb_bob`, `rational_polynomial`) and fisheye (`equidistant`)
//! models map an ideal normalised point to a distorted one. We need the inverse. A fixed number
//! of fixed-point iterations (what `cv::undistortPoints` does) is not exact for strong
//! distortion, so we solve with safeguarded Newton iterations to machine precision.
//!
//! A strong barrel lens folds over: past some radius the distorted radius shrinks again, and
//! distorted points beyond the fold's radius have no physical inverse (any "root" a solver finds
//! there lies on the far, non-physical branch). Each model finds its fold once, at construction,
//! and points beyond it are mapped to the fold's edge and reported as outside the model's domain.

/// Largest undistorted radius (normalised units) searched for the fold of a radial-tangential
/// lens: tan(89.4 deg). Beyond it the lens is treated as monotonic.
const RADTAN_R_CAP: f64 = 100.0;
/// Largest ray angle from the optical axis searched for the fold of a fisheye lens.
const FISHEYE_THETA_CAP: f64 = std::f64::consts::PI;
/// Newton stops when the residual of the distorted point is below this (normalised units),
/// or when its step no longer changes the point: f64 rounding keeps residuals near 1e-16.
const NEWTON_TOL: f64 = 1e-14;
const NEWTON_MAX_ITER: usize = 30;
/// A solve counts as converged when its residual is below this.
const CONVERGED_TOL: f64 = 1e-12;
/// The vectorised many-point path accepts a residual up to this (still 10x inside SPEC's
/// 1e-9 round trip, and 1e4x below what an f32 output can show).
const LANE_TOL: f64 = 1e-10;

/// An undistorted point and whether it lies inside the model's invertible domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Undistorted {
    /// The ray, not normalised: `(x, y, 1)` for perspective models, unit length for fisheye.
    pub ray: [f64; 3],
    pub in_domain: bool,
}

/// A radial-tangential model evaluated at one point.
struct Eval {
    x: f64,
    y: f64,
    /// Radial factor and its derivative with respect to r^2.
    f: f64,
    df: f64,
    /// The distorted point.
    dx: f64,
    dy: f64,
}

/// OpenCV radial-tangential distortion: `k1 k2 p1 p2 k3 k4 k5 k6` (missing ones are zero).
#[derive(Debug, Clone, PartialEq)]
pub struct RadialTangential {
    k: [f64; 8],
    /// Undistorted radius of the fold (or `RADTAN_R_CAP`).
    r_fold: f64,
    /// Distorted radius at the fold, ignoring tangential terms.
    rd_fold: f64,
}

impl RadialTangential {
    /// Builds the model; `coeffs` holds up to 8 finite coefficients in OpenCV order.
    pub fn new(coeffs: &[f64]) -> Self {
        let mut k = [0.0; 8];
        for (dst, src) in k.iter_mut().zip(coeffs) {
            *dst = *src;
        }
        let mut model = Self {
            k,
            r_fold: RADTAN_R_CAP,
            rd_fold: f64::INFINITY,
        };
        model.r_fold = find_fold(|r| model.radial_derivative(r), RADTAN_R_CAP);
        model.rd_fold = model.r_fold * model.radial_factor(model.r_fold * model.r_fold).0;
        if model.r_fold >= RADTAN_R_CAP && model.radial_derivative(RADTAN_R_CAP) > 0.0 {
            model.rd_fold = f64::INFINITY;
        }
        model
    }

    /// Radial factor `(1 + k1 r2 + k2 r4 + k3 r6) / (1 + k4 r2 + k5 r4 + k6 r6)` and its
    /// derivative with respect to `r2`.
    #[inline(always)]
    fn radial_factor(&self, r2: f64) -> (f64, f64) {
        let [k1, k2, _, _, k3, k4, k5, k6] = self.k;
        let num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
        let dnum = k1 + r2 * (2.0 * k2 + r2 * 3.0 * k3);
        let dden = k4 + r2 * (2.0 * k5 + r2 * 3.0 * k6);
        let inv = 1.0 / den;
        (num * inv, (dnum * den - num * dden) * inv * inv)
    }

    /// d/dr of the distorted radius `r * radial(r^2)`; non-positive at the fold, and negative
    /// where the rational denominator has crossed zero.
    fn radial_derivative(&self, r: f64) -> f64 {
        let [_, _, _, _, _, k4, k5, k6] = self.k;
        let r2 = r * r;
        let den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
        if den <= 0.0 {
            return -1.0;
        }
        let (f, df) = self.radial_factor(r2);
        f + 2.0 * r2 * df
    }

    /// Distorts an ideal normalised point.
    #[inline]
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let e = self.eval::<true>(x, y);
        (e.dx, e.dy)
    }

    /// The model at `(x, y)`: the distorted point and what Newton's method needs.
    #[inline(always)]
    fn eval<const RATIONAL: bool>(&self, x: f64, y: f64) -> Eval {
        let [_, _, p1, p2, ..] = self.k;
        let r2 = x * x + y * y;
        let (f, df) = self.factor::<RATIONAL>(r2);
        Eval {
            x,
            y,
            f,
            df,
            dx: x * f + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            dy: y * f + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        }
    }

    /// The Newton step `J^-1 (distort(x, y) - (xd, yd))` at an evaluated point.
    #[inline(always)]
    fn newton_step(&self, e: &Eval, xd: f64, yd: f64) -> (f64, f64) {
        let [_, _, p1, p2, ..] = self.k;
        let (x, y, f, df) = (e.x, e.y, e.f, e.df);
        let (ex, ey) = (e.dx - xd, e.dy - yd);
        let j11 = f + 2.0 * x * x * df + 2.0 * p1 * y + 6.0 * p2 * x;
        let j12 = 2.0 * x * y * df + 2.0 * p1 * x + 2.0 * p2 * y;
        let j22 = f + 2.0 * y * y * df + 6.0 * p1 * y + 2.0 * p2 * x;
        let inv_det = 1.0 / (j11 * j22 - j12 * j12);
        (
            (j22 * ex - j12 * ey) * inv_det,
            (j11 * ey - j12 * ex) * inv_det,
        )
    }

    /// Undistorts, starting Newton from `guess` (an ideal point near the answer), or from the
    /// radial-only inverse when `guess` is `None`. A guess that leaves Newton stalled (it
    /// ends beyond the fold) is tried again from the radial inverse, so whether a point lies
    /// beyond the fold never depends on the start.
    pub fn undistort_from(&self, xd: f64, yd: f64, guess: Option<(f64, f64)>) -> Undistorted {
        let u = self.solve_from(xd, yd, guess);
        if u.in_domain || guess.is_none() {
            return u;
        }
        self.solve_from(xd, yd, None)
    }

    fn solve_from(&self, xd: f64, yd: f64, guess: Option<(f64, f64)>) -> Undistorted {
        let rd = (xd * xd + yd * yd).sqrt();
        if rd == 0.0 {
            return Undistorted {
                ray: [0.0, 0.0, 1.0],
                in_domain: true,
            };
        }
        if rd >= self.rd_fold {
            return self.clamped(xd, yd, rd);
        }
        let (mut x, mut y) = match guess {
            Some(g) => g,
            None => {
                let r = solve_monotonic(
                    |r| {
                        let (f, df) = self.radial_factor(r * r);
                        (r * f - rd, f + 2.0 * r * r * df)
                    },
                    rd,
                    self.r_fold,
                );
                (xd * r / rd, yd * r / rd)
            }
        };
        let r_limit2 = self.r_fold * self.r_fold;
        let residual_at = |x: f64, y: f64| {
            let e = self.eval::<true>(x, y);
            ((e.dx - xd).abs().max((e.dy - yd).abs()), e)
        };
        let mut residual = f64::INFINITY;
        for _ in 0..NEWTON_MAX_ITER {
            let (r, e) = residual_at(x, y);
            residual = r;
            if residual <= NEWTON_TOL {
                break;
            }
            let (mut sx, mut sy) = self.newton_step(&e, xd, yd);
            if !(sx.is_finite() && sy.is_finite()) {
                break;
            }
            // Stay on the physical branch: halve steps that would cross the fold.
            let mut tries = 0;
            while (x - sx).powi(2) + (y - sy).powi(2) > r_limit2 && tries < 60 {
                sx *= 0.5;
                sy *= 0.5;
                tries += 1;
            }
            x -= sx;
            y -= sy;
            if sx.abs().max(sy.abs()) <= 1e-16 * (1.0 + x.abs().max(y.abs())) {
                residual = residual_at(x, y).0;
                break;
            }
        }
        if residual <= CONVERGED_TOL && x.is_finite() && y.is_finite() {
            Undistorted {
                ray: [x, y, 1.0],
                in_domain: true,
            }
        } else {
            self.clamped(xd, yd, rd)
        }
    }

    /// The point on the fold's edge in the direction of the distorted point.
    fn clamped(&self, xd: f64, yd: f64, rd: f64) -> Undistorted {
        let s = self.r_fold / rd;
        Undistorted {
            ray: [xd * s, yd * s, 1.0],
            in_domain: false,
        }
    }

    /// Undistorts many points at once: `x, y` hold Newton starts on entry and the answers on
    /// return. A fixed number of branch-free Newton steps runs over all lanes (so it
    /// vectorises), then each lane is verified; a lane that did not converge onto the physical
    /// branch is solved again by the careful scalar path. Returns the points beyond the fold.
    #[inline(always)]
    pub fn undistort_lanes(
        &self,
        xd: &[f64],
        yd: &[f64],
        x: &mut [f64],
        y: &mut [f64],
        in_domain: &mut [bool],
    ) -> u32 {
        if self.is_rational() {
            self.lanes::<true>(xd, yd, x, y, in_domain)
        } else {
            self.lanes::<false>(xd, yd, x, y, in_domain)
        }
    }

    /// True when the denominator coefficients k4..k6 are used.
    fn is_rational(&self) -> bool {
        self.k[5..].iter().any(|k| *k != 0.0)
    }

    /// `radial_factor`, without the division when the model has no denominator.
    #[inline(always)]
    fn factor<const RATIONAL: bool>(&self, r2: f64) -> (f64, f64) {
        if RATIONAL {
            self.radial_factor(r2)
        } else {
            let [k1, k2, _, _, k3, ..] = self.k;
            (
                1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)),
                k1 + r2 * (2.0 * k2 + r2 * 3.0 * k3),
            )
        }
    }

    #[inline(always)]
    fn lanes<const RATIONAL: bool>(
        &self,
        xd: &[f64],
        yd: &[f64],
        x: &mut [f64],
        y: &mut [f64],
        in_domain: &mut [bool],
    ) -> u32 {
        // Two steps from the table's start (within ~1e-5) reach ~1e-16 (quadratic
        // convergence); the check below sends any lane that did not to the careful path.
        const STEPS: usize = 2;
        let n = xd
            .len()
            .min(yd.len())
            .min(x.len())
            .min(y.len())
            .min(in_domain.len());
        let (xd, yd, x, y) = (&xd[..n], &yd[..n], &mut x[..n], &mut y[..n]);
        // Written as zipped iterators so the compiler sees no bounds checks and vectorises.
        for _ in 0..STEPS {
            for (((x, y), xd), yd) in x.iter_mut().zip(y.iter_mut()).zip(xd).zip(yd) {
                let e = self.eval::<RATIONAL>(*x, *y);
                let (sx, sy) = self.newton_step(&e, *xd, *yd);
                *x -= sx;
                *y -= sy;
            }
        }
        let r_limit2 = self.r_fold * self.r_fold;
        let mut beyond = 0;
        const CHUNK: usize = 64;
        let mut bad = [false; CHUNK];
        for (c, ((xs, ys), (xds, yds))) in x
            .chunks_mut(CHUNK)
            .zip(y.chunks_mut(CHUNK))
            .zip(xd.chunks(CHUNK).zip(yd.chunks(CHUNK)))
            .enumerate()
        {
            for ((((x, y), xd), yd), bad) in xs
                .iter()
                .zip(ys.iter())
                .zip(xds)
                .zip(yds)
                .zip(bad.iter_mut())
            {
                let e = self.eval::<RATIONAL>(*x, *y);
                let (ex, ey) = (e.dx - xd, e.dy - yd);
                let r2 = x * x + y * y;
                // NaN fails both comparisons and so takes the careful path too.
                *bad = !(ex.abs().max(ey.abs()) <= LANE_TOL && r2 <= r_limit2);
            }
            for (j, bad) in bad.iter().enumerate().take(xs.len()) {
                let i = c * CHUNK + j;
                in_domain[i] = true;
                if *bad {
                    // Usually nearly there (slow convergence close to the fold): continue from
                    // the current point when it is a finite point on the physical branch.
                    let (xi, yi) = (xs[j], ys[j]);
                    let start = (xi.is_finite() && yi.is_finite() && xi * xi + yi * yi <= r_limit2)
                        .then_some((xi, yi));
                    let u = self.undistort_from(xds[j], yds[j], start);
                    (xs[j], ys[j], in_domain[i]) = (u.ray[0], u.ray[1], u.in_domain);
                    beyond += u32::from(!u.in_domain);
                }
            }
        }
        beyond
    }
}

/// OpenCV fisheye (equidistant) distortion: `theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Equidistant {
    pub(super) k: [f64; 4],
    pub(super) theta_fold: f64,
    pub(super) theta_d_fold: f64,
    /// Newton starts for the many-point path (see `fisheye_lanes`).
    pub(super) starts: super::fisheye_lanes::ThetaTable,
}

impl Equidistant {
    pub fn new(coeffs: &[f64]) -> Self {
        let mut k = [0.0; 4];
        for (dst, src) in k.iter_mut().zip(coeffs) {
            *dst = *src;
        }
        let mut model = Self {
            k,
            theta_fold: FISHEYE_THETA_CAP,
            theta_d_fold: f64::INFINITY,
            starts: Default::default(),
        };
        model.theta_fold = find_fold(|t| model.eval(t).1, FISHEYE_THETA_CAP);
        model.theta_d_fold = model.eval(model.theta_fold).0;
        model.starts = super::fisheye_lanes::ThetaTable::new(&model);
        model
    }

    /// `theta_d(theta)` and its derivative.
    #[inline(always)]
    pub(super) fn eval(&self, t: f64) -> (f64, f64) {
        let [k1, k2, k3, k4] = self.k;
        let t2 = t * t;
        let poly = 1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
        let dpoly = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
        (t * poly, dpoly)
    }

    /// Undistorts a distorted normalised point into a unit ray; `Z = cos(theta)` so rays beyond
    /// 90 degrees point backwards.
    pub fn undistort(&self, xd: f64, yd: f64) -> Undistorted {
        let rd = (xd * xd + yd * yd).sqrt();
        if rd == 0.0 {
            return Undistorted {
                ray: [0.0, 0.0, 1.0],
                in_domain: true,
            };
        }
        let in_domain = rd < self.theta_d_fold;
        let theta = if in_domain {
            solve_monotonic(
                |t| {
                    let (f, df) = self.eval(t);
                    (f - rd, df)
                },
                rd,
                self.theta_fold,
            )
        } else {
            self.theta_fold
        };
        let (s, c) = theta.sin_cos();
        Undistorted {
            ray: [s * xd / rd, s * yd / rd, c],
            in_domain,
        }
    }
}

/// A lens's distortion, chosen from `CameraInfo.distortion_model`.
#[derive(Debug, Clone, PartialEq)]
pub enum Distortion {
    /// No distortion: the ray is `(x, y, 1)`.
    None,
    RadialTangential(RadialTangential),
    Equidistant(Equidistant),
}

impl Distortion {
    pub fn undistort(&self, xd: f64, yd: f64) -> Undistorted {
        match self {
            Distortion::None => Undistorted {
                ray: [xd, yd, 1.0],
                in_domain: true,
            },
            Distortion::RadialTangential(m) => m.undistort_from(xd, yd, None),
            Distortion::Equidistant(m) => m.undistort(xd, yd),
        }
    }
}

/// First point in `(0, cap]` where `derivative` stops being positive, located by a scan and a
/// bisection; `cap` when it stays positive.
fn find_fold(derivative: impl Fn(f64) -> f64, cap: f64) -> f64 {
    const STEPS: usize = 4096;
    let mut lo = 0.0;
    for i in 1..=STEPS {
        // Denser near the axis, where real lenses fold.
        let t = (i as f64 / STEPS as f64).powi(2) * cap;
        let d = derivative(t);
        if d.is_nan() || d <= 0.0 {
            let mut hi = t;
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if derivative(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return lo;
        }
        lo = t;
    }
    cap
}

/// Root of an increasing function on `[0, hi]` by Newton's method kept inside a shrinking
/// bracket. `f` returns value and derivative. A step that would leave the bracket, or that
/// is not under half the step before last, is a bisection instead: near a fold the
/// derivative is small and plain Newton can bounce between the bracket's two ends, each
/// bounce shrinking it by almost nothing (found by the round-trip property test).
pub(super) fn solve_monotonic(f: impl Fn(f64) -> (f64, f64), start: f64, hi: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    let mut t = start.clamp(lo, hi);
    let (mut step, mut step_before) = (hi - lo, hi - lo);
    for _ in 0..200 {
        let (v, dv) = f(t);
        if v == 0.0 {
            return t;
        }
        if v < 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        let newton = t - v / dv;
        let next = if newton > lo && newton < hi && (2.0 * v).abs() <= (step_before * dv).abs() {
            newton
        } else {
            0.5 * (lo + hi)
        };
        step_before = step;
        step = (next - t).abs();
        if step <= 1e-17 * t.abs().max(1e-300) || hi - lo <= f64::EPSILON * hi {
            return next;
        }
        t = next;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radtan_round_trip_strong_barrel() {
        let m = RadialTangential::new(&[-0.4, 0.15, 0.001, -0.0005, -0.02]);
        for i in -20..=20 {
            for j in -20..=20 {
                let (xd, yd) = (i as f64 * 0.03, j as f64 * 0.03);
                let u = m.undistort_from(xd, yd, None);
                if u.in_domain {
                    let (x, y) = m.distort(u.ray[0], u.ray[1]);
                    assert!(
                        (x - xd).abs() < 1e-12 && (y - yd).abs() < 1e-12,
                        "{xd} {yd}"
                    );
                }
            }
        }
    }

    #[test]
    fn fisheye_near_its_fold_converges_instead_of_bouncing() {
        // Found by the round-trip property: from the start theta = rd, plain Newton bounced
        // between the two ends of its bracket (the derivative is 0.12 there) for all 200
        // iterations and returned theta ~ rd, which distorts to 2.66, not 2.39.
        let m = Equidistant::new(&[
            0.010489051931381615,
            0.009301742209851142,
            0.0009494171461164146,
            -0.0004000763791776195,
        ]);
        let (xd, yd) = (-965.5 / 452.3962976842813, -484.7 / 452.3962976842813);
        let u = m.undistort(xd, yd);
        assert!(u.in_domain);
        let theta = u.ray[2].acos();
        let rd = xd.hypot(yd);
        assert!((m.eval(theta).0 - rd).abs() < 1e-12, "theta {theta}");
    }

    #[test]
    fn fisheye_beyond_ninety_degrees() {
        let m = Equidistant::new(&[0.0, 0.0, 0.0, 0.0]);
        let u = m.undistort(2.0, 0.0);
        assert!(u.in_domain);
        assert!(u.ray[2] < 0.0);
        assert!((u.ray[0] - 2.0f64.sin()).abs() < 1e-15);
    }
}
