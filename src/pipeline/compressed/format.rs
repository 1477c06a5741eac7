//! The `format` field of `sensor_msgs/CompressedImage`, read the way image_transport's
//! decoder reads it: `"<pixfmt>; jpeg compressed <fmt>"` or `"<pixfmt>; png compressed
//! <fmt>"` (compressed_image_transport), or only the codec (`jpeg`, `jpg`, `png`), as
//! cv_bridge and many drivers write it. The pixel format before the `;` is what the
//! decoded image is; without one it follows the image (`mono8` for grey, `bgr8` for colour).

use crate::encoding::PixelFormat;

use super::DecodeError;

/// The codec a format names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Codec {
    Jpeg,
    Png,
}

/// What a format string says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CompressedFormat {
    pub codec: Codec,
    /// The decoded image's pixel format, when the string names one.
    pub pixels: Option<PixelFormat>,
}

impl CompressedFormat {
    pub fn parse(format: &str) -> Result<Self, DecodeError> {
        let unknown = || DecodeError::Format(format.chars().take(64).collect());
        let (pixfmt, rest) = match format.split_once(';') {
            Some((p, rest)) => (Some(p.trim()), rest.trim()),
            None => (None, format.trim()),
        };
        let codec_word = rest.split_whitespace().next().unwrap_or("");
        let is = |name: &str| codec_word.eq_ignore_ascii_case(name);
        let codec = if is("jpeg") || is("jpg") {
            Codec::Jpeg
        } else if is("png") {
            Codec::Png
        } else {
            return Err(unknown());
        };
        // After the codec only "compressed <fmt>" may follow (compressedDepth is another
        // transport, with another layout).
        let mut words = rest.split_whitespace().skip(1);
        if words.next().is_some_and(|w| w != "compressed") {
            return Err(unknown());
        }
        let pixels = match pixfmt {
            None | Some("") => None,
            Some(p) => Some(
                PixelFormat::from_encoding(p)
                    .ok_or_else(|| DecodeError::PixelFormat(p.chars().take(32).collect()))?,
            ),
        };
        Ok(Self { codec, pixels })
    }

    /// The format as `inspect` lists it: codec, then the named pixel format.
    pub fn describe(&self) -> String {
        let codec = match self.codec {
            Codec::Jpeg => "jpeg",
            Codec::Png => "png",
        };
        match self.pixels {
            Some(p) => format!("{codec} -> {}", p.encoding_name()),
            None => codec.to_string(),
        }
    }
}

/// Whether `data` starts as a file of `codec` does (its magic bytes).
pub fn has_magic(codec: Codec, data: &[u8]) -> bool {
    match codec {
        Codec::Jpeg => data.starts_with(&[0xff, 0xd8, 0xff]),
        Codec::Png => data.starts_with(b"\x89PNG\r\n\x1a\n"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_transport_and_cv_bridge_formats_parse() {
        let f = |s| CompressedFormat::parse(s).map_err(|e| e.to_string());
        let jpeg = |p| {
            Ok(CompressedFormat {
                codec: Codec::Jpeg,
                pixels: p,
            })
        };
        let png = |p| {
            Ok(CompressedFormat {
                codec: Codec::Png,
                pixels: p,
            })
        };
        assert_eq!(f("jpeg"), jpeg(None));
        assert_eq!(f("JPG"), jpeg(None));
        assert_eq!(f(" png "), png(None));
        assert_eq!(
            f("bgr8; jpeg compressed bgr8"),
            jpeg(Some(PixelFormat::Bgr8))
        );
        assert_eq!(
            f("rgb8; jpeg compressed bgr8"),
            jpeg(Some(PixelFormat::Rgb8))
        );
        assert_eq!(
            f("mono8; jpeg compressed mono8"),
            jpeg(Some(PixelFormat::Mono8))
        );
        assert_eq!(
            f("mono16; png compressed mono16"),
            png(Some(PixelFormat::Mono16))
        );
        assert_eq!(
            f("rgba8; png compressed rgba8"),
            png(Some(PixelFormat::Rgba8))
        );
        for bad in [
            "",
            "tiff",
            "16UC1; compressedDepth png",
            "bgr8; jpeg squashed",
            "yuv422; jpeg compressed bgr8",
        ] {
            assert!(f(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn magic_bytes_tell_the_codecs_apart() {
        assert!(has_magic(Codec::Jpeg, &[0xff, 0xd8, 0xff, 0xe0]));
        assert!(!has_magic(Codec::Png, &[0xff, 0xd8, 0xff, 0xe0]));
        assert!(has_magic(Codec::Png, b"\x89PNG\r\n\x1a\n...."));
        assert!(!has_magic(Codec::Jpeg, &[]));
    }
}
