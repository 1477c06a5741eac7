//! MCAP files in the ROS 2 profile, as rosbag2 writes and reads them.

mod background_writer;
mod file_sink;
mod qos;
mod reader;
mod synth_log;
mod writer;

pub use background_writer::BackgroundWriter;
pub use file_sink::{FileContents, FileSink};
pub use qos::{QosProfile, offered_qos_yaml};
pub use reader::{BoundedMessages, InputError, InputLog, LogFile, ReadOutcome, RecordError};
pub use synth_log::{SynthLogError, write_synth_log};
pub use writer::{
    ChunkCompression, ROSBAG2_ZSTD_LEVEL, Ros2McapWriter, WriterError, WriterOptions,
    default_workers,
};
