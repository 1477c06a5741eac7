//! `kpe_node encode`: encode boxes of one calibration and print SPEC §5's JSON.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use serde::Serialize;

use super::{CmdResult, Failure};
use crate::config::{Parameters, load_calibration};
use crate::encoding::{DenseEncoder, encode_sparse};
use crate::geometry::{CameraModel, PixelBox};

#[derive(Serialize)]
struct Output {
    image_width: u32,
    image_height: u32,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    rois: Vec<RoiOut>,
}

#[derive(Serialize)]
struct RoiOut {
    #[serde(rename = "box")]
    bbox: [f64; 4],
    clipped: bool,
    /// The region reaches past the image (`roi.outside: keep | paper`).
    beyond_image: bool,
    angles: Vec<f32>,
    sparse: Vec<f32>,
    dense: Vec<f32>,
    dense_shape: [usize; 3],
}

/// Parses `X0,Y0,X1,Y1`.
pub fn parse_box(s: &str) -> Result<PixelBox, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--box {s:?}: expected four numbers X0,Y0,X1,Y1"))?;
    match v[..] {
        [x0, y0, x1, y1] => Ok(PixelBox::from_corners(x0, y0, x1, y1)),
        _ => Err(format!(
            "--box {s:?}: expected four numbers X0,Y0,X1,Y1, got {}",
            v.len()
        )),
    }
}

pub fn run(camera_info: &Path, boxes: &[PixelBox], params: &Parameters) -> CmdResult {
    let info = load_calibration(camera_info).map_err(Failure::usage)?;
    let model = CameraModel::new(&info, params.lens, params.image_is_rectified)
        .with_context(|| format!("calibration {}", camera_info.display()))
        .map_err(Failure::usage)?;
    let ep = params.encoding_params();
    let per_roi = 4
        * (10
            + ep.sparse_len() as u64
            + if params.mode.dense() {
                ep.dense_len() as u64
            } else {
                0
            });
    if per_roi > params.max_frame_bytes {
        return Err(Failure::Usage(anyhow::anyhow!(
            "one ROI's output ({per_roi} bytes) exceeds limits.max_frame_bytes ({})",
            params.max_frame_bytes
        )));
    }
    let mut dense_enc = DenseEncoder::new();
    let mut rois = Vec::with_capacity(boxes.len());
    let region = params.pipeline_config().region;
    let grid = (ep.dense.width, ep.dense.height);
    for (i, b) in boxes.iter().enumerate() {
        let r = region.region(b, grid, (model.width(), model.height()));
        let (b, beyond_image) = match r {
            Ok(r) => (r.encoded, r.beyond_image),
            Err(e) => {
                eprintln!("kpe_node: box {i} dropped: {e}");
                continue;
            }
        };
        let mut angles = vec![0.0f32; 10];
        let mut sparse = vec![
            0.0f32;
            if params.mode.sparse() {
                ep.sparse_len()
            } else {
                0
            }
        ];
        encode_sparse(&model, &b, &ep, &mut angles, &mut sparse)?;
        let (mut dense, mut shape) = (Vec::new(), [0, 0, 0]);
        if params.mode.dense() {
            dense = vec![0.0f32; ep.dense_len()];
            dense_enc.encode(&model, &b, &ep, &mut dense)?;
            shape = [
                ep.dense_channels(),
                ep.dense.height as usize,
                ep.dense.width as usize,
            ];
        }
        rois.push(RoiOut {
            bbox: [b.x_min, b.y_min, b.x_max, b.y_max],
            clipped: b.clipped,
            beyond_image,
            angles,
            sparse,
            dense,
            dense_shape: shape,
        });
    }
    let out = Output {
        image_width: model.width(),
        image_height: model.height(),
        fx: model.fx(),
        fy: model.fy(),
        cx: model.cx(),
        cy: model.cy(),
        rois,
    };
    let mut stdout = std::io::stdout().lock();
    serde_json::to_writer(&mut stdout, &out)?;
    writeln!(stdout)?;
    Ok(())
}
