//! `kpe_node inspect`: what an MCAP file holds.

use std::path::Path;

use anyhow::Context;

use super::CmdResult;
use crate::io::mcap::InputLog;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::{RosMessage, decode};

pub fn run(path: &Path) -> CmdResult {
    let log = InputLog::open(path)?;
    for (file, bytes) in &log.files {
        let summary = mcap::Summary::read(bytes)
            .with_context(|| format!("{}: reading the summary", file.display()))?;
        println!("{}  ({} bytes)", file.display(), bytes.len());
        let Some(summary) = summary else {
            println!(
                "  no summary section (file not finalised); run `kpe_node replay` to recover it"
            );
            continue;
        };
        let stats = summary.stats.as_ref();
        if let Some(s) = stats {
            let secs = (s.message_end_time.saturating_sub(s.message_start_time)) as f64 / 1e9;
            println!(
                "  {} messages over {:.3} s, {} channels, {} chunks",
                s.message_count, secs, s.channel_count, s.chunk_count
            );
        }
        println!(
            "  {:<28} {:<36} {:>8} {:>9}",
            "topic", "type", "count", "rate Hz"
        );
        for ch in summary.channels.values() {
            let count = stats
                .and_then(|s| s.channel_message_counts.get(&ch.id))
                .copied()
                .unwrap_or(0);
            let secs = stats
                .map(|s| s.message_end_time.saturating_sub(s.message_start_time) as f64 / 1e9)
                .unwrap_or(0.0);
            let rate = if secs > 0.0 && count > 1 {
                (count - 1) as f64 / secs
            } else {
                0.0
            };
            let ty = ch.schema.as_ref().map(|s| s.name.as_str()).unwrap_or("-");
            println!("  {:<28} {:<36} {:>8} {:>9.2}", ch.topic, ty, count, rate);
        }
    }
    // One decoded encoding, to show what the output looks like.
    let mut sample: Option<RoiEncodingArray> = None;
    let mut undecodable = 0u64;
    log.for_each_message(|m| -> Result<(), std::convert::Infallible> {
        let is_kpe = m
            .channel
            .schema
            .as_ref()
            .is_some_and(|s| s.name == RoiEncodingArray::TYPE_NAME);
        if sample.is_none() && is_kpe {
            match decode::<RoiEncodingArray>(&m.data) {
                Ok(a) if !a.rois.is_empty() => sample = Some(a),
                Ok(_) => {}
                Err(_) => undecodable += 1,
            }
        }
        Ok(())
    })
    .ok();
    match sample {
        Some(a) => {
            println!(
                "\nfirst {} message with ROIs: stamp {}.{:09}, {} ROIs, {}x{}, fx {:.3} fy {:.3} cx {:.3} cy {:.3}, encoding {} L={} layout {} model {:?}",
                RoiEncodingArray::TYPE_NAME,
                a.header.stamp.sec,
                a.header.stamp.nanosec,
                a.rois.len(),
                a.image_width,
                a.image_height,
                a.fx,
                a.fy,
                a.cx,
                a.cy,
                a.encoding,
                a.num_frequencies,
                a.dense_layout,
                a.distortion_model
            );
            let r = &a.rois[0];
            println!(
                "  roi {:?}: box [{:.2}, {:.2}, {:.2}, {:.2}] clipped {} angles {:?}",
                r.id, r.x_min, r.y_min, r.x_max, r.y_max, r.clipped, r.angles
            );
            let head: Vec<f32> = r.sparse.iter().take(8).copied().collect();
            println!(
                "  sparse: {} values, first {:?}; dense: {}x{}x{} ({} values)",
                r.sparse.len(),
                head,
                r.dense_channels,
                r.dense_height,
                r.dense_width,
                r.dense.len()
            );
        }
        None if undecodable > 0 => println!(
            "\n{undecodable} {} messages could not be decoded",
            RoiEncodingArray::TYPE_NAME
        ),
        None => println!("\nno {} messages with ROIs", RoiEncodingArray::TYPE_NAME),
    }
    Ok(())
}
