//! Zero-copy shared-memory output over iceoryx2 (SPEC §6): the frame layout every consumer
//! reads, the publisher the node and `replay` use, and a subscriber for Rust consumers.

mod frame_layout;
mod publisher;
mod subscriber;

pub use frame_layout::{
    BLOCK_ALIGN, FLAG_DENSE_HWC, FrameLayout, KPE_MAGIC, KPE_VERSION, KpeFrameHeader, KpeRoiRecord,
    LayoutError, ROI_BEYOND_IMAGE, ROI_CLIPPED, write_records,
};
pub use publisher::{ShmCounters, ShmError, ShmOutcome, ShmProblem, ShmPublisher, ShmSettings};
pub use publisher::{create_node, open_service};
pub use subscriber::{ReceivedFrame, ShmSubscriber};
