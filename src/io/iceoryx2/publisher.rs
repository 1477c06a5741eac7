//! `ShmPublisher`: encodes each prepared frame straight into a loaned iceoryx2 sample and
//! sends it. Subscribers that lag lose their oldest samples (safe overflow); subscribers that
//! die are cleaned up; neither ever blocks the node.

use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use thiserror::Error;

use super::frame_layout::{FrameLayout, KpeFrameHeader, write_records};
use crate::config::Parameters;

use crate::io::sink::{InPlaceSink, OutputError, Sink, SinkCounter, SinkReport};
use crate::pipeline::{BlockView, EncodeError, EncodedFrame, Pipeline, Problem};

/// Slices start this big and double (`AllocationStrategy::PowerOfTwo`) when a frame needs more.
const INITIAL_SLICE_LEN: usize = 64 * 1024;
/// How often dead subscribers' resources are reclaimed while publishing.
const CLEANUP_PERIOD: Duration = Duration::from_secs(1);

/// Shared-memory settings, from the `iceoryx2.*` parameters.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShmSettings {
    pub service: String,
    pub max_subscribers: usize,
    pub buffer_size: usize,
}

impl ShmSettings {
    pub fn from_params(p: &Parameters) -> Self {
        Self {
            service: p.iceoryx2_service.clone(),
            max_subscribers: p.iceoryx2_max_subscribers as usize,
            buffer_size: p.iceoryx2_buffer_size as usize,
        }
    }
}

#[derive(Debug, Error)]
pub enum ShmError {
    #[error("iceoryx2.service {0:?} is not a valid iceoryx2 service name")]
    BadServiceName(String),
    #[error("iceoryx2 node name {0:?} is not valid")]
    NodeName(String),
    #[error("iceoryx2 payload alignment {0} is not a power of two")]
    Alignment(usize),
    #[error("iceoryx2 node: {0}")]
    Node(#[source] iceoryx2::node::NodeCreationFailure),
    #[error(
        "iceoryx2 service {service:?}: {source} (another process may hold it with other settings)"
    )]
    Service {
        service: String,
        #[source]
        source: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError,
    },
    #[error("iceoryx2 publisher: {0}")]
    Publisher(#[source] iceoryx2::port::publisher::PublisherCreateError),
    #[error("iceoryx2 subscriber: {0}")]
    Subscriber(#[source] iceoryx2::port::subscriber::SubscriberCreateError),
    #[error("iceoryx2 receive: {0}")]
    Receive(#[source] iceoryx2::port::ReceiveError),
    #[error("a received frame does not match its header: {0}")]
    BadFrame(#[source] super::LayoutError),
}

/// Counters of the shared-memory output.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct ShmCounters {
    pub frames_sent: u64,
    pub loan_failures: u64,
    pub send_failures: u64,
    pub dead_nodes_cleaned: u64,
}

/// What went wrong with one shared-memory sample (the frame still reached other outputs).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShmProblem {
    #[error("loan of {bytes} bytes: {reason}")]
    Loan { bytes: usize, reason: String },
    #[error("sample layout: {0}")]
    Layout(String),
    #[error("send: {0}")]
    Send(String),
}

/// What happened to one frame on the shared-memory side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShmOutcome {
    /// Sent to this many subscribers (0 when nobody listens).
    Sent(usize),
    /// No sample could be loaned or sent; the frame was encoded into the pipeline's own
    /// memory instead, so other outputs still get it.
    Failed,
}

pub struct ShmPublisher {
    node: Node<ipc::Service>,
    // The service must outlive its publisher.
    publisher: Publisher<ipc::Service, [u8], KpeFrameHeader>,
    _service: PortFactory<ipc::Service, [u8], KpeFrameHeader>,
    sequence: u64,
    last_cleanup: Instant,
    pub counters: ShmCounters,
    pub last_problem: Option<ShmProblem>,
}

impl std::fmt::Debug for ShmPublisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShmPublisher")
            .field("sequence", &self.sequence)
            .field("counters", &self.counters)
            .finish()
    }
}

/// The service as both the publisher and a Rust subscriber open it.
pub fn open_service(
    node: &Node<ipc::Service>,
    s: &ShmSettings,
) -> Result<PortFactory<ipc::Service, [u8], KpeFrameHeader>, ShmError> {
    let name: ServiceName = s
        .service
        .as_str()
        .try_into()
        .map_err(|_| ShmError::BadServiceName(s.service.clone()))?;
    let align =
        Alignment::new(super::BLOCK_ALIGN).ok_or(ShmError::Alignment(super::BLOCK_ALIGN))?;
    node.service_builder(&name)
        .publish_subscribe::<[u8]>()
        .user_header::<KpeFrameHeader>()
        .payload_alignment(align)
        .max_subscribers(s.max_subscribers)
        .subscriber_max_buffer_size(s.buffer_size)
        .open_or_create()
        .map_err(|source| ShmError::Service {
            service: s.service.clone(),
            source,
        })
}

/// An iceoryx2 node that leaves signals to us and logs only errors (unless `IOX2_LOG_LEVEL`
/// says otherwise).
pub fn create_node(name: &str) -> Result<Node<ipc::Service>, ShmError> {
    set_log_level_from_env_or(LogLevel::Error);
    let name: NodeName = name
        .try_into()
        .map_err(|_| ShmError::NodeName(name.to_string()))?;
    NodeBuilder::new()
        .name(&name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(ShmError::Node)
}

impl ShmPublisher {
    pub fn new(settings: &ShmSettings) -> Result<Self, ShmError> {
        let node = create_node(crate::config::NODE_NAME)?;
        // Services left by processes that died (kill -9, a crash) are reclaimed first.
        let cleaned = node.try_cleanup_dead_nodes();
        let service = open_service(&node, settings)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(INITIAL_SLICE_LEN)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(ShmError::Publisher)?;
        Ok(Self {
            node,
            publisher,
            _service: service,
            sequence: 0,
            last_cleanup: Instant::now(),
            counters: ShmCounters {
                dead_nodes_cleaned: cleaned.cleanups,
                ..ShmCounters::default()
            },
            last_problem: None,
        })
    }

    /// Encodes the pipeline's prepared frame into a loaned sample, lets `before_send` read
    /// it (to write the same frame as CDR, say), and sends it. When no sample can be had the
    /// frame is encoded into the pipeline's own blocks and `before_send` still runs, so no
    /// other output loses it.
    pub fn publish_prepared<F>(
        &mut self,
        pipeline: &mut Pipeline,
        before_send: F,
    ) -> Result<ShmOutcome, EncodeError>
    where
        F: FnOnce(&EncodedFrame, BlockView<'_>),
    {
        self.maybe_cleanup();
        let layout = FrameLayout::of(pipeline.frame());
        let header = layout.header(pipeline.frame(), self.sequence);
        let sample = match self.publisher.loan_slice_uninit(layout.total) {
            Ok(s) => s,
            Err(e) => {
                let problem = ShmProblem::Loan {
                    bytes: layout.total,
                    reason: format!("{e:?}"),
                };
                return self.without_sample(pipeline, before_send, problem);
            }
        };
        // SAFETY: the payload is shared memory mapped from a file: its bytes always hold
        // values (zeros, or an earlier sample's), so reading them as u8 is defined. `split`
        // then zeroes the padding and the encoders overwrite every block in full, so what is
        // sent is fully determined by the frame.
        let mut sample = unsafe { sample.assume_init() };
        *sample.user_header_mut() = header;
        let payload = sample.payload_mut();
        let (records, blocks) = match layout.split(payload) {
            Ok(v) => v,
            Err(e) => {
                // Only if the service's alignment were wrong; dropping the sample returns it.
                drop(sample);
                let problem = ShmProblem::Layout(e.to_string());
                return self.without_sample(pipeline, before_send, problem);
            }
        };
        write_records(pipeline.frame(), records);
        pipeline.encode_prepared(blocks)?;
        match layout.view(sample.payload()) {
            Ok((_, view)) => before_send(pipeline.frame(), view),
            Err(e) => self.last_problem = Some(ShmProblem::Layout(e.to_string())),
        }
        self.sequence += 1;
        match sample.send() {
            Ok(n) => {
                self.counters.frames_sent += 1;
                Ok(ShmOutcome::Sent(n))
            }
            Err(e) => {
                self.counters.send_failures += 1;
                self.last_problem = Some(ShmProblem::Send(format!("{e:?}")));
                Ok(ShmOutcome::Failed)
            }
        }
    }

    /// No usable sample: the frame is encoded into the pipeline's own blocks, so the other
    /// outputs still get it, and the failure is counted.
    fn without_sample<F>(
        &mut self,
        pipeline: &mut Pipeline,
        before_send: F,
        problem: ShmProblem,
    ) -> Result<ShmOutcome, EncodeError>
    where
        F: FnOnce(&EncodedFrame, BlockView<'_>),
    {
        self.counters.loan_failures += 1;
        self.last_problem = Some(problem);
        let frame = pipeline.encode_prepared_owned()?;
        before_send(frame, frame.blocks());
        Ok(ShmOutcome::Failed)
    }

    fn maybe_cleanup(&mut self) {
        if self.last_cleanup.elapsed() >= CLEANUP_PERIOD {
            self.last_cleanup = Instant::now();
            self.counters.dead_nodes_cleaned += self.node.try_cleanup_dead_nodes().cleanups;
        }
    }

    /// Frames sent so far (the next frame's `sequence`).
    pub fn sequence(&self) -> u64 {
        self.sequence
    }
}

impl InPlaceSink for ShmPublisher {
    fn encode_and_send(
        &mut self,
        pipeline: &mut Pipeline,
        send: &mut dyn FnMut(&EncodedFrame, BlockView<'_>),
    ) -> Result<(), EncodeError> {
        self.publish_prepared(pipeline, send).map(|_| ())
    }
}

impl Sink for ShmPublisher {
    fn name(&self) -> &'static str {
        "iceoryx2"
    }

    /// Consumers read the sample's blocks, not messages.
    fn wants_cdr(&self) -> bool {
        false
    }

    /// Never called: the frame was sent from `encode_and_send`.
    fn write(&mut self, _: &EncodedFrame, _: &BlockView<'_>, _: &[u8]) -> Result<(), OutputError> {
        Ok(())
    }

    fn in_place(&mut self) -> Option<&mut dyn InPlaceSink> {
        Some(self)
    }

    fn report(&self) -> SinkReport {
        let c = &self.counters;
        SinkReport {
            counters: vec![
                SinkCounter::new("frames_sent", "iceoryx2 frames sent", c.frames_sent),
                SinkCounter::new("loan_failures", "iceoryx2 loan failures", c.loan_failures),
                SinkCounter::new("send_failures", "iceoryx2 send failures", c.send_failures),
            ],
            warning: (c.loan_failures + c.send_failures > 0)
                .then_some("some frames did not reach shared memory"),
        }
    }

    fn problem(&self) -> Option<Problem> {
        self.last_problem.as_ref().map(|p| Problem::Output {
            output: "shared memory",
            reason: p.to_string(),
        })
    }

    fn summary_line(&self) -> Option<String> {
        let c = &self.counters;
        Some(format!(
            "iceoryx2: {} frames sent, {} loan failures, {} send failures",
            c.frames_sent, c.loan_failures, c.send_failures
        ))
    }
}
