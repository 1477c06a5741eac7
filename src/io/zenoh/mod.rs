//! The Zenoh side of the ROS 2 adapter: how a session is configured and opened as
//! rmw_zenoh_cpp opens its own, so kpe_node joins a ROS graph whose RMW is Zenoh. The
//! entities themselves (keys, liveliness tokens, attachments, queryables) are ros2-client's
//! Zenoh backend; `io::ros2::middleware` picks it when `RMW_IMPLEMENTATION` names
//! rmw_zenoh_cpp.

mod session;

use thiserror::Error;

pub use session::{RouterCheck, SessionError, open_session_config, router_check, wait_for_router};

#[derive(Debug, Error)]
pub enum ZenohError {
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error("Zenoh session: {0}")]
    Open(String),
    #[error("Zenoh {0}")]
    Entity(String),
}
