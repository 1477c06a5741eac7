//! `sensor_msgs/CompressedImage` as a crop source: the format string, and a decoder that
//! keeps its buffers, so warm JPEG frames decode without a heap allocation of Rust's. An
//! image is decoded only when a frame that needs its crops is emitted; its header's size is
//! checked against the limits before anything is allocated for its pixels.
//!
//! JPEG goes through libjpeg-turbo (the `turbojpeg` crate): the decoder OpenCV, Pillow and
//! hence compressed_image_transport use, so the pixels are theirs; PNG through the `png`
//! crate. docs/design.md gives the measurements behind the choice.

mod format;
#[cfg(feature = "compressed")]
mod jpeg;
#[cfg(feature = "compressed")]
mod png;

pub use format::{Codec, CompressedFormat, has_magic};
use thiserror::Error;

use crate::encoding::PixelFormat;
use crate::msgs::sensor_msgs::{CompressedImage, CompressedImageView, Image};

/// Why a compressed image gave no pixels.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeError {
    #[error("format {0:?} names no codec this node decodes (jpeg, png)")]
    Format(String),
    #[error("format names pixel format {0:?}, which crops do not take")]
    PixelFormat(String),
    #[error("the data is not a {0} file (its first bytes say otherwise)")]
    NotThatCodec(&'static str),
    #[error("{width} x {height} image is over limits.max_image_pixels ({limit})")]
    TooManyPixels { width: u64, height: u64, limit: u64 },
    #[error(
        "{width} x {height} image would take {bytes} bytes, over limits.max_message_bytes ({limit})"
    )]
    TooManyBytes {
        width: u64,
        height: u64,
        bytes: u64,
        limit: u64,
    },
    #[error("{codec} image of {what} cannot become {target}")]
    Conversion {
        codec: &'static str,
        what: String,
        target: &'static str,
    },
    #[error("{codec}: {reason}")]
    Corrupt { codec: &'static str, reason: String },
    #[error("this build has no compressed image support (feature `compressed`)")]
    NotBuilt,
}

/// The bounds a decode is held to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    pub max_pixels: u64,
    pub max_bytes: u64,
}

impl DecodeLimits {
    /// Checks a header's size (`bytes_per_pixel` of the output) before anything is allocated.
    pub fn check(&self, width: u64, height: u64, bytes_per_pixel: u64) -> Result<(), DecodeError> {
        let pixels = width.saturating_mul(height);
        if pixels > self.max_pixels {
            return Err(DecodeError::TooManyPixels {
                width,
                height,
                limit: self.max_pixels,
            });
        }
        let bytes = pixels.saturating_mul(bytes_per_pixel);
        if bytes > self.max_bytes {
            return Err(DecodeError::TooManyBytes {
                width,
                height,
                bytes,
                limit: self.max_bytes,
            });
        }
        Ok(())
    }
}

/// Decodes compressed images into a reused `Image`.
#[derive(Default)]
pub struct ImageDecoder {
    /// The image handed out last, returned by [`Self::give_back`] for the next decode.
    spare: Image,
    #[cfg(feature = "compressed")]
    jpeg: jpeg::JpegDecoder,
    #[cfg(feature = "compressed")]
    png: png::PngDecoder,
}

impl std::fmt::Debug for ImageDecoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImageDecoder").finish_non_exhaustive()
    }
}

impl ImageDecoder {
    /// The pixels of `msg` as an `Image` with the encoding its format names (or `mono8` /
    /// `bgr8` by its channels). The buffer is the decoder's; hand it back when done.
    pub fn decode(
        &mut self,
        msg: &CompressedImageView<'_>,
        limits: DecodeLimits,
    ) -> Result<Image, DecodeError> {
        let format = CompressedFormat::parse(msg.format)?;
        let name = match format.codec {
            Codec::Jpeg => "JPEG",
            Codec::Png => "PNG",
        };
        if !has_magic(format.codec, msg.data) {
            return Err(DecodeError::NotThatCodec(name));
        }
        let mut image = std::mem::take(&mut self.spare);
        let decoded = self.decode_pixels(format, msg.data, limits, &mut image);
        match decoded {
            Ok(pixels) => {
                image.header.stamp = msg.stamp;
                image.header.frame_id.clear();
                image.header.frame_id.push_str(msg.frame_id);
                image.encoding.clear();
                image.encoding.push_str(pixels.encoding_name());
                image.is_bigendian = 0;
                Ok(image)
            }
            Err(e) => {
                self.spare = image;
                Err(e)
            }
        }
    }

    /// Returns an image `decode` gave, so its buffers serve the next one.
    pub fn give_back(&mut self, image: Image) {
        if image.data.capacity() >= self.spare.data.capacity() {
            self.spare = image;
        }
    }

    #[cfg(feature = "compressed")]
    fn decode_pixels(
        &mut self,
        format: CompressedFormat,
        data: &[u8],
        limits: DecodeLimits,
        out: &mut Image,
    ) -> Result<PixelFormat, DecodeError> {
        match format.codec {
            Codec::Jpeg => self.jpeg.decode(data, format.pixels, limits, out),
            Codec::Png => self.png.decode(data, format.pixels, limits, out),
        }
    }

    #[cfg(not(feature = "compressed"))]
    fn decode_pixels(
        &mut self,
        _: CompressedFormat,
        _: &[u8],
        _: DecodeLimits,
        _: &mut Image,
    ) -> Result<PixelFormat, DecodeError> {
        Err(DecodeError::NotBuilt)
    }
}

/// Sizes `out` for `width x height` pixels of `format` (rows packed), reusing its buffer.
#[cfg(feature = "compressed")]
fn shape_image(out: &mut Image, width: usize, height: usize, format: PixelFormat) {
    let step = width * format.bytes_per_pixel();
    out.width = width as u32;
    out.height = height as u32;
    out.step = step as u32;
    out.data.resize(step * height, 0);
}

/// A view of an owned message.
pub fn view(msg: &CompressedImage) -> CompressedImageView<'_> {
    CompressedImageView {
        stamp: msg.header.stamp,
        frame_id: &msg.header.frame_id,
        format: &msg.format,
        data: &msg.data,
    }
}
