//! `offered_qos_profiles` channel metadata, in the YAML form rosbag2 (Humble and later) reads.

/// The QoS a channel was offered with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QosProfile {
    pub reliable: bool,
    pub transient_local: bool,
    pub depth: u32,
}

impl QosProfile {
    /// ROS 2's sensor-data profile: best effort, volatile, keep last 5.
    pub const SENSOR_DATA: Self = Self {
        reliable: false,
        transient_local: false,
        depth: 5,
    };
    /// The node's output: reliable, volatile, keep last 10.
    pub const RELIABLE_10: Self = Self {
        reliable: true,
        transient_local: false,
        depth: 10,
    };
}

/// One-profile `offered_qos_profiles` YAML (rmw enum values: history 1 keep-last, reliability
/// 1 reliable / 2 best effort, durability 1 transient local / 2 volatile, liveliness 1
/// automatic; durations "infinite" as rmw writes them).
pub fn offered_qos_yaml(q: QosProfile) -> String {
    let inf = "\n    sec: 2147483647\n    nsec: 4294967295";
    format!(
        "- history: 1\n  depth: {}\n  reliability: {}\n  durability: {}\n  deadline:{inf}\n  lifespan:{inf}\n  liveliness: 1\n  liveliness_lease_duration:{inf}\n  avoid_ros_namespace_conventions: false",
        q.depth,
        if q.reliable { 1 } else { 2 },
        if q.transient_local { 1 } else { 2 },
    )
}
