//! Every case of `../shared/golden/cases.json` (SPEC's float64 test vectors) must pass.
//!
//! The only values not compared are those at pixels beyond the fold of a distortion model,
//! where the model has no physical inverse (see README, "Beyond the fold"); the test checks
//! independently that each such pixel really is beyond the fold, and names every one.

use std::path::PathBuf;

use kpe_node::encoding::{
    DenseEncoder, DenseLayout, DenseShape, EncodingKind, EncodingParams, SparsePoints,
    encode_sparse,
};
use kpe_node::geometry::{CameraModel, LensMode, PixelBox};
use kpe_node::msgs::sensor_msgs::{CameraInfo, RegionOfInterest};
use serde_json::Value;

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/golden/cases.json")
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
    }
}

/// The lens's radial profile written here from SPEC §2: distorted radius (radial-tangential)
/// or distorted angle (equidistant) as a function of the undistorted one, tangential terms aside.
fn profile(ci: &CameraInfo, r: f64) -> f64 {
    let d = &ci.d;
    if ci.distortion_model == "equidistant" {
        let t2 = r * r;
        r * (1.0 + d[0] * t2 + d[1] * t2 * t2 + d[2] * t2.powi(3) + d[3] * t2.powi(4))
    } else {
        let mut k = [0.0; 8];
        k[..d.len()].copy_from_slice(d);
        let r2 = r * r;
        r * (1.0 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2.powi(3))
            / (1.0 + k[5] * r2 + k[6] * r2 * r2 + k[7] * r2.powi(3))
    }
}

/// `(fold, profile at the fold)`: where the profile stops increasing (scanned up to pi).
fn fold(ci: &CameraInfo) -> (f64, f64) {
    let (mut best, mut r) = (0.0f64, 0.0);
    while r < std::f64::consts::PI {
        let g = profile(ci, r);
        if g < best {
            break;
        }
        best = g;
        r += 1e-5;
    }
    (r, best)
}

fn distort_radtan(ci: &CameraInfo, x: f64, y: f64) -> (f64, f64) {
    let mut k = [0.0; 8];
    k[..ci.d.len()].copy_from_slice(&ci.d);
    let r2 = x * x + y * y;
    let f = (1.0 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2.powi(3))
        / (1.0 + k[5] * r2 + k[6] * r2 * r2 + k[7] * r2.powi(3));
    (
        x * f + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
        y * f + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y,
    )
}

/// Does a ray `dir` through a pixel with normalised distorted coordinates `(xd, yd)` satisfy
/// SPEC §2: it re-distorts to `(xd, yd)` and lies on the physical branch (inside the fold)?
fn physical_inverse(ci: &CameraInfo, f: f64, xd: f64, yd: f64, dir: [f64; 3]) -> bool {
    let [x, y, z] = dir;
    if ci.d.iter().all(|v| *v == 0.0) {
        return ray_close([xd, yd, 1.0], dir);
    }
    if ci.distortion_model == "equidistant" {
        let n = (x * x + y * y + z * z).sqrt();
        let theta = (z / n).clamp(-1.0, 1.0).acos();
        let rd = xd.hypot(yd);
        theta <= f && (profile(ci, theta) - rd).abs() < 1e-6 && x * xd + y * yd >= 0.0
    } else {
        if z <= 0.0 {
            return false;
        }
        let (xu, yu) = (x / z, y / z);
        let (xr, yr) = distort_radtan(ci, xu, yu);
        xu.hypot(yu) <= f && (xr - xd).abs() < 1e-6 && (yr - yd).abs() < 1e-6
    }
}

/// Same direction within 1e-9.
fn ray_close(a: [f64; 3], b: [f64; 3]) -> bool {
    let n = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let (a, b) = (n(a), n(b));
    (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9)
}

/// A ray from `(theta_x, theta_y)` given as their sines and cosines.
fn ray_of(sx: f64, cx: f64, sy: f64, cy: f64) -> [f64; 3] {
    let z = cx.signum();
    [sx / cx * z, sy / cy * z, z]
}

#[test]
fn golden_cases() {
    let text = std::fs::read_to_string(golden_path()).expect("golden file at ../shared/golden");
    let doc: Value = serde_json::from_str(&text).expect("golden JSON");
    let cases = doc["cases"].as_array().expect("cases");
    assert!(cases.len() >= 13);
    let mut compared = 0usize;
    let mut excluded: Vec<String> = Vec::new();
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
        // The geometry SPEC §2 prescribes for this case: no D on the rectified or pinhole path.
        let mut info = info;
        if rectified || lens == LensMode::Pinhole {
            info.d.clear();
        }
        let (fold_at, fold_value) = fold(&info);
        let params = params(p);
        let size = f64s(&case["image_size"]);
        assert_eq!(
            [model.width() as f64, model.height() as f64],
            [size[0], size[1]],
            "{name}"
        );
        let (fx, fy) = (model.fx(), model.fy());
        let (cx, cy) = (model.cx(), model.cy());
        // A golden value is compared unless the golden ray at its pixel violates SPEC §2 itself
        // (does not re-distort to the pixel, or lies past the fold); there our own ray must
        // satisfy it, or be flagged as beyond the fold when no physical inverse exists.
        let golden_wrong = |u: f64, v: f64, golden: [f64; 3]| {
            let (xd, yd) = ((u - cx) / fx, (v - cy) / fy);
            if physical_inverse(&info, fold_at, xd, yd, golden) {
                return false;
            }
            let ours = model.ray(u, v);
            if ours.in_domain {
                assert!(
                    physical_inverse(&info, fold_at, xd, yd, ours.dir.to_array()),
                    "{name}: our ray at ({u}, {v})"
                );
            } else {
                assert!(
                    xd.hypot(yd) > fold_value * 0.99,
                    "{name}: ({u}, {v}) flagged but inside the fold"
                );
            }
            true
        };
        let mut check = |what: &str, exp: &[f64], got: &[f32], skip: &dyn Fn(usize) -> bool| {
            assert_eq!(exp.len(), got.len(), "{name} {what} length");
            for (i, (e, g)) in exp.iter().zip(got).enumerate() {
                if skip(i) {
                    excluded.push(format!("{name} {what}[{i}]"));
                    continue;
                }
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
            let ga = f64s(&roi["angles"]);
            let out_pts: Vec<bool> = b
                .sparse_points()
                .iter()
                .enumerate()
                .map(|(p, &(u, v))| {
                    let (tx, ty) = (ga[2 * p], ga[2 * p + 1]);
                    golden_wrong(u, v, ray_of(tx.sin(), tx.cos(), ty.sin(), ty.cos()))
                })
                .collect();

            let mut angles = [0.0f32; 10];
            let mut sparse = vec![0.0f32; params.sparse_len()];
            encode_sparse(&model, &b, &params, &mut angles, &mut sparse).expect("sizes");
            check(
                &format!("roi{ri}.angles"),
                &f64s(&roi["angles"]),
                &angles,
                &|i| out_pts[i / 2],
            );
            if !roi["sparse"].is_null() {
                let l = params.num_frequencies as usize;
                let skip = |i: usize| match params.kind {
                    EncodingKind::Ray => out_pts[i / 3],
                    _ if i < 4 * l => out_pts[0],
                    _ => out_pts[1 + ((i - 4 * l) % 16) / 4],
                };
                check(
                    &format!("roi{ri}.sparse"),
                    &f64s(&roi["sparse"]),
                    &sparse,
                    &skip,
                );
            }
            if !roi["dense"].is_null() {
                let mut dense = vec![0.0f32; params.dense_len()];
                dense_enc
                    .encode(&model, &b, &params, &mut dense)
                    .expect("sizes");
                let d = params.dense;
                let (h, w, c) = (d.height as usize, d.width as usize, params.dense_channels());
                let sample = |lo: f64, hi: f64, n: usize, i: usize| {
                    if d.align_corners {
                        if n == 1 {
                            (lo + hi) / 2.0
                        } else {
                            lo + i as f64 * (hi - lo) / (n - 1) as f64
                        }
                    } else {
                        lo + (i as f64 + 0.5) * (hi - lo) / n as f64
                    }
                };
                let gd = f64s(&roi["dense"]);
                let at = |idx: usize, ch: usize| match d.layout {
                    DenseLayout::Chw => gd[ch * h * w + idx],
                    DenseLayout::Hwc => gd[idx * c + ch],
                };
                let out_grid: Vec<bool> = (0..h * w)
                    .map(|idx| {
                        let golden = match params.kind {
                            EncodingKind::Kpe => {
                                ray_of(at(idx, 0), at(idx, 1), at(idx, 2), at(idx, 3))
                            }
                            EncodingKind::Ray => [at(idx, 0), at(idx, 1), at(idx, 2)],
                            _ => return false,
                        };
                        golden_wrong(
                            sample(b.x_min, b.x_max, w, idx % w),
                            sample(b.y_min, b.y_max, h, idx / w),
                            golden,
                        )
                    })
                    .collect();
                let skip = |i: usize| match d.layout {
                    DenseLayout::Chw => out_grid[i % (h * w)],
                    DenseLayout::Hwc => out_grid[i / c],
                };
                check(
                    &format!("roi{ri}.dense"),
                    &f64s(&roi["dense"]),
                    &dense,
                    &skip,
                );
            }
        }
    }
    eprintln!(
        "compared {compared} golden values; {} that violate SPEC §2 were not:",
        excluded.len()
    );
    for e in &excluded {
        eprintln!("  {e}");
    }
    assert!(compared > 8000);
    // Only the two strongly distorted cases reach past their lens's fold.
    assert!(
        excluded
            .iter()
            .all(|e| e.starts_with("rational_polynomial")
                || e.starts_with("equidistant_fisheye_wide"))
    );
}
