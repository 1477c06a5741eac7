//! `kpe_bench relay`: the latency benchmark's baseline. It does what the node does around the
//! encoding — take a Detection2DArray from DDS, decode it, publish a RoiEncodingArray of the
//! same shape reliably through the same `RawCdr` path — but sends a message built once at
//! start instead of encoding, so the difference between the two round trips is what
//! kpe_node's work adds.

use futures::StreamExt;
use kpe_node::io::ros2::middleware::{Publisher, Subscription};
use ros2_client::NodeOptions;

use kpe_node::config::RosArgs;
use kpe_node::io::ros2::graph::RELIABLE_10;
use kpe_node::io::ros2::runtime::{Shutdown, block_on};
use kpe_node::io::ros2::{NodeError, RawCdr, RosGraph};
use kpe_node::msgs::RosMessage;
use kpe_node::msgs::kpe_msgs::{RoiEncoding, RoiEncodingArray};
use kpe_node::msgs::vision_msgs::Detection2DArray;

/// The reply: `rois` ROIs of sparse KPE with L = 4 and, when `dense` is `(h, w)` with both
/// above 0, an h x w dense block each, the shape the benchmark's node sends.
fn canned_reply(rois: usize, (h, w): (u32, u32)) -> RoiEncodingArray {
    let dense_channels = if h > 0 && w > 0 { 16 } else { 0 };
    RoiEncodingArray {
        encoding: "kpe".into(),
        dense_layout: "chw".into(),
        num_frequencies: 4,
        rois: vec![
            RoiEncoding {
                angles: vec![0.0; 10],
                sparse: vec![0.0; 80],
                dense_channels,
                dense_height: h,
                dense_width: w,
                dense: vec![0.0; dense_channels as usize * h as usize * w as usize],
                ..RoiEncoding::default()
            };
            rois
        ],
        ..RoiEncodingArray::default()
    }
}

/// What the relay answers with.
pub struct Reply {
    pub rois: usize,
    pub dense: (u32, u32),
}

pub fn run(from: &str, to: &str, reply: &Reply, ros: &RosArgs) -> Result<(), NodeError> {
    block_on(async {
        let mut graph = RosGraph::new(ros, "kpe_relay", NodeOptions::new())?;
        let sub: Subscription<Detection2DArray> =
            graph.subscription(from, Detection2DArray::TYPE_NAME, RELIABLE_10)?;
        let publisher: Publisher<RawCdr> =
            graph.publisher(to, RoiEncodingArray::TYPE_NAME, RELIABLE_10)?;
        let mut canned = canned_reply(reply.rois, reply.dense);
        // The reply's CDR (of `canned`), written again only when the frame id changes: per
        // message only the stamp is patched in, as the node writes its CDR without serde.
        let mut cdr = Vec::new();
        let mut stream = std::pin::pin!(sub.async_stream());
        let mut shutdown = Shutdown::on_signals()?;
        loop {
            tokio::select! {
                Some(r) = stream.next() => {
                    if let Ok((m, _)) = r {
                        if cdr.is_empty() || canned.header.frame_id != m.header.frame_id {
                            canned.header.frame_id = m.header.frame_id;
                            if kpe_node::msgs::encode_into(&canned, &mut cdr).is_err() {
                                cdr.clear();
                                continue;
                            }
                        }
                        if stamp_into(&mut cdr, m.header.stamp.sec, m.header.stamp.nanosec) {
                            let _ = publisher.publish(RawCdr::from_encapsulated(&cdr));
                        }
                    }
                },
                _ = shutdown.requested() => return Ok(()),
            }
        }
    })
}

/// Writes a header stamp into a CDR message that begins with its header (after the 4-byte
/// encapsulation, little-endian: `sec` then `nanosec`). False if the buffer is too short.
fn stamp_into(cdr: &mut [u8], sec: i32, nanosec: u32) -> bool {
    match cdr.get_mut(4..12) {
        Some(s) => {
            s[..4].copy_from_slice(&sec.to_le_bytes());
            s[4..].copy_from_slice(&nanosec.to_le_bytes());
            true
        }
        None => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_patched_stamp_is_what_serde_writes_for_it() {
        let mut reply = canned_reply(3, (2, 2));
        reply.header.frame_id = "camera".into();
        let mut cdr = Vec::new();
        kpe_node::msgs::encode_into(&reply, &mut cdr).expect("encode");
        assert!(stamp_into(&mut cdr, 1_700_000_123, 456_789));
        reply.header.stamp.sec = 1_700_000_123;
        reply.header.stamp.nanosec = 456_789;
        assert_eq!(cdr, kpe_node::msgs::encode(&reply).expect("encode"));
        assert!(!stamp_into(&mut [0u8; 11], 1, 2));
    }
}
