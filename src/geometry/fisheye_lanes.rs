//! The fisheye inverse for many points at once.
//!
//! `theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8)` is one-dimensional, so a table of
//! `theta` at evenly spaced distorted radii, built once per calibration, starts each point
//! within about `step^2` of its root; two Newton steps then reach f64 rounding. Every lane is
//! verified by its residual, and one that fails (near a fold, where the table is poor) is
//! solved again by the careful scalar path, so the result never depends on the table's luck.
//! Sine and cosine of `theta` come from Taylor polynomials, so the whole loop vectorises.

use super::distortion::{Equidistant, Undistorted, solve_monotonic};
use std::f64::consts::{FRAC_PI_2, PI};

/// Nodes of the start table (32 KiB; a fisheye model with its table builds in under 1 ms).
const NODES: usize = 4096;
/// Newton steps every lane takes from its table start.
const STEPS: usize = 1;
/// Largest residual in `theta_d` (radians) a lane may keep: 1e4x below what an f32 output
/// can show, and the scalar solver's own acceptance.
const LANE_TOL: f64 = 1e-12;

/// `theta` at distorted radii `0, step, 2 step, ...` up to the fold's distorted radius.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ThetaTable {
    theta: Vec<f64>,
    inv_step: f64,
}

impl ThetaTable {
    pub fn new(m: &Equidistant) -> Self {
        let top = m.theta_d_fold;
        if !(top.is_finite() && top > 0.0) {
            return Self::default();
        }
        let step = top / (NODES - 1) as f64;
        let mut theta = Vec::with_capacity(NODES);
        let mut prev = 0.0;
        for i in 0..NODES {
            let rd = i as f64 * step;
            // The previous node's root is an excellent start for this one.
            prev = solve_monotonic(
                |t| {
                    let (f, df) = m.eval(t);
                    (f - rd, df)
                },
                prev,
                m.theta_fold,
            );
            theta.push(prev);
        }
        Self {
            theta,
            inv_step: 1.0 / step,
        }
    }

    /// Linear interpolation at `rd`, extrapolated from the last cell beyond it.
    #[inline(always)]
    fn start(&self, rd: f64) -> f64 {
        let last = self.theta.len().saturating_sub(2) as f64;
        let f = rd * self.inv_step;
        // NaN-safe: `max`/`min` return the number, so a NaN radius lands on cell 0.
        let c = f.floor().max(0.0).min(last);
        let a = f - c;
        // `c` is in range (at most NODES - 2), so its u32 conversion, which the vector units
        // have where a usize one stays scalar, is exact (3-4 % off fisheye sparse KPE).
        let (t0, t1) = match self.theta.get(c as u32 as usize..).and_then(|t| t.get(..2)) {
            Some([t0, t1]) => (*t0, *t1),
            _ => (f64::NAN, f64::NAN),
        };
        t0 + a * (t1 - t0)
    }
}

impl Equidistant {
    /// Unit rays `(x[j], y[j], z[j])` of the distorted normalised points `(xd[j], yd[j])`
    /// and whether each is inside the fold; all slices have one length. Returns the number of
    /// points beyond the fold. The same values as `undistort` to f64 rounding.
    #[inline(always)]
    pub fn undistort_lanes(
        &self,
        xd: &[f64],
        yd: &[f64],
        ray: [&mut [f64]; 3],
        in_domain: &mut [bool],
    ) -> u32 {
        let [x, y, z] = ray;
        let n = xd
            .len()
            .min(yd.len())
            .min(x.len())
            .min(y.len())
            .min(z.len());
        let (xd, yd, x, y, z) = (&xd[..n], &yd[..n], &mut x[..n], &mut y[..n], &mut z[..n]);
        // Table lookups first (loads by index do not vectorise), radii parked in `z`...
        for (((a, b), t), r) in xd.iter().zip(yd).zip(x.iter_mut()).zip(z.iter_mut()) {
            *r = (a * a + b * b).sqrt();
            *t = self.starts.start(*r);
        }
        // ...then the arithmetic, in lanes. A NaN start (no table: a lens without a usable
        // fold radius) fails the residual check like any other poor one.
        for j in 0..n {
            let (rd, mut t) = (z[j], x[j]);
            for _ in 0..STEPS {
                let (f, df) = self.eval(t);
                t -= (f - rd) / df;
            }
            let residual = (self.eval(t).0 - rd).abs();
            let inside = rd < self.theta_d_fold;
            let solved = residual <= LANE_TOL && t >= 0.0 && t <= self.theta_fold;
            let theta = if inside { t } else { self.theta_fold };
            let (s, c) = sin_cos_half_turn(theta);
            let sr = if rd > 0.0 { s / rd } else { 0.0 };
            // A lane left for the careful path is marked by a NaN.
            let good = solved || !inside;
            x[j] = if good { sr * xd[j] } else { f64::NAN };
            y[j] = sr * yd[j];
            z[j] = c;
            if let Some(d) = in_domain.get_mut(j) {
                *d = inside;
            }
        }
        let mut beyond = 0;
        for (j, (a, b)) in xd.iter().zip(yd).enumerate() {
            if x.get(j).is_some_and(|v| v.is_nan()) {
                let Undistorted { ray, in_domain: d } = self.undistort(*a, *b);
                [x[j], y[j], z[j]] = ray;
                in_domain[j] = d;
            }
            beyond += u32::from(!in_domain.get(j).copied().unwrap_or(true));
        }
        beyond
    }
}

/// Terms of the sine and cosine series beyond the first.
const TERMS: usize = 11;
/// `1 / ((2k)(2k + 1))` and `1 / ((2k - 1)(2k))` for k = 1, 2, ...: the ratios of successive
/// Taylor terms of sine and cosine.
const SIN_STEPS: [f64; TERMS] = series_steps(1.0);
const COS_STEPS: [f64; TERMS] = series_steps(0.0);

const fn series_steps(odd: f64) -> [f64; TERMS] {
    let mut out = [0.0; TERMS];
    let mut k = 0;
    while k < TERMS {
        let m = 2.0 * (k + 1) as f64 - 1.0 + odd;
        out[k] = 1.0 / (m * (m + 1.0));
        k += 1;
    }
    out
}

/// `(sin theta, cos theta)` for `theta` in `[0, pi]`, within 2e-16 and with small sines
/// accurate relative to themselves (near 0 and near pi, where a fisheye's rays point straight
/// ahead or straight back): the angle is reduced to `e` in `[0, pi/2]` (`e = pi - theta`
/// past a right angle, with pi's f64 rounding added back), and `sin e`, `cos e` are Taylor
/// series whose first omitted term is below 2e-18 there. Branch-free, so it vectorises.
#[inline(always)]
pub fn sin_cos_half_turn(theta: f64) -> (f64, f64) {
    /// `pi - PI` in f64: the part of pi that `PI` rounds away.
    const PI_LO: f64 = 1.224_646_799_147_353_2e-16;
    let far = theta > FRAC_PI_2;
    let e = if far { (PI - theta) + PI_LO } else { theta };
    let e2 = e * e;
    // Nested Horner forms: sin e = e (1 - e^2/(2 3) (1 - e^2/(4 5) (1 - ...))), likewise cos.
    let mut s = 1.0;
    let mut c = 1.0;
    for k in (0..TERMS).rev() {
        s = 1.0 - e2 * s * SIN_STEPS[k];
        c = 1.0 - e2 * c * COS_STEPS[k];
    }
    (e * s, if far { -c } else { c })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_turn_sine_and_cosine_match_libm() {
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let t = std::f64::consts::PI * f64::from(i) / 100_000.0;
            let (s, c) = sin_cos_half_turn(t);
            worst = worst.max((s - t.sin()).abs()).max((c - t.cos()).abs());
            // Small sines keep their relative accuracy (rays straight ahead or back).
            if t > 0.0 && t.sin() < 1e-3 {
                assert!((s / t.sin() - 1.0).abs() < 1e-14, "sin {t}: {s}");
            }
        }
        assert!(worst < 1e-15, "worst error {worst:e}");
        assert_eq!(sin_cos_half_turn(PI).0, PI.sin());
    }

    #[test]
    fn lanes_agree_with_the_scalar_inverse_inside_and_beyond_the_fold() {
        // A lens that folds near 70 degrees, and a mild 190-degree one.
        for k in [[-0.2, 0.01, 0.0, 0.0], [0.02, -0.003, 0.0, 0.0]] {
            let m = Equidistant::new(&k);
            let n = 4001;
            let xd: Vec<f64> = (0..n).map(|i| 3.5 * (i as f64 / n as f64) - 0.3).collect();
            let yd: Vec<f64> = xd.iter().map(|v| 0.37 * v).collect();
            let (mut x, mut y, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let mut inside = vec![false; n];
            let beyond = m.undistort_lanes(&xd, &yd, [&mut x, &mut y, &mut z], &mut inside);
            let mut want_beyond = 0;
            for j in 0..n {
                let r = m.undistort(xd[j], yd[j]);
                want_beyond += u32::from(!r.in_domain);
                assert_eq!(inside[j], r.in_domain, "point {j}");
                // Near the fold theta is ill-conditioned (d theta_d / d theta -> 0), so the
                // rays are compared through the lens: both must distort back onto the input
                // (or both sit on the fold's edge), in the same direction.
                let theta = |v: [f64; 3]| v[0].hypot(v[1]).atan2(v[2]);
                let (got, want) = (theta([x[j], y[j], z[j]]), theta(r.ray));
                let rd = xd[j].hypot(yd[j]);
                if r.in_domain {
                    assert!((m.eval(got).0 - rd).abs() < 1e-12, "point {j}: round trip");
                    let slope = m.eval(want).1;
                    assert!(
                        (got - want).abs() < 1e-12 / slope.min(1.0),
                        "point {j}: {got} vs {want}"
                    );
                } else {
                    assert!((got - want).abs() < 1e-15, "point {j}: fold edge");
                }
                let dir = |v: [f64; 3]| v[1].atan2(v[0]);
                if rd > 0.0 {
                    assert!(
                        (dir([x[j], y[j], z[j]]) - dir(r.ray)).abs() < 1e-12,
                        "point {j}"
                    );
                }
            }
            assert_eq!(beyond, want_beyond);
        }
    }
}
