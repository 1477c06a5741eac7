//! PNG through the `png` crate (palette and low bit depths expanded), decoded into a reused
//! buffer and then laid out as the crops want: 16-bit grey as little-endian `mono16`, colour
//! in the named channel order (`bgr8` / `bgra8` unless the format names `rgb8` / `rgba8`).

use std::io::Cursor;

use png::{BitDepth, ColorType, Decoder, Limits, Transformations};

use super::{DecodeError, DecodeLimits, shape_image};
use crate::encoding::PixelFormat;
use crate::msgs::sensor_msgs::Image;

/// What the png crate may allocate besides the pixels (row buffers, text and ICC chunks).
const DECODER_BYTES: usize = 16 << 20;

#[derive(Default)]
pub struct PngDecoder {
    /// The decoded rows as the png crate gives them, before layout.
    raw: Vec<u8>,
}

fn corrupt(e: png::DecodingError) -> DecodeError {
    DecodeError::Corrupt {
        codec: "PNG",
        reason: e.to_string(),
    }
}

/// The pixel format a PNG becomes when its format string names none (as OpenCV's
/// `imdecode(IMREAD_UNCHANGED)` gives it, which image_transport's decoder uses).
fn natural(color: ColorType, depth: BitDepth) -> Option<PixelFormat> {
    Some(match (color, depth) {
        (ColorType::Grayscale, BitDepth::Sixteen) => PixelFormat::Mono16,
        (ColorType::Grayscale, _) => PixelFormat::Mono8,
        (_, BitDepth::Sixteen) => return None,
        (ColorType::Rgb, _) => PixelFormat::Bgr8,
        _ => PixelFormat::Bgra8,
    })
}

impl PngDecoder {
    pub fn decode(
        &mut self,
        data: &[u8],
        named: Option<PixelFormat>,
        limits: DecodeLimits,
        out: &mut Image,
    ) -> Result<PixelFormat, DecodeError> {
        let mut decoder = Decoder::new_with_limits(
            Cursor::new(data),
            Limits {
                bytes: DECODER_BYTES,
            },
        );
        decoder.set_transformations(Transformations::EXPAND);
        decoder.set_ignore_text_chunk(true);
        let mut reader = decoder.read_info().map_err(corrupt)?;
        let (color, depth) = reader.output_color_type();
        let (w, h) = (reader.info().width, reader.info().height);
        let what = || format!("{color:?} {} bit", depth as u8);
        let pixels = named
            .or(natural(color, depth))
            .ok_or_else(|| DecodeError::Conversion {
                codec: "PNG",
                what: what(),
                target: "a crop format",
            })?;
        let raw_bpp = color.samples() as u64 * if depth == BitDepth::Sixteen { 2 } else { 1 };
        limits.check(
            u64::from(w),
            u64::from(h),
            raw_bpp.max(pixels.bytes_per_pixel() as u64),
        )?;
        let size = reader
            .output_buffer_size()
            .ok_or(DecodeError::TooManyBytes {
                width: w.into(),
                height: h.into(),
                bytes: u64::MAX,
                limit: limits.max_bytes,
            })?;
        self.raw.resize(size, 0);
        let info = reader.next_frame(&mut self.raw).map_err(corrupt)?;
        shape_image(out, w as usize, h as usize, pixels);
        let converted = lay_out(&self.raw, info.line_size, color, depth, pixels, out);
        converted
            .then_some(pixels)
            .ok_or_else(|| DecodeError::Conversion {
                codec: "PNG",
                what: what(),
                target: pixels.encoding_name(),
            })
    }
}

/// Copies decoded rows into `out` (already shaped) as `target`; `false` if the PNG's colour
/// type cannot become it (colour to grey, or 16 to 8 bits, which image_transport does not
/// do either).
fn lay_out(
    raw: &[u8],
    line: usize,
    color: ColorType,
    depth: BitDepth,
    target: PixelFormat,
    out: &mut Image,
) -> bool {
    let step = out.step as usize;
    if step == 0 || line == 0 {
        return true;
    }
    let rows = raw.chunks_exact(line).zip(out.data.chunks_exact_mut(step));
    let samples = color.samples();
    if depth == BitDepth::Sixteen {
        if color != ColorType::Grayscale || target != PixelFormat::Mono16 {
            return false;
        }
        for (src, dst) in rows {
            for (s, d) in src.chunks_exact(2).zip(dst.chunks_exact_mut(2)) {
                // PNG is big endian; mono16 here is little endian (is_bigendian = 0).
                d.copy_from_slice(&[s[1], s[0]]);
            }
        }
        return true;
    }
    let grey_in = matches!(color, ColorType::Grayscale | ColorType::GrayscaleAlpha);
    let swap = matches!(target, PixelFormat::Bgr8 | PixelFormat::Bgra8);
    let n = target.channels();
    if target == PixelFormat::Mono16 || (n == 1 && !grey_in) {
        return false;
    }
    for (src, dst) in rows {
        for (s, d) in src.chunks_exact(samples).zip(dst.chunks_exact_mut(n)) {
            let (r, g, b, a) = match *s {
                [v] => (v, v, v, 255),
                [v, a] => (v, v, v, a),
                [r, g, b] => (r, g, b, 255),
                [r, g, b, a] => (r, g, b, a),
                _ => return false,
            };
            let (first, third) = if swap { (b, r) } else { (r, b) };
            match d {
                [v] => *v = r,
                [x, y, z] => (*x, *y, *z) = (first, g, third),
                [x, y, z, w] => (*x, *y, *z, *w) = (first, g, third, a),
                _ => return false,
            }
        }
    }
    true
}
