//! `kpe_node`: the command line. Parses, dispatches, and turns failures into one line on
//! stderr and SPEC §5's exit codes (0 ok, 1 runtime failure, 2 bad command line or parameters).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use kpe_node::commands::{self, Failure};
use kpe_node::config::{self, RosArgs};

#[derive(Parser)]
#[command(
    name = "kpe_node",
    version,
    about = "Intrinsics-aware positional encodings (KPE) of image crops, for ROS 2"
)]
struct Cli {
    /// ROS 2 parameter file (also accepted inside --ros-args).
    #[arg(long = "params-file", global = true, value_name = "FILE")]
    params_file: Vec<PathBuf>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Encode boxes of one calibration and print JSON.
    Encode {
        /// Calibration YAML (camera_calibration_parsers format).
        #[arg(long, value_name = "CALIB.yaml")]
        camera_info: PathBuf,
        /// A box as X0,Y0,X1,Y1 in published-image pixels; repeat for more.
        #[arg(
            long = "box",
            value_name = "X0,Y0,X1,Y1",
            required = true,
            allow_hyphen_values = true
        )]
        boxes: Vec<String>,
    },
    /// Measure encoder throughput against memcpy.
    Bench {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn run(argv: Vec<String>) -> Result<(), Failure> {
    let (rest, ros): (Vec<String>, RosArgs) =
        config::split_ros_args(&argv).map_err(Failure::usage)?;
    let cli = match Cli::try_parse_from(std::iter::once("kpe_node".to_string()).chain(rest)) {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version itself and exits 0 for them, 2 for errors.
            e.exit();
        }
    };
    let params = || config::resolve_parameters(&ros, &cli.params_file).map_err(Failure::usage);
    match &cli.command {
        Some(Command::Encode { camera_info, boxes }) => {
            let p = params()?;
            let boxes = boxes
                .iter()
                .map(|b| commands::encode::parse_box(b))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| Failure::Usage(anyhow::anyhow!(e)))?;
            commands::encode::run(camera_info, &boxes, &p)
        }
        Some(Command::Bench { json }) => commands::bench::run(*json),
        None => Err(Failure::Usage(anyhow::anyhow!(
            "the ROS 2 node (kpe_node run) is not part of this build yet; see kpe_node --help"
        ))),
    }
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    match run(argv) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(e)) => {
            eprintln!("kpe_node: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(e)) => {
            eprintln!("kpe_node: {e:#}");
            ExitCode::from(1)
        }
    }
}
