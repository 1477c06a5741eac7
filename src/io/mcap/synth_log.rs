//! A synthetic log (`crate::synth`) written as an MCAP file, for `synth`, `demo` and the
//! benches.

use std::collections::BTreeMap;
use std::path::Path;

use thiserror::Error;

use super::{QosProfile, Ros2McapWriter, WriterError};
use crate::synth::{SynthError, SynthLog, SynthOptions};

#[derive(Debug, Error)]
pub enum SynthLogError {
    #[error(transparent)]
    Writer(#[from] WriterError),
    #[error("synthetic message: {0}")]
    Message(#[from] SynthError),
}

/// Writes the synthetic log of `o` to `out`; returns the number of messages.
pub fn write_synth_log(o: &SynthOptions, out: &Path) -> Result<u64, SynthLogError> {
    let mut w = Ros2McapWriter::create(out)?;
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    let mut log = SynthLog::new(o.clone());
    let mut n = 0;
    while let Some(frame) = log.next_frame() {
        for m in frame? {
            let id = match channels.get(&m.topic) {
                Some(id) => *id,
                None => {
                    let id = w.add_channel(&m.topic, m.type_name, QosProfile::SENSOR_DATA)?;
                    channels.insert(m.topic.clone(), id);
                    id
                }
            };
            w.write(id, m.log_time, m.log_time, &m.data)?;
            n += 1;
        }
    }
    w.finish()?;
    Ok(n)
}
