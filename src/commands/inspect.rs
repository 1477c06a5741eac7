//! `kpe_node inspect`: what an MCAP file holds.

use std::path::Path;

use super::CmdResult;
use crate::io::mcap::InputLog;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::{RosMessage, decode};

/// What a file without a usable summary still holds: a linear scan up to the first damage.
fn recover(bytes: &[u8], why: &str) {
    use mcap::read::{LinearReader, Options};
    println!("  {why}");
    let mut chunks = 0u64;
    let mut damage = None;
    match LinearReader::new_with_options(bytes, Options::IgnoreEndMagic.into()) {
        Ok(records) => {
            for r in records {
                match r {
                    Ok(mcap::records::Record::Chunk { .. }) => chunks += 1,
                    Ok(_) => {}
                    Err(e) => {
                        damage = Some(e.to_string());
                        break;
                    }
                }
            }
        }
        Err(e) => damage = Some(e.to_string()),
    }
    let mut per_topic: std::collections::BTreeMap<String, u64> = Default::default();
    let mut messages = 0u64;
    if let Ok(stream) = mcap::MessageStream::new_with_options(bytes, Options::IgnoreEndMagic.into())
    {
        for m in stream {
            let Ok(m) = m else { break };
            messages += 1;
            *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        }
    }
    println!(
        "  recovered {messages} messages in {chunks} complete chunks{}",
        damage.map_or(String::new(), |d| format!("; the rest is lost ({d})"))
    );
    for (topic, n) in per_topic {
        println!("  {topic:<28} {n:>8}");
    }
    println!("  `kpe_node replay` reads what was recovered (and writes a finalised file)");
}

pub fn run(path: &Path) -> CmdResult {
    let log = InputLog::open(path)?;
    for (file, bytes) in &log.files {
        println!("{}  ({} bytes)", file.display(), bytes.len());
        let summary = match mcap::Summary::read(bytes) {
            Ok(Some(s)) => s,
            Ok(None) => {
                recover(bytes, "no summary section (file not finalised)");
                continue;
            }
            Err(e) => {
                recover(
                    bytes,
                    &format!("no readable summary ({e}): the file was cut short"),
                );
                continue;
            }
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
