//! `kpe_node record`: subscribes to topics and writes a rosbag2-compatible MCAP file (the
//! `ros2` profile, each channel's offered QoS), finalised on SIGINT/SIGTERM or `--duration`.
//!
//! Messages are decoded by ros2-client into kpe_node's message types and written back as CDR
//! (`msgs::encode`, byte-identical for these types), so only types kpe_node knows can be
//! recorded: the node's inputs and outputs and `/diagnostics`.

use std::path::Path;
use std::pin::Pin;
use std::time::Duration;

use futures::stream::{LocalBoxStream, SelectAll, StreamExt};
use ros2_client::NodeOptions;

use super::middleware::Subscription;
use serde::{Serialize, de::DeserializeOwned};

use super::graph::{GraphError, RosGraph, SENSOR_DATA, input_qos};
use super::runtime::{Shutdown, block_on};
use crate::config::{Parameters, QosInput, RosArgs};
use crate::io::mcap::{QosProfile, Ros2McapWriter, WriterError, WriterOptions};
use crate::io::wiring::Topics;
use crate::msgs::RosMessage;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use crate::msgs::vision_msgs::Detection2DArray;
use crate::pipeline::INPUTS;

/// What `record` was asked for.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Topics (after remapping); empty: the three inputs and the output.
    pub topics: Vec<String>,
    pub duration: Option<Duration>,
    /// Chunk compression; the chunk size is the recorder's own (64 KiB).
    pub output: WriterOptions,
}

/// How a recording ended.
#[derive(Debug, Clone, Default)]
pub struct RecordSummary {
    pub messages: u64,
    pub undecodable: u64,
    pub per_topic: Vec<(String, u64)>,
}

type Item = (usize, Result<(Vec<u8>, u64), String>);

fn stream<'a, M>(sub: &'a Subscription<M>, idx: usize) -> LocalBoxStream<'a, Item>
where
    M: 'static + DeserializeOwned + Serialize + Send + Sync,
{
    sub.async_stream()
        .map(move |r| {
            let item = r.map_err(|e| format!("{e:?}")).and_then(|(m, info)| {
                let publish = info
                    .source_timestamp()
                    .map_or(0, |t| t.to_nanos().max(0) as u64);
                crate::msgs::encode(&m)
                    .map(|b| (b, publish))
                    .map_err(|e| e.to_string())
            });
            (idx, item)
        })
        .boxed_local()
}

/// The subscriptions, typed; kept apart from their streams, which borrow them.
#[derive(Default)]
struct Subs {
    infos: Vec<(usize, Subscription<CameraInfo>)>,
    dets: Vec<(usize, Subscription<Detection2DArray>)>,
    images: Vec<(usize, Subscription<Image>)>,
    compressed: Vec<(usize, Subscription<CompressedImage>)>,
    outputs: Vec<(usize, Subscription<RoiEncodingArray>)>,
    diags: Vec<(usize, Subscription<DiagnosticArray>)>,
}

impl Subs {
    /// One stream of every subscription's messages, each tagged with its topic's index.
    fn streams(&self) -> SelectAll<LocalBoxStream<'_, Item>> {
        let mut all = SelectAll::new();
        self.infos.iter().for_each(|(i, s)| all.push(stream(s, *i)));
        self.dets.iter().for_each(|(i, s)| all.push(stream(s, *i)));
        self.images
            .iter()
            .for_each(|(i, s)| all.push(stream(s, *i)));
        self.compressed
            .iter()
            .for_each(|(i, s)| all.push(stream(s, *i)));
        self.outputs
            .iter()
            .for_each(|(i, s)| all.push(stream(s, *i)));
        self.diags.iter().for_each(|(i, s)| all.push(stream(s, *i)));
        all
    }
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error(
        "cannot record {topic}: kpe_node records its inputs, its output and /diagnostics ({known})"
    )]
    UnknownTopic { topic: String, known: String },
    #[error(transparent)]
    Graph(#[from] GraphError),
    #[error(transparent)]
    Mcap(#[from] WriterError),
    #[error("runtime: {0}")]
    Runtime(#[from] std::io::Error),
}

/// The topics to record with their types: the asked ones (remapped), or the node's three
/// inputs and its output.
fn topics_to_record(
    params: &Parameters,
    ros: &RosArgs,
    asked: &[String],
) -> Result<Vec<(String, &'static str)>, RecordError> {
    let t = Topics::new(params, ros);
    // The pipeline's inputs (its table), then the output, then /diagnostics.
    let mut known: Vec<(String, &'static str)> = INPUTS
        .iter()
        .map(|row| (t.input(row.input).to_string(), row.type_name))
        .collect();
    known.push((t.output.clone(), RoiEncodingArray::TYPE_NAME));
    if asked.is_empty() {
        return Ok(known);
    }
    known.push(("/diagnostics".to_string(), DiagnosticArray::TYPE_NAME));
    asked
        .iter()
        .map(|a| {
            let topic = ros.remap(a);
            match known.iter().find(|(k, _)| *k == topic) {
                Some((_, ty)) => Ok((topic, *ty)),
                None => Err(RecordError::UnknownTopic {
                    topic,
                    known: known
                        .iter()
                        .map(|(k, _)| k.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                }),
            }
        })
        .collect()
}

/// Subscribes to topic `idx` as the node offers or takes it, and adds its channel.
fn subscribe(
    graph: &mut RosGraph,
    writer: &mut Ros2McapWriter,
    subs: &mut Subs,
    (idx, topic, ty): (usize, &str, &str),
    in_reliable: bool,
    depth: u32,
) -> Result<u16, RecordError> {
    let input = INPUTS.iter().any(|row| row.type_name == ty);
    // Inputs as the node takes them; outputs reliable, as the node offers them. A reliable
    // subscription keeps `qos.input_depth` samples: after an outage with reliable inputs the
    // node publishes the frames it missed in one burst, and a history shorter than that
    // drops some, uncounted, before they are written.
    let (qos, offered) = if input && !in_reliable {
        (SENSOR_DATA, QosProfile::SENSOR_DATA)
    } else {
        (
            input_qos(QosInput::Reliable, depth),
            QosProfile::RELIABLE_10,
        )
    };
    let channel = writer.add_channel(topic, ty, offered)?;
    match ty {
        CameraInfo::TYPE_NAME => subs.infos.push((idx, graph.subscription(topic, ty, qos)?)),
        Detection2DArray::TYPE_NAME => subs.dets.push((idx, graph.subscription(topic, ty, qos)?)),
        Image::TYPE_NAME => subs.images.push((idx, graph.subscription(topic, ty, qos)?)),
        CompressedImage::TYPE_NAME => subs
            .compressed
            .push((idx, graph.subscription(topic, ty, qos)?)),
        RoiEncodingArray::TYPE_NAME => subs
            .outputs
            .push((idx, graph.subscription(topic, ty, qos)?)),
        _ => subs.diags.push((idx, graph.subscription(topic, ty, qos)?)),
    }
    Ok(channel)
}

pub fn record(
    out: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &RecordOptions,
) -> Result<RecordSummary, RecordError> {
    block_on(record_async(out, params, ros, opts))
}

async fn record_async(
    out: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &RecordOptions,
) -> Result<RecordSummary, RecordError> {
    let topics = topics_to_record(params, ros, &opts.topics)?;
    super::patched_dds::bound_fragmented_samples(params.max_message_bytes);
    let mut graph = RosGraph::new(ros, "kpe_record", NodeOptions::new())?;
    // 64 KiB chunks: if the recorder is killed, the file is readable up to the last one.
    // Compressed as they fill, so no chunk waits in a pool when it is.
    let mut writer = Ros2McapWriter::create_with(
        out,
        &WriterOptions {
            chunk_size: Some(64 * 1024),
            workers: 0,
            ..opts.output
        },
    )?;
    let in_reliable = params.qos_input == QosInput::Reliable;
    let mut channels = Vec::new();
    let mut subs = Subs::default();
    for (idx, (t, ty)) in topics.iter().enumerate() {
        let ch = subscribe(
            &mut graph,
            &mut writer,
            &mut subs,
            (idx, t, ty),
            in_reliable,
            params.qos_input_depth,
        )?;
        channels.push(ch);
    }
    let mut summary = RecordSummary {
        per_topic: topics.iter().map(|(t, _)| (t.clone(), 0)).collect(),
        ..RecordSummary::default()
    };
    let names: Vec<&str> = topics.iter().map(|(t, _)| t.as_str()).collect();
    eprintln!("recording {} to {}", names.join(" "), out.display());
    write_until_stopped(&subs, &channels, &mut writer, &mut summary, opts.duration).await?;
    writer.finish()?;
    Ok(summary)
}

/// Writes every message received until SIGINT, SIGTERM or the duration.
async fn write_until_stopped(
    subs: &Subs,
    channels: &[u16],
    writer: &mut Ros2McapWriter,
    summary: &mut RecordSummary,
    duration: Option<Duration>,
) -> Result<(), RecordError> {
    let mut all = subs.streams();
    let mut shutdown = Shutdown::on_signals()?;
    let deadline = tokio::time::sleep(duration.unwrap_or(Duration::from_secs(u32::MAX.into())));
    let mut deadline: Pin<&mut tokio::time::Sleep> = std::pin::pin!(deadline);
    loop {
        tokio::select! {
            Some((idx, item)) = all.next() => match item {
                Ok((bytes, publish)) => {
                    let log = now_ns();
                    let (Some(ch), Some(count)) = (channels.get(idx), summary.per_topic.get_mut(idx)) else { continue };
                    writer.write(*ch, log, if publish == 0 { log } else { publish }, &bytes)?;
                    count.1 += 1;
                    summary.messages += 1;
                }
                Err(_) => summary.undecodable += 1,
            },
            _ = &mut deadline => return Ok(()),
            _ = shutdown.requested() => return Ok(()),
        }
    }
}
