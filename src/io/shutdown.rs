//! `Shutdown`: the one way every front end learns that it should stop: SIGINT or SIGTERM,
//! or a request from inside (a lifecycle `shutdown` transition). The node, `record`, the
//! relay and `replay --loop` all hold one; synchronous loops ask `is_requested`, async ones
//! select on `requested`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Cheap to clone: clones share the request.
pub struct Shutdown {
    shared: Arc<Shared>,
    /// The signal streams of this handle, made at its first `requested` (inside the runtime).
    #[cfg(feature = "ros2")]
    streams: Option<(tokio::signal::unix::Signal, tokio::signal::unix::Signal)>,
}

struct Shared {
    /// Set by the signal handlers (from the moment `on_signals` returns) and by `request`.
    flag: Arc<AtomicBool>,
    #[cfg(feature = "ros2")]
    notify: tokio::sync::Notify,
}

impl Clone for Shutdown {
    fn clone(&self) -> Self {
        Self {
            shared: self.shared.clone(),
            #[cfg(feature = "ros2")]
            streams: None,
        }
    }
}

impl std::fmt::Debug for Shutdown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shutdown")
            .field("requested", &self.is_requested())
            .finish()
    }
}

impl Shutdown {
    /// Catches SIGINT and SIGTERM from now on (instead of ending the process).
    pub fn on_signals() -> std::io::Result<Self> {
        let flag = Arc::new(AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, flag.clone())?;
        }
        Ok(Self {
            shared: Arc::new(Shared {
                flag,
                #[cfg(feature = "ros2")]
                notify: tokio::sync::Notify::new(),
            }),
            #[cfg(feature = "ros2")]
            streams: None,
        })
    }

    /// Whether a signal came or a stop was requested.
    pub fn is_requested(&self) -> bool {
        self.shared.flag.load(Ordering::SeqCst)
    }

    /// Asks every holder to stop, as a signal would.
    pub fn request(&self) {
        self.shared.flag.store(true, Ordering::SeqCst);
        #[cfg(feature = "ros2")]
        self.shared.notify.notify_one();
    }

    /// Resolves once a stop is requested (cancel-safe: use it in `select!`). Must be polled
    /// inside a tokio runtime.
    #[cfg(feature = "ros2")]
    pub async fn requested(&mut self) -> std::io::Result<()> {
        use tokio::signal::unix::{SignalKind, signal};
        if self.streams.is_none() {
            self.streams = Some((
                signal(SignalKind::interrupt())?,
                signal(SignalKind::terminate())?,
            ));
        }
        // After the streams exist, so a signal is either in the flag or in a stream.
        if self.is_requested() {
            return Ok(());
        }
        let notified = self.shared.notify.notified();
        let Some((interrupt, terminate)) = self.streams.as_mut() else {
            return Ok(());
        };
        tokio::select! {
            _ = interrupt.recv() => {},
            _ = terminate.recv() => {},
            _ = notified => {},
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_reaches_every_clone() {
        let a = Shutdown::on_signals().expect("signal handlers");
        let b = a.clone();
        assert!(!b.is_requested());
        a.request();
        assert!(b.is_requested());
    }

    #[cfg(feature = "ros2")]
    #[test]
    fn a_request_wakes_an_async_waiter() {
        let a = Shutdown::on_signals().expect("signal handlers");
        let mut b = a.clone();
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime");
        runtime.block_on(async move {
            let waiter = async { b.requested().await.expect("streams") };
            let requester = async { a.request() };
            tokio::join!(waiter, requester);
        });
    }
}
