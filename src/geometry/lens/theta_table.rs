//! Newton starts for the fisheye's many-point inverse: `theta` at evenly spaced distorted
//! radii, built once per calibration.

use super::solve::solve_monotonic;

/// Nodes of the start table (32 KiB; a fisheye model with its table builds in under 1 ms).
const NODES: usize = 4096;

/// `theta` at distorted radii `0, step, 2 step, ...` up to the fold's distorted radius.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ThetaTable {
    theta: Vec<f64>,
    inv_step: f64,
}

impl ThetaTable {
    /// The table of the lens whose `theta_d(theta)` and derivative `eval` gives, folding at
    /// `theta_fold` (distorted radius `theta_d_fold`).
    pub fn new(eval: impl Fn(f64) -> (f64, f64), theta_fold: f64, theta_d_fold: f64) -> Self {
        let top = theta_d_fold;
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
                    let (f, df) = eval(t);
                    (f - rd, df)
                },
                prev,
                theta_fold,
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
    pub(super) fn start(&self, rd: f64) -> f64 {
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
