//! JPEG through libjpeg-turbo: one decompressor, reused; pixels written straight into the
//! image's buffer in the pixel format the crops want (libjpeg-turbo converts colour and
//! order itself, as OpenCV's `imdecode` does through the same library).

use turbojpeg::{Colorspace, Decompressor, Image as TjImage, PixelFormat as TjFormat};

use super::{DecodeError, DecodeLimits, shape_image};
use crate::encoding::PixelFormat;
use crate::msgs::sensor_msgs::Image;

/// Progressive scans a JPEG may have (libjpeg-turbo's advice for untrusted input: a file of
/// thousands of tiny scans otherwise costs minutes).
const SCAN_LIMIT: u32 = 500;

#[derive(Default)]
pub struct JpegDecoder {
    /// Made on first use; `None` again after a failure to make one.
    handle: Option<Decompressor>,
}

fn corrupt(e: turbojpeg::Error) -> DecodeError {
    DecodeError::Corrupt {
        codec: "JPEG",
        reason: e.to_string(),
    }
}

impl JpegDecoder {
    pub fn decode(
        &mut self,
        data: &[u8],
        named: Option<PixelFormat>,
        limits: DecodeLimits,
        out: &mut Image,
    ) -> Result<PixelFormat, DecodeError> {
        let decoded = self.decode_with_handle(data, named, limits, out);
        if decoded.is_err() {
            // libjpeg leaves a handle mid-stream after an error (the next image then fails
            // with "two SOI markers"): the next one gets a fresh handle.
            self.handle = None;
        }
        decoded
    }

    fn decode_with_handle(
        &mut self,
        data: &[u8],
        named: Option<PixelFormat>,
        limits: DecodeLimits,
        out: &mut Image,
    ) -> Result<PixelFormat, DecodeError> {
        let tj = match &mut self.handle {
            Some(tj) => tj,
            slot => {
                let mut tj = Decompressor::new().map_err(corrupt)?;
                tj.set_scan_limit(SCAN_LIMIT).map_err(corrupt)?;
                slot.insert(tj)
            }
        };
        let header = tj.read_header(data).map_err(corrupt)?;
        let grey = header.colorspace == Colorspace::Gray;
        let pixels = named.unwrap_or(if grey {
            PixelFormat::Mono8
        } else {
            PixelFormat::Bgr8
        });
        let tj_format = match pixels {
            PixelFormat::Mono8 => TjFormat::GRAY,
            PixelFormat::Rgb8 => TjFormat::RGB,
            PixelFormat::Bgr8 => TjFormat::BGR,
            PixelFormat::Rgba8 => TjFormat::RGBA,
            PixelFormat::Bgra8 => TjFormat::BGRA,
            PixelFormat::Mono16 => {
                return Err(DecodeError::Conversion {
                    codec: "JPEG",
                    what: "8-bit samples".into(),
                    target: "mono16",
                });
            }
        };
        let (w, h) = (header.width, header.height);
        limits.check(w as u64, h as u64, pixels.bytes_per_pixel() as u64)?;
        shape_image(out, w, h, pixels);
        let image = TjImage {
            pixels: &mut out.data[..],
            width: w,
            pitch: out.step as usize,
            height: h,
            format: tj_format,
        };
        tj.decompress(data, image).map_err(corrupt)?;
        Ok(pixels)
    }
}
