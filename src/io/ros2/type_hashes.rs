//! The RIHS01 hash of every type the node has an endpoint of, computed from its embedded
//! definitions (`msgs::type_hash`) and registered with ros2-client before the endpoint is
//! made: rmw_zenoh keys and liveliness tokens carry it, and each DDS endpoint announces it in
//! USER_DATA (`typehash=RIHS01_...;`) as Jazzy's RMWs do.

use super::names::GraphError;
use crate::msgs::type_hash;

/// The DDS name of a `pkg/msg/Type` or `pkg/srv/Type`, as rmw_zenoh's keys spell it.
fn dds_type(ty: &str) -> String {
    let mut parts = ty.splitn(3, '/');
    let (pkg, kind, name) = (
        parts.next().unwrap_or(""),
        parts.next().unwrap_or(""),
        parts.next().unwrap_or(""),
    );
    format!("{pkg}::{kind}::dds_::{name}_")
}

/// Registers the hash of `ty` (a message or a service) with ros2-client, for both backends.
pub fn register(ty: &str) -> Result<(), GraphError> {
    let hash = match ty.contains("/srv/") {
        true => type_hash::service_hash(ty),
        false => type_hash::type_hash(ty),
    };
    let hash = hash.ok_or_else(|| GraphError::BadType(format!("{ty} (no definition to hash)")))?;
    super::patched_dds::register_type_hash(&dds_type(ty), &hash)
        .map_err(|reason| GraphError::BadType(format!("{ty}: {reason}")))
}

/// Every type ros2-client creates entities of by itself: the parameter services and their
/// events, and rosout.
pub const BUILT_IN: [&str; 8] = [
    "rcl_interfaces/srv/DescribeParameters",
    "rcl_interfaces/srv/GetParameters",
    "rcl_interfaces/srv/GetParameterTypes",
    "rcl_interfaces/srv/ListParameters",
    "rcl_interfaces/srv/SetParameters",
    "rcl_interfaces/srv/SetParametersAtomically",
    "rcl_interfaces/msg/ParameterEvent",
    "rcl_interfaces/msg/Log",
];

/// Registers `BUILT_IN`.
pub fn register_built_in() -> Result<(), GraphError> {
    BUILT_IN.iter().try_for_each(|ty| register(ty))
}

#[cfg(test)]
mod tests {
    use super::dds_type;

    #[test]
    fn dds_type_names_as_rmw_zenoh_keys_spell_them() {
        assert_eq!(
            dds_type("sensor_msgs/msg/CameraInfo"),
            "sensor_msgs::msg::dds_::CameraInfo_"
        );
        assert_eq!(
            dds_type("lifecycle_msgs/srv/ChangeState"),
            "lifecycle_msgs::srv::dds_::ChangeState_"
        );
    }
}
