//! The radial-tangential lens's Newton starts: its undistorted points on a grid of published
//! pixels, built once per calibration and interpolated per point, per row or per lane.

use super::lanes::RayRows;
use super::radial_tangential::RadialTangential;

/// Finest stride (published pixels) of the table of undistorted points that seeds Newton's
/// method: close enough that one Newton step reaches ~1e-12, so the vectorised dense path
/// usually needs just one.
const MIN_GUESS_STRIDE: f64 = 4.0;
/// Largest table (16 bytes a node): 4 MiB, about 40 ms to build once per calibration.
const MAX_GUESS_NODES: f64 = 262_144.0;

#[derive(Debug, Clone, Default)]
/// Undistorted points on a grid of published pixels (radial-tangential lenses): a Newton
/// start within a few digits of the answer, so each solve takes one or two iterations.
pub struct GuessTable {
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

    /// The table of lens `m` over a `width x height` image whose pixels `normalise` maps to
    /// normalised distorted coordinates.
    pub fn new(
        m: &RadialTangential,
        (width, height): (u32, u32),
        normalise: impl Fn(f64, f64) -> (f64, f64),
    ) -> Self {
        let (w, h) = (f64::from(width), f64::from(height));
        let stride = MIN_GUESS_STRIDE.max((w * h / MAX_GUESS_NODES).sqrt().ceil());
        let cols = (w / stride).ceil() as usize + 1;
        let rows = (h / stride).ceil() as usize + 1;
        let mut points = Vec::with_capacity(cols * rows);
        for r in 0..rows {
            let mut prev: Option<(f64, f64)> = None;
            for c in 0..cols {
                let (xd, yd) = normalise(c as f64 * stride, r as f64 * stride);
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
        Self {
            stride,
            cols,
            rows,
            points,
        }
    }

    /// Bilinear interpolation in the guess table, when the four nodes around `(u, v)` exist.
    #[inline(always)]
    pub fn guess(&self, u: f64, v: f64) -> Option<(f64, f64)> {
        let g = self;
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
    pub fn guess_clamped(&self, u: f64, v: f64) -> (f64, f64) {
        let (node, a, b) = self.cell(u, v);
        self.blend(node, a, b)
    }

    /// `guess_clamped` for many points: the cells are found in one loop, which vectorises
    /// (`GuessTable::cell` gives a u32 index, a conversion the vector units have where a
    /// usize one stays scalar), and blended in a second. Same-process timing on the bench's
    /// KITTI boxes: 7-8 % off distorted sparse KPE.
    #[inline(always)]
    pub fn guess_lanes(&self, us: &[f64], vs: &[f64], x: &mut [f64], y: &mut [f64]) {
        const CHUNK: usize = 64;
        let g = self;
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
    pub fn guess_row(&self, us: &[f64], v: f64, rows: &mut RayRows) {
        let RayRows {
            xd,
            yd,
            x,
            y,
            blend,
            ..
        } = rows;
        let g = self;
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
}
