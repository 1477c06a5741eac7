//! `RosGraph`: a ros2-client context and node with its spinner on a thread of its own, and
//! the QoS profiles and names of SPEC §5.

use std::time::Duration;

use ros2_client::{
    CreateError, NodeName, NodeOptions, QosProfile,
    builtin_interfaces::Time,
    dds::{self, ContextOptions, NodeCreateError, RosoutRaw, ServiceMapping},
    qos::{Durability, History, Reliability, WhenFull},
    ros2::LogLevel,
};
use serde::{Serialize, de::DeserializeOwned};

use super::middleware::{Publisher, Rmw, Server, Subscription};
pub use super::names::{GraphError, service_type_name, topic_name, type_name};
use super::patched_dds::with_max_samples;
use super::security::{self, Security};
use super::type_hashes;
use crate::config::{
    Endpoint, NODE_NAME, OutputHistory, Parameters, QosInput, QosOverride, RosArgs,
};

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

/// The middleware's context and node; the node's Zenoh parameter services are answered on a
/// thread of their own, as the DDS spinner answers them.
// Made once per run and never moved on the frame path: boxing would buy nothing.
#[allow(clippy::large_enum_variant)]
enum Backend {
    Dds {
        _context: dds::Context,
        node: dds::Node,
    },
    #[cfg(feature = "zenoh")]
    Zenoh(super::zenoh_graph::ZenohGraph),
}

pub struct RosGraph {
    backend: Backend,
    /// What the participant runs with (diagnostics report it).
    pub security: Security,
    fqn: String,
    base_name: String,
}

/// The DDS participant, secured as `security` says; a Permissive fallback is said once.
fn secured_context(security: &Security) -> Result<dds::Context, GraphError> {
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
    dds::Context::with_options(options).map_err(creating("DDS participant"))
}

/// The node's name and namespace after `-r __node:=` / `-r __ns:=`.
fn node_name(ros: &RosArgs, default_name: &str) -> Result<NodeName, GraphError> {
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
    NodeName::new(&ns, &name).map_err(|e| GraphError::BadNodeName {
        name,
        ns,
        reason: format!("{e:?}"),
    })
}

/// A DDS node with rosout and `options`' parameters; its spinner runs on its own thread.
fn dds_node(
    context: &dds::Context,
    name: NodeName,
    options: NodeOptions,
) -> Result<dds::Node, GraphError> {
    let (base, ns) = (name.base_name().to_string(), name.namespace().to_string());
    let mut node = context
        .new_node(name, options.enable_rosout(true))
        .map_err(|e| match e {
            NodeCreateError::DDS(source) => GraphError::Create {
                what: "node".into(),
                source,
            },
            NodeCreateError::BadParameter(reason) => GraphError::BadNodeName {
                name: base,
                ns,
                reason,
            },
        })?;
    let spinner = node.spinner().map_err(creating("node spinner"))?;
    // The spinner's first poll, here, makes its own readers (discovery info, clock) before
    // this thread makes any entity: RustDDS with security deadlocks when two threads create
    // endpoints at once (one holds the participant and waits for the security plugins, the
    // other the reverse), which a secured node hit once in CI.
    let mut spin = Box::pin(spinner.spin());
    let waker = futures::task::noop_waker();
    if let std::task::Poll::Ready(r) = spin
        .as_mut()
        .poll(&mut std::task::Context::from_waker(&waker))
    {
        return Err(r
            .map_err(creating("node spinner"))
            .err()
            .unwrap_or_else(|| {
                GraphError::Spinner(std::io::Error::other("the spinner stopped at once"))
            }));
    }
    std::thread::Builder::new()
        .name("ros2-spinner".into())
        .spawn(move || {
            let _ = futures::executor::block_on(spin);
        })
        .map_err(GraphError::Spinner)?;
    Ok(node)
}

impl RosGraph {
    /// A node named by `-r __node:=` / `-r __ns:=` (default `kpe_encoder` in `/`), with rosout
    /// and `options`' parameters, on the middleware `RMW_IMPLEMENTATION` names.
    pub fn new(
        ros: &RosArgs,
        default_name: &str,
        options: NodeOptions,
    ) -> Result<Self, GraphError> {
        let name = node_name(ros, default_name)?;
        let (fqn, base_name) = (name.fully_qualified_name(), name.base_name().to_string());
        let security = security::resolve(
            |k| std::env::var(k).ok(),
            name.namespace(),
            name.base_name(),
            ros.enclave.as_deref(),
        )?;
        type_hashes::register_built_in()?;
        let backend = match Rmw::chosen() {
            #[cfg(feature = "zenoh")]
            Rmw::Zenoh => Backend::Zenoh(super::zenoh_graph::ZenohGraph::new(
                domain_id()?,
                name,
                options,
                &security,
            )?),
            #[cfg(not(feature = "zenoh"))]
            Rmw::Zenoh => return Err(GraphError::ZenohNotBuilt),
            Rmw::Dds => {
                let context = secured_context(&security)?;
                let node = dds_node(&context, name, options)?;
                Backend::Dds {
                    _context: context,
                    node,
                }
            }
        };
        Ok(Self {
            backend,
            security,
            fqn,
            base_name,
        })
    }

    pub fn default_name() -> &'static str {
        NODE_NAME
    }

    /// The node's fully qualified name (`/ns/name`).
    pub fn fully_qualified_name(&self) -> &str {
        &self.fqn
    }

    /// Which middleware the node is on.
    pub fn rmw(&self) -> Rmw {
        match self.backend {
            Backend::Dds { .. } => Rmw::Dds,
            #[cfg(feature = "zenoh")]
            Backend::Zenoh(_) => Rmw::Zenoh,
        }
    }

    /// A line to `/rosout` with the given stamp.
    pub fn rosout(&self, stamp: Time, level: LogLevel, msg: &str, line: u32) {
        match &self.backend {
            Backend::Dds { node, .. } => node.rosout_raw(
                stamp,
                level,
                &self.base_name,
                msg,
                file!(),
                "kpe_node",
                line,
            ),
            #[cfg(feature = "zenoh")]
            Backend::Zenoh(z) => z.rosout(stamp, level, &self.base_name, msg, line),
        }
    }

    /// A subscription to `topic` (a ROS name, already remapped) of type `ty`.
    pub fn subscription<M: DeserializeOwned + 'static>(
        &mut self,
        topic: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>, GraphError> {
        type_hashes::register(ty)?;
        match &mut self.backend {
            Backend::Dds { node, .. } => {
                let t = dds_topic(node, topic, ty, &qos)?;
                let s = node.create_subscription(&t, Some(qos));
                Ok(Subscription::Dds(
                    s.map_err(creating(format!("subscription to {topic}")))?,
                ))
            }
            #[cfg(feature = "zenoh")]
            Backend::Zenoh(z) => Ok(Subscription::Zenoh(z.subscription(topic, ty, qos)?)),
        }
    }

    /// A publisher on `topic` (a ROS name, already remapped) of type `ty`.
    pub fn publisher<M: Serialize>(
        &mut self,
        topic: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>, GraphError> {
        type_hashes::register(ty)?;
        match &mut self.backend {
            Backend::Dds { node, .. } => {
                let t = dds_topic(node, topic, ty, &qos)?;
                let p = node.create_publisher(&t, Some(qos));
                Ok(Publisher::Dds(
                    p.map_err(creating(format!("publisher on {topic}")))?,
                ))
            }
            #[cfg(feature = "zenoh")]
            Backend::Zenoh(z) => Ok(Publisher::Zenoh(z.publisher(topic, ty, qos)?)),
        }
    }

    /// A server of service `name` (absolute), type `pkg/srv/Type`, in `mapping` on DDS.
    pub fn server<Q, R>(
        &mut self,
        mapping: ServiceMapping,
        name: &str,
        ty: &str,
    ) -> Result<Server<Q, R>, GraphError>
    where
        Q: ros2_client::Message + Clone + 'static,
        R: ros2_client::Message + 'static,
    {
        let (service, service_type) = (topic_name(name)?, service_type_name(ty)?);
        type_hashes::register(ty)?;
        match &mut self.backend {
            Backend::Dds { node, .. } => node
                .create_server(mapping, &service, &service_type, RELIABLE_10, RELIABLE_10)
                .map(Server::Dds)
                .map_err(creating(format!("service {name}"))),
            #[cfg(feature = "zenoh")]
            Backend::Zenoh(z) => Ok(Server::Zenoh(z.server(name, &service, &service_type)?)),
        }
    }
}

/// The DDS topic of ROS topic `topic` (already remapped) and type `ty`.
fn dds_topic(
    node: &dds::Node,
    topic: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<dds::rustdds::Topic, GraphError> {
    node.create_topic(&topic_name(topic)?, type_name(ty)?, qos)
        .map_err(creating(format!("topic {topic}")))
}

fn creating(what: impl Into<String>) -> impl FnOnce(CreateError) -> GraphError {
    let what = what.into();
    move |source| GraphError::Create { what, source }
}
