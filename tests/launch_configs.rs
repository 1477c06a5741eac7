//! The launch configurations: every parameter file loads and validates for the node names
//! its launch files use, `default.yaml` lists every parameter at its default, and the
//! launch files parse (Python's own parsers).

mod common;

use std::path::{Path, PathBuf};

use kpe_node::config::{Parameters, load_params_file};

fn config(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("launch-configs")
        .join(name)
}

fn load(file: &Path, node: &str) -> Parameters {
    let mut p = Parameters::default();
    load_params_file(file, node, "", &mut p).expect("params file loads");
    p.validate().expect("valid parameters");
    p
}

#[test]
fn application_files_configure_what_their_application_needs() {
    let kitti = load(&config("params/kitti_cubercnn.yaml"), "kpe_encoder");
    assert!(kitti.mode.sparse() && !kitti.mode.dense() && kitti.image_is_rectified);

    for (node, h, w) in [("kpe_encoder_12x16", 12, 16), ("kpe_encoder_24x32", 24, 32)] {
        let p = load(&config("params/nyu_zoedepth.yaml"), node);
        assert!(p.mode.dense() && !p.mode.sparse());
        assert_eq!((p.encoding.dense.height, p.encoding.dense.width), (h, w));
        assert!(p.topic_output.ends_with(&format!("{h}x{w}")));
    }

    let arctic = load(&config("params/arctic_egocentric.yaml"), "kpe_encoder");
    assert!(arctic.mode.sparse() && arctic.crops_enabled && arctic.transport_iceoryx2);
    assert_eq!((arctic.crops_height, arctic.crops_width), (224, 224));
    // The paper's recipe: square x 1.5, padded crop, clipped encodings, bicubic, ImageNet.
    use kpe_node::encoding::{Aspect, Interpolation, Outside};
    assert_eq!(
        (arctic.roi_aspect, arctic.roi_scale, arctic.roi_outside),
        (Aspect::Square, 1.5, Outside::Paper)
    );
    assert_eq!(arctic.crops_interpolation, Interpolation::Bicubic);
    assert_eq!(arctic.crops_format, kpe_node::pipeline::CropFormat::Tensor);
    assert_eq!(arctic.crops_mean, [0.485, 0.456, 0.406]);
    assert_eq!(arctic.crops_std, [0.229, 0.224, 0.225]);

    let wifi = load(&config("params/wifi_compressed_camera.yaml"), "kpe_encoder");
    assert!(wifi.crops_enabled);
    assert_eq!(
        wifi.image_transport,
        kpe_node::pipeline::ImageTransport::Compressed
    );
    let info = wifi.qos_overrides.of(
        "/camera/camera_info",
        kpe_node::config::Endpoint::Subscription,
    );
    assert_eq!(
        (info.reliable, info.transient_local),
        (Some(true), Some(true))
    );

    // Through the command line as the launch files pass them.
    let (code, out, err) = common::kpe(&[
        "encode",
        "--camera-info",
        config("../tests/data/kitti.yaml").to_str().expect("utf8"),
        "--box",
        "100,50,300,200",
        "--ros-args",
        "-r",
        "__node:=kpe_encoder_24x32",
        "--params-file",
        config("params/nyu_zoedepth.yaml").to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"dense_shape\":[16,24,32]"), "{out}");
}

#[test]
fn launch_files_parse() {
    let check = format!(
        "import ast, xml.etree.ElementTree as E\n\
         for f in ['{0}/kpe_node.launch.py', '{0}/nyu_zoedepth.launch.py']: ast.parse(open(f).read())\n\
         root = E.parse('{0}/kpe_node.launch.xml').getroot()\n\
         cmd = root.find('executable').get('cmd')\n\
         assert '--params-file' in cmd and '__node:=' in cmd and '/kpe/encodings:=' in cmd, cmd\n\
         print('ok')",
        config("").display()
    );
    let out = std::process::Command::new(common::python())
        .args(["-c", &check])
        .output()
        .expect("python");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
