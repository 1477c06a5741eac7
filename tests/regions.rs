//! The region policy (SPEC §3, "The region"): every `roi.aspect` x `roi.outside` x
//! `roi.scale` on random boxes (rotated, at and past the image's edges) against an f64 model
//! written here, and the region through the pipeline into the ROI records and encodings.

use kpe_node::config::Parameters;
use kpe_node::encoding::{Aspect, Outside, RegionPolicy};
use kpe_node::geometry::{BoxError, PixelBox};
use kpe_node::msgs::sensor_msgs::CameraInfo;
use kpe_node::msgs::vision_msgs::{Detection2D, Detection2DArray};
use kpe_node::pipeline::Pipeline;
use proptest::prelude::*;

/// What SPEC §3 says the region is: `(encoded, cropped, clipped, beyond_image)` or `None`
/// when the box is dropped.
type Expected = Option<([f64; 4], [f64; 4], bool, bool)>;

/// SPEC §3 in f64: axis-aligned box of the rotated box, aspect, scale about the centre,
/// then the outside rule against `[0, w-1] x [0, h-1]`.
#[allow(clippy::too_many_arguments)]
fn model(
    (cx, cy, sx, sy, theta): (f64, f64, f64, f64, f64),
    aspect: Aspect,
    scale: f64,
    outside: Outside,
    (gw, gh): (u32, u32),
    (w, h): (u32, u32),
) -> Expected {
    let (c, s) = (theta.cos().abs(), theta.sin().abs());
    let (mut bw, mut bh) = if theta == 0.0 {
        (sx, sy)
    } else {
        (c * sx + s * sy, s * sx + c * sy)
    };
    match aspect {
        Aspect::Stretch => {}
        Aspect::Square => {
            let m = bw.max(bh);
            (bw, bh) = (m, m);
        }
        Aspect::Grid => {
            let r = f64::from(gw) / f64::from(gh);
            if bw / bh < r {
                bw = bh * r;
            } else {
                bh = bw / r;
            }
        }
    }
    let (bw, bh) = (bw * scale, bh * scale);
    if !(bw > 0.0 && bh > 0.0) {
        return None;
    }
    let region = [cx - bw / 2.0, cy - bh / 2.0, cx + bw / 2.0, cy + bh / 2.0];
    let (xm, ym) = (f64::from(w - 1), f64::from(h - 1));
    let inside = [
        region[0].clamp(0.0, xm),
        region[1].clamp(0.0, ym),
        region[2].clamp(0.0, xm),
        region[3].clamp(0.0, ym),
    ];
    if !(inside[2] > inside[0] && inside[3] > inside[1]) {
        return None; // no overlap with the image
    }
    let past = inside != region;
    Some(match outside {
        Outside::Clip => (inside, inside, past, false),
        Outside::Keep => (region, region, false, past),
        Outside::Paper => (inside, region, past, past),
    })
}

fn corners(b: &PixelBox) -> [f64; 4] {
    [b.x_min, b.y_min, b.x_max, b.y_max]
}

fn close(a: [f64; 4], b: [f64; 4]) -> bool {
    a.iter()
        .zip(&b)
        .all(|(x, y)| (x - y).abs() <= 1e-9 * (1.0 + y.abs()))
}

fn aspect() -> impl Strategy<Value = Aspect> {
    prop_oneof![
        Just(Aspect::Stretch),
        Just(Aspect::Square),
        Just(Aspect::Grid)
    ]
}

fn outside() -> impl Strategy<Value = Outside> {
    prop_oneof![
        Just(Outside::Clip),
        Just(Outside::Keep),
        Just(Outside::Paper)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn regions_match_the_f64_model(
        (cx, cy) in (-200.0f64..1400.0, -200.0f64..900.0),
        (sx, sy) in (0.5f64..600.0, 0.5f64..600.0),
        theta in prop_oneof![Just(0.0), -3.2f64..3.2],
        aspect in aspect(),
        scale in prop_oneof![Just(1.0), Just(1.5), 0.05f64..20.0],
        outside in outside(),
        (gw, gh) in (1u32..300, 1u32..300),
        (w, h) in (2u32..1300, 2u32..800),
    ) {
        let b = PixelBox::from_center_size(cx, cy, sx, sy, theta);
        let policy = RegionPolicy { aspect, scale, outside };
        let got = policy.region(&b, (gw, gh), (w, h));
        let want = model((cx, cy, sx, sy, theta), aspect, scale, outside, (gw, gh), (w, h));
        match (got, want) {
            (Ok(r), Some((enc, crop, clipped, beyond))) => {
                prop_assert!(close(corners(&r.encoded), enc), "encoded {:?} vs {:?}", r.encoded, enc);
                prop_assert!(close(corners(&r.cropped), crop), "cropped {:?} vs {:?}", r.cropped, crop);
                prop_assert_eq!(r.encoded.clipped, clipped);
                prop_assert_eq!(r.beyond_image, beyond);
            }
            (Err(BoxError::Empty), None) => {}
            (got, want) => prop_assert!(false, "{:?} vs {:?}", got, want),
        }
    }
}

#[test]
fn non_finite_boxes_are_dropped_as_such() {
    let p = RegionPolicy::default();
    let b = PixelBox::from_corners(f64::NAN, 0.0, 10.0, 10.0);
    assert_eq!(p.region(&b, (7, 7), (100, 100)), Err(BoxError::NonFinite));
}

/// A 640 x 480 pinhole camera (f = 500) and one detection through the pipeline.
fn run(params: &[(&str, &str)], center: (f64, f64), size: (f64, f64)) -> Pipeline {
    let mut p = Parameters::default();
    for (k, v) in params {
        p.set_from_str(k, v).expect(k);
    }
    let mut pipe = Pipeline::new(&p.pipeline_config());
    let f = 500.0;
    let mut info = CameraInfo {
        width: 640,
        height: 480,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [f, 0.0, 320.0, 0.0, f, 240.0, 0.0, 0.0, 1.0],
        p: [f, 0.0, 320.0, 0.0, 0.0, f, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    };
    info.header.stamp.sec = 3;
    pipe.push_camera_info(info);
    let mut d = Detection2D::default();
    (d.bbox.center.position.x, d.bbox.center.position.y) = center;
    (d.bbox.size_x, d.bbox.size_y) = size;
    let mut dets = Detection2DArray {
        detections: vec![d],
        ..Detection2DArray::default()
    };
    dets.header.stamp.sec = 3;
    pipe.push_detections(dets, 0);
    pipe
}

#[test]
fn the_papers_recipe_through_the_pipeline() {
    // A 100 x 60 box near the right edge: the paper's square of 1.5 x 100 = 150 reaches past.
    let mut pipe = run(
        &[
            ("roi.aspect", "square"),
            ("roi.scale", "1.5"),
            ("roi.outside", "paper"),
        ],
        (600.0, 200.0),
        (100.0, 60.0),
    );
    let frame = pipe.next_frame().expect("a frame");
    assert_eq!(frame.rois().len(), 1);
    let r = &frame.rois()[0];
    // Encodings describe the square clipped to the image; the crop shows it whole.
    assert_eq!(
        [r.x_min, r.y_min, r.x_max, r.y_max],
        [525.0, 125.0, 639.0, 275.0]
    );
    assert!(r.clipped && r.beyond_image);
    let m = frame.to_message();
    let a = &m.rois[0].angles;
    assert_eq!(a.len(), 10);
    // The centre of the clipped square, as the paper's code computes its KPE.
    let (tx, ty) = (
        ((582.0f64 - 320.0) / 500.0).atan(),
        ((200.0f64 - 240.0) / 500.0).atan(),
    );
    assert!((f64::from(a[0]) - tx).abs() < 2e-6 && (f64::from(a[1]) - ty).abs() < 2e-6);

    // keep: the whole square, not clipped, beyond the image.
    let mut pipe = run(
        &[
            ("roi.aspect", "square"),
            ("roi.scale", "1.5"),
            ("roi.outside", "keep"),
        ],
        (600.0, 200.0),
        (100.0, 60.0),
    );
    let frame = pipe.next_frame().expect("a frame");
    let r = &frame.rois()[0];
    assert_eq!(
        [r.x_min, r.y_min, r.x_max, r.y_max],
        [525.0, 125.0, 675.0, 275.0]
    );
    assert!(!r.clipped && r.beyond_image);

    // clip_boxes stays an alias: false is keep.
    let mut pipe = run(&[("clip_boxes", "false")], (630.0, 200.0), (40.0, 20.0));
    let frame = pipe.next_frame().expect("a frame");
    let r = &frame.rois()[0];
    assert_eq!([r.x_min, r.x_max], [610.0, 650.0]);
    assert!(r.beyond_image);

    // A region wholly outside the image is dropped and counted.
    let mut pipe = run(&[("roi.outside", "keep")], (900.0, 200.0), (40.0, 20.0));
    assert!(pipe.next_frame().is_some_and(|f| f.rois().is_empty()));
    assert_eq!(pipe.counters().boxes_invalid_empty, 1);
}

#[test]
fn roi_outside_and_clip_boxes_stay_in_step() {
    let mut p = Parameters::default();
    p.set_from_str("roi.outside", "paper").expect("valid");
    assert_eq!(p.get("clip_boxes"), Some(serde_yaml::Value::Bool(false)));
    p.set_from_str("clip_boxes", "true").expect("valid");
    assert_eq!(
        p.get("roi.outside"),
        Some(serde_yaml::Value::String("clip".into()))
    );
    p.set_from_str("clip_boxes", "false").expect("valid");
    assert_eq!(
        p.get("roi.outside"),
        Some(serde_yaml::Value::String("keep".into()))
    );
    for (name, bad) in [
        ("roi.aspect", "round"),
        ("roi.scale", "0"),
        ("roi.scale", "21"),
        ("roi.outside", "wrap"),
        ("crops.pad_value", "65536"),
    ] {
        let e = p.set_from_str(name, bad).expect_err(name).to_string();
        assert!(e.starts_with(&format!("parameter '{name}'")), "{e}");
    }
}
