//! The subcommands behind `main`: each takes parsed arguments and does one job.

// `replay` and `synth` need only the MCAP adapter (the Python package's `replay` uses them);
// the rest are the binary's.
#[cfg(all(feature = "ros2", feature = "iceoryx2"))]
pub mod bench;
#[cfg(all(feature = "ros2", feature = "iceoryx2"))]
pub mod demo;
#[cfg(all(feature = "ros2", feature = "iceoryx2"))]
pub mod encode;
#[cfg(all(feature = "ros2", feature = "iceoryx2"))]
pub mod inspect;
pub mod replay;
pub mod synth;

/// How a command failed, which decides the exit code (SPEC §5).
#[derive(Debug)]
pub enum Failure {
    /// Bad command line or parameters: exit 2.
    Usage(anyhow::Error),
    /// Anything else: exit 1.
    Runtime(anyhow::Error),
}

impl Failure {
    pub fn usage(e: impl Into<anyhow::Error>) -> Self {
        Failure::Usage(e.into())
    }
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Runtime(e.into())
    }
}

pub type CmdResult = Result<(), Failure>;
