//! `kpe_bench replay`: a replay of 3000 synthetic frames x 30 boxes (sparse KPE, encodings
//! only) against reading and decoding alone, and against the same work in Python
//! (`tests/peers/replay_baseline.py`, mcap-ros2-support + numpy), all in one run.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;

/// The replay benchmark: 3000 frames x 30 boxes, sparse KPE, encodings only.
#[derive(Serialize)]
struct ReplayReport {
    frames: u32,
    boxes_per_frame: u32,
    /// Reading and decoding the input alone (no encoding, no output).
    read_decode_s: f64,
    /// Reading, decoding and encoding (no output).
    pipeline_s: f64,
    /// The whole `replay --no-passthrough`, output file included.
    replay_s: f64,
    /// `(pipeline - read_decode) / replay`: what encoding adds to a replay.
    encoding_share: f64,
    rois_per_s: f64,
    /// The same work in Python (mcap-ros2-support + numpy), when a Python with the peers is found.
    python_s: Option<f64>,
    speedup_vs_python: Option<f64>,
}

fn best_of<T>(n: usize, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<(f64, T)> {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..n {
        let t = Instant::now();
        let v = f()?;
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(v);
    }
    last.map(|v| (best, v))
        .ok_or_else(|| anyhow::anyhow!("no runs"))
}

/// The Python with the peers: `KPE_PYTHON`, else the tests' venv under `target/` (run
/// from the source tree, as benches are).
fn find_python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("KPE_PYTHON") {
        return Some(p.into());
    }
    let venv = PathBuf::from("target/tmp/python-peers/bin/python");
    venv.exists().then_some(venv)
}

pub fn run(json: bool) -> anyhow::Result<()> {
    use kpe_node::commands::replay::{ReplayOptions, replay_log};
    use kpe_node::commands::synth::write_synth;
    use kpe_node::config::{Parameters, RosArgs};
    use kpe_node::io::mcap::InputLog;
    use kpe_node::msgs::decode;
    use kpe_node::msgs::sensor_msgs::CameraInfo;
    use kpe_node::msgs::vision_msgs::Detection2DArray;
    use kpe_node::synth::{SynthCamera, SynthOptions};

    let dir = std::env::temp_dir().join(format!("kpe_bench_{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let (frames, boxes) = (3000, 30);
    let input = dir.join("input.mcap");
    write_synth(
        &SynthOptions {
            camera: SynthCamera::Kitti,
            frames,
            boxes,
            seed: 3,
            ..SynthOptions::default()
        },
        &input,
    )?;
    let log = InputLog::open(
        &input,
        kpe_node::commands::replay::limit_usize(Parameters::default().max_message_bytes),
    )?;
    let params = Parameters::default();
    let ros = RosArgs::default();
    let opts = ReplayOptions {
        rate: None,
        delay: Duration::ZERO,
        passthrough: false,
        publish: Default::default(),
        publish_inputs: false,
        progress: false,
        output: Default::default(),
        start_offset: Default::default(),
        topics: Vec::new(),
        clock_hz: None,
        loop_until: None,
    };

    let (read_decode_s, _) = best_of(3, || {
        let mut n = 0usize;
        log.for_each_message(|m| -> anyhow::Result<()> {
            if m.channel.topic == "/detections" {
                n += black_box(decode::<Detection2DArray>(&m.data)?)
                    .detections
                    .len();
            } else {
                black_box(decode::<CameraInfo>(&m.data)?);
            }
            Ok(())
        })?;
        Ok(n)
    })?;
    let replay = |out: Option<&Path>| -> anyhow::Result<u64> {
        match replay_log(&log, out, &params, &ros, &opts) {
            Ok(s) => Ok(s.counters.rois_encoded),
            Err(
                kpe_node::commands::Failure::Usage(e) | kpe_node::commands::Failure::Runtime(e),
            ) => Err(e),
        }
    };
    let (pipeline_s, rois) = best_of(3, || replay(None))?;
    let output = dir.join("output.mcap");
    let (replay_s, _) = best_of(3, || replay(Some(&output)))?;

    let python_s = python_baseline(&input, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let report = ReplayReport {
        frames,
        boxes_per_frame: boxes,
        read_decode_s,
        pipeline_s,
        replay_s,
        encoding_share: (pipeline_s - read_decode_s).max(0.0) / replay_s,
        rois_per_s: rois as f64 / replay_s,
        python_s,
        speedup_vs_python: python_s.map(|p| p / replay_s),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}

/// Seconds the Python pipeline takes for the same log, when a Python with the peers is found.
fn python_baseline(input: &Path, dir: &Path) -> Option<f64> {
    let py = find_python()?;
    let out = std::process::Command::new(py)
        .arg("tests/peers/replay_baseline.py")
        .arg(input)
        .arg(dir.join("python.mcap"))
        .output()
        .ok()?;
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
    v["seconds"].as_f64()
}

fn print_table(report: &ReplayReport) {
    let (frames, boxes) = (report.frames, report.boxes_per_frame);
    println!("replay of {frames} frames x {boxes} boxes, sparse KPE, encodings only (best of 3):");
    println!("  read + decode only   {:8.3} s", report.read_decode_s);
    println!("  + encode (no output) {:8.3} s", report.pipeline_s);
    println!(
        "  replay with output   {:8.3} s  ({:.0} ROIs/s)",
        report.replay_s, report.rois_per_s
    );
    println!(
        "  encoding share of replay time: {:.1}%",
        100.0 * report.encoding_share
    );
    match (report.python_s, report.speedup_vs_python) {
        (Some(p), Some(x)) => {
            println!("  Python (mcap-ros2-support + numpy): {p:.3} s, kpe_node {x:.1}x faster")
        }
        _ => println!(
            "  Python baseline skipped (no KPE_PYTHON, and no target/tmp/python-peers from the tests)"
        ),
    }
}
