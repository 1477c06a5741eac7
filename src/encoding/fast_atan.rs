//! `atan2` by a polynomial, for the ten angles of every ROI.
//!
//! libm's `atan2` costs ~20 ns here; ten of them would eat the whole sparse budget. This
//! odd polynomial (11 terms, fitted by us with a reweighted least-squares minimax on [0, 1])
//! is within 1.5e-10 rad of the true value, far below the f32 rounding of the output
//! (6e-8 at pi/2), and branch-free so the compiler can vectorise it.

use std::f64::consts::{FRAC_PI_2, PI};

const COEFFS: [f64; 11] = [
    0.9999999966733558,
    -0.33333302093735473,
    0.19999129860842085,
    -0.1427443259092275,
    0.11028653039608564,
    -0.08713865477499079,
    0.06541387055629357,
    -0.04208820193071486,
    0.020467903323949023,
    -0.006394795557183465,
    0.0009375630888958155,
];

/// f32 coefficients of an 8-term odd polynomial for `atan` on [0, 1] (fitted by us the same
/// way): within 1.2e-7 evaluated in f32, i.e. about one f32 ulp of the result.
const COEFFS_F32: [f32; 8] = [
    0.999_999_34,
    -0.333_298_6,
    0.199_465_66,
    -0.139_086_32,
    0.096_422_01,
    -0.055_912_342,
    0.021_862_954,
    -0.004_054_563,
];

/// `atan(q)` for `|q| <= 1` in f32 arithmetic, for outputs that are f32 anyway: four or
/// eight lanes per instruction instead of two.
#[inline(always)]
pub fn atan_unit_f32(q: f32) -> f32 {
    let z = q * q;
    let mut p = COEFFS_F32[7];
    for c in COEFFS_F32[..7].iter().rev() {
        p = p * z + c;
    }
    q * p
}

/// `atan(q)` for `|q| <= 1`, by the polynomial alone.
#[inline(always)]
pub fn atan_unit(q: f64) -> f64 {
    let z = q * q;
    let mut p = COEFFS[10];
    for c in COEFFS[..10].iter().rev() {
        p = p * z + c;
    }
    q * p
}

/// `atan2(y, x)` within 1.5e-10 rad for finite inputs; `atan2(0, 0)` is 0.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ay, ax) = (y.abs(), x.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    let a = if den == 0.0 { 0.0 } else { num / den };
    let z = a * a;
    let mut p = COEFFS[10];
    for c in COEFFS[..10].iter().rev() {
        p = p * z + c;
    }
    let mut r = a * p;
    if swap {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

#[cfg(test)]
mod tests {
    #[test]
    fn f32_polynomial_is_within_an_ulp_or_two() {
        let mut worst = 0.0f64;
        for i in -10000..=10000 {
            let q = i as f64 / 10000.0;
            worst = worst.max((f64::from(super::atan_unit_f32(q as f32)) - q.atan()).abs());
        }
        assert!(worst < 2e-7, "worst error {worst}");
    }

    #[test]
    fn matches_libm_everywhere() {
        let mut worst = 0.0f64;
        for i in -400..=400 {
            for j in -400..=400 {
                let (y, x) = (i as f64 * 0.037, j as f64 * 0.041);
                if x == 0.0 && y == 0.0 {
                    continue;
                }
                worst = worst.max((super::atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 2e-10, "worst error {worst}");
    }
}
