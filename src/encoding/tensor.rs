//! Network-ready crops (`crops.format: tensor`, SPEC §3): float32 CHW blocks in RGB order
//! (bgr and bgra reordered, alpha dropped) or one mono channel, each value
//! `(pixel / max - mean_c) / std_c`.
//!
//! The tensor is the normalisation of the crop the message carries, so a consumer of
//! either output sees the same pixels. For 8-bit images each channel's 256 possible values
//! are normalised once in f64 (a table), so every value is correctly rounded and the
//! per-pixel work is a lookup.

use super::OutputLenError;
use super::crop::PixelFormat;

/// The normalisation of `crops.mean` and `crops.std` (R, G, B; mono uses the first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensorNorm {
    pub mean: [f64; 3],
    pub std: [f64; 3],
}

impl Default for TensorNorm {
    fn default() -> Self {
        Self {
            mean: [0.0; 3],
            std: [1.0; 3],
        }
    }
}

/// Channels of the tensor of a crop in `format`: 1 for mono, else 3.
pub fn tensor_channels(format: PixelFormat) -> usize {
    match format {
        PixelFormat::Mono8 | PixelFormat::Mono16 => 1,
        _ => 3,
    }
}

/// The shared-memory `crop_pixel_format` of tensors of `format` (SPEC §6): 7 RGB, 8 mono.
pub fn tensor_code(format: PixelFormat) -> u32 {
    if tensor_channels(format) == 1 { 8 } else { 7 }
}

/// Which source channel feeds tensor channel `c` (RGB order).
fn source_channel(format: PixelFormat, c: usize) -> usize {
    match format {
        PixelFormat::Bgr8 | PixelFormat::Bgra8 => 2 - c,
        _ => c,
    }
}

/// Turns crops into tensors; holds the 8-bit tables of one normalisation.
#[derive(Debug, Clone)]
pub struct TensorWriter {
    norm: TensorNorm,
    table: [[f32; 256]; 3],
}

impl TensorWriter {
    pub fn new(norm: TensorNorm) -> Self {
        let mut table = [[0.0f32; 256]; 3];
        for (c, t) in table.iter_mut().enumerate() {
            for (v, x) in t.iter_mut().enumerate() {
                *x = ((v as f64 / 255.0 - norm.mean[c]) / norm.std[c]) as f32;
            }
        }
        Self { norm, table }
    }

    pub fn norm(&self) -> TensorNorm {
        self.norm
    }

    /// The tensor of one crop (`pixels` pixels of `format`, row-major, mono16 in the byte
    /// order `big_endian` says) into `out`, channel-planar.
    pub fn write(
        &self,
        format: PixelFormat,
        big_endian: bool,
        crop: &[u8],
        out: &mut [f32],
    ) -> Result<(), OutputLenError> {
        let bpp = format.bytes_per_pixel();
        let pixels = crop.len() / bpp;
        let channels = tensor_channels(format);
        if out.len() != pixels * channels {
            return Err(OutputLenError {
                expected: pixels * channels,
                got: out.len(),
            });
        }
        if format == PixelFormat::Mono16 {
            let (m, s) = (self.norm.mean[0], self.norm.std[0]);
            for (o, p) in out.iter_mut().zip(crop.chunks_exact(2)) {
                let v = if big_endian {
                    u16::from_be_bytes([p[0], p[1]])
                } else {
                    u16::from_le_bytes([p[0], p[1]])
                };
                *o = ((f64::from(v) / 65535.0 - m) / s) as f32;
            }
            return Ok(());
        }
        for (c, plane) in out.chunks_exact_mut(pixels.max(1)).enumerate() {
            let (src, table) = (source_channel(format, c), &self.table[c]);
            for (o, px) in plane.iter_mut().zip(crop.chunks_exact(bpp)) {
                *o = table[usize::from(px[src])];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bgr_is_reordered_to_rgb_planes_and_normalised() {
        let w = TensorWriter::new(TensorNorm {
            mean: [0.485, 0.456, 0.406],
            std: [0.229, 0.224, 0.225],
        });
        // Two bgr8 pixels: (b, g, r) = (10, 20, 30) and (255, 0, 128).
        let crop = [10, 20, 30, 255, 0, 128];
        let mut out = [0.0f32; 6];
        w.write(PixelFormat::Bgr8, false, &crop, &mut out).unwrap();
        let f = |v: f64, c: usize| {
            let (m, s) = ([0.485, 0.456, 0.406][c], [0.229, 0.224, 0.225][c]);
            ((v / 255.0 - m) / s) as f32
        };
        assert_eq!(
            out,
            [
                f(30.0, 0),
                f(128.0, 0),
                f(20.0, 1),
                f(0.0, 1),
                f(10.0, 2),
                f(255.0, 2)
            ]
        );
        assert!(
            w.write(PixelFormat::Bgr8, false, &crop, &mut [0.0; 5])
                .is_err()
        );
    }

    #[test]
    fn mono16_uses_the_first_channel_and_its_byte_order() {
        let w = TensorWriter::new(TensorNorm {
            mean: [0.5, 9.0, 9.0],
            std: [0.25, 9.0, 9.0],
        });
        let mut out = [0.0f32; 1];
        w.write(PixelFormat::Mono16, true, &[0xFF, 0xFF], &mut out)
            .unwrap();
        assert_eq!(out, [2.0]);
        assert_eq!(tensor_code(PixelFormat::Mono16), 8);
        assert_eq!(tensor_code(PixelFormat::Rgba8), 7);
    }
}
