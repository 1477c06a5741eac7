//! Emitting ready frames: each is encoded once, into shared memory when that output is on
//! (every other output then reads the sample itself), else into the pipeline's own blocks,
//! and written once as CDR for the outputs that take messages.

use crate::io::iceoryx2::ShmPublisher;
use crate::pipeline::{BlockView, EncodedFrame, Pipeline};

/// Encodes every frame the pipeline has ready and hands each, with its CDR
/// (`kpe_msgs/msg/RoiEncodingArray`, encapsulation header included), to `write`. A frame that
/// fails to encode is counted by the pipeline and skipped; `write`'s first error stops.
pub fn emit_ready<E>(
    pipeline: &mut Pipeline,
    mut shm: Option<&mut ShmPublisher>,
    cdr: &mut Vec<u8>,
    mut write: impl FnMut(&EncodedFrame, &[u8]) -> Result<(), E>,
) -> Result<u64, E> {
    let mut emitted = 0;
    while pipeline.prepare_next().is_some() {
        let mut written: Result<(), E> = Ok(());
        let mut record = |frame: &EncodedFrame, view: BlockView<'_>| {
            frame.write_cdr_with(view, cdr);
            written = write(frame, cdr);
        };
        let encoded = match shm.as_deref_mut() {
            Some(p) => p.publish_prepared(pipeline, &mut record).is_ok(),
            None => match pipeline.encode_prepared_owned() {
                Ok(frame) => {
                    record(frame, frame.blocks());
                    true
                }
                Err(_) => false,
            },
        };
        written?;
        emitted += u64::from(encoded);
    }
    Ok(emitted)
}
