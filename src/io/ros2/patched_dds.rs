//! Every API that exists only in the patched RustDDS and ros2-client (`vendor/patches/`), in
//! one place: if a patch is merged upstream under another name, or dropped, this file is
//! the one to change, and the rest of the project keeps its own names.

use ros2_client::{NodeOptions, QosProfile, dds::ServiceMapping};
use serde::Serialize;

use super::middleware::Publisher;

/// Frames `publisher` replaced before every reader had acknowledged them (a slow or
/// unreachable subscriber's loss; RustDDS patch 0007). Zenoh keeps no such count: 0.
pub fn replaced_unacknowledged<M: Serialize>(publisher: &Publisher<M>) -> u64 {
    publisher.dds().map_or(0, |p| {
        ros2_client::dds::rustdds::keep_last_replacements::replaced_unacknowledged(p.guid())
    })
}

/// Waits up to `max_wait` for every reliable DDS subscriber of `publisher` to acknowledge all
/// it published (ros2-client patch 0009); false on the timeout. Zenoh has no
/// acknowledgments: true at once.
pub fn wait_for_acknowledgments<M: Serialize>(
    publisher: &Publisher<M>,
    max_wait: std::time::Duration,
) -> bool {
    publisher
        .dds()
        .is_none_or(|p| p.wait_for_acknowledgments(max_wait).unwrap_or(false))
}

/// The RIHS01 hash of `dds_type` that Zenoh keys and DDS USER_DATA carry (ros2-client
/// patches 0005 and 0008).
pub fn register_type_hash(dds_type: &str, rihs01: &str) -> Result<(), String> {
    ros2_client::register_type_hash(dds_type, rihs01)
}

/// Bounds what DDS fragments may make the process reserve: a fragmented sample may
/// declare at most `max_message_bytes`, and all incomplete ones share a budget of four such
/// samples (RustDDS patch 0001).
pub fn bound_fragmented_samples(max_message_bytes: u64) {
    let n = usize::try_from(max_message_bytes).unwrap_or(usize::MAX);
    ros2_client::dds::rustdds::fragment_limits::set_max_sample_bytes(n);
}

/// Fragmented DDS samples refused so far for their declared size or the shared budget.
pub fn refused_fragmented_samples() -> u64 {
    ros2_client::dds::rustdds::fragment_limits::refused_samples()
}

/// `profile` with RESOURCE_LIMITS `max_samples` (ros2-client patch 0003).
pub fn with_max_samples(profile: QosProfile, max_samples: usize) -> QosProfile {
    QosProfile {
        max_samples: Some(max_samples),
        ..profile
    }
}

/// `options` whose parameter services answer in `mapping`'s wire layout (ros2-client
/// patch 0002).
pub fn parameter_services_in(options: NodeOptions, mapping: ServiceMapping) -> NodeOptions {
    options.parameter_service_mapping(mapping)
}

/// `options` whose `describe_parameters` answers `descriptor` for its parameter
/// (ros2-client patch 0004).
pub fn with_descriptor(
    options: NodeOptions,
    descriptor: ros2_client::parameters::ParameterDescriptor,
) -> NodeOptions {
    options.describe_parameter(descriptor)
}
