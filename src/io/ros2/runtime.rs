//! The one way every ROS 2 front end (node, record, replay's publisher, the relay) runs:
//! a single-threaded tokio runtime, and SIGINT/SIGTERM as a stream the main loop selects on.

use std::future::Future;

use tokio::signal::unix::{Signal, SignalKind, signal};

/// Runs `f` to completion on a current-thread runtime: every front end's state lives on
/// this one thread, so the pipeline needs no lock.
pub fn block_on<T, E: From<std::io::Error>>(f: impl Future<Output = Result<T, E>>) -> Result<T, E> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(f)
}

/// SIGINT and SIGTERM, caught from creation on (a signal between two polls is not lost).
pub struct Shutdown {
    interrupt: Signal,
    terminate: Signal,
}

impl Shutdown {
    /// Must be called inside the runtime.
    pub fn new() -> std::io::Result<Self> {
        Ok(Self {
            interrupt: signal(SignalKind::interrupt())?,
            terminate: signal(SignalKind::terminate())?,
        })
    }

    /// Resolves at the first SIGINT or SIGTERM (cancel-safe: use it in `select!`).
    pub async fn requested(&mut self) {
        tokio::select! {
            _ = self.interrupt.recv() => {},
            _ = self.terminate.recv() => {},
        }
    }
}
