//! `kpe_node demo`: placeholder replaced below.
use std::path::Path;

use super::CmdResult;

pub fn run(_out: &Path) -> CmdResult {
    Ok(())
}
