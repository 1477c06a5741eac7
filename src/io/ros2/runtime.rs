//! The one way every ROS 2 front end (node, record, replay's publisher, the relay) runs:
//! a single-threaded tokio runtime; they stop through the one `Shutdown` (`io::shutdown`).

use std::future::Future;

use super::middleware::Rmw;
pub use crate::io::shutdown::Shutdown;

/// Runs `f` to completion on this thread: every front end's state lives on it, so the
/// pipeline needs no lock. On Zenoh the runtime has one idle worker besides, because Zenoh's
/// blocking calls refuse a current-thread runtime; `f` itself still runs here alone.
pub fn block_on<T, E: From<std::io::Error>>(f: impl Future<Output = Result<T, E>>) -> Result<T, E> {
    let runtime = match Rmw::chosen() {
        Rmw::Dds => tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?,
        Rmw::Zenoh => tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()?,
    };
    runtime.block_on(f)
}
