//! The one-dimensional solvers the lenses share: where a lens folds over, and the root of an
//! increasing function kept inside its bracket. Pure numerics, no lens in sight.

/// First point in `(0, cap]` where `derivative` stops being positive, located by a scan and a
/// bisection; `cap` when it stays positive.
pub(super) fn find_fold(derivative: impl Fn(f64) -> f64, cap: f64) -> f64 {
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
