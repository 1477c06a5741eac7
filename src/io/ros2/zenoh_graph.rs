//! The node on rmw_zenoh's protocol: a ros2-client Zenoh context and node, the session
//! configured and the router looked for as rmw_zenoh does (`io::zenoh`), every type's RIHS01
//! hash registered before its first entity (`type_hashes`: keys and liveliness tokens carry
//! it), the parameter services answered on a thread of their own, and `/rosout` stamped by
//! the caller.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ros2_client::{
    Log, Name, NodeName, NodeOptions, QosProfile, ServiceTypeName,
    builtin_interfaces::Time,
    qos::{Durability, History, Reliability, WhenFull},
    ros2::LogLevel,
    zenoh::{Context, ContextOptions, Node, Publisher, Server, Subscription},
};
use serde::{Serialize, de::DeserializeOwned};

use super::names::{GraphError, topic_name, type_name};
use super::security::Security;
use crate::io::zenoh::{self as session, ZenohError};

/// How often the parameter thread answers pending requests.
const PARAMETER_POLL: Duration = Duration::from_millis(5);

/// `/rosout`'s profile in rclcpp: reliable, transient local, keep last 1000.
const ROSOUT_QOS: QosProfile = QosProfile {
    reliability: Reliability::Reliable {
        when_full: WhenFull::Wait(Duration::from_millis(100)),
    },
    durability: Durability::TransientLocal,
    history: History::KeepLast { depth: 1000 },
    ..QosProfile::subscription_default()
};

pub struct ZenohGraph {
    node: Arc<Node>,
    rosout: Publisher<Log>,
    stop: Arc<AtomicBool>,
    _context: Context,
}

impl Drop for ZenohGraph {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

impl ZenohGraph {
    pub fn new(
        domain: u16,
        name: NodeName,
        options: NodeOptions,
        security: &Security,
    ) -> Result<Self, GraphError> {
        if !matches!(security, Security::Off) {
            eprintln!(
                "security: SROS2 keystores secure DDS only; on rmw_zenoh kpe_node runs unsecured \
                 (use Zenoh's TLS and access control in ZENOH_SESSION_CONFIG_URI)"
            );
        }
        let env = |k: &str| std::env::var(k).ok();
        let config = session::open_session_config(env)?;
        let check = session::router_check(env)?;
        let context =
            Context::with_options(ContextOptions::new().domain_id(domain).zenoh_config(config))
                .map_err(|e| ZenohError::Open(e.to_string()))?;
        session::wait_for_router(context.session(), check);
        let node = context
            .new_node(name, options.enable_rosout(false))
            .map_err(|e| ZenohError::Open(format!("node: {e}")))?;
        let node = Arc::new(node);
        let rosout = publisher_on(&node, "/rosout", "rcl_interfaces/msg/Log", ROSOUT_QOS)?;
        let stop = Arc::new(AtomicBool::new(false));
        let (n, s) = (node.clone(), stop.clone());
        std::thread::Builder::new()
            .name("zenoh-parameters".into())
            .spawn(move || {
                if let Some(server) = n.parameter_server() {
                    server.spin(PARAMETER_POLL, || s.load(Ordering::Relaxed));
                }
            })
            .map_err(GraphError::Spinner)?;
        Ok(Self {
            node,
            rosout,
            stop,
            _context: context,
        })
    }

    pub fn rosout(&self, stamp: Time, level: LogLevel, name: &str, msg: &str, line: u32) {
        let _ = self.rosout.publish(Log {
            stamp,
            level: level as u8,
            name: name.to_string(),
            msg: msg.to_string(),
            file: file!().to_string(),
            function: "kpe_node".to_string(),
            line,
        });
    }

    pub fn subscription<M: DeserializeOwned>(
        &mut self,
        topic: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>, GraphError> {
        let t = self
            .node
            .create_topic(&topic_name(topic)?, type_name(ty)?, &qos);
        self.node
            .create_subscription(&t, Some(qos))
            .map_err(|e| ZenohError::Entity(format!("subscription to {topic}: {e}")).into())
    }

    pub fn publisher<M: Serialize>(
        &mut self,
        topic: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>, GraphError> {
        publisher_on(&self.node, topic, ty, qos)
    }

    pub fn server<Q: DeserializeOwned, R: Serialize>(
        &mut self,
        name: &str,
        service: &Name,
        service_type: &ServiceTypeName,
    ) -> Result<Server<Q, R>, GraphError> {
        self.node
            .create_server(service, service_type)
            .map_err(|e| ZenohError::Entity(format!("service {name}: {e}")).into())
    }
}

fn publisher_on<M: Serialize>(
    node: &Node,
    topic: &str,
    ty: &str,
    qos: QosProfile,
) -> Result<Publisher<M>, GraphError> {
    let t = node.create_topic(&topic_name(topic)?, type_name(ty)?, &qos);
    node.create_publisher(&t, Some(qos))
        .map_err(|e| ZenohError::Entity(format!("publisher on {topic}: {e}")).into())
}
