//! The region the network sees (SPEC §3, "The region"): from the detector's box to the box
//! the encodings describe and the box the crop shows, by `roi.aspect`, `roi.scale` and
//! `roi.outside`. The paper's training code crops a square of 1.5 x the box's longer side
//! around its centre, pads what falls outside the image, and encodes the square clipped to
//! the image: `square`, 1.5, `paper` here.

use crate::geometry::{BoxError, PixelBox};

/// How the region's shape follows the box (`roi.aspect`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Aspect {
    /// The box as it is.
    #[default]
    Stretch,
    /// A square of the box's longer side.
    Square,
    /// The shorter side enlarged until the region has the grid's aspect (never shrunk).
    Grid,
}

/// What happens to a region that reaches past the image (`roi.outside`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Outside {
    /// Clipped to the image; crop and encodings describe the clipped region.
    #[default]
    Clip,
    /// Kept whole; crop samples outside the image take the pad value.
    Keep,
    /// The crop as with `Keep`, the encodings of the region clipped to the image.
    Paper,
}

/// The region settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionPolicy {
    pub aspect: Aspect,
    /// Both sides are multiplied by this (> 0).
    pub scale: f64,
    pub outside: Outside,
}

impl Default for RegionPolicy {
    fn default() -> Self {
        Self {
            aspect: Aspect::Stretch,
            scale: 1.0,
            outside: Outside::Clip,
        }
    }
}

/// One detection's region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    /// What the encodings describe (`clipped` set when clipping changed it).
    pub encoded: PixelBox,
    /// What the crop shows.
    pub cropped: PixelBox,
    /// The crop reaches past the image (its outside samples are padding).
    pub beyond_image: bool,
}

impl RegionPolicy {
    /// The region of the axis-aligned box `b` for a `grid_w x grid_h` grid on an image of
    /// `width x height`. A region with non-finite coordinates, no area, or no overlap with
    /// the image is an error (the box is dropped and counted).
    pub fn region(
        &self,
        b: &PixelBox,
        (grid_w, grid_h): (u32, u32),
        (width, height): (u32, u32),
    ) -> Result<Region, BoxError> {
        let coords = [b.x_min, b.y_min, b.x_max, b.y_max];
        if coords.iter().any(|v| !v.is_finite()) || !self.scale.is_finite() {
            return Err(BoxError::NonFinite);
        }
        let (cx, cy) = ((b.x_min + b.x_max) / 2.0, (b.y_min + b.y_max) / 2.0);
        let (mut w, mut h) = (b.x_max - b.x_min, b.y_max - b.y_min);
        match self.aspect {
            Aspect::Stretch => {}
            Aspect::Square => (w, h) = (w.max(h), w.max(h)),
            Aspect::Grid => {
                let r = f64::from(grid_w.max(1)) / f64::from(grid_h.max(1));
                if w < h * r {
                    w = h * r;
                } else {
                    h = w / r;
                }
            }
        }
        let (w, h) = (w * self.scale, h * self.scale);
        let identity = self.aspect == Aspect::Stretch && self.scale == 1.0;
        // The box itself when nothing changes it: corners exact, not rebuilt from the centre.
        let region = if identity {
            PixelBox::from_corners(b.x_min, b.y_min, b.x_max, b.y_max)
        } else {
            PixelBox::from_corners(cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0)
        };
        if !(w > 0.0 && h > 0.0 && region.x_max.is_finite() && region.y_max.is_finite()) {
            return Err(if w.is_finite() && h.is_finite() {
                BoxError::Empty
            } else {
                BoxError::NonFinite
            });
        }
        // The part inside the image must have area, whatever the policy.
        let inside = region.validated(width, height, true)?;
        Ok(match self.outside {
            Outside::Clip => Region {
                encoded: inside,
                cropped: inside,
                beyond_image: false,
            },
            Outside::Keep => Region {
                encoded: region,
                cropped: region,
                beyond_image: inside.clipped,
            },
            Outside::Paper => Region {
                encoded: inside,
                cropped: region,
                beyond_image: inside.clipped,
            },
        })
    }
}
