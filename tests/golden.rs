//! Every case of `tests/golden/cases.json` (SPEC's float64 test vectors) must pass.
//!
//! Every value is compared, those at pixels beyond a lens's fold too: the file follows
//! SPEC §2's fold-edge rule.

use std::path::PathBuf;

use kpe_node::encoding::{
    DenseEncoder, DenseLayout, DenseShape, EncodingKind, EncodingParams, SparsePoints,
    encode_sparse,
};
use kpe_node::geometry::{CameraModel, LensMode, PixelBox};
use kpe_node::msgs::sensor_msgs::{CameraInfo, RegionOfInterest};
use serde_json::Value;

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/cases.json")
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn camera_info(ci: &Value) -> CameraInfo {
    let roi = &ci["roi"];
    let u = |v: &Value| v.as_u64().expect("uint") as u32;
    CameraInfo {
        width: u(&ci["width"]),
        height: u(&ci["height"]),
        distortion_model: ci["distortion_model"].as_str().expect("model").to_string(),
        d: f64s(&ci["d"]),
        k: f64s(&ci["k"]).try_into().expect("9"),
        r: f64s(&ci["r"]).try_into().expect("9"),
        p: f64s(&ci["p"]).try_into().expect("12"),
        binning_x: u(&ci["binning_x"]),
        binning_y: u(&ci["binning_y"]),
        roi: RegionOfInterest {
            x_offset: u(&roi["x_offset"]),
            y_offset: u(&roi["y_offset"]),
            height: u(&roi["height"]),
            width: u(&roi["width"]),
            do_rectify: roi["do_rectify"].as_bool().expect("bool"),
        },
        ..CameraInfo::default()
    }
}

fn params(p: &Value) -> EncodingParams {
    let kind = match p["encoding"].as_str().expect("encoding") {
        "kpe" => EncodingKind::Kpe,
        "image_location" => EncodingKind::ImageLocation,
        "camconv" => EncodingKind::Camconv,
        "ray" => EncodingKind::Ray,
        other => panic!("unknown encoding {other}"),
    };
    let dense = match p.get("dense") {
        Some(d) => DenseShape {
            height: d["height"].as_u64().expect("h") as u32,
            width: d["width"].as_u64().expect("w") as u32,
            align_corners: d["align_corners"].as_bool().expect("ac"),
            layout: if d["layout"] == "hwc" {
                DenseLayout::Hwc
            } else {
                DenseLayout::Chw
            },
        },
        None => DenseShape::default(),
    };
    EncodingParams {
        kind,
        num_frequencies: p["num_frequencies"].as_u64().expect("L") as u32,
        sparse_points: if p["sparse_points"] == "center" {
            SparsePoints::Center
        } else {
            SparsePoints::CenterCorners
        },
        dense,
        camconv_scale: p["camconv_scale"].as_f64().expect("scale"),
        ..EncodingParams::default()
    }
}

#[test]
fn golden_cases() {
    let text =
        std::fs::read_to_string(golden_path()).expect("golden file at tests/golden/cases.json");
    let doc: Value = serde_json::from_str(&text).expect("golden JSON");
    let cases = doc["cases"].as_array().expect("cases");
    assert!(cases.len() >= 13);
    let mut compared = 0usize;
    let mut dense_enc = DenseEncoder::new();
    for case in cases {
        let name = case["name"].as_str().expect("name");
        let tol = case["tolerance"].as_f64().expect("tolerance");
        let info = camera_info(&case["camera_info"]);
        let p = &case["params"];
        let lens = if p["lens"] == "pinhole" {
            LensMode::Pinhole
        } else {
            LensMode::Auto
        };
        let rectified = p["image_is_rectified"].as_bool().expect("rectified");
        let model = CameraModel::new(&info, lens, rectified).expect("valid calibration");
        let params = params(p);
        let size = f64s(&case["image_size"]);
        assert_eq!(
            [model.width() as f64, model.height() as f64],
            [size[0], size[1]],
            "{name}"
        );
        let mut check = |what: &str, exp: &[f64], got: &[f32]| {
            assert_eq!(exp.len(), got.len(), "{name} {what} length");
            for (i, (e, g)) in exp.iter().zip(got).enumerate() {
                compared += 1;
                assert!(
                    (e - f64::from(*g)).abs() <= tol,
                    "{name} {what}[{i}]: expected {e}, got {g}"
                );
            }
        };
        for (ri, roi) in case["rois"].as_array().expect("rois").iter().enumerate() {
            let ib = f64s(&roi["input_box"]);
            let b = PixelBox::from_corners(ib[0], ib[1], ib[2], ib[3])
                .validated(model.width(), model.height(), true)
                .expect("golden boxes are valid");
            assert_eq!(
                [b.x_min, b.y_min, b.x_max, b.y_max].to_vec(),
                f64s(&roi["box"]),
                "{name} box"
            );
            assert_eq!(
                b.clipped,
                roi["clipped"].as_bool().expect("clipped"),
                "{name} clipped"
            );
            let mut angles = [0.0f32; 10];
            let mut sparse = vec![0.0f32; params.sparse_len()];
            encode_sparse(&model, &b, &params, &mut angles, &mut sparse).expect("sizes");
            check(&format!("roi{ri}.angles"), &f64s(&roi["angles"]), &angles);
            if !roi["sparse"].is_null() {
                check(&format!("roi{ri}.sparse"), &f64s(&roi["sparse"]), &sparse);
            }
            if !roi["dense"].is_null() {
                let mut dense = vec![0.0f32; params.dense_len()];
                dense_enc
                    .encode(&model, &b, &params, &mut dense)
                    .expect("sizes");
                check(&format!("roi{ri}.dense"), &f64s(&roi["dense"]), &dense);
            }
        }
    }
    // Every value of the file, beyond-fold points included (SPEC §2's fold-edge rule).
    assert_eq!(compared, 15_261, "golden values compared");
}
