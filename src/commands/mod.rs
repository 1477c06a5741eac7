//! The subcommands behind `main`: each takes parsed arguments and does one job.

pub mod bench;
pub mod demo;
pub mod encode;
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
