//! `Sink`: what one output does with the frames of a run. Every transport (an MCAP file,
//! ROS 2, shared memory, and whatever comes next) implements it in its own module, and
//! `wiring` puts the ones the parameters ask for into a run's `Outputs`; nothing else names
//! a transport. Sinks report counters and problems as plain values, so diagnostics and the
//! exit lines need no transport types either.

use thiserror::Error;

#[cfg(feature = "mcap")]
use crate::io::mcap::WriterError;
use crate::pipeline::{BlockView, EncodeError, EncodedFrame, Pipeline, Problem};

/// Why a frame could not be written (a full disk, say): this ends the run.
#[derive(Debug, Error)]
pub enum OutputError {
    #[cfg(feature = "mcap")]
    #[error(transparent)]
    Mcap(#[from] WriterError),
}

/// One counter of a sink: its name for programs (`published`), the label diagnostics show
/// (`ros2 frames published`), and its value.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SinkCounter {
    pub name: &'static str,
    pub label: &'static str,
    pub value: u64,
}

impl SinkCounter {
    pub fn new(name: &'static str, label: &'static str, value: u64) -> Self {
        Self { name, label, value }
    }
}

/// What a sink says of itself for diagnostics and summaries.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct SinkReport {
    pub counters: Vec<SinkCounter>,
    /// Set when frames did not reach this output: diagnostics' WARN message.
    pub warning: Option<&'static str>,
}

/// A sink that encodes frames straight into memory of its own (a loaned shared-memory
/// sample), so that the frame is encoded once and the other sinks read that same memory.
pub trait InPlaceSink {
    /// Encodes the pipeline's prepared frame into its own memory (or, when it has none to
    /// give, into the pipeline's blocks), calls `send` with it, then sends it itself.
    fn encode_and_send(
        &mut self,
        pipeline: &mut Pipeline,
        send: &mut dyn FnMut(&EncodedFrame, BlockView<'_>),
    ) -> Result<(), EncodeError>;
}

/// An input message as a log holds it, for sinks that pass inputs on (a file's passthrough,
/// `replay --publish-inputs`).
#[cfg(feature = "mcap")]
pub type InputMessage<'a> = mcap::Message<'a>;

pub trait Sink {
    /// The output's name in summaries (`mcap`, `ros2`, `iceoryx2`).
    fn name(&self) -> &'static str;

    /// Whether `write` reads the frame's CDR (none of the sinks wanting it, it is not made).
    fn wants_cdr(&self) -> bool {
        true
    }

    /// One frame: its blocks and, when some sink wants it, its CDR (encapsulation included).
    fn write(
        &mut self,
        frame: &EncodedFrame,
        view: &BlockView<'_>,
        cdr: &[u8],
    ) -> Result<(), OutputError>;

    /// The in-place side of this sink, if it is one (at most one per run).
    fn in_place(&mut self) -> Option<&mut dyn InPlaceSink> {
        None
    }

    /// An input message of a replayed log, in log order, before the frames it completes.
    #[cfg(feature = "mcap")]
    fn pass_input(&mut self, _message: &InputMessage<'_>) -> Result<(), OutputError> {
        Ok(())
    }

    /// A tick of the replayed log's clock at log time `ns` (`replay --clock`).
    fn clock_tick(&mut self, _ns: u64) {}

    /// The end of one pass of `replay --loop`; a file closes here (it holds one pass).
    fn end_pass(&mut self) -> Result<(), OutputError> {
        Ok(())
    }

    fn report(&self) -> SinkReport;

    /// The last thing that went wrong with this output, if anything did.
    fn problem(&self) -> Option<Problem> {
        None
    }

    /// The line a summary prints for this output (`None`: nothing to say).
    fn summary_line(&self) -> Option<String> {
        None
    }

    /// The end of the run: a file writes its summary, a publisher drains.
    fn finish(self: Box<Self>) -> Result<(), OutputError> {
        Ok(())
    }
}
