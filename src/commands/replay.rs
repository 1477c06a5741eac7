//! `kpe_node replay`: an MCAP log through the pipeline, into an MCAP log.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use super::{CmdResult, Failure};
use crate::config::{Parameters, RosArgs, load_calibration};
use crate::io::emit::emit_ready;
use crate::io::iceoryx2::{ShmCounters, ShmPublisher, ShmSettings};
use crate::io::mcap::{InputLog, QosProfile, Ros2McapWriter};
use crate::io::ros2::replay_publisher::{Ros2ReplayCounters, Ros2ReplayPublisher};
use crate::msgs::RosMessage;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::sensor_msgs::{CameraInfo, Image};
use crate::msgs::vision_msgs::Detection2DArray;
use crate::pipeline::{Counters, Pipeline};

/// How to pace and what to write.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// Playback rate relative to log time; `None` is as fast as possible.
    pub rate: Option<f64>,
    pub delay: Duration,
    pub passthrough: bool,
    pub progress: bool,
    /// Also publish every frame to shared memory (`--publish iceoryx2|both`).
    pub iceoryx2: bool,
    /// Also publish every frame over ROS 2 (`--publish ros2|both`).
    pub ros2: bool,
    /// With `ros2`: republish the input messages too (`--publish-inputs`).
    pub publish_inputs: bool,
}

/// The closing numbers of a replay.
#[derive(Debug, Clone, Serialize)]
pub struct ReplaySummary {
    pub messages_read: u64,
    pub counters: Counters,
    pub seconds: f64,
    pub rois_per_second: f64,
    pub stopped_early: Option<String>,
    pub last_problem: Option<String>,
    /// Shared-memory counters, when frames were published there.
    pub iceoryx2: Option<ShmCounters>,
    /// ROS 2 counters, when frames were published there.
    pub ros2: Option<Ros2ReplayCounters>,
}

impl ReplaySummary {
    pub fn print(&self) {
        let c = &self.counters;
        println!(
            "replayed {} messages in {:.3} s: {} frames in, {} encoded, {} ROIs ({:.0} ROIs/s)",
            self.messages_read,
            self.seconds,
            c.frames_in,
            c.frames_out,
            c.rois_encoded,
            self.rois_per_second
        );
        let skips: Vec<String> = [
            ("no camera info", c.skipped_no_camera_info),
            ("bad calibration", c.skipped_bad_calibration),
            ("undecodable detections", c.skipped_bad_payload),
            ("out of order", c.out_of_order),
        ]
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(what, n)| format!("{n} {what}"))
        .collect();
        println!(
            "frames skipped: {}",
            if skips.is_empty() {
                "none".to_string()
            } else {
                skips.join(", ")
            }
        );
        let drops: Vec<String> = [
            ("non-finite", c.boxes_invalid_nonfinite),
            ("empty after clipping", c.boxes_invalid_empty),
            ("over limits", c.boxes_over_limit),
        ]
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(what, n)| format!("{n} {what}"))
        .collect();
        println!(
            "boxes dropped: {}",
            if drops.is_empty() {
                "none".to_string()
            } else {
                drops.join(", ")
            }
        );
        if c.crops_no_image + c.crops_failed > 0 {
            println!(
                "frames without crops: {} no matching image, {} image not croppable",
                c.crops_no_image, c.crops_failed
            );
        }
        if c.inputs_bad_payload + c.queue_drops + c.points_beyond_fold > 0 {
            println!(
                "also: {} undecodable camera info/image messages, {} queue drops, {} sample points beyond a lens fold",
                c.inputs_bad_payload, c.queue_drops, c.points_beyond_fold
            );
        }
        if let Some(p) = &self.last_problem {
            println!("last problem: {p}");
        }
        if let Some(s) = &self.stopped_early {
            println!("input ended early: {s}");
        }
        if let Some(c) = &self.ros2 {
            println!(
                "ros2: {} encodings published, {} input messages republished, {} not republished",
                c.encodings_published, c.inputs_published, c.inputs_skipped
            );
        }
        if let Some(c) = &self.iceoryx2 {
            println!(
                "iceoryx2: {} frames sent, {} loan failures, {} send failures",
                c.frames_sent, c.loan_failures, c.send_failures
            );
        }
    }
}

/// The input topics, after remapping.
struct Topics {
    camera_info: String,
    detections: String,
    image: String,
    output: String,
}

impl Topics {
    fn new(p: &Parameters, ros: &RosArgs) -> Self {
        Self {
            camera_info: ros.remap(&p.topic_camera_info),
            detections: ros.remap(&p.topic_detections),
            image: ros.remap(&p.topic_image),
            output: ros.remap(&p.topic_output),
        }
    }
}

fn check_channel(ch: &mcap::Channel<'_>, want: &[(&String, &str)]) -> anyhow::Result<()> {
    for (topic, type_name) in want {
        if &&ch.topic == topic {
            let got = ch
                .schema
                .as_ref()
                .map(|s| s.name.as_str())
                .unwrap_or("(no schema)");
            let short = crate::msgs::schema::short_name(type_name);
            if got != *type_name && got != short {
                bail!("topic {topic} carries {got}, expected {type_name}");
            }
            if ch.message_encoding != "cdr" {
                bail!(
                    "topic {topic} has message encoding {:?}, expected cdr",
                    ch.message_encoding
                );
            }
        }
    }
    Ok(())
}

/// Emits ready frames to the output file (when there is one).
fn emit(
    pipeline: &mut Pipeline,
    shm: Option<&mut ShmPublisher>,
    buf: &mut Vec<u8>,
    mut writer: Option<&mut Ros2McapWriter>,
    channel: Option<u16>,
    mut ros2: Option<&mut Ros2ReplayPublisher>,
) -> Result<(), Failure> {
    emit_ready(pipeline, shm, buf, |frame, cdr| {
        if let (Some(w), Some(id)) = (writer.as_deref_mut(), channel) {
            w.write(id, frame.log_time, frame.log_time, cdr)?;
        }
        if let Some(r) = ros2.as_deref_mut() {
            r.publish_output(cdr);
        }
        Ok::<(), Failure>(())
    })?;
    Ok(())
}

/// Replays `log` through a pipeline built from `params`, writing to `out` when given.
pub fn replay_log(
    log: &InputLog,
    out: Option<&Path>,
    params: &Parameters,
    ros: &RosArgs,
    opts: &ReplayOptions,
) -> Result<ReplaySummary, Failure> {
    let topics = Topics::new(params, ros);
    let mut pipeline = Pipeline::new(params);
    if let Some(path) = params.camera_info_url.strip_prefix("file://") {
        let info = load_calibration(Path::new(path)).map_err(Failure::usage)?;
        pipeline.set_fallback_camera_info(info);
    }
    let mut shm = if opts.iceoryx2 {
        Some(ShmPublisher::new(&ShmSettings::from_params(params)).map_err(anyhow::Error::from)?)
    } else {
        None
    };
    let mut ros2 = if opts.ros2 {
        Some(Ros2ReplayPublisher::new(ros, &topics.output).map_err(anyhow::Error::from)?)
    } else {
        None
    };
    if opts.publish_inputs
        && let Some(r) = ros2.as_mut()
    {
        // A pass over the log for its channels (the summary is not trusted as input).
        let mut seen = std::collections::BTreeSet::new();
        for file in &log.files {
            let Ok(messages) = file.messages(log.max_record_bytes) else {
                continue;
            };
            for m in messages.map_while(Result::ok) {
                if seen.insert(m.channel.id) {
                    r.declare_input(&m.channel);
                }
            }
        }
    }
    let mut writer = match out {
        Some(p) => Some(Ros2McapWriter::create(p)?),
        None => None,
    };
    let out_channel = match writer.as_mut() {
        Some(w) => Some(w.add_channel(
            &topics.output,
            RoiEncodingArray::TYPE_NAME,
            QosProfile::RELIABLE_10,
        )?),
        None => None,
    };
    let progress = if opts.progress && std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(log.len_bytes());
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {percent:>3}% {binary_bytes_per_sec} {msg}")
                .map_err(|e| anyhow!("progress bar: {e}"))?,
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let mut passthrough: BTreeMap<u16, u16> = BTreeMap::new();
    let mut buf = Vec::new();
    let start = Instant::now();
    let mut first_log_time: Option<u64> = None;
    let mut delayed = opts.delay.is_zero();
    let want = [
        (&topics.camera_info, CameraInfo::TYPE_NAME),
        (&topics.detections, Detection2DArray::TYPE_NAME),
        (&topics.image, Image::TYPE_NAME),
    ];
    let mut checked: BTreeMap<u16, ()> = BTreeMap::new();
    let mut consumed: u64 = 0;

    let outcome = log.for_each_message(|m| -> Result<(), Failure> {
        let ch = &m.channel;
        if checked.insert(ch.id, ()).is_none() {
            check_channel(ch, &want).map_err(Failure::Runtime)?;
        }
        if !delayed {
            std::thread::sleep(opts.delay);
            delayed = true;
        }
        if let Some(rate) = opts.rate {
            let first = *first_log_time.get_or_insert(m.log_time);
            let due = Duration::from_secs_f64(m.log_time.saturating_sub(first) as f64 / 1e9 / rate)
                + opts.delay;
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        if let Some(w) = writer.as_mut()
            && opts.passthrough
        {
            let id = match passthrough.get(&ch.id) {
                Some(id) => *id,
                None => {
                    let id = w.copy_channel(ch)?;
                    passthrough.insert(ch.id, id);
                    id
                }
            };
            w.write_with_sequence(id, m.sequence, m.log_time, m.publish_time, &m.data)?;
        }
        if opts.publish_inputs
            && let Some(r) = ros2.as_mut()
        {
            r.publish_input(ch, &m.data);
        }
        if ch.topic == topics.camera_info {
            pipeline.push_camera_info_cdr(&m.data);
        } else if ch.topic == topics.detections {
            pipeline.push_detections_cdr(&m.data, m.log_time);
        } else if ch.topic == topics.image {
            pipeline.push_image_cdr(&m.data);
        }
        emit(
            &mut pipeline,
            shm.as_mut(),
            &mut buf,
            writer.as_mut(),
            out_channel,
            ros2.as_mut(),
        )?;
        consumed += m.data.len() as u64;
        if consumed > 1 << 20 {
            progress.inc(consumed);
            consumed = 0;
        }
        Ok(())
    })?;
    pipeline.finish();
    emit(
        &mut pipeline,
        shm.as_mut(),
        &mut buf,
        writer.as_mut(),
        out_channel,
        ros2.as_mut(),
    )?;
    progress.finish_and_clear();
    if let Some(w) = writer {
        w.finish()?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let counters = pipeline.counters().clone();
    Ok(ReplaySummary {
        messages_read: outcome.messages,
        rois_per_second: counters.rois_encoded as f64 / seconds.max(1e-9),
        counters,
        seconds,
        stopped_early: outcome.stopped_early,
        last_problem: shm
            .as_ref()
            .and_then(|s| s.last_problem.clone())
            .or_else(|| pipeline.last_problem.clone()),
        iceoryx2: shm.map(|s| s.counters.clone()),
        ros2: ros2.map(|r| r.counters.clone()),
    })
}

pub fn run(
    input: &Path,
    out: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &ReplayOptions,
) -> CmdResult {
    let log = InputLog::open(input, limit_usize(params.max_message_bytes))?;
    let summary = replay_log(&log, Some(out), params, ros, opts)?;
    summary.print();
    Ok(())
}

/// `limits.max_message_bytes` as a record-length limit (saturating on 32-bit targets).
pub fn limit_usize(bytes: u64) -> usize {
    usize::try_from(bytes).unwrap_or(usize::MAX)
}
