//! ROS 2 message types the node reads and writes.
//!
//! Plain serde structs whose field order is the CDR wire order, so one derive gives both
//! the in-memory type and its serialisation. Grouped by ROS package.

pub mod builtin_interfaces;
pub mod sensor_msgs;
pub mod std_msgs;
