//! Axis-aligned boxes in published-image pixels, from detections.

use thiserror::Error;

/// Why a box is not encoded. Counted per reason by the pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum BoxError {
    #[error("box has non-finite coordinates")]
    NonFinite,
    #[error("box has non-positive size after clipping")]
    Empty,
}

/// `[x_min, x_max] x [y_min, y_max]` in published-image pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelBox {
    pub x_min: f64,
    pub y_min: f64,
    pub x_max: f64,
    pub y_max: f64,
    /// Set when clipping changed the box.
    pub clipped: bool,
}

impl PixelBox {
    /// From corners as given (e.g. on the command line).
    pub fn from_corners(x_min: f64, y_min: f64, x_max: f64, y_max: f64) -> Self {
        Self {
            x_min,
            y_min,
            x_max,
            y_max,
            clipped: false,
        }
    }

    /// From a `vision_msgs` BoundingBox2D: centre, size and rotation `theta` (radians). A rotated
    /// box becomes the axis-aligned box around it.
    pub fn from_center_size(cx: f64, cy: f64, size_x: f64, size_y: f64, theta: f64) -> Self {
        let (hx, hy) = if theta == 0.0 {
            (size_x / 2.0, size_y / 2.0)
        } else {
            let (s, c) = theta.sin_cos();
            (
                (c.abs() * size_x + s.abs() * size_y) / 2.0,
                (s.abs() * size_x + c.abs() * size_y) / 2.0,
            )
        };
        Self::from_corners(cx - hx, cy - hy, cx + hx, cy + hy)
    }

    /// Checks the box and, with `clip`, clips it to `[0, w-1] x [0, h-1]`.
    pub fn validated(self, width: u32, height: u32, clip: bool) -> Result<Self, BoxError> {
        let coords = [self.x_min, self.y_min, self.x_max, self.y_max];
        if coords.iter().any(|v| !v.is_finite()) {
            return Err(BoxError::NonFinite);
        }
        let mut b = self;
        if clip {
            let (xm, ym) = (
                f64::from(width.saturating_sub(1)),
                f64::from(height.saturating_sub(1)),
            );
            b.x_min = self.x_min.clamp(0.0, xm);
            b.x_max = self.x_max.clamp(0.0, xm);
            b.y_min = self.y_min.clamp(0.0, ym);
            b.y_max = self.y_max.clamp(0.0, ym);
            b.clipped = self.clipped || [b.x_min, b.y_min, b.x_max, b.y_max] != coords;
        }
        if !(b.x_max > b.x_min && b.y_max > b.y_min) {
            return Err(BoxError::Empty);
        }
        Ok(b)
    }

    /// Centre then corners `(x0,y0), (x0,y1), (x1,y0), (x1,y1)`: the sparse point order.
    pub fn sparse_points(&self) -> [(f64, f64); 5] {
        let (x0, y0, x1, y1) = (self.x_min, self.y_min, self.x_max, self.y_max);
        [
            ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
            (x0, y0),
            (x0, y1),
            (x1, y0),
            (x1, y1),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_box_is_enclosed() {
        let b = PixelBox::from_center_size(100.0, 50.0, 40.0, 20.0, std::f64::consts::FRAC_PI_2);
        assert!((b.x_max - b.x_min - 20.0).abs() < 1e-12);
        assert!((b.y_max - b.y_min - 40.0).abs() < 1e-12);
    }

    #[test]
    fn clipping_flags_and_rejects() {
        let b = PixelBox::from_corners(-5.0, 10.0, 50.0, 20.0)
            .validated(40, 30, true)
            .unwrap();
        assert_eq!((b.x_min, b.x_max), (0.0, 39.0));
        assert!(b.clipped);
        assert_eq!(
            PixelBox::from_corners(50.0, 0.0, 60.0, 10.0).validated(40, 30, true),
            Err(BoxError::Empty)
        );
        assert_eq!(
            PixelBox::from_corners(f64::NAN, 0.0, 6.0, 10.0).validated(40, 30, true),
            Err(BoxError::NonFinite)
        );
    }
}
