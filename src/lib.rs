//! kpe_node: intrinsics-aware positional encodings (KPE) of image crops, for ROS 2.
//!
//! The library is a sans-I/O core (`geometry`, `encoding`, `pipeline`, `msgs`, `config`,
//! `synth`) that builds alone (`--no-default-features`), and thin adapters in `io`, each
//! behind the cargo feature of its crate (`ros2`, `iceoryx2`, `mcap`). `docs/design.md`
//! draws the data flow.

#[cfg(feature = "mcap")]
pub mod commands;
pub mod config;
pub mod encoding;
#[cfg(all(feature = "ros2", feature = "iceoryx2", feature = "mcap"))]
pub mod fuzzing;
pub mod geometry;
pub mod io;
pub mod msgs;
pub mod pipeline;
#[cfg(feature = "mcap")]
pub mod render;
pub mod synth;
pub mod synth_compress;
