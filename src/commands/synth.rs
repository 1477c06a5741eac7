//! `kpe_node synth`: write a synthetic log.

use std::collections::BTreeMap;
use std::path::Path;

use super::CmdResult;
use crate::io::mcap::{QosProfile, Ros2McapWriter, WriterError};
use crate::synth::{SynthLog, SynthOptions};

/// Writes the synthetic log of `o` to `out`; returns the number of messages.
pub fn write_synth(o: &SynthOptions, out: &Path) -> anyhow::Result<u64> {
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
    w.finish().map_err(|e: WriterError| anyhow::anyhow!(e))?;
    Ok(n)
}

pub fn run(o: &SynthOptions, out: &Path) -> CmdResult {
    let n = write_synth(o, out)?;
    println!(
        "wrote {n} messages ({} frames, camera {:?}) to {}",
        o.frames,
        o.camera,
        out.display()
    );
    Ok(())
}
