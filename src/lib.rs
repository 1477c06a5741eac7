//! kpe_node: intrinsics-aware positional encodings (KPE) of image crops, for ROS 2.
//!
//! The library is a sans-I/O core (`geometry`, `encoding`, `pipeline`, `msgs`, `config`)
//! and thin adapters in `io`. See the README for the picture.

pub mod commands;
pub mod config;
pub mod encoding;
pub mod fuzzing;
pub mod geometry;
pub mod io;
pub mod msgs;
pub mod pipeline;
pub mod render;
pub mod synth;
