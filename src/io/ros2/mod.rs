//! The ROS 2 adapter (ros2-client over RustDDS, or over Zenoh as rmw_zenoh speaks it): the
//! node, record, replay's publishers, and what they share (the graph, the runtime, the
//! output publisher).

pub mod diagnostics;
pub mod graph;
pub mod lifecycle_machine;
mod lifecycle_services;
pub mod middleware;
mod names;
pub mod node;
pub mod patched_dds;
mod raw_cdr;
#[cfg(feature = "mcap")]
pub mod record;
#[cfg(feature = "mcap")]
pub mod replay_publisher;
mod ros_output;
pub mod ros_params;
pub mod runtime;
pub mod security;
mod sequence_gaps;
pub mod type_hashes;
#[cfg(feature = "zenoh")]
mod zenoh_graph;

pub use graph::{GraphError, RosGraph};
pub use node::{NodeError, run};
pub use raw_cdr::RawCdr;
pub use ros_output::RosOutput;
