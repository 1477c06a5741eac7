//! `kpe_node inspect`: what an MCAP file holds.

use std::path::Path;

use super::CmdResult;
use crate::io::mcap::{InputLog, LogFile};
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::sensor_msgs::CompressedImage;
use crate::msgs::{RosMessage, decode};
use crate::pipeline::compressed::CompressedFormat;

/// Top-level chunks that are complete, and the damage that stopped the scan, if any. Only
/// opcodes are looked at: no record is parsed here. A chunk is at most `max_record_bytes`
/// (`limits.max_message_bytes`) long, or it counts as damage.
fn chunk_scan(file: &LogFile, max_record_bytes: usize) -> (u64, Option<String>) {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    use std::io::Read;
    let mut source = match file.reader() {
        Ok(s) => s,
        Err(e) => return (0, Some(e.to_string())),
    };
    let mut r = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(false)
            .with_emit_chunks(true)
            .with_record_length_limit(max_record_bytes),
    );
    let mut chunks = 0u64;
    while let Some(ev) = r.next_event() {
        match ev {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let buf = r.insert(need);
                let n = loop {
                    match source.read(buf) {
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        Err(e) => return (chunks, Some(e.to_string())),
                        Ok(n) => break n,
                    }
                };
                r.notify_read(n);
            }
            Ok(LinearReadEvent::Record { opcode, .. }) => {
                if opcode == mcap::records::op::CHUNK {
                    chunks += 1;
                }
            }
            Err(e) => return (chunks, Some(e.to_string())),
        }
    }
    (chunks, None)
}

/// Channel by channel, from a scan of the messages (the summary is not trusted as input).
#[derive(Default)]
struct ChannelStats {
    topic: String,
    type_name: String,
    count: u64,
    first: u64,
    last: u64,
    /// `sensor_msgs/CompressedImage` only: each format string seen, with its count (the
    /// first few distinct ones), and the messages whose CDR did not decode.
    formats: std::collections::BTreeMap<String, u64>,
    undecodable: u64,
}

/// Distinct compressed formats listed per topic; more are counted under "(others)".
const MAX_FORMATS: usize = 8;

impl ChannelStats {
    fn note_format(&mut self, data: &[u8]) {
        let Ok(msg) = decode::<CompressedImage>(data) else {
            self.undecodable += 1;
            return;
        };
        let format = msg.format.as_str();
        let key = match self.formats.contains_key(format) || self.formats.len() < MAX_FORMATS {
            true => format,
            false => "(others)",
        };
        *self.formats.entry(key.to_string()).or_default() += 1;
    }

    /// The formats line of a compressed image topic, as `inspect` prints it.
    fn formats_line(&self) -> Option<String> {
        if self.formats.is_empty() && self.undecodable == 0 {
            return None;
        }
        let parse = |f: &str| match CompressedFormat::parse(f) {
            Ok(p) => p.describe(),
            Err(_) => "not decodable here".to_string(),
        };
        let mut parts: Vec<String> = self
            .formats
            .iter()
            .map(|(f, n)| format!("{f:?} ({}) x{n}", parse(f)))
            .collect();
        if self.undecodable > 0 {
            parts.push(format!("{} undecodable messages", self.undecodable));
        }
        Some(format!("    {} formats: {}", self.topic, parts.join(", ")))
    }
}

pub fn run(path: &Path, max_record_bytes: usize) -> CmdResult {
    let log = InputLog::open(path, max_record_bytes)?;
    for file in &log.files {
        print_file(file, max_record_bytes)?;
    }
    print_sample(&log);
    Ok(())
}

/// What one pass over a file's messages found.
#[derive(Default)]
struct FileScan {
    channels: std::collections::BTreeMap<u16, ChannelStats>,
    messages: u64,
    first: Option<u64>,
    last: u64,
    damage: Option<String>,
}

fn scan_messages(file: &LogFile, max_record_bytes: usize) -> anyhow::Result<FileScan> {
    let mut s = FileScan::default();
    for m in file.messages(max_record_bytes)? {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                s.damage = Some(e.to_string());
                break;
            }
        };
        s.messages += 1;
        s.first = Some(s.first.map_or(m.log_time, |f| f.min(m.log_time)));
        s.last = s.last.max(m.log_time);
        let c = s
            .channels
            .entry(m.channel.id)
            .or_insert_with(|| ChannelStats {
                topic: m.channel.topic.clone(),
                type_name: m
                    .channel
                    .schema
                    .as_ref()
                    .map_or("-".into(), |s| s.name.clone()),
                first: m.log_time,
                ..ChannelStats::default()
            });
        c.count += 1;
        c.last = m.log_time;
        if c.type_name == CompressedImage::TYPE_NAME {
            c.note_format(&m.data);
        }
    }
    Ok(s)
}

fn print_file(file: &LogFile, max_record_bytes: usize) -> anyhow::Result<()> {
    println!("{}  ({} bytes)", file.path.display(), file.len);
    let s = scan_messages(file, max_record_bytes)?;
    let (chunks, chunk_damage) = chunk_scan(file, max_record_bytes);
    let first = s.first.unwrap_or(s.last);
    let secs = s.last.saturating_sub(first) as f64 / 1e9;
    println!(
        "  {} messages over {secs:.3} s, {} channels, {chunks} chunks",
        s.messages,
        s.channels.len()
    );
    if let Some(d) = s.damage.or(chunk_damage) {
        println!(
            "  the file is cut short or damaged ({d}): recovered {} messages in {chunks} complete chunks; the rest is lost",
            s.messages
        );
        println!("  `kpe_node replay` reads what was recovered (and writes a finalised file)");
    }
    println!(
        "  {:<28} {:<36} {:>8} {:>9}",
        "topic", "type", "count", "rate Hz"
    );
    for c in s.channels.values() {
        println!(
            "  {:<28} {:<36} {:>8} {:>9}",
            c.topic,
            c.type_name,
            c.count,
            rate(c.count, c.last.saturating_sub(c.first))
        );
    }
    for line in s.channels.values().filter_map(ChannelStats::formats_line) {
        println!("{line}");
    }
    Ok(())
}

/// Messages per second over a topic's span of log time, or "-" when it spans less than a
/// millisecond (one message, or messages that share a stamp: no rate to speak of).
fn rate(count: u64, span_ns: u64) -> String {
    if count < 2 || span_ns < 1_000_000 {
        return "-".into();
    }
    format!("{:.2}", (count - 1) as f64 / (span_ns as f64 / 1e9))
}

/// The first encodings message with ROIs, and how many could not be decoded before it.
fn first_encodings(log: &InputLog) -> (Option<RoiEncodingArray>, u64) {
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
    (sample, undecodable)
}

/// One decoded encoding, to show what the output looks like.
fn print_sample(log: &InputLog) {
    let (sample, undecodable) = first_encodings(log);
    let name = RoiEncodingArray::TYPE_NAME;
    let Some(a) = sample else {
        match undecodable {
            0 => println!("\nno {name} messages with ROIs"),
            n => println!("\n{n} {name} messages could not be decoded"),
        }
        return;
    };
    println!(
        "\nfirst {name} message with ROIs: stamp {}.{:09}, {} ROIs, {}x{}, fx {:.3} fy {:.3} cx {:.3} cy {:.3}, encoding {} L={} layout {} model {:?}",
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
    let Some(r) = a.rois.first() else { return };
    println!(
        "  roi {:?}: region [{:.2}, {:.2}, {:.2}, {:.2}] clipped {} angles {:?}",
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

#[cfg(test)]
mod tests {
    #[test]
    fn rates_only_where_a_topic_spans_time() {
        assert_eq!(super::rate(1, 0), "-");
        assert_eq!(super::rate(10, 0), "-");
        // Ten messages 27 ns apart in all (a bag whose stamps barely differ): no rate.
        assert_eq!(super::rate(10, 27), "-");
        assert_eq!(super::rate(31, 1_000_000_000), "30.00");
        assert_eq!(super::rate(2, 1_000_000), "1000.00");
    }
}
