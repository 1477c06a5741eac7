//! Camera geometry: from a `CameraInfo` to the viewing ray, and from there to angles.
//!
//! Everything here depends only on the calibration and a pixel position; it is computed in
//! f64 and never touches I/O. `CameraModel` is built once per distinct CameraInfo and then
//! answers `ray(u, v)` for published-image pixels.

mod camera_model;
pub mod lens;
mod pixel_box;

pub use camera_model::{CalibrationError, CameraModel, LensMode, Ray, published_size};
pub use lens::{Equidistant, Lens, PointLanes, RadialTangential, RayRows};
pub use pixel_box::{BoxError, PixelBox};
