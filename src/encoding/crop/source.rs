//! What every crop path shares: a validated view of the image (`CropSource`), its pixel
//! formats and borders, the bilinear tap and the rounding all paths use. A leaf, so the
//! kernels in `crop.rs`, `crop/*.rs` and `encoding/kernels` import it and nothing here
//! imports them.

use thiserror::Error;

use crate::encoding::outcome::OutputLenError;

/// Why an image cannot be cropped. The frame's encodings are still published.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CropError {
    #[error(
        "image encoding {0:?} is not supported for crops (mono8, mono16, rgb8, bgr8, rgba8, bgra8)"
    )]
    UnsupportedEncoding(String),
    #[error(
        "image {width}x{height} with step {step} does not fit its {len} data bytes (pixel size {pixel})"
    )]
    BadLayout {
        width: u32,
        height: u32,
        step: u32,
        len: usize,
        pixel: usize,
    },
    #[error(transparent)]
    OutputLen(#[from] OutputLenError),
}

/// The pixel formats crops keep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelFormat {
    Mono8,
    Mono16,
    Rgb8,
    Bgr8,
    Rgba8,
    Bgra8,
}

impl PixelFormat {
    pub fn from_encoding(e: &str) -> Option<Self> {
        Some(match e {
            "mono8" | "8UC1" => PixelFormat::Mono8,
            "mono16" | "16UC1" => PixelFormat::Mono16,
            "rgb8" => PixelFormat::Rgb8,
            "bgr8" | "8UC3" => PixelFormat::Bgr8,
            "rgba8" => PixelFormat::Rgba8,
            "bgra8" | "8UC4" => PixelFormat::Bgra8,
            _ => return None,
        })
    }
    /// Channels per pixel.
    /// The `sensor_msgs/Image` encoding of this format.
    pub fn encoding_name(self) -> &'static str {
        match self {
            PixelFormat::Mono8 => "mono8",
            PixelFormat::Mono16 => "mono16",
            PixelFormat::Rgb8 => "rgb8",
            PixelFormat::Bgr8 => "bgr8",
            PixelFormat::Rgba8 => "rgba8",
            PixelFormat::Bgra8 => "bgra8",
        }
    }
    pub fn channels(self) -> usize {
        match self {
            PixelFormat::Mono8 | PixelFormat::Mono16 => 1,
            PixelFormat::Rgb8 | PixelFormat::Bgr8 => 3,
            PixelFormat::Rgba8 | PixelFormat::Bgra8 => 4,
        }
    }
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            PixelFormat::Mono16 => 2,
            other => other.channels(),
        }
    }
    /// The code of the shared-memory frame header (SPEC §6).
    pub fn code(self) -> u32 {
        match self {
            PixelFormat::Mono8 => 1,
            PixelFormat::Rgb8 => 2,
            PixelFormat::Bgr8 => 3,
            PixelFormat::Rgba8 => 4,
            PixelFormat::Bgra8 => 5,
            PixelFormat::Mono16 => 6,
        }
    }
}

/// What a crop reads where a tap falls outside the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Border {
    /// The nearest border pixel (OpenCV's `BORDER_REPLICATE`; `roi.outside: clip`).
    #[default]
    Replicate,
    /// This value in every channel (OpenCV's `BORDER_CONSTANT`; `keep` and `paper`),
    /// saturated to 255 for 8-bit formats.
    Constant(u16),
}

/// A validated view of an image for cropping.
#[derive(Debug, Clone, Copy)]
pub struct CropSource<'a> {
    pub format: PixelFormat,
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) step: usize,
    pub(super) big_endian: bool,
    pub(super) data: &'a [u8],
}

/// One bilinear tap along an axis: the two pixels around a coordinate and the weight of the
/// second, with the coordinate clamped to the image (border pixels repeat outside it).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Tap {
    pub(crate) i0: usize,
    pub(crate) i1: usize,
    pub(crate) w: f32,
}

impl Tap {
    /// A tap with a constant border, in padded coordinates: pixel `k` is index `k + 1`, and
    /// indices 0 and `n + 1` are the padding on either side (a coordinate more than a pixel
    /// outside reads padding only).
    pub(super) fn padded(t: f64, n: usize) -> Self {
        let last = n as f64 + 1.0;
        let e = if t.is_nan() {
            0.0
        } else {
            (t + 1.0).clamp(0.0, last)
        };
        let i0 = e.floor();
        let i1 = (i0 + 1.0).min(last);
        Self {
            i0: i0 as usize,
            i1: i1 as usize,
            w: (e - i0) as f32,
        }
    }

    pub(super) fn new(t: f64, max: f64) -> Self {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, max) };
        let i0 = t.floor();
        let i1 = (i0 + 1.0).min(max);
        Self {
            i0: i0 as usize,
            i1: i1 as usize,
            w: (t - i0) as f32,
        }
    }
}

/// Rounds `v` in [0, 2^22) to the nearest integer (ties to even) without a float-to-int
/// conversion: adding 1.5 * 2^23 leaves the integer in the low mantissa bits. Branch-free,
/// so the horizontal pass vectorises.
#[inline(always)]
pub(crate) fn round_bits(v: f32) -> u32 {
    (v + 12_582_912.0).to_bits() & 0x003F_FFFF
}
