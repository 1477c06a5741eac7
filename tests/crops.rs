//! Crops: bilinear, bicubic and area samples at exactly the dense grid's points, in every
//! supported encoding, with padded rows and big-endian mono16, against f64 evaluations written
//! here; unsupported encodings are diagnosed, encodings go on.

mod common;

use kpe_node::config::Parameters;
use kpe_node::encoding::{Border, CropScratch, CropSource, DenseLayout, DenseShape, Interpolation};
use kpe_node::geometry::PixelBox;
use kpe_node::msgs::sensor_msgs::Image;
use kpe_node::pipeline::{Input, Pipeline};

const W: u32 = 64;
const H: u32 = 48;

/// Channel `c` of the affine test image at `(u, v)`, for 8-bit or 16-bit formats.
fn affine(c: usize, u: f64, v: f64, wide: bool) -> f64 {
    // Integer coefficients: the pixels hold the function exactly.
    if wide {
        500.0 * u + 300.0 * v + 1000.0 + 7.0 * c as f64
    } else {
        2.0 * u + v + 10.0 + 5.0 * c as f64
    }
}

/// An image whose pixel (x, y) holds `affine(c, x, y)`, with `pad` bytes after every row.
fn image(encoding: &str, channels: usize, wide: bool, big_endian: bool, pad: usize) -> Image {
    let bpp = if wide { 2 } else { channels };
    let step = W as usize * bpp + pad;
    let mut data = vec![0xAAu8; step * H as usize];
    for y in 0..H as usize {
        for x in 0..W as usize {
            for c in 0..channels {
                let v = affine(c, x as f64, y as f64, wide);
                let at = y * step + x * bpp;
                if wide {
                    let b = if big_endian {
                        (v as u16).to_be_bytes()
                    } else {
                        (v as u16).to_le_bytes()
                    };
                    data[at..at + 2].copy_from_slice(&b);
                } else {
                    data[at + c] = v as u8;
                }
            }
        }
    }
    Image {
        height: H,
        width: W,
        encoding: encoding.into(),
        is_bigendian: u8::from(big_endian),
        step: step as u32,
        data,
        ..Image::default()
    }
}

/// SPEC §3's sample position, written here.
fn pos(lo: f64, hi: f64, n: u32, i: u32, align: bool) -> f64 {
    match (align, n) {
        (true, 1) => (lo + hi) / 2.0,
        (true, _) => lo + f64::from(i) * (hi - lo) / f64::from(n - 1),
        (false, _) => lo + (f64::from(i) + 0.5) * (hi - lo) / f64::from(n),
    }
}

#[test]
fn affine_images_crop_exactly_at_the_grid_points() {
    let cases = [
        ("mono8", 1, false, false),
        ("rgb8", 3, false, false),
        ("bgr8", 3, false, false),
        ("rgba8", 4, false, false),
        ("bgra8", 4, false, false),
        ("mono16", 1, true, false),
        ("mono16", 1, true, true),
    ];
    // Bilinear reproduces an affine image at its sample points. Keys' cubic with a = -0.75
    // and the area filter's partial pixels are not exact on linear functions; the
    // double-sum test below checks them.
    let b = PixelBox::from_corners(5.3, 4.7, 50.2, 40.9);
    let mut taps = CropScratch::default();
    let filters = [Interpolation::Bilinear];
    for (enc, ch, wide, be) in cases {
        for (pad, filter) in [0, 5].into_iter().flat_map(|p| filters.map(|f| (p, f))) {
            for align in [false, true] {
                let img = image(enc, ch, wide, be, pad);
                let src = CropSource::new(&img).expect("croppable");
                let shape = DenseShape {
                    height: 7,
                    width: 9,
                    align_corners: align,
                    layout: DenseLayout::Chw,
                };
                let mut out = vec![0u8; src.crop_len(&shape)];
                src.crop_with(&b, &shape, filter, Border::Replicate, &mut out, &mut taps)
                    .expect("crop");
                let bpp = if wide { 2 } else { ch };
                for i in 0..7 {
                    for j in 0..9 {
                        let (u, v) = (
                            pos(b.x_min, b.x_max, 9, j, align),
                            pos(b.y_min, b.y_max, 7, i, align),
                        );
                        for c in 0..ch {
                            let at = (i as usize * 9 + j as usize) * bpp;
                            let got = if wide {
                                let p = [out[at], out[at + 1]];
                                f64::from(if be {
                                    u16::from_be_bytes(p)
                                } else {
                                    u16::from_le_bytes(p)
                                })
                            } else {
                                f64::from(out[at + c])
                            };
                            let want = affine(c, u, v, wide);
                            assert!(
                                (got - want).abs() <= 0.5 + 1e-2,
                                "{filter:?} {enc} be={be} pad={pad} align={align} ({i},{j}) c{c}: {got} vs {want}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn samples_outside_the_image_clamp_to_the_border() {
    let img = image("mono8", 1, false, false, 0);
    let src = CropSource::new(&img).expect("croppable");
    let b = PixelBox::from_corners(-10.0, -6.0, 80.0, 60.0);
    let shape = DenseShape {
        height: 5,
        width: 5,
        align_corners: true,
        layout: DenseLayout::Chw,
    };
    let mut out = vec![0u8; 25];
    src.crop(&b, &shape, &mut out, &mut CropScratch::default())
        .expect("crop");
    for i in 0..5 {
        for j in 0..5 {
            let u = pos(b.x_min, b.x_max, 5, j, true).clamp(0.0, f64::from(W - 1));
            let v = pos(b.y_min, b.y_max, 5, i, true).clamp(0.0, f64::from(H - 1));
            assert!((f64::from(out[(i * 5 + j) as usize]) - affine(0, u, v, false)).abs() <= 0.51);
        }
    }
}

/// Bilinear with a constant border in f64, written here: taps `floor(t)` and `floor(t) + 1`,
/// each reading `pad` when outside the image (OpenCV's `BORDER_CONSTANT`).
fn constant_border(img: &dyn Fn(i64, i64) -> f64, pad: f64, u: f64, v: f64) -> f64 {
    let at = |x: i64, y: i64| {
        if (0..i64::from(W)).contains(&x) && (0..i64::from(H)).contains(&y) {
            img(x, y)
        } else {
            pad
        }
    };
    let (x0, y0) = (u.floor(), v.floor());
    let (fx, fy) = (u - x0, v - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1, y0) * fx;
    let bottom = at(x0, y0 + 1) * (1.0 - fx) + at(x0 + 1, y0 + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

#[test]
fn samples_outside_the_image_read_the_pad_value_with_a_constant_border() {
    for (enc, ch, wide, pad) in [
        ("mono8", 1, false, 77u16),
        ("rgb8", 3, false, 300),
        ("bgra8", 4, false, 0),
        ("mono16", 1, true, 40_000),
    ] {
        let img = image(enc, ch, wide, false, 3);
        let src = CropSource::new(&img).expect("croppable");
        // Past every edge, by more than a pixel and by less.
        let b = PixelBox::from_corners(-10.3, -0.6, 70.2, 48.4);
        let shape = DenseShape {
            height: 9,
            width: 11,
            align_corners: true,
            layout: DenseLayout::Chw,
        };
        let mut out = vec![0u8; src.crop_len(&shape)];
        let border = Border::Constant(pad);
        src.crop_with_border(&b, &shape, border, &mut out, &mut CropScratch::default())
            .expect("crop");
        let padf = if wide {
            f64::from(pad)
        } else {
            f64::from(pad.min(255))
        };
        let (mut inside, mut outside) = (0, 0);
        for i in 0..9 {
            for j in 0..11 {
                let (u, v) = (
                    pos(b.x_min, b.x_max, 11, j, true),
                    pos(b.y_min, b.y_max, 9, i, true),
                );
                for c in 0..ch {
                    let px = |x: i64, y: i64| affine(c, x as f64, y as f64, wide);
                    let want = constant_border(&px, padf, u, v);
                    let k = (i * 11 + j) as usize;
                    let got = if wide {
                        f64::from(u16::from_le_bytes([out[2 * k], out[2 * k + 1]]))
                    } else {
                        f64::from(out[k * ch + c])
                    };
                    assert!(
                        (got - want).abs() <= 1.0,
                        "{enc} ({u}, {v}) c{c}: {got} vs {want}"
                    );
                    if u < -1.0 || v < -1.0 || u > f64::from(W) || v > f64::from(H) {
                        assert_eq!(
                            got, padf,
                            "{enc}: a sample a pixel or more outside is the pad"
                        );
                        outside += 1;
                    } else {
                        inside += 1;
                    }
                }
            }
        }
        assert!(
            outside > 0 && inside > 0,
            "{enc}: {outside} outside, {inside} inside"
        );
    }
}

#[test]
fn bad_images_are_errors_not_panics() {
    let mut img = image("mono8", 1, false, false, 0);
    img.data.truncate(100);
    assert!(CropSource::new(&img).is_err());
    let mut img = image("rgb8", 3, false, false, 0);
    img.step = 10;
    assert!(CropSource::new(&img).is_err());
    let mut img = image("rgb8", 3, false, false, 0);
    img.step = u32::MAX;
    assert!(CropSource::new(&img).is_err());
    assert!(CropSource::new(&image("yuv422", 2, false, false, 0)).is_err());
    assert!(CropSource::new(&Image::default()).is_err());
}

fn pipeline_frame(
    encoding: &str,
) -> (
    kpe_node::msgs::kpe_msgs::RoiEncodingArray,
    kpe_node::pipeline::Counters,
) {
    let mut p = Parameters::default();
    for (k, v) in [
        ("mode", "both"),
        ("crops.enabled", "true"),
        ("crops.height", "6"),
        ("crops.width", "8"),
    ] {
        p.set_from_str(k, v).expect(k);
    }
    let mut pipe = Pipeline::new(&p.pipeline_config());
    let mut info = common::camera_info();
    info.roi = Default::default();
    (info.binning_x, info.binning_y, info.width, info.height) = (1, 1, W, H);
    info.d = vec![0.0; 5];
    info.k = [40.0, 0.0, 31.0, 0.0, 40.0, 23.0, 0.0, 0.0, 1.0];
    let mut det = common::detections();
    for (n, d) in det.detections.iter_mut().enumerate() {
        d.bbox.center.position.x = 20.0 + 8.0 * n as f64;
        d.bbox.center.position.y = 24.0;
        (d.bbox.size_x, d.bbox.size_y, d.bbox.center.theta) = (12.0, 10.0, 0.0);
    }
    let mut img = image(encoding, 1, true, false, 0);
    img.header = det.header.clone();
    info.header = det.header.clone();
    pipe.push_camera_info(info);
    pipe.push(Input::Image, &kpe_node::msgs::encode(&img).expect("img"), 0);
    pipe.push_detections(det, 1);
    pipe.finish();
    let frame = pipe.next_frame().expect("frame").to_message();
    (frame, pipe.counters().clone())
}

#[test]
fn crop_pixels_and_dense_samples_are_the_same_points() {
    let (frame, c) = pipeline_frame("mono16");
    assert_eq!(c.crops_failed + c.crops_no_image, 0);
    assert_eq!(frame.rois.len(), common::detections().detections.len());
    for roi in &frame.rois {
        let crop = &roi.crop;
        assert_eq!(
            (crop.height, crop.width, crop.encoding.as_str(), crop.step),
            (6, 8, "mono16", 16)
        );
        assert_eq!(crop.header, frame.header);
        assert_eq!((roi.dense_height, roi.dense_width), (6, 8));
        for i in 0..6 {
            for j in 0..8 {
                // The crop holds 500 u + 300 v + 1000; solve for the sample's u and v ...
                let at = 2 * (i * 8 + j);
                let val = f64::from(u16::from_le_bytes([crop.data[at], crop.data[at + 1]]));
                let v = pos(roi.y_min, roi.y_max, 6, i as u32, false);
                let u = (val - 1000.0 - 300.0 * v) / 500.0;
                assert!((u - pos(roi.x_min, roi.x_max, 8, j as u32, false)).abs() < 2e-3);
                // ... and the dense encoding at the same index is the angle of that u.
                let dense_sin_x = f64::from(roi.dense[i * 8 + j]);
                assert!((dense_sin_x - ((u - 31.0) / 40.0).atan().sin()).abs() < 1e-4);
            }
        }
    }
}

#[test]
fn unsupported_encoding_is_diagnosed_and_encodings_still_published() {
    let (frame, c) = pipeline_frame("yuv422");
    assert_eq!(c.crops_failed, 1);
    assert_eq!(frame.rois.len(), 3);
    assert!(
        frame
            .rois
            .iter()
            .all(|r| r.crop.data.is_empty() && r.sparse.len() == 80 && r.dense.len() == 16 * 48)
    );
}

/// A small deterministic generator, so failures reproduce.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Keys' cubic kernel, a = -0.75, written here from its definition.
fn keys(x: f64) -> f64 {
    let (a, x) = (-0.75, x.abs());
    if x <= 1.0 {
        (a + 2.0) * x.powi(3) - (a + 3.0) * x * x + 1.0
    } else if x < 2.0 {
        a * x.powi(3) - 5.0 * a * x * x + 8.0 * a * x - 4.0 * a
    } else {
        0.0
    }
}

/// The weights SPEC §3 gives source pixel `k` for a sample at `u` with footprint `s`.
fn weight(filter: Interpolation, u: f64, s: f64, k: i64) -> f64 {
    let k = k as f64;
    match filter {
        Interpolation::Bicubic if (k - u.floor()).abs() <= 2.0 && k - u.floor() >= -1.0 => {
            keys(u - k)
        }
        Interpolation::Area if s > 1.0 => {
            let len = (u + s / 2.0).min(k + 0.5) - (u - s / 2.0).max(k - 0.5);
            len.max(0.0) / s
        }
        Interpolation::Bilinear | Interpolation::Area => (1.0 - (u - k).abs()).max(0.0),
        Interpolation::Bicubic => 0.0,
    }
}

/// The crop sample at `(u, v)` of one channel (`px(c, r)`, `None` outside the image) as a
/// plain double sum over the image and the padding, clamped to `0..=max`.
fn reference(
    px: &dyn Fn(i64, i64) -> Option<f64>,
    filter: Interpolation,
    (u, v): (f64, f64),
    (sx, sy): (f64, f64),
    (pad, max): (f64, f64),
) -> f64 {
    let reach = |t: f64, s: f64| {
        (
            (t - s / 2.0 - 3.0).floor() as i64,
            (t + s / 2.0 + 3.0).ceil() as i64,
        )
    };
    let ((c0, c1), (r0, r1)) = (reach(u, sx), reach(v, sy));
    let mut sum = 0.0;
    for r in r0..=r1 {
        let wr = weight(filter, v, sy, r);
        if wr == 0.0 {
            continue;
        }
        for c in c0..=c1 {
            sum += wr * weight(filter, u, sx, c) * px(c, r).unwrap_or(pad);
        }
    }
    sum.clamp(0.0, max)
}

/// A random image of `encoding` (`channels`, 8- or 16-bit little endian), `w` x `h`.
fn random_image(
    encoding: &str,
    channels: usize,
    wide: bool,
    (w, h): (u32, u32),
    rng: &mut Lcg,
) -> Image {
    let bpp = if wide { 2 } else { channels };
    let data = (0..w as usize * h as usize * bpp)
        .map(|_| (rng.next() * 256.0) as u8)
        .collect();
    Image {
        height: h,
        width: w,
        encoding: encoding.into(),
        step: w * bpp as u32,
        data,
        ..Image::default()
    }
}

#[test]
fn bicubic_and_area_match_an_f64_double_sum_with_either_border() {
    let (w, h) = (37i64, 29i64);
    let mut rng = Lcg(7);
    let mut scratch = CropScratch::default();
    let mut checked = 0;
    for (enc, ch, wide) in [
        ("mono8", 1, false),
        ("rgb8", 3, false),
        ("bgra8", 4, false),
        ("mono16", 1, true),
    ] {
        let img = random_image(enc, ch, wide, (w as u32, h as u32), &mut rng);
        let src = CropSource::new(&img).expect("croppable");
        let bpp = if wide { 2 } else { ch };
        let value = |at: usize| {
            if wide {
                f64::from(u16::from_le_bytes([img.data[at], img.data[at + 1]]))
            } else {
                f64::from(img.data[at])
            }
        };
        for case in 0..120 {
            let filter = [Interpolation::Bicubic, Interpolation::Area][case % 2];
            let constant = case % 4 >= 2;
            let (cx, cy) = (
                rng.next() * 1.6 * w as f64 - 0.3 * w as f64,
                rng.next() * 1.6 * h as f64 - 0.3 * h as f64,
            );
            let (bw, bh) = (1.0 + rng.next() * 60.0, 1.0 + rng.next() * 50.0);
            let b =
                PixelBox::from_corners(cx - bw / 2.0, cy - bh / 2.0, cx + bw / 2.0, cy + bh / 2.0);
            let shape = DenseShape {
                height: 1 + (rng.next() * 20.0) as u32,
                width: 1 + (rng.next() * 20.0) as u32,
                align_corners: false,
                layout: DenseLayout::Chw,
            };
            let max = if wide { 65535.0 } else { 255.0 };
            let pad = (rng.next() * 256.0).floor();
            let border = if constant {
                Border::Constant(pad as u16)
            } else {
                Border::Replicate
            };
            let mut out = vec![0u8; src.crop_len(&shape)];
            src.crop_with(&b, &shape, filter, border, &mut out, &mut scratch)
                .expect("crop");
            let (sx, sy) = (bw / f64::from(shape.width), bh / f64::from(shape.height));
            for c in 0..ch {
                // Replicate: a tap outside reads the nearest pixel; constant: the pad value.
                let px = |x: i64, y: i64| {
                    let inside = (0..w).contains(&x) && (0..h).contains(&y);
                    if constant && !inside {
                        return None;
                    }
                    let (x, y) = (x.clamp(0, w - 1), y.clamp(0, h - 1));
                    Some(value((y * w + x) as usize * bpp + c))
                };
                for i in 0..shape.height {
                    for j in 0..shape.width {
                        let uv = (
                            pos(b.x_min, b.x_max, shape.width, j, false),
                            pos(b.y_min, b.y_max, shape.height, i, false),
                        );
                        let want = reference(&px, filter, uv, (sx, sy), (pad, max));
                        let at = (i * shape.width + j) as usize * bpp;
                        let got = if wide {
                            f64::from(u16::from_le_bytes([out[at], out[at + 1]]))
                        } else {
                            f64::from(out[at + c])
                        };
                        // 16-bit sums of f32 products: a few hundredths of a level.
                        let tol = if wide { 0.5 + 0.05 } else { 0.5 + 1e-3 };
                        assert!(
                            (got - want).abs() <= tol,
                            "{enc} case {case} {filter:?} {border:?} {b:?} {shape:?} ({i},{j}) c{c}: {got} vs {want}"
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 40_000, "{checked}");
}

#[test]
fn a_hostile_region_costs_taps_for_the_image_not_the_box() {
    let img = image("rgb8", 3, false, false, 0);
    let src = CropSource::new(&img).expect("croppable");
    let mut scratch = CropScratch::default();
    let shape = DenseShape {
        height: 224,
        width: 224,
        align_corners: false,
        layout: DenseLayout::Chw,
    };
    let mut out = vec![0u8; src.crop_len(&shape)];
    // A region of 2e12 x 2e12 pixels (roi.outside: keep), shrunk to 224 x 224 by the
    // area filter: the image is a speck in one output pixel, the rest is padding.
    let b = PixelBox::from_corners(-1e12, -1e12, 1e12, 1e12);
    let start = std::time::Instant::now();
    for filter in [Interpolation::Area, Interpolation::Bicubic] {
        src.crop_with(
            &b,
            &shape,
            filter,
            Border::Constant(9),
            &mut out,
            &mut scratch,
        )
        .expect("crop");
        assert!(out.iter().all(|&p| p == 9), "{filter:?}");
    }
    // Not a timing target: a loop over the box's 2e12 columns would never end.
    assert!(start.elapsed() < std::time::Duration::from_secs(20));
}
