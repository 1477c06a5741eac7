//! The `kpe_node` binary: `encode` output against an f64 evaluation, exit codes, one-line errors.

mod common;

use common::kpe;

fn calib() -> String {
    format!("{}/tests/data/kitti.yaml", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn encode_prints_spec_json() {
    let c = calib();
    let (code, out, err) = kpe(&[
        "encode",
        "--camera-info",
        &c,
        "--box",
        "100,50,300,200",
        "--box",
        "-20,10,50,400",
        "--ros-args",
        "-p",
        "mode:=both",
        "-p",
        "dense.height:=2",
        "-p",
        "dense.width:=3",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    assert_eq!(v["image_width"], 1242);
    let (fx, cx, cy) = (721.5377, 609.5593, 172.854);
    let rois = v["rois"].as_array().expect("rois");
    assert_eq!(rois.len(), 2);
    // The second box was clipped to the image.
    assert_eq!(rois[1]["box"], serde_json::json!([0.0, 10.0, 50.0, 374.0]));
    assert_eq!(rois[1]["clipped"], true);
    let r = &rois[0];
    let (x0, y0, x1, y1) = (100.0f64, 50.0f64, 300.0f64, 200.0f64);
    let pts = [
        ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
        (x0, y0),
        (x0, y1),
        (x1, y0),
        (x1, y1),
    ];
    let want: Vec<f64> = pts
        .iter()
        .flat_map(|(u, v)| [((u - cx) / fx).atan(), ((v - cy) / fx).atan()])
        .collect();
    let nums = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .expect("an array")
            .iter()
            .map(|x| x.as_f64().expect("a number"))
            .collect()
    };
    let close = |what: &str, got: &[f64], want: &[f64]| {
        assert_eq!(got.len(), want.len(), "{what} length");
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 2e-6, "{what}[{i}]: {g} vs {w}");
        }
    };
    close("angles", &nums(&r["angles"]), &want);
    // Sparse: sinusoids of the centre, then of the corners, for k, for angle, (sin, cos).
    let ladder = |a: &[f64]| -> Vec<f64> {
        (0..4)
            .flat_map(|k| {
                a.iter().flat_map(move |x| {
                    [(f64::from(1 << k) * x).sin(), (f64::from(1 << k) * x).cos()]
                })
            })
            .collect()
    };
    let mut sparse = ladder(&want[..2]);
    sparse.extend(ladder(&want[2..]));
    close("sparse", &nums(&r["sparse"]), &sparse);
    assert_eq!(r["dense_shape"], serde_json::json!([16, 2, 3]));
    // Dense CHW: channel (k * 2 + axis) * 2 + s at the cell centres of a 2 x 3 grid.
    let mut dense = vec![0.0; 16 * 6];
    for i in 0..2 {
        for j in 0..3 {
            let u = x0 + (j as f64 + 0.5) * (x1 - x0) / 3.0;
            let v = y0 + (i as f64 + 0.5) * (y1 - y0) / 2.0;
            let a = [((u - cx) / fx).atan(), ((v - cy) / fx).atan()];
            for k in 0..4 {
                for (axis, t) in a.iter().enumerate() {
                    let f = f64::from(1 << k) * t;
                    for (s, val) in [f.sin(), f.cos()].into_iter().enumerate() {
                        dense[((k * 2 + axis) * 2 + s) * 6 + i * 3 + j] = val;
                    }
                }
            }
        }
    }
    close("dense", &nums(&r["dense"]), &dense);
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let c = calib();
    for args in [
        vec!["encode", "--camera-info", &c, "--box", "1,2,3"],
        vec![
            "encode",
            "--camera-info",
            &c,
            "--box",
            "1,2,3,4",
            "--ros-args",
            "-p",
            "num_frequencies:=0",
        ],
        vec![
            "encode",
            "--camera-info",
            &c,
            "--box",
            "1,2,3,4",
            "--ros-args",
            "-p",
            "bogus:=1",
        ],
        vec![
            "encode",
            "--camera-info",
            "/nonexistent.yaml",
            "--box",
            "1,2,3,4",
        ],
        vec![
            "encode",
            "--camera-info",
            &c,
            "--box",
            "1,2,3,4",
            "--ros-args",
            "-p",
        ],
        vec![
            "encode",
            "--camera-info",
            &c,
            "--box",
            "1,2,3,4",
            "--params-file",
            "/nonexistent.yaml",
        ],
        vec!["nonsense-command"],
    ] {
        let (code, _, err) = kpe(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(!err.trim().is_empty(), "{args:?}");
        if args[0] == "encode" {
            assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
}

#[test]
fn params_file_applies_outside_ros_args() {
    let dir = std::env::temp_dir().join(format!("kpe_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let f = dir.join("p.yaml");
    std::fs::write(
        &f,
        "kpe_encoder:\n  ros__parameters:\n    num_frequencies: 2\n    sparse_points: center\n",
    )
    .expect("write");
    let c = calib();
    let (code, out, err) = kpe(&[
        "encode",
        "--camera-info",
        &c,
        "--box",
        "10,10,20,20",
        "--params-file",
        f.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["rois"][0]["sparse"].as_array().expect("sparse").len(), 8);
}

#[test]
fn cargo_run_means_kpe_node() {
    // With two binaries (kpe_node and the developers' kpe_bench), `cargo run --release --
    // demo`, the README's first command, needs `default-run` to know which one it means.
    let manifest = std::fs::read_to_string(format!("{}/Cargo.toml", env!("CARGO_MANIFEST_DIR")))
        .expect("Cargo.toml");
    assert!(
        manifest
            .lines()
            .any(|l| l.trim() == "default-run = \"kpe_node\""),
        "Cargo.toml lacks default-run = \"kpe_node\""
    );
}
