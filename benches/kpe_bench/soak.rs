//! `kpe_bench soak N`: N synthetic frames through the pipeline in one process (CDR in,
//! CDR out, no files), with the resident set size sampled as it goes, to show that memory is
//! flat after warm-up. Generated on the fly: a million frames would be gigabytes as a file.

use serde::Serialize;

use kpe_node::config::Parameters;
use kpe_node::msgs::RosMessage;
use kpe_node::msgs::sensor_msgs::CameraInfo;
use kpe_node::msgs::vision_msgs::Detection2DArray;
use kpe_node::pipeline::{Input, Pipeline};
use kpe_node::synth::{SynthCamera, SynthLog, SynthOptions};

#[derive(Debug, Serialize)]
pub struct SoakReport {
    pub frames: u64,
    pub frames_encoded: u64,
    pub rois_encoded: u64,
    pub seconds: f64,
    /// `(frames done, VmRSS in KiB)`, ten samples.
    pub rss_kib: Vec<(u64, u64)>,
    /// VmRSS after warm-up (10% of the frames) and at the end.
    pub rss_after_warmup_kib: u64,
    pub rss_end_kib: u64,
    pub peak_rss_kib: u64,
}

/// A `/proc/self/status` field in KiB (0 where there is no procfs).
fn status_kib(field: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(field))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}

pub fn soak(frames: u32) -> anyhow::Result<SoakReport> {
    let mut log = SynthLog::new(SynthOptions {
        camera: SynthCamera::Kitti,
        frames,
        boxes: 20,
        seed: 7,
        ..SynthOptions::default()
    });
    let mut pipeline = Pipeline::new(&Parameters::default().pipeline_config());
    let mut out = Vec::new();
    let mut rss = Vec::new();
    let step = u64::from(frames / 10).max(1);
    let start = std::time::Instant::now();
    let mut done = 0u64;
    let mut warm = 0;
    while let Some(msgs) = log.next_frame() {
        for m in msgs? {
            if m.type_name == CameraInfo::TYPE_NAME {
                pipeline.push(Input::CameraInfo, &m.data, 0);
            } else if m.type_name == Detection2DArray::TYPE_NAME {
                pipeline.push(Input::Detections, &m.data, m.log_time);
            }
        }
        while let Some(f) = pipeline.next_frame() {
            f.write_cdr(&mut out);
            std::hint::black_box(&out);
        }
        done += 1;
        if done.is_multiple_of(step) {
            let kib = status_kib("VmRSS:");
            if rss.is_empty() {
                warm = kib;
            }
            rss.push((done, kib));
        }
    }
    pipeline.finish();
    while pipeline.next_frame().is_some() {}
    let c = pipeline.counters();
    Ok(SoakReport {
        frames: done,
        frames_encoded: c.frames_out,
        rois_encoded: c.rois_encoded,
        seconds: start.elapsed().as_secs_f64(),
        rss_after_warmup_kib: warm,
        rss_end_kib: status_kib("VmRSS:"),
        peak_rss_kib: status_kib("VmHWM:"),
        rss_kib: rss,
    })
}

pub fn run(frames: u32, json: bool) -> anyhow::Result<()> {
    let r = soak(frames)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&r).map_err(anyhow::Error::from)?
        );
    } else {
        println!(
            "soak: {} frames ({} encoded, {} ROIs) in {:.1} s; RSS {} KiB after warm-up, {} KiB at the end (peak {} KiB)",
            r.frames,
            r.frames_encoded,
            r.rois_encoded,
            r.seconds,
            r.rss_after_warmup_kib,
            r.rss_end_kib,
            r.peak_rss_kib
        );
        let samples: Vec<String> = r.rss_kib.iter().map(|(f, k)| format!("{f}:{k}")).collect();
        println!("RSS samples (frames:KiB): {}", samples.join(" "));
    }
    Ok(())
}
