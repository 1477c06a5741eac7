//! `RosGraph`: a ros2-client context and node with its spinner on a thread of its own, and
//! the QoS profiles and names of SPEC §5.

use std::time::Duration;

use ros2_client::{
    Context, ContextOptions, CreateError, MessageTypeName, Name, Node, NodeCreateError, NodeName,
    NodeOptions, Publisher, QosProfile, ServiceMapping, Subscription,
    qos::{Durability, History, Reliability, WhenFull},
};
use serde::Serialize;
use thiserror::Error;

use super::patched_dds::with_max_samples;
use super::security::{self, Security, SecurityError};
use crate::config::{
    Endpoint, NODE_NAME, OutputHistory, Parameters, QosInput, QosOverride, RosArgs,
};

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
}

/// The sensor-data profile of rclcpp (best effort, volatile, keep last 5).
pub const SENSOR_DATA: QosProfile = QosProfile {
    reliability: Reliability::BestEffort,
    history: History::KeepLast { depth: 5 },
    ..QosProfile::subscription_default()
};

/// Reliable, volatile, keep last 10 (rclcpp's default).
pub const RELIABLE_10: QosProfile = QosProfile {
    reliability: Reliability::Reliable {
        when_full: WhenFull::Wait(Duration::from_millis(100)),
    },
    durability: Durability::Volatile,
    history: History::KeepLast { depth: 10 },
    ..QosProfile::subscription_default()
};

/// The inputs' profile: `qos.input` with `qos.input_depth`.
pub fn input_qos(q: QosInput, depth: u32) -> QosProfile {
    let history = History::KeepLast {
        depth: depth.max(1) as usize,
    };
    match q {
        QosInput::SensorData => SENSOR_DATA.history(history),
        QosInput::Reliable => RELIABLE_10.history(history),
    }
}

/// The encodings' profile: reliable, volatile, `qos.output_history` with
/// `qos.output_depth`. It never waits: with keep_last a newer frame replaces the oldest
/// (the vendored RustDDS patch), with keep_all a frame beyond `depth` unacknowledged
/// ones is refused at once and counted by the caller.
pub fn output_qos(history: OutputHistory, depth: u32) -> QosProfile {
    let depth = depth.max(1) as usize;
    let profile = QosProfile {
        reliability: Reliability::Reliable {
            when_full: WhenFull::Fail,
        },
        ..RELIABLE_10
    };
    match history {
        OutputHistory::KeepLast => profile.history(History::KeepLast { depth }),
        OutputHistory::KeepAll => with_max_samples(profile.history(History::KeepAll), depth),
    }
}

/// `profile` with the `qos_overrides.*` given for one endpoint laid over it.
pub fn overridden(mut profile: QosProfile, o: QosOverride) -> QosProfile {
    if let Some(reliable) = o.reliable {
        profile.reliability = match (reliable, profile.reliability) {
            (false, _) => Reliability::BestEffort,
            (true, r @ Reliability::Reliable { .. }) => r,
            (true, Reliability::BestEffort) => RELIABLE_10.reliability,
        };
    }
    if let Some(t) = o.transient_local {
        profile.durability = if t {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        };
    }
    let depth = match profile.history {
        History::KeepLast { depth } => depth,
        History::KeepAll => 10,
    };
    let depth = o.depth.map_or(depth, |d| d as usize);
    profile.history = match o.keep_all {
        Some(true) => History::KeepAll,
        Some(false) => History::KeepLast { depth },
        None if matches!(profile.history, History::KeepAll) => History::KeepAll,
        None => History::KeepLast { depth },
    };
    profile
}

/// The profile of the subscription to `topic`: `qos.input` and `qos.input_depth`, then its
/// `qos_overrides.<topic>.subscription.*`.
pub fn subscription_qos(params: &Parameters, topic: &str) -> QosProfile {
    let base = input_qos(params.qos_input, params.qos_input_depth);
    overridden(base, params.qos_overrides.of(topic, Endpoint::Subscription))
}

/// The profile of the output publisher on `topic`: `qos.output_*`, then its
/// `qos_overrides.<topic>.publisher.*`.
pub fn publisher_qos(params: &Parameters, topic: &str) -> QosProfile {
    let base = output_qos(params.qos_output_history, params.qos_output_depth);
    overridden(base, params.qos_overrides.of(topic, Endpoint::Publisher))
}

/// `ROS_DOMAIN_ID`, default 0.
pub fn domain_id() -> Result<u16, GraphError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => match s.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => Err(GraphError::BadDomain(s)),
        },
        Err(_) => Ok(0),
    }
}

/// The service wire layout the peers' RMW expects, from `RMW_IMPLEMENTATION` as every
/// ROS 2 process learns its RMW: rmw_cyclonedds_cpp puts a 16-byte request header in the
/// payload (ros2-client's `Cyclone`); rmw_fastrtps_cpp, rmw_connextdds and the default
/// carry the request's identity in inline QoS (`Enhanced`).
pub fn service_mapping() -> ServiceMapping {
    match std::env::var("RMW_IMPLEMENTATION")
        .as_deref()
        .map(str::trim)
    {
        Ok("rmw_cyclonedds_cpp") => ServiceMapping::Cyclone,
        _ => ServiceMapping::Enhanced,
    }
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

pub struct RosGraph {
    pub context: Context,
    pub node: Node,
    /// What the participant runs with (diagnostics report it).
    pub security: Security,
}

/// The DDS participant, secured as `security` says; a Permissive fallback is said once.
fn secured_context(security: &Security) -> Result<Context, GraphError> {
    let options = ContextOptions::new().domain_id(domain_id()?);
    let options = match security {
        Security::Off => options,
        Security::Unsecured { reason } => {
            eprintln!(
                "security: {reason}; running without security (ROS_SECURITY_STRATEGY=Permissive)"
            );
            options
        }
        #[cfg(feature = "security")]
        Security::On { dir, .. } => options.enable_security(dir, String::new()),
        #[cfg(not(feature = "security"))]
        Security::On { enforce: true, .. } => return Err(GraphError::SecurityNotBuilt),
        #[cfg(not(feature = "security"))]
        Security::On { .. } => {
            eprintln!(
                "security: kpe_node was built without the `security` feature; running without security"
            );
            options
        }
    };
    Context::with_options(options).map_err(creating("DDS participant"))
}

impl RosGraph {
    /// A node named by `-r __node:=` / `-r __ns:=` (default `kpe_encoder` in `/`), with rosout
    /// and `options`' parameters; its spinner runs on its own thread.
    pub fn new(
        ros: &RosArgs,
        default_name: &str,
        options: NodeOptions,
    ) -> Result<Self, GraphError> {
        let name = ros
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let ns = ros.namespace.clone().unwrap_or_else(|| "/".to_string());
        let ns = if ns.starts_with('/') {
            ns
        } else {
            format!("/{ns}")
        };
        let security = security::resolve(
            |k| std::env::var(k).ok(),
            &ns,
            &name,
            ros.enclave.as_deref(),
        )?;
        let context = secured_context(&security)?;
        let node_name = NodeName::new(&ns, &name).map_err(|e| GraphError::BadNodeName {
            name: name.clone(),
            ns: ns.clone(),
            reason: format!("{e:?}"),
        })?;
        let mut node = context
            .new_node(node_name, options.enable_rosout(true))
            .map_err(|e| match e {
                NodeCreateError::DDS(source) => GraphError::Create {
                    what: "node".into(),
                    source,
                },
                NodeCreateError::BadParameter(reason) => GraphError::BadNodeName {
                    name: name.clone(),
                    ns: ns.clone(),
                    reason,
                },
            })?;
        let spinner = node.spinner().map_err(creating("node spinner"))?;
        std::thread::Builder::new()
            .name("ros2-spinner".into())
            .spawn(move || {
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(GraphError::Spinner)?;
        Ok(Self {
            context,
            node,
            security,
        })
    }

    pub fn default_name() -> &'static str {
        NODE_NAME
    }

    /// The DDS topic of ROS topic `topic` (already remapped) and type `ty`.
    fn topic(
        &self,
        topic: &str,
        ty: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, GraphError> {
        self.node
            .create_topic(&topic_name(topic)?, type_name(ty)?, qos)
            .map_err(creating(format!("topic {topic}")))
    }

    /// A subscription to `topic` (a ROS name, already remapped) of type `ty`.
    pub fn subscription<M: 'static>(
        &mut self,
        topic: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>, GraphError> {
        let t = self.topic(topic, ty, &qos)?;
        self.node
            .create_subscription(&t, Some(qos))
            .map_err(creating(format!("subscription to {topic}")))
    }

    /// A publisher on `topic` (a ROS name, already remapped) of type `ty`.
    pub fn publisher<M: Serialize>(
        &mut self,
        topic: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>, GraphError> {
        let t = self.topic(topic, ty, &qos)?;
        self.node
            .create_publisher(&t, Some(qos))
            .map_err(creating(format!("publisher on {topic}")))
    }
}

fn creating(what: impl Into<String>) -> impl FnOnce(CreateError) -> GraphError {
    let what = what.into();
    move |source| GraphError::Create { what, source }
}
