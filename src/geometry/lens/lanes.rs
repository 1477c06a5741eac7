//! What the lenses hand back: an undistorted point, and the caller-owned lanes of the
//! many-point paths (rows of a dense grid, a sparse batch's points).

/// An undistorted point and whether it lies inside the model's invertible domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Undistorted {
    /// The ray, not normalised: `(x, y, 1)` for perspective models, unit length for fisheye.
    pub ray: [f64; 3],
    pub in_domain: bool,
}

/// Caller-owned lanes for `CameraModel::undistort_points`: the normalised distorted points
/// (scratch), the rays and whether each is inside the fold, all of one length.
pub struct PointLanes<'a> {
    pub xd: &'a mut [f64],
    pub yd: &'a mut [f64],
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub z: &'a mut [f64],
    pub in_domain: &'a mut [bool],
}

/// Scratch and results of `CameraModel::rays_row`, reused across rows and frames.
#[derive(Debug, Clone, Default)]
pub struct RayRows {
    /// The guess table's two rows around the current row, blended.
    pub(super) blend: Vec<[f64; 2]>,
    pub(crate) xd: Vec<f64>,
    pub(crate) yd: Vec<f64>,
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

    pub(crate) fn resize(&mut self, n: usize) {
        for v in self.lanes() {
            v.resize(n, 0.0);
        }
        self.in_domain.resize(n, true);
    }
}
