//! ROS names as ros2-client takes them, and the error every graph call returns (kept apart
//! from `graph` so that each middleware's module can use them).

use ros2_client::{CreateError, MessageTypeName, Name, ServiceTypeName};
use thiserror::Error;

use super::security::SecurityError;

#[derive(Debug, Error)]
pub enum GraphError {
    #[error("ROS_DOMAIN_ID {0:?} is not a domain id (0-232)")]
    BadDomain(String),
    #[error("node name {name:?} in namespace {ns:?}: {reason}")]
    BadNodeName {
        name: String,
        ns: String,
        reason: String,
    },
    #[error("topic name {0:?} is not a valid ROS 2 name")]
    BadTopic(String),
    #[error("type name {0:?} is not pkg/msg/Type")]
    BadType(String),
    #[error("{what}: {source}")]
    Create {
        what: String,
        #[source]
        source: CreateError,
    },
    #[error(transparent)]
    Security(#[from] SecurityError),
    #[error("ROS_SECURITY_STRATEGY=Enforce, but kpe_node was built without the `security` feature")]
    SecurityNotBuilt,
    #[error("spinner thread: {0}")]
    Spinner(#[source] std::io::Error),
    #[error("RMW_IMPLEMENTATION=rmw_zenoh_cpp, but kpe_node was built without the `zenoh` feature")]
    ZenohNotBuilt,
    #[cfg(feature = "zenoh")]
    #[error(transparent)]
    Zenoh(#[from] crate::io::zenoh::ZenohError),
    #[cfg(feature = "zenoh")]
    #[error(transparent)]
    ZenohSession(#[from] crate::io::zenoh::SessionError),
}

/// A ROS 2 topic name, absolute or relative to the node's namespace.
pub fn topic_name(topic: &str) -> Result<Name, GraphError> {
    Name::parse(topic).map_err(|_| GraphError::BadTopic(topic.to_string()))
}

/// `pkg/msg/Type` (or `pkg/Type`) as ros2-client's type name.
pub fn type_name(full: &str) -> Result<MessageTypeName, GraphError> {
    let parts: Vec<&str> = full.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", t] | [pkg, t] if !pkg.is_empty() && !t.is_empty() => {
            Ok(MessageTypeName::new(pkg, t))
        }
        _ => Err(GraphError::BadType(full.to_string())),
    }
}

/// `pkg/srv/Type` as ros2-client's service type name.
pub fn service_type_name(full: &str) -> Result<ServiceTypeName, GraphError> {
    match full.split('/').collect::<Vec<_>>().as_slice() {
        [pkg, "srv", t] if !pkg.is_empty() && !t.is_empty() => Ok(ServiceTypeName::new(pkg, t)),
        _ => Err(GraphError::BadType(full.to_string())),
    }
}
