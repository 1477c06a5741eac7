//! `Outputs`: the sinks of a run (built by `wiring` from the parameters), and the one loop
//! every front end uses to send each ready frame to all of them.
//!
//! A frame is encoded once: into the in-place sink's memory when there is one (the shared
//! memory sample; the other sinks then read that sample itself), else into the pipeline's
//! own blocks; and it is written once as CDR, when some sink takes messages.

#[cfg(feature = "mcap")]
use super::sink::InputMessage;
pub use super::sink::OutputError;
use super::sink::{Sink, SinkReport};
use crate::pipeline::{BlockView, EncodedFrame, Pipeline, Problem};

/// Every output of a run; `Outputs::default()` has none.
#[derive(Default)]
pub struct Outputs {
    sinks: Vec<Box<dyn Sink>>,
    cdr: Vec<u8>,
}

impl Outputs {
    pub fn push(&mut self, sink: Box<dyn Sink>) {
        self.sinks.push(sink);
    }

    /// Whether an output of this name is in the run.
    pub fn has(&self, name: &str) -> bool {
        self.sinks.iter().any(|s| s.name() == name)
    }

    /// Encodes every frame the pipeline has ready, sends it to each output, and calls `each`
    /// with it. A frame that fails to encode is counted by the pipeline and skipped; the
    /// first write error stops. Returns the frames emitted.
    pub fn emit(
        &mut self,
        pipeline: &mut Pipeline,
        mut each: impl FnMut(&EncodedFrame),
    ) -> Result<u64, OutputError> {
        let Outputs { sinks, cdr } = self;
        let wants_cdr = sinks.iter().any(|s| s.wants_cdr());
        let in_place = sinks.iter_mut().position(|s| s.in_place().is_some());
        let mut emitted = 0;
        while pipeline.prepare_next().is_some() {
            let mut written = Ok(());
            let (before, rest) = sinks.split_at_mut(in_place.unwrap_or(0));
            let (own, after) = match in_place {
                Some(_) => match rest.split_first_mut() {
                    Some((own, after)) => (Some(own), after),
                    None => (None, rest),
                },
                None => (None, rest),
            };
            let mut send = |frame: &EncodedFrame, view: BlockView<'_>| {
                if wants_cdr {
                    frame.write_cdr_with(view, cdr);
                }
                written = before
                    .iter_mut()
                    .chain(after.iter_mut())
                    .try_for_each(|s| s.write(frame, &view, cdr));
                each(frame);
            };
            let encoded = match own.and_then(|s| s.in_place()) {
                Some(sink) => sink.encode_and_send(pipeline, &mut send).is_ok(),
                None => encode_owned(pipeline, &mut send),
            };
            written?;
            emitted += u64::from(encoded);
        }
        Ok(emitted)
    }

    /// An input message of a replayed log, to every sink that passes inputs on.
    #[cfg(feature = "mcap")]
    pub fn pass_input(&mut self, message: &InputMessage<'_>) -> Result<(), OutputError> {
        self.sinks
            .iter_mut()
            .try_for_each(|s| s.pass_input(message))
    }

    /// A tick of the replayed log's clock.
    pub fn clock_tick(&mut self, ns: u64) {
        self.sinks.iter_mut().for_each(|s| s.clock_tick(ns));
    }

    /// The end of one pass of `replay --loop`.
    pub fn end_pass(&mut self) -> Result<(), OutputError> {
        self.sinks.iter_mut().try_for_each(|s| s.end_pass())
    }

    /// The last problem of an output, if any.
    pub fn problem(&self) -> Option<Problem> {
        self.sinks.iter().find_map(|s| s.problem())
    }

    /// Each output's name and report, in the order they were added.
    pub fn reports(&self) -> Vec<(&'static str, SinkReport)> {
        self.sinks.iter().map(|s| (s.name(), s.report())).collect()
    }

    /// The counter `counter` of the output `sink` (0 when either is absent).
    pub fn counter(&self, sink: &str, counter: &str) -> u64 {
        self.sinks
            .iter()
            .filter(|s| s.name() == sink)
            .flat_map(|s| s.report().counters)
            .find(|c| c.name == counter)
            .map_or(0, |c| c.value)
    }

    /// The lines a summary prints for the outputs.
    pub fn summary_lines(&self) -> Vec<String> {
        self.sinks.iter().filter_map(|s| s.summary_line()).collect()
    }

    /// Finishes every output (a file writes its summary); the first error is returned, after
    /// all have been finished.
    pub fn finish(self) -> Result<(), OutputError> {
        let mut first = Ok(());
        for sink in self.sinks {
            let done = sink.finish();
            if first.is_ok() {
                first = done;
            }
        }
        first
    }
}

/// Encodes the prepared frame into the pipeline's own blocks and sends it.
fn encode_owned(
    pipeline: &mut Pipeline,
    send: &mut impl FnMut(&EncodedFrame, BlockView<'_>),
) -> bool {
    match pipeline.encode_prepared_owned() {
        Ok(frame) => {
            send(frame, frame.blocks());
            true
        }
        Err(_) => false,
    }
}
