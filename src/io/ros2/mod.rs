//! The ROS 2 adapter (ros2-client over RustDDS): the node, record, and what they share.

pub mod diagnostics;
pub mod graph;
pub mod node;
mod raw_cdr;
pub mod record;
pub mod relay;
pub mod replay_publisher;
pub mod ros_params;

pub use graph::{GraphError, RosGraph};
pub use node::{NodeError, run};
pub use raw_cdr::RawCdr;
