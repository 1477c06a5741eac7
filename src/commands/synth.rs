//! `kpe_node synth`: write a synthetic log.

use std::path::Path;

use super::CmdResult;
use crate::io::mcap::write_synth_log;
use crate::synth::SynthOptions;

/// Writes the synthetic log of `o` to `out`; returns the number of messages.
pub fn write_synth(o: &SynthOptions, out: &Path) -> anyhow::Result<u64> {
    Ok(write_synth_log(o, out)?)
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
