//! The AVX2 and portable builds of the hot loops (sparse batch, dense, crops) run side by
//! side in this one process on the same inputs and agree bit for bit. The instruction set
//! is a value the encoders are given (`EncodingParams::isa`, `CropScratch::for_isa`), so
//! the two runs cannot affect each other or another test.

use kpe_node::encoding::{
    Border, CropScratch, CropSource, DenseEncoder, DenseLayout, DenseShape, EncodingKind,
    EncodingParams, Interpolation, Isa, SparsePoints, encode_sparse_batch,
};
use kpe_node::geometry::{CameraModel, LensMode, PixelBox};
use kpe_node::msgs::sensor_msgs::{CameraInfo, Image};

fn camera(model: &str, d: Vec<f64>, w: u32, h: u32, f: f64) -> CameraModel {
    let (cx, cy) = (f64::from(w) * 0.52, f64::from(h) * 0.47);
    let info = CameraInfo {
        width: w,
        height: h,
        distortion_model: model.into(),
        d,
        k: [f, 0.0, cx, 0.0, f * 1.01, cy, 0.0, 0.0, 1.0],
        p: [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    };
    CameraModel::new(&info, LensMode::Auto, false).expect("a valid camera")
}

fn cameras() -> Vec<(&'static str, CameraModel)> {
    vec![
        (
            "pinhole",
            camera("plumb_bob", vec![0.0; 5], 1242, 375, 721.5),
        ),
        (
            "plumb_bob",
            camera(
                "plumb_bob",
                vec![-0.369, 0.197, 1.35e-3, 5.7e-4, -0.0677],
                1242,
                375,
                721.5,
            ),
        ),
        (
            "rational",
            camera(
                "rational_polynomial",
                vec![-0.3, 0.08, 1e-4, -2e-4, 0.0, 0.1, 0.02, 0.001],
                1280,
                800,
                600.0,
            ),
        ),
        (
            "fisheye",
            camera(
                "equidistant",
                vec![0.02, -0.01, 0.003, -4e-4],
                1280,
                1024,
                330.0,
            ),
        ),
    ]
}

/// Deterministic boxes over a `w x h` image, some at or across its edges.
fn boxes(n: usize, w: f64, h: f64) -> Vec<PixelBox> {
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|i| {
            let (bw, bh) = (2.0 + next() * w * 0.5, 2.0 + next() * h * 0.5);
            let (x0, y0) = (next() * (w - 1.0), next() * (h - 1.0));
            let b = PixelBox::from_corners(x0, y0, x0 + bw, y0 + bh);
            match i % 5 {
                0 => PixelBox::from_corners(0.0, 0.0, bw, bh),
                1 => PixelBox::from_corners(w - 1.0 - bw, h - 1.0 - bh, w - 1.0, h - 1.0),
                _ => b,
            }
            .validated(w as u32, h as u32, true)
            .expect("a box inside the image")
        })
        .collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Runs `f` with the AVX2 build, then the portable one; both outputs.
fn both<T>(mut f: impl FnMut(Isa) -> T) -> (T, T) {
    let fast = f(Isa::avx2().unwrap_or(Isa::PORTABLE));
    (fast, f(Isa::PORTABLE))
}

fn sparse_parity(name: &str, model: &CameraModel, compared: &mut usize) {
    let bs = boxes(53, f64::from(model.width()), f64::from(model.height()));
    for (kind, points, l) in [
        (EncodingKind::Kpe, SparsePoints::CenterCorners, 4),
        (EncodingKind::Kpe, SparsePoints::Center, 8),
        (EncodingKind::ImageLocation, SparsePoints::CenterCorners, 3),
        (EncodingKind::Ray, SparsePoints::CenterCorners, 4),
    ] {
        let params = EncodingParams {
            kind,
            sparse_points: points,
            num_frequencies: l,
            ..EncodingParams::default()
        };
        let (a, b) = both(|isa| {
            let params = EncodingParams { isa, ..params };
            let mut angles = vec![0.0f32; 10 * bs.len()];
            let mut sparse = vec![0.0f32; params.sparse_len() * bs.len()];
            encode_sparse_batch(model, &bs, &params, &mut angles, &mut sparse).expect("sizes");
            (bits(&angles), bits(&sparse))
        });
        assert_eq!(a.0.len(), 10 * bs.len());
        assert_eq!(a.1.len(), params.sparse_len() * bs.len());
        assert!(a == b, "{name} {kind:?} sparse: AVX2 and portable differ");
        *compared += a.0.len() + a.1.len();
    }
}

fn dense_parity(name: &str, model: &CameraModel, compared: &mut usize) {
    let bs = boxes(7, f64::from(model.width()), f64::from(model.height()));
    for (kind, h, w, align, layout) in [
        (EncodingKind::Kpe, 7, 7, false, DenseLayout::Chw),
        (EncodingKind::Kpe, 32, 32, false, DenseLayout::Chw),
        (EncodingKind::Kpe, 13, 17, true, DenseLayout::Hwc),
        (EncodingKind::Kpe, 1, 1, true, DenseLayout::Chw),
        (EncodingKind::ImageLocation, 9, 5, false, DenseLayout::Hwc),
        (EncodingKind::Camconv, 8, 8, false, DenseLayout::Chw),
        (EncodingKind::Ray, 6, 11, false, DenseLayout::Chw),
    ] {
        let params = EncodingParams {
            kind,
            dense: DenseShape {
                height: h,
                width: w,
                align_corners: align,
                layout,
            },
            ..EncodingParams::default()
        };
        for b in &bs {
            let (x, y) = both(|isa| {
                let params = EncodingParams { isa, ..params };
                let mut out = vec![0.0f32; params.dense_len()];
                DenseEncoder::new()
                    .encode(model, b, &params, &mut out)
                    .expect("size");
                bits(&out)
            });
            assert_eq!(x.len(), params.dense_len());
            assert!(
                x == y,
                "{name} {kind:?} {h}x{w} dense at {b:?}: AVX2 and portable differ"
            );
            *compared += x.len();
        }
    }
}

fn image(encoding: &str, channels: usize, bytes_per_channel: usize, w: u32, h: u32) -> Image {
    let step = w as usize * channels * bytes_per_channel + 3; // padded rows
    let mut s = 0x9E37_79B9u32;
    let data = (0..step * h as usize)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 24) as u8
        })
        .collect();
    Image {
        height: h,
        width: w,
        encoding: encoding.into(),
        is_bigendian: 0,
        step: step as u32,
        data,
        ..Image::default()
    }
}

fn crop_parity(compared: &mut usize) {
    for (enc, ch, bpc) in [
        ("mono8", 1, 1),
        ("mono16", 1, 2),
        ("rgb8", 3, 1),
        ("bgr8", 3, 1),
        ("rgba8", 4, 1),
        ("bgra8", 4, 1),
    ] {
        let img = image(enc, ch, bpc, 197, 121);
        let src = CropSource::new(&img).expect("croppable");
        for b in boxes(9, 197.0, 121.0) {
            for (h, w, align) in [
                (5, 7, false),
                (64, 48, true),
                (224, 224, false),
                (1, 1, false),
            ] {
                let shape = DenseShape {
                    height: h,
                    width: w,
                    align_corners: align,
                    layout: DenseLayout::Chw,
                };
                let filters = [
                    Interpolation::Bilinear,
                    Interpolation::Bicubic,
                    Interpolation::Area,
                ];
                let borders = [Border::Replicate, Border::Constant(113)];
                for (border, filter) in borders.into_iter().flat_map(|b| filters.map(|f| (b, f))) {
                    let (x, y) = both(|isa| {
                        let mut out = vec![0u8; src.crop_len(&shape)];
                        let mut scratch = CropScratch::for_isa(isa);
                        src.crop_with(&b, &shape, filter, border, &mut out, &mut scratch)
                            .expect("crop");
                        out
                    });
                    assert_eq!(x.len(), h as usize * w as usize * ch * bpc);
                    assert!(
                        x == y,
                        "{enc} {h}x{w} {border:?} {filter:?} crop at {b:?}: AVX2 and portable differ"
                    );
                    *compared += x.len();
                }
            }
        }
    }
}

#[test]
fn avx2_and_portable_builds_agree_bit_for_bit() {
    #[cfg(target_arch = "x86_64")]
    assert!(
        Isa::avx2().is_some(),
        "this machine has no AVX2: the comparison would be portable against portable"
    );
    let mut compared = 0;
    for (name, model) in cameras() {
        sparse_parity(name, &model, &mut compared);
        dense_parity(name, &model, &mut compared);
    }
    crop_parity(&mut compared);
    assert!(compared > 1_000_000, "{compared} values compared");
    println!("{compared} values and bytes compared, AVX2 against portable");
}
