//! The sans-I/O heart of the node: frame assembly by stamp, encoding, counters.
//!
//! Every front end (MCAP replay, the ROS 2 node, shared memory) feeds raw CDR payloads in and
//! takes `EncodedFrame`s out; nothing here touches a socket, a file or a clock.

mod assembler;
mod counters;
mod encoded_frame;
mod processor;

pub use assembler::{AssembledFrame, FrameAssembler};
pub use counters::Counters;
pub use encoded_frame::{BlockSizes, BlockView, EncodedFrame, FrameBlocks, RoiRecord};
pub use processor::{CameraModelCache, EncodeError, Pipeline};
