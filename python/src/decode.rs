//! `decode_image`: a `sensor_msgs/CompressedImage` payload (JPEG or PNG) to the pixels the
//! node crops from, by the node's own decoder, so a training set of compressed frames sees
//! what the node sees.

use pyo3::prelude::*;
use pyo3::types::PyBytes;

use kpe_node::msgs::sensor_msgs::CompressedImageView;
use kpe_node::pipeline::compressed::{DecodeLimits, ImageDecoder};

use crate::encoder::{shaped, value_error};

/// `(pixels, encoding)`: an `(H, W)` or `(H, W, C)` uint8 (uint16 for `mono16`) array and
/// its ROS encoding. `format` is the message's format string (`"jpeg"`, `"png"`,
/// `"rgb8; jpeg compressed bgr8"`, ...). Raises `ValueError` for a corrupt image or one of
/// more than `max_pixels` pixels.
#[pyfunction]
#[pyo3(signature = (data, format="jpeg", max_pixels=64_000_000))]
pub fn decode_image<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyBytes>,
    format: &str,
    max_pixels: u64,
) -> PyResult<(Bound<'py, PyAny>, String)> {
    let bytes = data.as_bytes();
    let view = CompressedImageView {
        stamp: Default::default(),
        frame_id: "",
        format,
        data: bytes,
    };
    let limits = DecodeLimits {
        max_pixels,
        max_bytes: u64::MAX,
    };
    let image = py
        .detach(|| ImageDecoder::default().decode(&view, limits))
        .map_err(value_error)?;
    let (h, w) = (image.height as usize, image.width as usize);
    let channels = match image.encoding.as_str() {
        "mono8" | "mono16" => 1,
        "rgb8" | "bgr8" => 3,
        _ => 4,
    };
    let array = if image.encoding == "mono16" {
        let v: Vec<u16> = image
            .data
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        shaped(py, v, &[h, w])?
    } else if channels == 1 {
        shaped(py, image.data, &[h, w])?
    } else {
        shaped(py, image.data, &[h, w, channels])?
    };
    Ok((array, image.encoding))
}
