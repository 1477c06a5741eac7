//! `kpe_node`: the command line. Parses, dispatches, and turns failures into one line on
//! stderr and SPEC §5's exit codes (0 ok, 1 runtime failure, 2 bad command line or parameters).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use kpe_node::commands::{self, Failure};
use kpe_node::config::{self, RosArgs};
use kpe_node::io::shutdown::Shutdown;
use kpe_node::io::wiring::Transports;
use kpe_node::pipeline::compressed::Codec;
use kpe_node::synth::{SynthCamera, SynthOptions};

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
    /// Replay an MCAP file or rosbag2 folder through the encoder into a new MCAP file.
    Replay(ReplayArgs),
    /// Write a synthetic log: a camera, moving boxes, optional images.
    Synth(SynthArgs),
    /// Synthesize a log, replay it, print the summary and draw the encoding field.
    Demo {
        /// Where demo.mcap and encoding.png go.
        #[arg(long, default_value = "kpe_demo")]
        out: PathBuf,
        /// Camera frames as sensor_msgs/CompressedImage (jpeg or png), decoded for crops as
        /// `image_transport: compressed` does.
        #[arg(long, value_name = "jpeg|png", value_parser = parse_codec)]
        compressed: Option<Codec>,
    },
    /// Channels, counts, rates and a decoded encoding of an MCAP file.
    Inspect { file: PathBuf },
    /// Run the ROS 2 node.
    Run {
        /// A managed node (REP-2002): starts unconfigured, driven by ~/change_state.
        #[arg(long)]
        lifecycle: bool,
    },
    /// Record topics from the ROS 2 graph into an MCAP file (rosbag2-compatible).
    Record {
        #[arg(long)]
        out: PathBuf,
        /// Topics to record (default: the three inputs and the output).
        #[arg(long, num_args = 1..)]
        topics: Vec<String>,
        /// Stop after this many seconds (default: at SIGINT/SIGTERM).
        #[arg(long)]
        duration: Option<f64>,
        #[command(flatten)]
        compression: CompressionArgs,
    },
    /// Measure encoder throughput against memcpy, in the same run.
    Bench {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// MCAP chunk compression of an output file, as rosbag2's storage options allow.
#[derive(clap::Args, Clone, Copy)]
struct CompressionArgs {
    /// Chunk compression of the output file.
    #[arg(long, value_enum, default_value_t = CompressionArg::Zstd)]
    compression: CompressionArg,
    /// Compression level: zstd 1..=22, lz4 1..=16; 0 (the default) is rosbag2's (zstd 1).
    #[arg(long, default_value_t = 0)]
    compression_level: u32,
    /// Threads compressing full chunks (replay; record compresses as it writes). The file is
    /// the same bytes for any number; 0 compresses on the writing thread. Default: one per
    /// core, at most 4.
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=64))]
    compression_workers: Option<u16>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum CompressionArg {
    Zstd,
    Lz4,
    None,
}

impl CompressionArgs {
    fn writer_options(self) -> Result<kpe_node::io::mcap::WriterOptions, Failure> {
        use kpe_node::io::mcap::{ChunkCompression, WriterOptions};
        let (compression, max) = match self.compression {
            CompressionArg::Zstd => (ChunkCompression::Zstd, 22),
            CompressionArg::Lz4 => (ChunkCompression::Lz4, 16),
            CompressionArg::None => (ChunkCompression::None, 0),
        };
        if self.compression_level > max {
            return Err(usage(&match max {
                0 => "--compression-level needs --compression zstd or lz4".to_string(),
                _ => format!("--compression-level must be 0..={max} for this compression"),
            }));
        }
        Ok(WriterOptions {
            compression,
            level: self.compression_level,
            chunk_size: None,
            workers: self
                .compression_workers
                .map_or_else(kpe_node::io::mcap::default_workers, usize::from),
        })
    }
}

#[derive(clap::Args)]
struct ReplayArgs {
    /// Input: an .mcap file or a rosbag2 folder (metadata.yaml + .mcap); several inputs are
    /// replayed one output each into the folder --out names.
    #[arg(required = true, num_args = 1..)]
    input: Vec<PathBuf>,
    /// Output .mcap file (a folder with several inputs).
    #[arg(long)]
    out: PathBuf,
    /// With several inputs: how many replay at once (each output the same bytes as alone).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Where to publish what is computed besides the output file: a list of ros2 and
    /// iceoryx2 (`--publish ros2,iceoryx2`; `both` and `none` are aliases).
    #[arg(long, default_value = "none", value_parser = Transports::parse)]
    publish: Transports,
    /// Pace playback by log time at this rate (1.0 = real time).
    #[arg(long, conflicts_with = "fast")]
    rate: Option<f64>,
    /// As fast as possible (the default).
    #[arg(long)]
    fast: bool,
    /// Wait this many seconds before the first message.
    #[arg(long, default_value_t = 0.0)]
    delay: f64,
    /// Write only the encodings, not the input messages.
    #[arg(long)]
    no_passthrough: bool,
    /// With --publish ros2|both: publish the input messages too, as `ros2 bag play` does.
    #[arg(long)]
    publish_inputs: bool,
    /// Start this many seconds into the log (as `ros2 bag play --start-offset`).
    #[arg(long, default_value_t = 0.0)]
    start_offset: f64,
    /// Play only these topics (the log's names; as `ros2 bag play --topics`).
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
    /// Play again from the start until SIGINT/SIGTERM (needs --publish); the output file
    /// holds the first pass.
    #[arg(long = "loop")]
    looping: bool,
    /// With --publish ros2|both: publish /clock at log time, HZ times a second (default 40).
    #[arg(long, num_args = 0..=1, default_missing_value = "40", value_name = "HZ")]
    clock: Option<f64>,
    #[command(flatten)]
    compression: CompressionArgs,
}

#[derive(clap::Args)]
struct SynthArgs {
    #[arg(long)]
    out: PathBuf,
    #[arg(long, value_enum, default_value_t = SynthCamera::Kitti)]
    camera: SynthCamera,
    #[arg(long, default_value_t = 100)]
    frames: u32,
    /// Boxes per frame.
    #[arg(long, default_value_t = 12)]
    boxes: u32,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Also write rgb8 images.
    #[arg(long)]
    images: bool,
    /// Write the images as sensor_msgs/CompressedImage on <topics.image>/compressed
    /// (with --images): jpeg (quality 90, 4:2:0) or png.
    #[arg(long, value_name = "jpeg|png", value_parser = parse_codec)]
    compressed: Option<Codec>,
}

fn parse_codec(s: &str) -> Result<Codec, String> {
    match s {
        "jpeg" | "jpg" => Ok(Codec::Jpeg),
        "png" => Ok(Codec::Png),
        other => Err(format!("{other:?} is not jpeg or png")),
    }
}

fn usage(message: &str) -> Failure {
    Failure::Usage(anyhow::anyhow!("{message}"))
}

fn replay(cli: &Cli, ros: &RosArgs, args: &ReplayArgs) -> Result<(), Failure> {
    let base = config::Parameters::replay_defaults();
    let p = config::resolve_parameters_over(base, ros, &cli.params_file).map_err(Failure::usage)?;
    let ReplayArgs {
        input,
        out,
        publish,
        rate,
        delay,
        no_passthrough,
        publish_inputs,
        compression,
        start_offset,
        topics,
        clock,
        looping,
        jobs,
        ..
    } = args;
    if *jobs == 0 {
        return Err(usage("--jobs takes a number of at least 1"));
    }
    if *looping && !publish.any() {
        return Err(usage("--loop needs --publish ros2, iceoryx2 or both"));
    }
    if clock.is_some() && !publish.ros2 {
        return Err(usage("--clock needs --publish ros2 or both"));
    }
    if clock.is_some_and(|hz| !(hz.is_finite() && hz > 0.0 && hz <= 10_000.0)) {
        return Err(usage(
            "--clock takes a rate in Hz, above 0 and at most 10000",
        ));
    }
    if !(start_offset.is_finite() && *start_offset >= 0.0 && *start_offset < 1e9) {
        return Err(usage(
            "--start-offset must be a non-negative number of seconds",
        ));
    }
    if *publish_inputs && !publish.ros2 {
        return Err(usage("--publish-inputs needs --publish ros2 or both"));
    }
    if rate.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
        return Err(usage("--rate must be a positive number"));
    }
    if !(delay.is_finite() && *delay >= 0.0 && *delay < 1e6) {
        return Err(usage("--delay must be a non-negative number of seconds"));
    }
    let opts = commands::replay::ReplayOptions {
        rate: *rate,
        delay: std::time::Duration::from_secs_f64(*delay),
        passthrough: !no_passthrough,
        progress: true,
        publish: *publish,
        publish_inputs: *publish_inputs,
        output: compression.writer_options()?,
        start_offset: std::time::Duration::from_secs_f64(*start_offset),
        topics: topics.clone(),
        clock_hz: *clock,
        loop_until: match looping {
            true => Some(
                Shutdown::on_signals()
                    .map_err(|e| Failure::Runtime(anyhow::anyhow!("signal handler: {e}")))?,
            ),
            false => None,
        },
    };
    match &input[..] {
        [one] => commands::replay::run(one, out, &p, ros, &opts),
        many if publish.any() => Err(usage(&format!(
            "--publish takes one input, not {}: their topics would mix",
            many.len()
        ))),
        many => commands::replay::run_many(many, out, &p, ros, &opts, *jobs),
    }
}

fn record(
    cli: &Cli,
    ros: &RosArgs,
    out: &std::path::Path,
    topics: &[String],
    duration: Option<f64>,
    compression: CompressionArgs,
) -> Result<(), Failure> {
    let p = config::resolve_parameters(ros, &cli.params_file).map_err(Failure::usage)?;
    if duration.is_some_and(|d| !(d.is_finite() && d > 0.0 && d < 1e9)) {
        return Err(usage("--duration must be a positive number of seconds"));
    }
    let opts = kpe_node::io::ros2::record::RecordOptions {
        topics: topics.to_vec(),
        duration: duration.map(std::time::Duration::from_secs_f64),
        output: compression.writer_options()?,
    };
    let s = kpe_node::io::ros2::record::record(out, &p, ros, &opts)?;
    let per: Vec<String> = s
        .per_topic
        .iter()
        .map(|(t, n)| format!("{t} {n}"))
        .collect();
    println!(
        "recorded {} messages to {} ({}); {} undecodable",
        s.messages,
        out.display(),
        per.join(", "),
        s.undecodable
    );
    Ok(())
}

fn synth(cli: &Cli, ros: &RosArgs, args: &SynthArgs) -> Result<(), Failure> {
    let p = config::resolve_parameters(ros, &cli.params_file).map_err(Failure::usage)?;
    let o = SynthOptions {
        camera: args.camera,
        frames: args.frames,
        boxes: args.boxes,
        seed: args.seed,
        images: args.images || args.compressed.is_some(),
        compressed: args.compressed,
        topic_camera_info: ros.remap(&p.topic_camera_info),
        topic_detections: ros.remap(&p.topic_detections),
        topic_image: ros.remap(&p.topic_image),
    };
    commands::synth::run(&o, &args.out)
}

fn run(argv: Vec<String>) -> Result<(), Failure> {
    let (rest, ros): (Vec<String>, RosArgs) =
        config::split_ros_args(&argv).map_err(Failure::usage)?;
    // clap prints help/version itself and exits 0 for them, 2 for errors.
    let cli = Cli::try_parse_from(std::iter::once("kpe_node".to_string()).chain(rest))
        .unwrap_or_else(|e| e.exit());
    let params = || config::resolve_parameters(&ros, &cli.params_file).map_err(Failure::usage);
    match &cli.command {
        Some(Command::Encode { camera_info, boxes }) => {
            let p = params()?;
            let boxes = boxes
                .iter()
                .map(|b| commands::encode::parse_box(b))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| usage(&e))?;
            commands::encode::run(camera_info, &boxes, &p)
        }
        Some(Command::Bench { json }) => commands::bench::run(*json),
        Some(Command::Replay(args)) => replay(&cli, &ros, args),
        Some(Command::Synth(args)) => synth(&cli, &ros, args),
        Some(Command::Demo { out, compressed }) => commands::demo::run(out, *compressed),
        Some(Command::Inspect { file }) => {
            let p = params()?;
            commands::inspect::run(file, commands::replay::limit_usize(p.max_message_bytes))
        }
        Some(Command::Record {
            out,
            topics,
            duration,
            compression,
        }) => record(&cli, &ros, out, topics, *duration, *compression),
        Some(Command::Run { lifecycle }) => {
            Ok(kpe_node::io::ros2::run(params()?, &ros, *lifecycle)?)
        }
        None => Ok(kpe_node::io::ros2::run(params()?, &ros, false)?),
    }
}

fn main() -> ExitCode {
    // Output into a closed pipe (`kpe_node inspect f.mcap | head`) ends the process quietly,
    // as for any Unix tool, instead of a panic on the next print.
    // SAFETY: restoring a signal's default disposition at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Silent unless RUST_LOG asks (the DDS stack logs through the `log` facade).
    env_logger::Builder::from_env(env_logger::Env::new().default_filter_or("off")).init();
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
