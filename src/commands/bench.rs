//! `kpe_node bench`: encoder throughput against this machine's memcpy, in the same run.
//!
//! Shared machines are noisy, so every figure is the best of several repetitions and the
//! dense figures are reported as a ratio to memcpy over the same number of bytes.

use std::hint::black_box;
use std::time::{Duration, Instant};

use serde::Serialize;

use super::CmdResult;
use crate::encoding::second_core::{SecondCore, split_rois};
use crate::encoding::{DenseEncoder, EncodingParams, encode_sparse_batch};
use crate::geometry::{CameraModel, LensMode, PixelBox};
use crate::msgs::sensor_msgs::CameraInfo;

/// The KITTI colour camera; with `distorted`, the raw (unrectified) KITTI distortion.
pub fn kitti_camera(distorted: bool) -> CameraInfo {
    let (fx, cx, cy) = (721.5377, 609.5593, 172.854);
    CameraInfo {
        width: 1242,
        height: 375,
        distortion_model: "plumb_bob".into(),
        d: if distorted {
            vec![
                -0.3691481,
                0.1968681,
                0.001353473,
                0.0005677587,
                -0.06770705,
            ]
        } else {
            vec![0.0; 5]
        },
        k: [fx, 0.0, cx, 0.0, fx, cy, 0.0, 0.0, 1.0],
        p: [fx, 0.0, cx, 0.0, 0.0, fx, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    }
}

/// Deterministic boxes spread over a `w x h` image.
pub fn bench_boxes(n: usize, w: f64, h: f64) -> Vec<PixelBox> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (bw, bh) = (20.0 + next() * w * 0.3, 20.0 + next() * h * 0.3);
            let (x0, y0) = (next() * (w - bw - 1.0), next() * (h - bh - 1.0));
            PixelBox::from_corners(x0, y0, x0 + bw, y0 + bh)
        })
        .collect()
}

/// Best rate (units per second) of `reps` timed runs of at least `min` each; `f` returns the
/// units it processed.
fn best_rate(reps: usize, min: Duration, mut f: impl FnMut() -> u64) -> f64 {
    let mut best = 0.0f64;
    for _ in 0..reps {
        let start = Instant::now();
        let mut units = 0u64;
        while start.elapsed() < min {
            units += f();
        }
        best = best.max(units as f64 / start.elapsed().as_secs_f64());
    }
    best
}

#[derive(Serialize)]
struct Report {
    sparse_ns_per_roi: f64,
    /// Sparse through KITTI's raw distortion, frames of 30 boxes.
    sparse_plumb_bob_ns_per_roi: f64,
    /// Sparse through a 190-degree equidistant fisheye, frames of 30 boxes.
    sparse_fisheye_ns_per_roi: f64,
    /// `replay` of 3000 synthetic frames x 30 boxes (sparse, default options, output file).
    replay_rois_per_s: f64,
    /// The same replay with `--compression none`: everything but the compression.
    replay_uncompressed_rois_per_s: f64,
    /// The replay's output before compression (bytes).
    replay_output_bytes: u64,
    /// The bound one core's zstd sets: ROIs per second of zstd alone compressing that output
    /// at the default level in 1 MiB chunks, as the writer does.
    replay_zstd_one_core_rois_per_s: f64,
    /// Twice that: zstd alone on both cores, the most a replay with default options could do.
    replay_zstd_two_core_bound_rois_per_s: f64,
    /// `replay_rois_per_s` as a share of that bound.
    replay_vs_zstd_two_core_bound: f64,
    /// The same replay with its chunks compressed on the writer's one thread (no workers, as
    /// before the pool), in turns with the default in the same run.
    replay_one_thread_compression_rois_per_s: f64,
    /// `replay_rois_per_s` over that.
    replay_pool_vs_one_thread: f64,
    /// The same as `replay_uncompressed_rois_per_s` (the name for it).
    replay_none_rois_per_s: f64,
    dense_bytes_per_s: f64,
    dense_plumb_bob_bytes_per_s: f64,
    memcpy_bytes_per_s: f64,
    dense_vs_memcpy: f64,
    dense_plumb_bob_vs_memcpy: f64,
    dense_grid: [u32; 2],
    rois_per_frame: usize,
    frame_bytes: usize,
    grids: Vec<GridReport>,
    /// 32 crops of 224 x 224 rgb8 from a 1920 x 1080 image.
    crops_bytes_per_s: f64,
    crops_memcpy_bytes_per_s: f64,
    crops_vs_memcpy: f64,
    /// The same crops with `crops.interpolation: bicubic` and `area`.
    crops_bicubic_bytes_per_s: f64,
    crops_bicubic_vs_memcpy: f64,
    crops_area_bytes_per_s: f64,
    crops_area_vs_memcpy: f64,
    /// Bilinear crops of the frame split over two cores, as the pipeline splits frames this
    /// big (the memcpy baseline stays one core's).
    crops_two_cores_bytes_per_s: f64,
    crops_two_cores_vs_memcpy: f64,
    /// Dense plumb_bob 32 x 32 split over two cores (memcpy: one core's).
    dense_plumb_bob_two_cores_vs_memcpy: f64,
}

#[derive(Serialize)]
struct GridReport {
    grid: [u32; 2],
    frame_bytes: usize,
    dense_bytes_per_s: f64,
    dense_plumb_bob_bytes_per_s: f64,
    /// The same frame split over two cores, as the pipeline splits frames this big.
    dense_plumb_bob_two_cores_bytes_per_s: f64,
    memcpy_bytes_per_s: f64,
}

const REPS: usize = 5;
const MIN_TIME: Duration = Duration::from_millis(150);
const ROIS_PER_FRAME: usize = 32;

/// Dense throughput of frames of `boxes`; with `core`, split over two cores as the pipeline
/// splits frames this big.
fn dense_rate(
    model: &CameraModel,
    boxes: &[PixelBox],
    params: &EncodingParams,
    out: &mut [f32],
    core: Option<&SecondCore>,
) -> f64 {
    let (mut e0, mut e1) = (DenseEncoder::new(), DenseEncoder::new());
    let per = params.dense_len();
    let work = |enc: &mut DenseEncoder, boxes: &[PixelBox], out: &mut [f32]| {
        boxes
            .iter()
            .zip(out.chunks_exact_mut(per))
            .all(|(b, chunk)| enc.encode(model, b, params, chunk).is_ok())
    };
    best_rate(REPS, MIN_TIME, || {
        // Sizes are fixed above; a failure here would be a bug in the bench itself.
        match split_rois(core, boxes, out, per, (&mut e0, &mut e1), work, |a, b| {
            a && b
        }) {
            Ok(true) => {}
            _ => return 0,
        }
        black_box(&mut *out);
        (out.len() * 4) as u64
    })
}

fn memcpy_rate(len: usize) -> f64 {
    let src = vec![1.5f32; len];
    let mut dst = vec![0.0f32; len];
    best_rate(REPS, MIN_TIME, || {
        dst.copy_from_slice(black_box(&src));
        black_box(&mut dst);
        (len * 4) as u64
    })
}

fn grid(
    pin: &CameraModel,
    dist: &CameraModel,
    boxes: &[PixelBox],
    g: u32,
    core: Option<&SecondCore>,
) -> GridReport {
    let mut params = EncodingParams::default();
    params.dense.height = g;
    params.dense.width = g;
    let len = params.dense_len() * boxes.len();
    let mut out = vec![0.0f32; len];
    GridReport {
        grid: [g, g],
        frame_bytes: len * 4,
        memcpy_bytes_per_s: memcpy_rate(len),
        dense_bytes_per_s: dense_rate(pin, boxes, &params, &mut out, None),
        dense_plumb_bob_bytes_per_s: dense_rate(dist, boxes, &params, &mut out, None),
        dense_plumb_bob_two_cores_bytes_per_s: dense_rate(dist, boxes, &params, &mut out, core),
    }
}

/// Crop throughput with each filter (bilinear, bicubic, area) and bilinear over two cores,
/// and memcpy over the same output size.
fn crops_rate(core: Option<&SecondCore>) -> anyhow::Result<([f64; 4], f64)> {
    use crate::encoding::{
        Border, CropScratch, CropSource, DenseLayout, DenseShape, Interpolation,
    };
    use crate::msgs::sensor_msgs::Image;
    let (w, h) = (1920usize, 1080usize);
    let data: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
    let img = Image {
        width: w as u32,
        height: h as u32,
        encoding: "rgb8".into(),
        step: (w * 3) as u32,
        data,
        ..Image::default()
    };
    let src = CropSource::new(&img)?;
    let boxes = bench_boxes(32, w as f64, h as f64);
    let shape = DenseShape {
        height: 224,
        width: 224,
        align_corners: false,
        layout: DenseLayout::Chw,
    };
    let n = src.crop_len(&shape);
    let mut out = vec![0u8; n * boxes.len()];
    let (mut s0, mut s1) = (CropScratch::default(), CropScratch::default());
    let runs = [
        (Interpolation::Bilinear, None),
        (Interpolation::Bicubic, None),
        (Interpolation::Area, None),
        (Interpolation::Bilinear, core),
    ];
    let rates = runs.map(|(filter, core)| {
        let work = |scratch: &mut CropScratch, boxes: &[PixelBox], out: &mut [u8]| {
            boxes.iter().zip(out.chunks_exact_mut(n)).all(|(b, chunk)| {
                let border = Border::Replicate;
                src.crop_with(b, &shape, filter, border, chunk, scratch)
                    .is_ok()
            })
        };
        best_rate(REPS, MIN_TIME, || {
            match split_rois(
                core,
                &boxes,
                &mut out,
                n,
                (&mut s0, &mut s1),
                work,
                |a, b| a && b,
            ) {
                Ok(true) => {}
                _ => return 0,
            }
            black_box(&mut out);
            out.len() as u64
        })
    });
    let copy = memcpy_rate(out.len() / 4);
    Ok((rates, copy))
}

/// A 190-degree equidistant fisheye on 1280 x 1024: 95 degrees off axis at the side edges.
pub fn fisheye_190_camera() -> CameraInfo {
    let f = 640.0 / 95f64.to_radians();
    CameraInfo {
        width: 1280,
        height: 1024,
        distortion_model: "equidistant".into(),
        d: vec![0.01, -0.002, 0.0005, -0.0001],
        k: [f, 0.0, 640.0, 0.0, f, 512.0, 0.0, 0.0, 1.0],
        p: [f, 0.0, 640.0, 0.0, 0.0, f, 512.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    }
}

/// Nanoseconds per ROI of sparse KPE (L = 4) in frames of 30 boxes.
fn sparse_ns_per_roi(model: &CameraModel, boxes: &[PixelBox]) -> f64 {
    let params = EncodingParams::default();
    let mut angles = vec![0.0f32; 10 * 30];
    let mut sparse = vec![0.0f32; params.sparse_len() * 30];
    let rois_per_s = best_rate(REPS, MIN_TIME, || {
        for frame in boxes.chunks_exact(30) {
            let r = encode_sparse_batch(model, black_box(frame), &params, &mut angles, &mut sparse);
            black_box((&r, &angles, &sparse));
        }
        (boxes.len() / 30 * 30) as u64
    });
    1e9 / rois_per_s
}

/// The replay figures: ROIs per second of a whole `replay` (read, decode, encode, write the
/// output file) of 3000 synthetic KITTI frames x 30 boxes, in a temporary folder, best of 3,
/// with default options, with the compression on the writer's one thread (no workers) and with
/// `--compression none`; and the bound zstd sets.
struct ReplayFigures {
    rois_per_s: f64,
    one_thread_rois_per_s: f64,
    uncompressed_rois_per_s: f64,
    output_bytes: u64,
    zstd_one_core_rois_per_s: f64,
}

fn replay_figures() -> anyhow::Result<ReplayFigures> {
    use crate::commands::replay::{ReplayOptions, replay_log};
    use crate::config::{Parameters, RosArgs};
    use crate::io::mcap::{ChunkCompression, InputLog, WriterOptions};
    use crate::synth::{SynthCamera, SynthOptions};
    let dir = std::env::temp_dir().join(format!("kpe_bench_replay_{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let input = dir.join("input.mcap");
    let synth = SynthOptions {
        camera: SynthCamera::Kitti,
        frames: 3000,
        boxes: 30,
        seed: 3,
        ..SynthOptions::default()
    };
    super::synth::write_synth(&synth, &input)?;
    // `replay`'s own defaults (annotations on), as the "default options" mean.
    let params = Parameters::replay_defaults();
    let log = InputLog::open(&input, super::replay::limit_usize(params.max_message_bytes))?;
    let mut opts = ReplayOptions {
        rate: None,
        delay: Duration::ZERO,
        passthrough: true,
        progress: false,
        publish: Default::default(),
        publish_inputs: false,
        output: Default::default(),
        start_offset: Default::default(),
        topics: Vec::new(),
        clock_hz: None,
        loop_until: None,
    };
    let out = dir.join("out.mcap");
    let best = |opts: &ReplayOptions, runs: usize| -> anyhow::Result<(f64, u64)> {
        let mut best = (0.0f64, 0);
        for _ in 0..runs {
            // A new file each time: truncating the last run's 110 MB is not the replay's work.
            let _ = std::fs::remove_file(&out);
            let start = Instant::now();
            let s =
                replay_log(&log, Some(&out), &params, &RosArgs::default(), opts).map_err(|e| {
                    match e {
                        super::Failure::Usage(e) | super::Failure::Runtime(e) => e,
                    }
                })?;
            let rate = s.counters.rois_encoded as f64 / start.elapsed().as_secs_f64();
            best = (best.0.max(rate), s.counters.rois_encoded);
        }
        Ok(best)
    };
    // The pool against one compressing thread, taken in turns: this machine's speed drifts.
    let one_thread = ReplayOptions {
        output: WriterOptions {
            workers: 0,
            ..WriterOptions::default()
        },
        ..opts.clone()
    };
    let (mut rois_per_s, mut one_thread_rois_per_s, mut rois) = (0.0f64, 0.0f64, 0);
    for _ in 0..3 {
        let (rate, n) = best(&opts, 1)?;
        (rois_per_s, rois) = (rois_per_s.max(rate), n);
        one_thread_rois_per_s = one_thread_rois_per_s.max(best(&one_thread, 1)?.0);
    }
    opts.output = WriterOptions {
        compression: ChunkCompression::None,
        ..WriterOptions::default()
    };
    let (uncompressed_rois_per_s, _) = best(&opts, 3)?;
    let bytes = std::fs::read(&out)?;
    let zstd_seconds = zstd_seconds(&bytes)?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(ReplayFigures {
        rois_per_s,
        one_thread_rois_per_s,
        uncompressed_rois_per_s,
        output_bytes: bytes.len() as u64,
        zstd_one_core_rois_per_s: rois as f64 / zstd_seconds,
    })
}

/// Best of 3: seconds one core's zstd takes to compress `bytes` in 1 MiB pieces at the
/// writer's default level.
fn zstd_seconds(bytes: &[u8]) -> anyhow::Result<f64> {
    let level = crate::io::mcap::ROSBAG2_ZSTD_LEVEL as i32;
    let mut c = zstd::bulk::Compressor::new(level)?;
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        for piece in bytes.chunks(1 << 20) {
            black_box(c.compress(piece)?);
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    Ok(best)
}

fn measure() -> anyhow::Result<Report> {
    let pin = CameraModel::new(&kitti_camera(false), LensMode::Auto, false)?;
    let dist = CameraModel::new(&kitti_camera(true), LensMode::Auto, false)?;
    let fisheye = CameraModel::new(&fisheye_190_camera(), LensMode::Auto, false)?;
    let boxes = bench_boxes(1024, 1242.0, 375.0);
    let frame = &boxes[..ROIS_PER_FRAME];
    let core = SecondCore::start();
    let grids: Vec<GridReport> = [32, 64]
        .iter()
        .map(|g| grid(&pin, &dist, frame, *g, core.as_ref()))
        .collect();
    let g32 = &grids[0];
    let ([crops_bytes_per_s, bicubic, area, crops_two], crops_memcpy_bytes_per_s) =
        crops_rate(core.as_ref())?;
    let replay = replay_figures()?;
    Ok(Report {
        sparse_ns_per_roi: sparse_ns_per_roi(&pin, &boxes),
        sparse_plumb_bob_ns_per_roi: sparse_ns_per_roi(&dist, &boxes),
        sparse_fisheye_ns_per_roi: sparse_ns_per_roi(&fisheye, &bench_boxes(1020, 1280.0, 1024.0)),
        replay_rois_per_s: replay.rois_per_s,
        replay_uncompressed_rois_per_s: replay.uncompressed_rois_per_s,
        replay_output_bytes: replay.output_bytes,
        replay_zstd_one_core_rois_per_s: replay.zstd_one_core_rois_per_s,
        replay_zstd_two_core_bound_rois_per_s: 2.0 * replay.zstd_one_core_rois_per_s,
        replay_vs_zstd_two_core_bound: replay.rois_per_s / (2.0 * replay.zstd_one_core_rois_per_s),
        replay_none_rois_per_s: replay.uncompressed_rois_per_s,
        replay_one_thread_compression_rois_per_s: replay.one_thread_rois_per_s,
        replay_pool_vs_one_thread: replay.rois_per_s / replay.one_thread_rois_per_s,
        dense_bytes_per_s: g32.dense_bytes_per_s,
        dense_plumb_bob_bytes_per_s: g32.dense_plumb_bob_bytes_per_s,
        memcpy_bytes_per_s: g32.memcpy_bytes_per_s,
        dense_vs_memcpy: g32.dense_bytes_per_s / g32.memcpy_bytes_per_s,
        dense_plumb_bob_vs_memcpy: g32.dense_plumb_bob_bytes_per_s / g32.memcpy_bytes_per_s,
        dense_grid: [32, 32],
        rois_per_frame: ROIS_PER_FRAME,
        frame_bytes: g32.frame_bytes,
        crops_bytes_per_s,
        crops_memcpy_bytes_per_s,
        crops_vs_memcpy: crops_bytes_per_s / crops_memcpy_bytes_per_s,
        crops_bicubic_bytes_per_s: bicubic,
        crops_bicubic_vs_memcpy: bicubic / crops_memcpy_bytes_per_s,
        crops_area_bytes_per_s: area,
        crops_area_vs_memcpy: area / crops_memcpy_bytes_per_s,
        crops_two_cores_bytes_per_s: crops_two,
        crops_two_cores_vs_memcpy: crops_two / crops_memcpy_bytes_per_s,
        dense_plumb_bob_two_cores_vs_memcpy: g32.dense_plumb_bob_two_cores_bytes_per_s
            / g32.memcpy_bytes_per_s,
        grids,
    })
}

pub fn run(json: bool) -> CmdResult {
    let report = measure()?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "sparse KPE (L=4), ns per ROI: pinhole {:.1}, plumb_bob {:.1}, 190-degree fisheye {:.1}",
            report.sparse_ns_per_roi,
            report.sparse_plumb_bob_ns_per_roi,
            report.sparse_fisheye_ns_per_roi
        );
        println!(
            "replay 3000 frames x 30 boxes (output written): {:.0} ROIs/s ({:.2}x one compressing thread; {:.2} of zstd's two-core bound {:.0}); uncompressed {:.0}; one core's zstd alone on its {:.0} MB: {:.0}",
            report.replay_rois_per_s,
            report.replay_pool_vs_one_thread,
            report.replay_vs_zstd_two_core_bound,
            report.replay_zstd_two_core_bound_rois_per_s,
            report.replay_uncompressed_rois_per_s,
            report.replay_output_bytes as f64 / 1e6,
            report.replay_zstd_one_core_rois_per_s
        );
        for g in &report.grids {
            let gb = |x: f64| x / 1e9;
            println!(
                "dense {}x{} ({} ROIs, {} KiB): pinhole {:6.2} GB/s ({:.2}x memcpy), plumb_bob {:6.2} GB/s ({:.2}x; two cores {:.2}x), memcpy {:6.2} GB/s",
                g.grid[0],
                g.grid[1],
                ROIS_PER_FRAME,
                g.frame_bytes / 1024,
                gb(g.dense_bytes_per_s),
                g.dense_bytes_per_s / g.memcpy_bytes_per_s,
                gb(g.dense_plumb_bob_bytes_per_s),
                g.dense_plumb_bob_bytes_per_s / g.memcpy_bytes_per_s,
                g.dense_plumb_bob_two_cores_bytes_per_s / g.memcpy_bytes_per_s,
                gb(g.memcpy_bytes_per_s)
            );
        }
        println!(
            "crops 32 x 224x224 rgb8 from 1920x1080: bilinear {:6.2} GB/s ({:.2}x memcpy of {:6.2} GB/s; two cores {:.2}x), bicubic {:.2} GB/s ({:.2}x), area {:.2} GB/s ({:.2}x)",
            report.crops_bytes_per_s / 1e9,
            report.crops_vs_memcpy,
            report.crops_memcpy_bytes_per_s / 1e9,
            report.crops_two_cores_vs_memcpy,
            report.crops_bicubic_bytes_per_s / 1e9,
            report.crops_bicubic_vs_memcpy,
            report.crops_area_bytes_per_s / 1e9,
            report.crops_area_vs_memcpy,
        );
    }
    Ok(())
}
