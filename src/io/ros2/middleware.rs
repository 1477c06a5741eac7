//! The node's entities over either middleware ros2-client speaks: DDS (RustDDS) or Zenoh
//! (its rmw_zenoh-compatible backend). Which one is `RMW_IMPLEMENTATION`'s choice, as rcl
//! makes it, so the node, `record` and `replay --publish ros2` run one code path and only
//! these wrappers look at the backend. Streams are boxed once per entity, never per message.

use futures::StreamExt;
use futures::stream::LocalBoxStream;
use ros2_client::{MessageInfo, ReadResult, RmwRequestId, WriteResult, dds};
use serde::{Serialize, de::DeserializeOwned};

/// The ROS middleware of this process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rmw {
    Dds,
    Zenoh,
}

impl Rmw {
    /// `RMW_IMPLEMENTATION` as rcl reads it: `rmw_zenoh_cpp` is Zenoh, every other value (or
    /// none) one of the DDS RMWs, whose service layout `graph::service_mapping` picks.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Self {
        match var("RMW_IMPLEMENTATION").as_deref().map(str::trim) {
            Some("rmw_zenoh_cpp") => Rmw::Zenoh,
            _ => Rmw::Dds,
        }
    }

    pub fn chosen() -> Self {
        Self::from_env(|k| std::env::var(k).ok())
    }
}

/// A subscription on either middleware.
// Made once per run and never moved on the frame path: boxing would buy nothing.
#[allow(clippy::large_enum_variant)]
pub enum Subscription<M> {
    Dds(dds::Subscription<M>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Subscription<M>),
}

impl<M: DeserializeOwned + 'static> Subscription<M> {
    /// Every sample as it arrives, or why it could not be read (a Zenoh sample without
    /// rmw_zenoh's attachment, or with another type hash, is such an error).
    pub fn async_stream(&self) -> LocalBoxStream<'_, ReadResult<(M, MessageInfo)>> {
        match self {
            Self::Dds(s) => s.async_stream().boxed_local(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(s) => s.async_stream().boxed_local(),
        }
    }
}

/// A publisher on either middleware.
pub enum Publisher<M: Serialize> {
    Dds(dds::Publisher<M>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Publisher<M>),
}

impl<M: Serialize> Publisher<M> {
    pub fn publish(&self, m: M) -> WriteResult<(), M> {
        match self {
            Self::Dds(p) => p.publish(m),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(p) => p.publish(m),
        }
    }

    /// The DDS writer, for what only RustDDS counts (frames replaced unacknowledged).
    pub fn dds(&self) -> Option<&dds::Publisher<M>> {
        match self {
            Self::Dds(p) => Some(p),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(_) => None,
        }
    }
}

/// A service server on either middleware.
// Made once per run and never moved on the frame path: boxing would buy nothing.
#[allow(clippy::large_enum_variant)]
pub enum Server<Q: ros2_client::Message, R: ros2_client::Message> {
    Dds(dds::Server<Q, R>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Server<Q, R>),
}

impl<Q, R> Server<Q, R>
where
    Q: ros2_client::Message + Clone + 'static,
    R: ros2_client::Message + 'static,
{
    /// Every request in arrival order; one that does not decode is an `Err`.
    pub fn requests(&self) -> LocalBoxStream<'_, Result<(RmwRequestId, Q), String>> {
        match self {
            Self::Dds(s) => s
                .receive_request_stream()
                .map(|r| r.map_err(|e| e.to_string()))
                .boxed_local(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(s) => futures::stream::unfold(s, |s| async move {
                Some((
                    s.async_receive_request().await.map_err(|e| e.to_string()),
                    s,
                ))
            })
            .boxed_local(),
        }
    }

    pub fn send_response(&self, id: RmwRequestId, r: R) -> Result<(), String> {
        match self {
            Self::Dds(s) => s.send_response(id, r).map_err(|e| e.to_string()),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(s) => s.send_response(id, r).map_err(|e| e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Rmw;

    #[test]
    fn rmw_zenoh_cpp_alone_selects_zenoh() {
        let env = |v: &'static str| move |_: &str| Some(v.to_string());
        assert_eq!(Rmw::from_env(env("rmw_zenoh_cpp")), Rmw::Zenoh);
        assert_eq!(Rmw::from_env(env(" rmw_zenoh_cpp ")), Rmw::Zenoh);
        assert_eq!(Rmw::from_env(env("rmw_cyclonedds_cpp")), Rmw::Dds);
        assert_eq!(Rmw::from_env(env("rmw_fastrtps_cpp")), Rmw::Dds);
        assert_eq!(Rmw::from_env(|_| None), Rmw::Dds);
    }
}
