//! Adapters between the sans-I/O pipeline and the outside world, each behind the cargo
//! feature of its crate. Each holds no logic of its own beyond moving bytes.

#[cfg(feature = "iceoryx2")]
pub mod iceoryx2;
#[cfg(feature = "mcap")]
pub mod mcap;
pub mod outputs;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod shutdown;
pub mod sink;
pub mod wiring;
#[cfg(feature = "zenoh")]
pub mod zenoh;

pub use outputs::{OutputError, Outputs};
