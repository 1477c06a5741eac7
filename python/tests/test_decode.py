"""`decode_image`, the node's JPEG / PNG decoder, against Pillow's encoder and decoder
(Pillow bundles its own libjpeg-turbo and zlib)."""

import io

import numpy as np
import pytest
from PIL import Image

import kpe_node


def picture(h=97, w=133):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 255 // w, y * 255 // h, (x * y) % 256], -1).astype(np.uint8)


def saved(arr, fmt, **kw):
    out = io.BytesIO()
    Image.fromarray(arr).save(out, format=fmt, **kw)
    return out.getvalue()


def test_png_decodes_to_the_same_pixels_in_the_named_order():
    rgb = picture()
    data = saved(rgb, "PNG")
    pixels, encoding = kpe_node.decode_image(data, "png")
    assert encoding == "bgr8" and pixels.dtype == np.uint8
    assert np.array_equal(pixels, rgb[..., ::-1])
    pixels, encoding = kpe_node.decode_image(data, "rgb8; png compressed rgb8")
    assert encoding == "rgb8" and np.array_equal(pixels, rgb)


def test_sixteen_bit_grey_png_is_mono16():
    deep = (np.arange(97 * 133, dtype=np.uint32).reshape(97, 133) * 37 % 65536).astype(np.uint16)
    pixels, encoding = kpe_node.decode_image(saved(deep, "PNG"), "png")
    assert encoding == "mono16" and pixels.dtype == np.uint16
    assert np.array_equal(pixels, deep)


@pytest.mark.parametrize("subsampling", [0, 1, 2])
def test_jpeg_pixels_are_pillows(subsampling):
    rgb = picture(301, 419)
    data = saved(rgb, "JPEG", quality=85, subsampling=subsampling)
    pixels, encoding = kpe_node.decode_image(data, "rgb8; jpeg compressed bgr8")
    theirs = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    assert encoding == "rgb8" and pixels.shape == theirs.shape
    close = np.abs(pixels.astype(int) - theirs.astype(int)) <= 1
    assert close.mean() >= 0.999, close.mean()


def test_bad_images_raise_value_error_naming_the_problem():
    rgb = picture()
    jpeg = saved(rgb, "JPEG")
    with pytest.raises(ValueError, match="Premature end|JPEG"):
        kpe_node.decode_image(jpeg[: len(jpeg) // 2], "jpeg")
    with pytest.raises(ValueError, match="not a PNG"):
        kpe_node.decode_image(jpeg, "png")
    with pytest.raises(ValueError, match="names no codec"):
        kpe_node.decode_image(jpeg, "tiff")
    with pytest.raises(ValueError, match="max_image_pixels"):
        kpe_node.decode_image(jpeg, "jpeg", max_pixels=100)
