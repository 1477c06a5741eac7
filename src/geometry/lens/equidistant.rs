//! OpenCV's fisheye lens (`equidistant`): `theta_d = theta (1 + k1 theta^2 + ... + k4
//! theta^8)` and its inverse, one point at a time (a bracketed Newton solve) or many lanes at
//! once.
//!
//! For many points, a table of `theta` at evenly spaced distorted radii (`theta_table.rs`),
//! built once per calibration, starts each point within about `step^2` of its root; two
//! Newton steps then reach f64 rounding. Every lane is verified by its residual, and one that
//! fails (near a fold, where the table is poor) is solved again by the careful scalar path,
//! so the result never depends on the table's luck. Sine and cosine of `theta` come from
//! Taylor polynomials, so the whole loop vectorises.

use std::f64::consts::{FRAC_PI_2, PI};

use super::lanes::Undistorted;
use super::solve::{find_fold, solve_monotonic};
use super::theta_table::ThetaTable;

/// Largest ray angle from the optical axis searched for the fold of a fisheye lens.
const FISHEYE_THETA_CAP: f64 = PI;
/// Newton steps every lane takes from its table start.
const STEPS: usize = 1;
/// Largest residual in `theta_d` (radians) a lane may keep: 1e4x below what an f32 output
/// can show, and the scalar solver's own acceptance.
const LANE_THETA_TOL: f64 = 1e-12;

/// OpenCV fisheye (equidistant) distortion: `theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Equidistant {
    k: [f64; 4],
    theta_fold: f64,
    theta_d_fold: f64,
    /// Newton starts for the many-point path (see `fisheye_lanes`).
    starts: ThetaTable,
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
        model.starts = ThetaTable::new(|t| model.eval(t), model.theta_fold, model.theta_d_fold);
        model
    }

    /// The distorted radius of the fold (infinite without one).
    pub fn fold_radius(&self) -> f64 {
        self.theta_d_fold
    }

    /// `theta_d(theta)` and its derivative.
    #[inline(always)]
    fn eval(&self, t: f64) -> (f64, f64) {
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
            let solved = residual <= LANE_THETA_TOL && t >= 0.0 && t <= self.theta_fold;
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
