//! `kpe_node demo`: no setup, no arguments. Synthesises a wide-angle log, replays it, prints
//! the summary, and draws `encoding.png`: two boxes that look alike sit at different angles.
//! `--compressed jpeg|png` makes the camera frames compressed, and crops them.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use anyhow::Context;

use super::CmdResult;
use super::replay::{ReplayOptions, replay_log};
use super::synth::write_synth;
use crate::config::{Parameters, RosArgs};
use crate::encoding::EncodingParams;
use crate::geometry::{CameraModel, LensMode, PixelBox};
use crate::io::mcap::InputLog;
use crate::pipeline::ImageTransport;
use crate::pipeline::compressed::Codec;
use crate::render::encoding_picture;
use crate::synth::{SynthCamera, SynthOptions};

pub fn run(dir: &Path, compressed: Option<Codec>) -> CmdResult {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let input = dir.join(".demo_input.mcap");
    let o = SynthOptions {
        camera: SynthCamera::Fisheye,
        frames: 200,
        boxes: 16,
        seed: 7,
        // The picture under the boxes in Foxglove (flat colours: chunks compress well).
        images: true,
        compressed,
        ..SynthOptions::default()
    };
    write_synth(&o, &input)?;
    let log = InputLog::open(
        &input,
        crate::commands::replay::limit_usize(Parameters::default().max_message_bytes),
    )?;
    let out = dir.join("demo.mcap");
    let mut params = Parameters::replay_defaults();
    if compressed.is_some() {
        // The frames' crops come from the decoded images.
        params.image_transport = ImageTransport::Compressed;
        params.crops_enabled = true;
    }
    let opts = ReplayOptions {
        rate: None,
        delay: std::time::Duration::ZERO,
        passthrough: true,
        publish: Default::default(),
        publish_inputs: false,
        progress: true,
        output: Default::default(),
        start_offset: Default::default(),
        topics: Vec::new(),
        clock_hz: None,
        loop_until: None,
    };
    let summary = replay_log(&log, Some(&out), &params, &RosArgs::default(), &opts)?;
    drop(log);
    let _ = std::fs::remove_file(&input);
    summary.print();

    // Two 160 x 160 boxes: one at the image centre, one near the edge.
    let model = CameraModel::new(&o.camera.camera_info(), LensMode::Auto, false)?;
    let (w, h) = (f64::from(model.width()), f64::from(model.height()));
    let a = PixelBox::from_corners(
        w / 2.0 - 80.0,
        h / 2.0 - 80.0,
        w / 2.0 + 80.0,
        h / 2.0 + 80.0,
    );
    let b = PixelBox::from_corners(w - 260.0, h / 2.0 - 240.0, w - 100.0, h / 2.0 - 80.0);
    let picture = encoding_picture(&model, &a, &b, &EncodingParams::default(), 2);
    let png_path = dir.join("encoding.png");
    let file =
        File::create(&png_path).with_context(|| format!("creating {}", png_path.display()))?;
    let mut enc = png::Encoder::new(
        BufWriter::new(file),
        picture.width as u32,
        picture.height as u32,
    );
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().context("writing PNG")?;
    writer
        .write_image_data(&picture.rgb)
        .context("writing PNG")?;
    writer.finish().context("writing PNG")?;
    println!("wrote {} and {}", out.display(), png_path.display());
    Ok(())
}
