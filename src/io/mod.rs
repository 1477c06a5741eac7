//! Adapters between the sans-I/O pipeline and the outside world. Each holds no logic of
//! its own beyond moving bytes.

pub mod emit;
pub mod iceoryx2;
pub mod mcap;
pub mod ros2;
