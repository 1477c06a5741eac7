//! The sans-I/O heart of the node: frame assembly by stamp, encoding, counters.
//!
//! Every front end (MCAP replay, the ROS 2 node, shared memory) feeds raw CDR payloads in and
//! takes `EncodedFrame`s out; nothing here touches a socket, a file or a clock.

mod annotations;
mod assembler;
mod cdr_writer;
pub mod compressed;
mod config;
mod counters;
mod encoded_frame;
mod inputs;
mod problem;
mod processor;

pub use annotations::{annotations_cdr_into, annotations_into};
pub use assembler::{AssembledFrame, FrameAssembler, QueueLengths};
pub use config::{CameraInfoPolicy, CropFormat, ImageTransport, Mode, PipelineConfig};
pub use counters::Counters;
pub use encoded_frame::{BlockSizes, BlockView, EncodedFrame, FrameBlocks, RoiRecord};
pub use inputs::{HeldImage, INPUTS, ImageError, InputRow, input_row};
pub use problem::{Input, Problem};
pub use processor::{CameraModelCache, EncodeError, Pipeline};
