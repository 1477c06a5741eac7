//! OpenCV's radial-tangential lens (`plumb_bob`, `rational_polynomial`) and its exact
//! inverse: safeguarded Newton iterations to machine precision, from a start that the guess
//! table (`guess_table.rs`) gives within a few digits, one point or many lanes at a time.

use super::lanes::Undistorted;
use super::solve::{find_fold, solve_monotonic};

/// Largest undistorted radius (normalised units) searched for the fold of a radial-tangential
/// lens: tan(89.4 deg). Beyond it the lens is treated as monotonic.
const RADTAN_R_CAP: f64 = 100.0;
/// The vectorised many-point path accepts a residual up to this (still 10x inside SPEC's
/// 1e-9 round trip, and 1e4x below what an f32 output can show).
const LANE_TOL: f64 = 1e-10;
/// Newton stops when the residual of the distorted point is below this (normalised units),
/// or when its step no longer changes the point: f64 rounding keeps residuals near 1e-16.
const NEWTON_TOL: f64 = 1e-14;
const NEWTON_MAX_ITER: usize = 30;
/// A solve counts as converged when its residual is below this.
const CONVERGED_TOL: f64 = 1e-12;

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

    /// The distorted radius of the fold, ignoring tangential terms (infinite without one).
    pub fn fold_radius(&self) -> f64 {
        self.rd_fold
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
}
