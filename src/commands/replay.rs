//! `kpe_node replay`: an MCAP log through the pipeline, into an MCAP log.

use std::collections::{BTreeMap, BTreeSet};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use super::{CmdResult, Failure};
use crate::config::{Parameters, RosArgs};
use crate::io::mcap::{InputLog, ReadOutcome, WriterOptions};
use crate::io::shutdown::Shutdown;
use crate::io::sink::SinkReport;
use crate::io::wiring::{self, ReplayPlan, Topics, Transports};
use crate::io::{OutputError, Outputs};
use crate::pipeline::{Counters, INPUTS, ImageTransport, Input, Pipeline, input_row};

/// How to pace and what to write.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// Playback rate relative to log time; `None` is as fast as possible.
    pub rate: Option<f64>,
    pub delay: Duration,
    pub passthrough: bool,
    pub progress: bool,
    /// Where else every frame goes (`--publish ros2,iceoryx2`).
    pub publish: Transports,
    /// With ROS 2: republish the input messages too (`--publish-inputs`).
    pub publish_inputs: bool,
    /// The output file's chunk compression (`--compression`, `--compression-level`).
    pub output: WriterOptions,
    /// Messages before the log's first log time plus this are skipped (`--start-offset`).
    pub start_offset: Duration,
    /// Only these topics are played; empty is all (`--topics`).
    pub topics: Vec<String>,
    /// With `ros2`: publish `/clock` at log time, this many times per second (`--clock`).
    pub clock_hz: Option<f64>,
    /// `--loop`: play again from the start until a stop is requested (SIGINT, SIGTERM).
    pub loop_until: Option<Shutdown>,
}

impl ReplayOptions {
    fn looping(&self) -> bool {
        self.loop_until.is_some()
    }

    /// With `--loop`: a signal came, so the current pass ends now.
    fn stop_requested(&self) -> bool {
        self.loop_until.as_ref().is_some_and(Shutdown::is_requested)
    }

    /// Whether `m` is played: on a selected topic, and not before the start offset from
    /// `first` (the log's first log time).
    fn plays(&self, m: &mcap::Message<'_>, first: u64) -> bool {
        let offset = u64::try_from(self.start_offset.as_nanos()).unwrap_or(u64::MAX);
        (self.topics.is_empty() || self.topics.contains(&m.channel.topic))
            && m.log_time >= first.saturating_add(offset)
    }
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
    /// Each output's name and counters.
    pub outputs: Vec<(&'static str, SinkReport)>,
    /// What each output says of itself in the summary.
    pub output_lines: Vec<String>,
    /// Every topic of the input with its type (the channels seen while reading).
    pub topics: BTreeMap<String, String>,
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
                "frames without crops: {} no matching image, {} image not croppable ({} compressed images did not decode)",
                c.crops_no_image, c.crops_failed, c.images_undecodable
            );
        }
        if c.inputs_bad_payload + c.queue_drops + c.points_beyond_fold > 0 {
            println!(
                "also: {} undecodable camera info/image messages, {} queue drops, {} sample points past the lens's fold (encoded at its edge, as SPEC section 2 says)",
                c.inputs_bad_payload, c.queue_drops, c.points_beyond_fold
            );
        }
        if let Some(p) = &self.last_problem {
            println!("last problem: {p}");
        }
        if let Some(s) = &self.stopped_early {
            println!("input ended early: {s}");
        }
        for line in &self.output_lines {
            println!("{line}");
        }
    }
}

fn check_channel(ch: &mcap::Channel<'_>, want: &[(&str, &str)]) -> anyhow::Result<()> {
    for (topic, type_name) in want {
        if ch.topic == *topic {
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

/// The replay's outputs, as `opts` asks for them.
fn open_outputs(
    log: &InputLog,
    out: Option<&Path>,
    params: &Parameters,
    ros: &RosArgs,
    opts: &ReplayOptions,
) -> Result<Outputs, Failure> {
    let plan = ReplayPlan {
        file: out.map(|p| (p, &opts.output)),
        passthrough: opts.passthrough,
        transports: opts.publish,
        publish_inputs: opts.publish_inputs,
        clock: opts.clock_hz.is_some(),
    };
    Ok(wiring::replay_outputs(log, &plan, params, ros).map_err(anyhow::Error::from)?)
}

fn progress_bar(opts: &ReplayOptions, log: &InputLog) -> Result<ProgressBar, Failure> {
    if !(opts.progress && std::io::stderr().is_terminal()) {
        return Ok(ProgressBar::hidden());
    }
    let bar = ProgressBar::new(log.len_bytes());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% {binary_bytes_per_sec} {msg}")
            .map_err(|e| anyhow!("progress bar: {e}"))?,
    );
    Ok(bar)
}

/// Paces playback by log time (`--rate`) after `--delay`, as `ros2 bag play` does, and
/// ticks `/clock` (`--clock`) every `1 / HZ` seconds of playback.
struct Pacer {
    rate: Option<f64>,
    delay: Duration,
    delayed: bool,
    start: Instant,
    first_log_time: Option<u64>,
    /// Log time between clock ticks, and the next tick's log time.
    clock_step: Option<u64>,
    next_tick: u64,
}

impl Pacer {
    fn new(opts: &ReplayOptions) -> Self {
        Self {
            rate: opts.rate,
            delay: opts.delay,
            delayed: opts.delay.is_zero(),
            start: Instant::now(),
            first_log_time: None,
            // One tick per 1 / HZ s of wall time at the playback rate (at rate 1 unpaced).
            clock_step: opts
                .clock_hz
                .map(|hz| (opts.rate.unwrap_or(1.0) / hz * 1e9).max(1.0) as u64),
            next_tick: 0,
        }
    }

    /// A new pass of `--loop`: paced from now, without the delay.
    fn restart(&mut self) {
        self.delay = Duration::ZERO;
        self.delayed = true;
        self.start = Instant::now();
        self.first_log_time = None;
    }

    /// Sleeps until the message at `log_time` is due, calling `tick` with each clock tick's
    /// log time on the way.
    fn wait_for(&mut self, log_time: u64, mut tick: impl FnMut(u64)) {
        if !self.delayed {
            std::thread::sleep(self.delay);
            self.delayed = true;
        }
        let first = *self.first_log_time.get_or_insert_with(|| {
            self.next_tick = log_time;
            log_time
        });
        if let Some(step) = self.clock_step {
            while self.next_tick <= log_time {
                self.sleep_until(first, self.next_tick);
                tick(self.next_tick);
                self.next_tick = self.next_tick.saturating_add(step);
            }
        }
        self.sleep_until(first, log_time);
    }

    /// With `--rate`, sleeps until log time `t` is due.
    fn sleep_until(&self, first: u64, t: u64) {
        if let Some(rate) = self.rate {
            let due =
                Duration::from_secs_f64(t.saturating_sub(first) as f64 / 1e9 / rate) + self.delay;
            if let Some(wait) = due.checked_sub(self.start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    }
}

/// One message of the log into the pipeline, by its (remapped) topic.
fn feed(pipeline: &mut Pipeline, topics: &Topics, m: &mcap::Message<'_>) {
    if let Some(input) = topics.input_of(&m.channel.topic) {
        pipeline.push(input, &m.data, m.log_time);
    }
}

/// One replay's moving parts, message by message.
struct Playback<'a> {
    opts: &'a ReplayOptions,
    topics: Topics,
    pipeline: Pipeline,
    outputs: Outputs,
    pacer: Pacer,
    progress: ProgressBar,
    checked: BTreeSet<u16>,
    seen_topics: BTreeMap<String, String>,
    consumed: u64,
    first_log_time: Option<u64>,
}

impl Playback<'_> {
    fn message(&mut self, m: &mcap::Message<'_>) -> Result<(), Failure> {
        if self.opts.stop_requested()
            || !self
                .opts
                .plays(m, *self.first_log_time.get_or_insert(m.log_time))
        {
            return Ok(());
        }
        if self.checked.insert(m.channel.id) {
            self.check(&m.channel)?;
        }
        let outputs = &mut self.outputs;
        self.pacer.wait_for(m.log_time, |t| outputs.clock_tick(t));
        self.outputs.pass_input(m)?;
        feed(&mut self.pipeline, &self.topics, m);
        self.outputs.emit(&mut self.pipeline, |_| {})?;
        self.consumed += m.data.len() as u64;
        if self.consumed > 1 << 20 {
            self.progress.inc(std::mem::take(&mut self.consumed));
        }
        Ok(())
    }

    /// A channel's first message: its type must be what its topic asks for.
    fn check(&mut self, ch: &mcap::Channel<'_>) -> Result<(), Failure> {
        let t = &self.topics;
        let want: Vec<(&str, &str)> = INPUTS
            .iter()
            .map(|row| (t.input(row.input), row.type_name))
            .collect();
        check_channel(ch, &want).map_err(Failure::Runtime)?;
        let ty = ch
            .schema
            .as_ref()
            .map_or("(no schema)", |s| s.name.as_str());
        self.seen_topics.insert(ch.topic.clone(), ty.to_string());
        Ok(())
    }

    /// The end of a pass: waiting frames go out. With `--loop` and no signal yet, the next
    /// pass starts (`true`); the output file holds the first pass only.
    fn end_pass(&mut self) -> Result<bool, Failure> {
        self.pipeline.finish();
        self.outputs.emit(&mut self.pipeline, |_| {})?;
        if !self.opts.looping() || self.opts.stop_requested() {
            return Ok(false);
        }
        self.outputs.end_pass()?;
        self.pipeline.restart();
        self.pacer.restart();
        self.first_log_time = None;
        Ok(true)
    }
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
    let pipeline = wiring::pipeline(params).map_err(Failure::usage)?;
    let outputs = open_outputs(log, out, params, ros, opts)?;
    let mut play = Playback {
        opts,
        topics,
        pipeline,
        outputs,
        pacer: Pacer::new(opts),
        progress: progress_bar(opts, log)?,
        checked: BTreeSet::new(),
        seen_topics: BTreeMap::new(),
        consumed: 0,
        first_log_time: None,
    };
    let start = Instant::now();
    let outcome = loop {
        let outcome = log.for_each_message(|m| play.message(m))?;
        if !play.end_pass()? {
            break outcome;
        }
    };
    play.progress.finish_and_clear();
    let mut summary = summarise(outcome, start, play.pipeline, play.outputs)?;
    summary.topics = play.seen_topics;
    Ok(summary)
}

/// The closing numbers; closes the output file.
fn summarise(
    outcome: ReadOutcome,
    start: Instant,
    pipeline: Pipeline,
    outputs: Outputs,
) -> Result<ReplaySummary, OutputError> {
    let last_problem = outputs
        .problem()
        .or_else(|| pipeline.last_problem.clone())
        .map(|p| p.to_string());
    let (reports, output_lines) = (outputs.reports(), outputs.summary_lines());
    outputs.finish()?;
    let seconds = start.elapsed().as_secs_f64();
    let counters = pipeline.counters().clone();
    Ok(ReplaySummary {
        messages_read: outcome.messages,
        rois_per_second: counters.rois_encoded as f64 / seconds.max(1e-9),
        counters,
        seconds,
        stopped_early: outcome.stopped_early,
        last_problem,
        outputs: reports,
        output_lines,
        topics: BTreeMap::new(),
    })
}

pub fn run(
    input: &Path,
    out: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &ReplayOptions,
) -> CmdResult {
    replay_file(input, out, params, ros, opts)?.print();
    Ok(())
}

/// One input into one output file; no output (and the reason) when the input holds no
/// detections topic.
pub fn replay_file(
    input: &Path,
    out: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &ReplayOptions,
) -> Result<ReplaySummary, Failure> {
    let log = InputLog::open(input, limit_usize(params.max_message_bytes))?;
    let summary = replay_log(&log, Some(out), params, ros, opts)?;
    let topics = Topics::new(params, ros);
    if let Some(hint) = image_transport_hint(params, &topics, &summary) {
        eprintln!("kpe_node: {hint}");
    }
    let detections = topics.detections;
    if summary.topics.contains_key(&detections) {
        return Ok(summary);
    }
    // Nothing to encode: no output file, and the reason in one line.
    let _ = std::fs::remove_file(out);
    let held: Vec<String> = summary
        .topics
        .iter()
        .map(|(t, ty)| format!("{t} ({ty})"))
        .collect();
    Err(Failure::Runtime(anyhow!(
        "{} has no {detections} topic ({}, after remapping){}; it holds: {}",
        input.display(),
        input_row(Input::Detections).map_or("", |r| r.topic_parameter),
        if opts.topics.is_empty() {
            ""
        } else {
            " among the topics --topics selects"
        },
        if held.is_empty() {
            "no messages".to_string()
        } else {
            held.join(", ")
        }
    )))
}

/// With crops on, a log that holds only the other image transport's topic gets a line saying
/// which `image_transport` would read it.
fn image_transport_hint(
    params: &Parameters,
    topics: &Topics,
    summary: &ReplaySummary,
) -> Option<String> {
    if !params.crops_enabled || summary.counters.crops_no_image == 0 {
        return None;
    }
    let has = |t: &str| summary.topics.contains_key(t);
    match params.image_transport {
        ImageTransport::Raw if !has(&topics.image) && has(&topics.compressed_image) => {
            Some(format!(
                "the log's images are on {} (sensor_msgs/CompressedImage): add -p image_transport:=compressed to crop from them",
                topics.compressed_image
            ))
        }
        ImageTransport::Compressed if !has(&topics.compressed_image) && has(&topics.image) => {
            Some(format!(
                "the log's images are on {} (sensor_msgs/Image): image_transport is compressed, so they were not read",
                topics.image
            ))
        }
        _ => None,
    }
}

/// Several inputs, one output each (`OUT_DIR/<input's name>.mcap`), `jobs` at a time: every
/// replay has its own pipeline and writer, so each output is the same bytes as a replay of
/// its input alone. Summaries print in input order; the first failure is the result.
pub fn run_many(
    inputs: &[PathBuf],
    out_dir: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &ReplayOptions,
    jobs: usize,
) -> CmdResult {
    let outputs = output_names(inputs, out_dir)?;
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Failure::Runtime(anyhow!("{}: {e}", out_dir.display())))?;
    let opts = ReplayOptions {
        progress: false,
        ..opts.clone()
    };
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<Result<ReplaySummary, Failure>>>> =
        inputs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, inputs.len()) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let (Some(input), Some(output), Some(slot)) =
                        (inputs.get(i), outputs.get(i), results.get(i))
                    else {
                        break;
                    };
                    let r = replay_file(input, output, params, ros, &opts);
                    if let Ok(mut slot) = slot.lock() {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    let mut first_error = None;
    for ((input, output), result) in inputs.iter().zip(&outputs).zip(results) {
        println!("{} -> {}", input.display(), output.display());
        match result.into_inner().ok().flatten() {
            Some(Ok(summary)) => summary.print(),
            Some(Err(e)) => {
                let (Failure::Usage(why) | Failure::Runtime(why)) = &e;
                println!("failed: {why}");
                first_error.get_or_insert(e);
            }
            None => {
                first_error.get_or_insert(Failure::Runtime(anyhow!(
                    "{} was not replayed",
                    input.display()
                )));
            }
        }
    }
    first_error.map_or(Ok(()), Err)
}

/// `OUT_DIR/<name>.mcap` for each input (a file's stem, a rosbag2 folder's name); two inputs
/// of one name are a usage error, not one output overwriting the other.
fn output_names(inputs: &[PathBuf], out_dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    let mut seen = BTreeSet::new();
    inputs
        .iter()
        .map(|input| {
            let name = input
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|s| !s.is_empty())
                .ok_or_else(|| {
                    Failure::usage(anyhow!(
                        "{}: no file name to name its output",
                        input.display()
                    ))
                })?;
            if !seen.insert(name.clone()) {
                return Err(Failure::usage(anyhow!(
                    "two inputs are named {name}: their outputs would share {}",
                    out_dir.join(format!("{name}.mcap")).display()
                )));
            }
            Ok(out_dir.join(format!("{name}.mcap")))
        })
        .collect()
}

/// `limits.max_message_bytes` as a record-length limit (saturating on 32-bit targets).
pub fn limit_usize(bytes: u64) -> usize {
    usize::try_from(bytes).unwrap_or(usize::MAX)
}
