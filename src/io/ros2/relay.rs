//! `kpe_node relay`: the latency benchmark's baseline. It does what the node does around the
//! encoding — take a Detection2DArray from DDS, decode it, publish a RoiEncodingArray of the
//! same shape reliably through the same `RawCdr` path — but sends a message built once at
//! start instead of encoding, so the difference between the two round trips is what
//! kpe_node's work adds.

use futures::StreamExt;
use ros2_client::{NodeOptions, Publisher, Subscription};

use super::graph::{RELIABLE_10, RosGraph, topic_name, type_name};
use super::node::NodeError;
use super::raw_cdr::RawCdr;
use crate::config::RosArgs;
use crate::msgs::RosMessage;
use crate::msgs::kpe_msgs::{RoiEncoding, RoiEncodingArray};
use crate::msgs::vision_msgs::Detection2DArray;

pub fn run(from: &str, to: &str, ros: &RosArgs) -> Result<(), NodeError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| NodeError::Runtime(format!("tokio: {e}")))?;
    runtime.block_on(async {
        let mut graph = RosGraph::new(ros, "kpe_relay", NodeOptions::new())?;
        let node = &mut graph.node;
        let ty = || type_name(Detection2DArray::TYPE_NAME);
        let err = |e| NodeError::Runtime(format!("relay: {e:?}"));
        let t_in = node
            .create_topic(&topic_name(from)?, ty()?, &RELIABLE_10)
            .map_err(err)?;
        let t_out = node
            .create_topic(
                &topic_name(to)?,
                type_name(RoiEncodingArray::TYPE_NAME)?,
                &RELIABLE_10,
            )
            .map_err(err)?;
        // 20 ROIs of sparse KPE, L = 4: what the node sends for the benchmark's frames.
        let canned = RoiEncodingArray {
            encoding: "kpe".into(),
            dense_layout: "chw".into(),
            num_frequencies: 4,
            rois: vec![
                RoiEncoding {
                    angles: vec![0.0; 10],
                    sparse: vec![0.0; 80],
                    ..RoiEncoding::default()
                };
                20
            ],
            ..RoiEncodingArray::default()
        };
        let mut cdr = Vec::new();
        let sub: Subscription<Detection2DArray> = node
            .create_subscription(&t_in, Some(RELIABLE_10))
            .map_err(err)?;
        let publisher: Publisher<RawCdr> = node
            .create_publisher(&t_out, Some(RELIABLE_10))
            .map_err(err)?;
        let mut stream = std::pin::pin!(sub.async_stream());
        let ctrl_c = tokio::signal::ctrl_c();
        tokio::pin!(ctrl_c);
        loop {
            tokio::select! {
                Some(r) = stream.next() => {
                    if let Ok((m, _)) = r {
                        let mut reply = canned.clone();
                        reply.header = m.header;
                        if crate::msgs::encode_into(&reply, &mut cdr).is_ok() {
                            let _ = publisher.publish(RawCdr::from_encapsulated(&cdr));
                        }
                    }
                },
                _ = &mut ctrl_c => break,
            }
        }
        Ok(())
    })
}
