//! Compressed camera images (`image_transport: compressed`) against OpenCV and Pillow:
//! decoded pixels against `cv2.imdecode` (the same libjpeg-turbo and libpng compressed
//! image_transport runs), crops of compressed frames against OpenCV's decode and crop recipe
//! (`tests/peers/crops_opencv.py`), a rosbag2 folder written by `rosbags`, and hostile images.

mod common;

use std::path::Path;

use kpe_node::config::Parameters;
use kpe_node::msgs::sensor_msgs::{CompressedImage, CompressedImageView, Image};
use kpe_node::pipeline::Pipeline;
use kpe_node::pipeline::compressed::{Codec, DecodeLimits, ImageDecoder};
use kpe_node::synth_compress::compress;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

const LIMITS: DecodeLimits = DecodeLimits {
    max_pixels: 50_000_000,
    max_bytes: 1 << 28,
};

fn view<'a>(format: &'a str, data: &'a [u8]) -> CompressedImageView<'a> {
    CompressedImageView {
        stamp: Default::default(),
        frame_id: "cam",
        format,
        data,
    }
}

/// Channels and bytes per sample of an image encoding the decoder gives.
fn layout(encoding: &str) -> (u64, u64) {
    match encoding {
        "mono8" => (1, 1),
        "mono16" => (1, 2),
        "bgr8" | "rgb8" => (3, 1),
        "bgra8" | "rgba8" => (4, 1),
        other => panic!("unexpected encoding {other}"),
    }
}

#[test]
fn decoded_pixels_are_opencvs() {
    let dir = common::temp_dir("compressed_files");
    let log = common::run_peer("compressed_images.py", &["files", s(&dir)]);
    assert!(log.contains("wrote 26 files"), "{log}");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).expect("manifest"))
            .expect("json");
    let mut decoder = ImageDecoder::default();
    let (mut jpegs, mut pngs, mut worst_share) = (0, 0, 1.0f64);
    for case in manifest.as_array().expect("list") {
        let field = |k: &str| case[k].as_str().expect(k).to_string();
        let num = |k: &str| case[k].as_u64().expect(k);
        let (file, codec) = (field("file"), field("codec"));
        let data = std::fs::read(dir.join(&file)).expect("file");
        let want = std::fs::read(dir.join(field("raw"))).expect("raw");
        let image = decoder
            .decode(&view(&codec, &data), LIMITS)
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        let (ch, bytes) = layout(&image.encoding);
        assert_eq!(
            (
                u64::from(image.width),
                u64::from(image.height),
                ch,
                8 * bytes
            ),
            (num("width"), num("height"), num("channels"), num("bits")),
            "{file}: {}",
            image.encoding
        );
        assert_eq!(image.data.len(), want.len(), "{file}");
        if codec == "png" {
            assert!(
                image.data == want,
                "{file}: PNG pixels differ from OpenCV's"
            );
            pngs += 1;
        } else {
            let close = image
                .data
                .iter()
                .zip(&want)
                .filter(|(a, b)| a.abs_diff(**b) <= 1)
                .count();
            let share = close as f64 / want.len() as f64;
            assert!(share >= 0.999, "{file}: {share:.5} of samples within 1");
            worst_share = worst_share.min(share);
            jpegs += 1;
        }
        decoder.give_back(image);
    }
    assert_eq!((jpegs, pngs), (16, 10));
    println!(
        "{jpegs} JPEGs (worst: {worst_share:.6} of samples within 1 of OpenCV), {pngs} PNGs identical"
    );
}

/// (peer recipe, roi.aspect, roi.scale, roi.outside, crops.interpolation)
const RECIPES: [(&str, &str, &str, &str, &str); 3] = [
    ("bicubic_clip", "stretch", "1.0", "clip", "bicubic"),
    ("bilinear_keep", "square", "1.3", "keep", "bilinear"),
    ("paper", "square", "1.5", "paper", "bicubic"),
];

fn replay_compressed(input: &Path, out: &Path, r: &(&str, &str, &str, &str, &str)) -> String {
    let params = [
        "crops.enabled:=true".to_string(),
        "crops.height:=32".into(),
        "crops.width:=32".into(),
        format!("roi.aspect:={}", r.1),
        format!("roi.scale:={}", r.2),
        format!("roi.outside:={}", r.3),
        format!("crops.interpolation:={}", r.4),
        "image_transport:=compressed".into(),
    ];
    let mut args = vec!["replay", s(input), "--out", s(out), "--ros-args"];
    for p in &params {
        args.extend(["-p", p.as_str()]);
    }
    let (code, stdout, err) = common::kpe(&args);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(!stdout.contains("frames without crops"), "{stdout}");
    stdout
}

#[test]
fn crops_of_compressed_frames_are_opencvs() {
    let dir = common::temp_dir("compressed_crops");
    for codec in ["jpeg", "png"] {
        for r in &RECIPES {
            let inp = dir.join(format!("{codec}_{}.in.mcap", r.0));
            let out = dir.join(format!("{codec}_{}.out.mcap", r.0));
            common::run_peer("crops_opencv.py", &["make", s(&inp), r.0, codec]);
            let stdout = replay_compressed(&inp, &out, r);
            assert!(stdout.contains("12 frames in, 12 encoded"), "{stdout}");
            let log = common::run_peer("crops_opencv.py", &["check", s(&inp), s(&out), r.0]);
            assert!(log.contains(&format!("ok {}: ", r.0)), "{log}");
            println!("{codec}: {}", log.trim());
        }
    }
}

#[test]
fn a_rosbag2_folder_of_compressed_images_replays_with_crops() {
    let dir = common::temp_dir("compressed_bag");
    let bag = dir.join("bag");
    let log = common::run_peer("compressed_images.py", &["bag", s(&bag)]);
    assert!(log.contains("wrote the bag"), "{log}");
    let out = dir.join("out.mcap");
    let stdout = replay_compressed(&bag, &out, &RECIPES[0]);
    assert!(stdout.contains("12 frames in, 12 encoded"), "{stdout}");
    let inner = bag.join("bag.mcap");
    let log = common::run_peer(
        "crops_opencv.py",
        &["check", s(&inner), s(&out), RECIPES[0].0],
    );
    assert!(log.contains("ok bicubic_clip: "), "{log}");
}

/// A 1242 x 375 rgb8 picture of the test camera's size.
fn picture() -> Image {
    let info = common::camera_info();
    let (w, h) = (info.width as usize, info.height as usize);
    let mut data = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            data.extend_from_slice(&[(x % 256) as u8, (y % 256) as u8, ((x ^ y) % 256) as u8]);
        }
    }
    Image {
        header: common::camera_info().header,
        height: h as u32,
        width: w as u32,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: (w * 3) as u32,
        data,
    }
}

/// CRC-32 of PNG chunks (ISO 3309), to write a well-formed header that lies.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// The hostile images and what each is: (label, format, data).
fn hostile_images(jpeg: &[u8], png: &[u8]) -> Vec<(&'static str, String, Vec<u8>)> {
    let half = jpeg[..jpeg.len() / 2].to_vec();
    let mut bad_crc = png.to_vec();
    let idat = bad_crc.windows(4).position(|w| w == b"IDAT").expect("IDAT");
    bad_crc[idat + 8] ^= 0x55;
    let mut huge_jpeg = jpeg.to_vec();
    let sof = huge_jpeg
        .windows(2)
        .position(|w| w == [0xff, 0xc0])
        .expect("SOF0");
    huge_jpeg[sof + 5..sof + 9].copy_from_slice(&[0xff, 0xff, 0xff, 0xff]);
    let mut huge_png = png.to_vec();
    huge_png[16..24].copy_from_slice(&[0, 0, 0xff, 0xff, 0, 0, 0xff, 0xff]);
    let crc = crc32(&huge_png[12..29]);
    huge_png[29..33].copy_from_slice(&crc.to_be_bytes());
    vec![
        ("a JPEG cut in half", "jpeg".into(), half),
        ("a PNG with a bad CRC", "png".into(), bad_crc),
        ("a JPEG claiming 65535 x 65535", "jpeg".into(), huge_jpeg),
        ("a PNG claiming 65535 x 65535", "png".into(), huge_png),
        ("zero bytes", "jpeg".into(), Vec::new()),
        (
            "a JPEG named png",
            "bgr8; png compressed bgr8".into(),
            jpeg.to_vec(),
        ),
        ("a PNG named jpeg", "jpeg".into(), png.to_vec()),
        ("a codec no one decodes", "tiff".into(), png.to_vec()),
    ]
}

fn rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("status");
    let line = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .expect("VmRSS");
    line.split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .expect("kB")
}

#[test]
fn hostile_images_are_counted_and_their_frames_go_out_without_crops() {
    let image = picture();
    let jpeg = compress(&image, Codec::Jpeg).expect("jpeg").data;
    let png = compress(&image, Codec::Png).expect("png").data;
    let mut p = Parameters::default();
    p.set_from_str("crops.enabled", "true").expect("crops");
    p.set_from_str("image_transport", "compressed")
        .expect("transport");
    let mut pipe = Pipeline::new(&p.pipeline_config());
    let good = |format: &str, data: &[u8]| (String::from(format), data.to_vec());
    let mut frames = vec![
        ("good JPEG", good("jpeg", &jpeg)),
        ("good PNG", good("png", &png)),
    ];
    frames.extend(
        hostile_images(&jpeg, &png)
            .into_iter()
            .map(|(l, f, d)| (l, (f, d))),
    );
    frames.push((
        "good JPEG after them",
        good("rgb8; jpeg compressed bgr8", &jpeg),
    ));
    let rss_before = rss_kib();
    for (i, (label, (format, data))) in frames.into_iter().enumerate() {
        let mut det = common::detections();
        det.header.stamp.sec += i as i32;
        let mut info = common::camera_info();
        info.header.stamp = det.header.stamp;
        let mut header = info.header.clone();
        header.frame_id = "cam".into();
        pipe.push_camera_info(info);
        pipe.push_compressed_image(CompressedImage {
            header,
            format,
            data,
        });
        pipe.push_detections(det, i as u64);
        let undecodable = pipe.counters().images_undecodable;
        let frame = pipe
            .next_frame()
            .unwrap_or_else(|| panic!("{label}: no frame"));
        assert_eq!(frame.num_rois(), 3, "{label}");
        let hostile = !label.starts_with("good");
        assert_eq!(
            frame.crop_format.is_none(),
            hostile,
            "{label}: crops {:?}",
            pipe.last_problem
        );
        let counted = pipe.counters().images_undecodable - undecodable;
        assert_eq!(
            counted,
            u64::from(hostile),
            "{label}: {:?}",
            pipe.last_problem
        );
        if hostile {
            println!("{label}: {}", pipe.last_problem.as_ref().expect("problem"));
        }
    }
    let c = pipe.counters();
    assert_eq!(
        (c.frames_out, c.images_undecodable, c.crops_failed),
        (11, 8, 8)
    );
    let grown = rss_kib().saturating_sub(rss_before);
    assert!(grown < 64 * 1024, "RSS grew by {grown} KiB");
}

#[test]
fn synth_inspect_and_demo_take_compressed_images() {
    let dir = common::temp_dir("compressed_cli");
    for codec in ["jpeg", "png"] {
        let log = dir.join(format!("{codec}.mcap"));
        let (code, out, err) = common::kpe(&[
            "synth",
            "--out",
            s(&log),
            "--frames",
            "6",
            "--compressed",
            codec,
        ]);
        assert_eq!(code, 0, "{out}{err}");
        let (code, out, err) = common::kpe(&["inspect", s(&log)]);
        assert_eq!(code, 0, "{out}{err}");
        let fmt = format!("formats: \"rgb8; {codec} compressed");
        assert!(
            out.contains("/camera/image_raw/compressed") && out.contains(&fmt),
            "{out}"
        );
        let (code, out, err) =
            common::kpe(&["demo", "--out", s(&dir.join(codec)), "--compressed", codec]);
        assert_eq!(code, 0, "{out}{err}");
        assert!(out.contains("200 frames in, 200 encoded"), "{out}");
        assert!(!out.contains("frames without crops"), "{out}");
    }
    let (code, _, err) = common::kpe(&[
        "synth",
        "--out",
        s(&dir.join("x.mcap")),
        "--compressed",
        "gif",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("\"gif\" is not jpeg or png"), "{err}");
}

/// Every `/kpe/encodings` payload of an MCAP file, in order.
fn encodings_of(path: &Path) -> Vec<Vec<u8>> {
    let log = kpe_node::io::mcap::InputLog::open(path, 1 << 28).expect("open");
    let mut out = Vec::new();
    log.for_each_message(|m| -> Result<(), std::convert::Infallible> {
        if m.channel.topic == "/kpe/encodings" {
            out.push(m.data.to_vec());
        }
        Ok(())
    })
    .expect("read");
    out
}

#[test]
fn png_frames_crop_to_the_same_bytes_as_the_raw_images() {
    let dir = common::temp_dir("compressed_png_identity");
    let mut outputs = Vec::new();
    for (name, extra) in [("raw", None), ("png", Some("png"))] {
        let (log, out) = (
            dir.join(format!("{name}.mcap")),
            dir.join(format!("{name}.out.mcap")),
        );
        let mut args = vec!["synth", "--out", s(&log), "--frames", "8", "--images"];
        if let Some(codec) = extra {
            args.extend(["--compressed", codec]);
        }
        let (code, o, e) = common::kpe(&args);
        assert_eq!(code, 0, "{o}{e}");
        let transport = format!(
            "image_transport:={}",
            if extra.is_some() { "compressed" } else { "raw" }
        );
        let (code, o, e) = common::kpe(&[
            "replay",
            s(&log),
            "--out",
            s(&out),
            "--ros-args",
            "-p",
            "crops.enabled:=true",
            "-p",
            "crops.interpolation:=bicubic",
            "-p",
            &transport,
        ]);
        assert_eq!(code, 0, "{o}{e}");
        assert!(
            o.contains("8 frames in, 8 encoded") && !o.contains("without crops"),
            "{o}"
        );
        outputs.push(encodings_of(&out));
    }
    assert_eq!(outputs[0].len(), 8);
    assert!(
        outputs[0] == outputs[1],
        "PNG frames' encodings and crops differ from the raw ones"
    );
}
