//! The region and crop recipes against OpenCV itself (`tests/peers/crops_opencv.py`): random
//! rgb8, bgr8 and mono8 images and boxes at and past the image edges, replayed through
//! kpe_node, each crop rebuilt by OpenCV (`warpAffine` at the crop's sample points with
//! INTER_CUBIC or INTER_LINEAR and a constant or replicated border, `resize` with INTER_AREA)
//! and each encoding by an f64 evaluation in the peer.

mod common;

use std::path::Path;

/// (recipe name in the peer, roi.aspect, roi.scale, roi.outside, crops.interpolation)
const RECIPES: [(&str, &str, &str, &str, &str); 5] = [
    ("paper", "square", "1.5", "paper", "bicubic"),
    ("bicubic_keep", "grid", "1.2", "keep", "bicubic"),
    ("bicubic_clip", "stretch", "1.0", "clip", "bicubic"),
    ("bilinear_keep", "square", "1.3", "keep", "bilinear"),
    ("area", "stretch", "1.0", "clip", "area"),
];

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

/// `-p` arguments of a recipe, 32 x 32 crops (the peer's GRID).
pub fn recipe_args(r: &(&str, &str, &str, &str, &str)) -> Vec<String> {
    [
        "crops.enabled:=true".to_string(),
        "crops.height:=32".into(),
        "crops.width:=32".into(),
        format!("roi.aspect:={}", r.1),
        format!("roi.scale:={}", r.2),
        format!("roi.outside:={}", r.3),
        format!("crops.interpolation:={}", r.4),
    ]
    .into_iter()
    .flat_map(|p| ["-p".to_string(), p])
    .collect()
}

#[test]
fn every_recipe_crops_as_opencv_and_encodes_as_f64() {
    let dir = common::temp_dir("crops_opencv");
    for r in &RECIPES {
        let (inp, out) = (
            dir.join(format!("{}.in.mcap", r.0)),
            dir.join(format!("{}.out.mcap", r.0)),
        );
        common::run_peer("crops_opencv.py", &["make", s(&inp), r.0]);
        let mut args = vec!["replay", s(&inp), "--out", s(&out), "--ros-args"];
        let params = recipe_args(r);
        args.extend(params.iter().map(String::as_str));
        let (code, stdout, err) = common::kpe(&args);
        assert_eq!(code, 0, "{stdout}{err}");
        assert!(stdout.contains("12 frames in, 12 encoded"), "{stdout}");
        let log = common::run_peer("crops_opencv.py", &["check", s(&inp), s(&out), r.0]);
        assert!(log.contains(&format!("ok {}: ", r.0)), "{log}");
        println!("{}", log.trim());
    }
}
