//! Compressed images for `synth --compressed`: JPEG through libjpeg-turbo (quality 90,
//! 4:2:0, as compressed_image_transport's defaults make it) and PNG through the `png` crate,
//! with the format strings compressed_image_transport writes.

use crate::msgs::sensor_msgs::{CompressedImage, Image};
use crate::pipeline::compressed::Codec;

/// `image` (rgb8) as a `sensor_msgs/CompressedImage` of `codec`.
#[cfg(feature = "compressed")]
pub fn compress(image: &Image, codec: Codec) -> Result<CompressedImage, String> {
    let (w, h) = (image.width as usize, image.height as usize);
    let (format, data) = match codec {
        Codec::Jpeg => {
            let mut c = turbojpeg::Compressor::new().map_err(|e| e.to_string())?;
            c.set_quality(90).map_err(|e| e.to_string())?;
            c.set_subsamp(turbojpeg::Subsamp::Sub2x2)
                .map_err(|e| e.to_string())?;
            let src = turbojpeg::Image {
                pixels: &image.data[..],
                width: w,
                pitch: image.step as usize,
                height: h,
                format: turbojpeg::PixelFormat::RGB,
            };
            let data = c.compress_to_vec(src).map_err(|e| e.to_string())?;
            ("rgb8; jpeg compressed bgr8", data)
        }
        Codec::Png => {
            let mut data = Vec::new();
            let mut e = png::Encoder::new(&mut data, image.width, image.height);
            e.set_color(png::ColorType::Rgb);
            e.set_depth(png::BitDepth::Eight);
            let mut writer = e.write_header().map_err(|e| e.to_string())?;
            writer
                .write_image_data(&image.data)
                .map_err(|e| e.to_string())?;
            writer.finish().map_err(|e| e.to_string())?;
            ("rgb8; png compressed rgb8", data)
        }
    };
    Ok(CompressedImage {
        header: image.header.clone(),
        format: format.to_string(),
        data,
    })
}

#[cfg(not(feature = "compressed"))]
pub fn compress(_: &Image, _: Codec) -> Result<CompressedImage, String> {
    Err("this build has no compressed image support (feature `compressed`)".into())
}
