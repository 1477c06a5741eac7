//! The one way every ROS 2 front end (node, record, replay's publisher, the relay) runs:
//! a single-threaded tokio runtime; they stop through the one `Shutdown` (`io::shutdown`).

use std::future::Future;

pub use crate::io::shutdown::Shutdown;

/// Runs `f` to completion on a current-thread runtime: every front end's state lives on
/// this one thread, so the pipeline needs no lock.
pub fn block_on<T, E: From<std::io::Error>>(f: impl Future<Output = Result<T, E>>) -> Result<T, E> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(f)
}
