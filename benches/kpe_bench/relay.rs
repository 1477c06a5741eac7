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
        let canned = canned_reply(reply.rois, reply.dense);
        let mut cdr = Vec::new();
        let mut stream = std::pin::pin!(sub.async_stream());
        let mut shutdown = Shutdown::on_signals()?;
        loop {
            tokio::select! {
                Some(r) = stream.next() => {
                    if let Ok((m, _)) = r {
                        let mut reply = canned.clone();
                        reply.header = m.header;
                        if kpe_node::msgs::encode_into(&reply, &mut cdr).is_ok() {
                            let _ = publisher.publish(RawCdr::from_encapsulated(&cdr));
                        }
                    }
                },
                _ = shutdown.requested() => return Ok(()),
            }
        }
    })
}
