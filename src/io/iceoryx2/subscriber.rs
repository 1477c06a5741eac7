//! `ShmSubscriber`: the receiving side for Rust consumers. Every received header is checked
//! against its payload before any block is handed out.

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use super::frame_layout::{FrameLayout, KpeFrameHeader, KpeRoiRecord, LayoutError};
use super::publisher::{ShmError, ShmSettings, create_node, open_service};
use crate::pipeline::BlockView;

pub struct ShmSubscriber {
    node: Node<ipc::Service>,
    subscriber: Subscriber<ipc::Service, [u8], KpeFrameHeader>,
    _service: PortFactory<ipc::Service, [u8], KpeFrameHeader>,
}

/// A frame held in shared memory; the publisher cannot reuse it until this is dropped.
pub struct ReceivedFrame {
    sample: Sample<ipc::Service, [u8], KpeFrameHeader>,
    layout: FrameLayout,
}

impl ShmSubscriber {
    /// Opens (or creates, if the node is not up yet) the service and subscribes.
    pub fn new(settings: &ShmSettings, node_name: &str) -> Result<Self, ShmError> {
        let node = create_node(node_name)?;
        let service = open_service(&node, settings)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(ShmError::Subscriber)?;
        Ok(Self {
            node,
            subscriber,
            _service: service,
        })
    }

    /// The next frame, if one is waiting. A frame whose header does not describe its payload
    /// is an error, not a panic.
    pub fn receive(&self) -> Result<Option<ReceivedFrame>, ShmError> {
        let Some(sample) = self.subscriber.receive().map_err(ShmError::Receive)? else {
            return Ok(None);
        };
        let layout = FrameLayout::from_header(sample.user_header(), sample.payload().len())
            .map_err(ShmError::BadFrame)?;
        Ok(Some(ReceivedFrame { sample, layout }))
    }

    /// Sleeps up to `timeout` (iceoryx2's wait; returns early on a termination signal only
    /// when the node handles signals, which ours leave to the caller).
    pub fn wait(&self, timeout: std::time::Duration) {
        let _ = self.node.wait(timeout);
    }
}

impl ReceivedFrame {
    pub fn header(&self) -> &KpeFrameHeader {
        self.sample.user_header()
    }

    pub fn layout(&self) -> &FrameLayout {
        &self.layout
    }

    pub fn payload(&self) -> &[u8] {
        self.sample.payload()
    }

    /// The ROI records and encoding blocks, in place.
    pub fn blocks(&self) -> Result<(&[KpeRoiRecord], BlockView<'_>), LayoutError> {
        self.layout.view(self.sample.payload())
    }
}
