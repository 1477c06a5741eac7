//! `kpe_node record`: subscribes to topics and writes a rosbag2-compatible MCAP file (the
//! `ros2` profile, each channel's offered QoS), finalised on SIGINT/SIGTERM or `--duration`.
//!
//! Messages are decoded by ros2-client into kpe_node's message types and written back as CDR
//! (`msgs::encode`, byte-identical for these types), so only types kpe_node knows can be
//! recorded: the node's inputs and outputs and `/diagnostics`.

use std::path::Path;
use std::pin::Pin;
use std::time::Duration;

use futures::stream::{BoxStream, SelectAll, StreamExt};
use ros2_client::{NodeOptions, Subscription};
use serde::{Serialize, de::DeserializeOwned};

use super::graph::{RELIABLE_10, RosGraph, SENSOR_DATA, topic_name, type_name};
use super::node::NodeError;
use crate::config::{Parameters, QosInput, RosArgs};
use crate::io::mcap::{QosProfile, Ros2McapWriter};
use crate::msgs::RosMessage;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::sensor_msgs::{CameraInfo, Image};
use crate::msgs::vision_msgs::Detection2DArray;

/// What `record` was asked for.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Topics (after remapping); empty: the three inputs and the output.
    pub topics: Vec<String>,
    pub duration: Option<Duration>,
}

/// How a recording ended.
#[derive(Debug, Clone, Default)]
pub struct RecordSummary {
    pub messages: u64,
    pub undecodable: u64,
    pub per_topic: Vec<(String, u64)>,
}

type Item = (usize, Result<(Vec<u8>, u64), String>);

fn stream<'a, M>(sub: &'a Subscription<M>, idx: usize) -> BoxStream<'a, Item>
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
        .boxed()
}

/// The subscriptions, typed; kept apart from their streams, which borrow them.
#[derive(Default)]
struct Subs {
    infos: Vec<(usize, Subscription<CameraInfo>)>,
    dets: Vec<(usize, Subscription<Detection2DArray>)>,
    images: Vec<(usize, Subscription<Image>)>,
    outputs: Vec<(usize, Subscription<RoiEncodingArray>)>,
    diags: Vec<(usize, Subscription<DiagnosticArray>)>,
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

pub fn record(
    out: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &RecordOptions,
) -> Result<RecordSummary, NodeError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| NodeError::Runtime(format!("tokio: {e}")))?;
    runtime.block_on(record_async(out, params, ros, opts))
}

async fn record_async(
    out: &Path,
    params: &Parameters,
    ros: &RosArgs,
    opts: &RecordOptions,
) -> Result<RecordSummary, NodeError> {
    let known = [
        (ros.remap(&params.topic_camera_info), CameraInfo::TYPE_NAME),
        (
            ros.remap(&params.topic_detections),
            Detection2DArray::TYPE_NAME,
        ),
        (ros.remap(&params.topic_image), Image::TYPE_NAME),
        (ros.remap(&params.topic_output), RoiEncodingArray::TYPE_NAME),
        ("/diagnostics".to_string(), DiagnosticArray::TYPE_NAME),
    ];
    let wanted: Vec<String> = if opts.topics.is_empty() {
        known[..4].iter().map(|(t, _)| t.clone()).collect()
    } else {
        opts.topics.iter().map(|t| ros.remap(t)).collect()
    };
    let mut topics = Vec::new();
    for t in &wanted {
        let Some((_, ty)) = known.iter().find(|(k, _)| k == t) else {
            return Err(NodeError::Runtime(format!(
                "cannot record {t}: kpe_node records its inputs, its output and /diagnostics ({})",
                known
                    .iter()
                    .map(|(k, _)| k.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        };
        topics.push((t.clone(), *ty));
    }

    let mut graph = RosGraph::new(ros, "kpe_record", NodeOptions::new())?;
    // 64 KiB chunks: if the recorder is killed, the file is readable up to the last one.
    let mut writer = Ros2McapWriter::create_with_chunk_size(out, Some(64 * 1024))
        .map_err(|e| NodeError::Runtime(e.to_string()))?;
    let in_reliable = params.qos_input == QosInput::Reliable;
    let mut channels = Vec::new();
    let mut subs = Subs::default();
    for (idx, (t, ty)) in topics.iter().enumerate() {
        let input = *ty == CameraInfo::TYPE_NAME
            || *ty == Detection2DArray::TYPE_NAME
            || *ty == Image::TYPE_NAME;
        // Inputs as the node takes them; outputs reliable, as the node offers them.
        let (qos, offered) = if input && !in_reliable {
            (SENSOR_DATA, QosProfile::SENSOR_DATA)
        } else {
            (RELIABLE_10, QosProfile::RELIABLE_10)
        };
        channels.push(
            writer
                .add_channel(t, ty, offered)
                .map_err(|e| NodeError::Runtime(e.to_string()))?,
        );
        let node = &mut graph.node;
        let topic = node
            .create_topic(&topic_name(t)?, type_name(ty)?, &qos)
            .map_err(|e| NodeError::Runtime(format!("topic {t}: {e:?}")))?;
        let err = |e| NodeError::Runtime(format!("subscription {t}: {e:?}"));
        match *ty {
            CameraInfo::TYPE_NAME => subs.infos.push((
                idx,
                node.create_subscription(&topic, Some(qos)).map_err(err)?,
            )),
            Detection2DArray::TYPE_NAME => subs.dets.push((
                idx,
                node.create_subscription(&topic, Some(qos)).map_err(err)?,
            )),
            Image::TYPE_NAME => subs.images.push((
                idx,
                node.create_subscription(&topic, Some(qos)).map_err(err)?,
            )),
            RoiEncodingArray::TYPE_NAME => subs.outputs.push((
                idx,
                node.create_subscription(&topic, Some(qos)).map_err(err)?,
            )),
            _ => subs.diags.push((
                idx,
                node.create_subscription(&topic, Some(qos)).map_err(err)?,
            )),
        }
    }
    let mut all: SelectAll<BoxStream<'_, Item>> = SelectAll::new();
    subs.infos.iter().for_each(|(i, s)| all.push(stream(s, *i)));
    subs.dets.iter().for_each(|(i, s)| all.push(stream(s, *i)));
    subs.images
        .iter()
        .for_each(|(i, s)| all.push(stream(s, *i)));
    subs.outputs
        .iter()
        .for_each(|(i, s)| all.push(stream(s, *i)));
    subs.diags.iter().for_each(|(i, s)| all.push(stream(s, *i)));

    let mut summary = RecordSummary {
        per_topic: topics.iter().map(|(t, _)| (t.clone(), 0)).collect(),
        ..RecordSummary::default()
    };
    let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .map_err(|e| NodeError::Runtime(format!("SIGTERM handler: {e}")))?;
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    let deadline = tokio::time::sleep(
        opts.duration
            .unwrap_or(Duration::from_secs(u32::MAX.into())),
    );
    let mut deadline: Pin<&mut tokio::time::Sleep> = std::pin::pin!(deadline);
    eprintln!("recording {} to {}", wanted.join(" "), out.display());
    loop {
        tokio::select! {
            Some((idx, item)) = all.next() => match item {
                Ok((bytes, publish)) => {
                    let log = now_ns();
                    let (Some(ch), Some(count)) = (channels.get(idx), summary.per_topic.get_mut(idx)) else { continue };
                    writer
                        .write(*ch, log, if publish == 0 { log } else { publish }, &bytes)
                        .map_err(|e| NodeError::Runtime(e.to_string()))?;
                    count.1 += 1;
                    summary.messages += 1;
                }
                Err(_) => summary.undecodable += 1,
            },
            _ = &mut deadline => break,
            _ = &mut ctrl_c => break,
            _ = sigterm.recv() => break,
        }
    }
    drop(all);
    writer
        .finish()
        .map_err(|e| NodeError::Runtime(e.to_string()))?;
    Ok(summary)
}
