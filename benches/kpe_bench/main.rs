//! `kpe_bench`: the developers' benchmarks that are not part of the product — replay against
//! reading alone and against Python, shared-memory latency against raw iceoryx2, the soak,
//! and the latency benchmark's relay. Run from the source tree (`cargo run --release --bin
//! kpe_bench -- ...`); the scripts in `benches/` drive it.

mod relay;
mod replay;
mod shm;
mod soak;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use kpe_node::config::split_ros_args;

#[derive(Parser)]
#[command(name = "kpe_bench", about = "kpe_node's developer benchmarks")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Replay 3000 frames x 30 boxes against reading alone and against Python.
    Replay {
        #[arg(long)]
        json: bool,
    },
    /// Shared-memory latency (frame assembled -> subscriber holds it) against raw iceoryx2 of
    /// the same payload sizes.
    Shm {
        #[arg(long)]
        json: bool,
    },
    /// This many synthetic frames through the pipeline, resident memory sampled.
    Soak {
        frames: u32,
        #[arg(long)]
        json: bool,
    },
    /// Latency baseline: republish detections from one topic to another as a canned encoding.
    Relay {
        #[arg(long, default_value = "/detections")]
        from: String,
        #[arg(long, default_value = "/relay/detections")]
        to: String,
        /// ROIs in each reply (the node's reply has one per box).
        #[arg(long, default_value_t = 20)]
        rois: usize,
        /// A dense block of H x W (16 channels, L = 4) in each ROI of the reply.
        #[arg(long, num_args = 2, value_names = ["H", "W"])]
        dense: Option<Vec<u32>>,
    },
}

fn run(argv: Vec<String>) -> anyhow::Result<()> {
    let (rest, ros) = split_ros_args(&argv)?;
    let cli = Cli::try_parse_from(std::iter::once("kpe_bench".to_string()).chain(rest))
        .unwrap_or_else(|e| e.exit());
    match cli.command {
        Command::Replay { json } => replay::run(json),
        Command::Shm { json } => shm::run(json),
        Command::Soak { frames, json } => soak::run(frames, json),
        Command::Relay {
            from,
            to,
            rois,
            dense,
        } => {
            let dense = match dense.as_deref() {
                Some([h, w]) => (*h, *w),
                _ => (0, 0),
            };
            let reply = relay::Reply { rois, dense };
            Ok(relay::run(&from, &to, &reply, &ros)?)
        }
    }
}

fn main() -> ExitCode {
    match run(std::env::args().skip(1).collect()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kpe_bench: {e:#}");
            ExitCode::FAILURE
        }
    }
}
