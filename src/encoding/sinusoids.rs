//! The frequency ladder `sin(2^k a), cos(2^k a)`, `k = 0..L-1`.
//!
//! Computed from `(sin a, cos a)` by double-angle steps, so only the first rung needs a
//! transcendental (and for angles of a ray not even that: `sin a = X / hypot(X, Z)`). In f64 the
//! error after k steps is about `2^k` ulps, 1e-11 at L = 16, far inside SPEC's tolerances.

/// `(sin a, cos a)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinCos {
    pub sin: f64,
    pub cos: f64,
}

impl SinCos {
    #[inline]
    pub fn of_angle(a: f64) -> Self {
        let (sin, cos) = a.sin_cos();
        Self { sin, cos }
    }

    /// Sine and cosine of `atan(t)`.
    #[inline]
    pub fn of_slope(t: f64) -> Self {
        let h = 1.0 / (1.0 + t * t).sqrt();
        Self { sin: t * h, cos: h }
    }

    #[inline]
    pub fn doubled(self) -> Self {
        Self {
            sin: 2.0 * self.sin * self.cos,
            cos: (self.cos - self.sin) * (self.cos + self.sin),
        }
    }
}

/// `1 / sqrt(x)` for a positive, f32-representable `x`, without the f64 divider: an f32 seed
/// (24 bits) refined by two Newton steps (48, then f64 rounding: within 2 ulp).
#[inline(always)]
pub fn inv_sqrt(x: f64) -> f64 {
    let mut h = f64::from(1.0 / (x as f32).sqrt());
    h *= 1.5 - 0.5 * x * h * h;
    h *= 1.5 - 0.5 * x * h * h;
    h
}

/// Fills `out[k] = (sin 2^k a, cos 2^k a)` for `k < out.len()`.
#[inline]
pub fn ladder(first: SinCos, out: &mut [SinCos]) {
    let mut sc = first;
    for rung in out.iter_mut() {
        *rung = sc;
        sc = sc.doubled();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inv_sqrt_is_f64_accurate() {
        for i in 0..10_000 {
            let x = 1e-6 + i as f64 * 0.37;
            let want = 1.0 / x.sqrt();
            assert!(
                (inv_sqrt(x) - want).abs() <= 4.0 * f64::EPSILON * want,
                "{x}"
            );
        }
    }

    #[test]
    fn ladder_matches_direct_evaluation() {
        for i in -50..=50 {
            let a = i as f64 * 0.0613;
            let mut rungs = [SinCos { sin: 0.0, cos: 0.0 }; 16];
            ladder(SinCos::of_angle(a), &mut rungs);
            for (k, r) in rungs.iter().enumerate() {
                let f = (1u32 << k) as f64 * a;
                assert!((r.sin - f.sin()).abs() < 1e-10, "k={k} a={a}");
                assert!((r.cos - f.cos()).abs() < 1e-10, "k={k} a={a}");
            }
        }
    }
}
