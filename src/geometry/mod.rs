//! Camera geometry: from a `CameraInfo` to the viewing ray, and from there to angles.
//!
//! Everything here depends only on the calibration and a pixel position; it is computed in
//! f64 and never touches I/O. `CameraModel` is built once per distinct CameraInfo and then
//! answers `ray(u, v)` for published-image pixels.

mod camera_model;
mod distortion;
mod fisheye_lanes;
mod pixel_box;

pub use camera_model::{
    CalibrationError, CameraModel, LensMode, PointLanes, Ray, RayRows, published_size,
};
pub use distortion::{Distortion, Equidistant, RadialTangential};
pub use pixel_box::{BoxError, PixelBox};
