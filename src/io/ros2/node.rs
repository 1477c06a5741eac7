//! `kpe_node run`: the ROS 2 node. Subscriptions feed the pipeline; ready frames go to the
//! shared outputs (`/kpe/encodings`, shared memory); `/diagnostics` at 1 Hz; parameters
//! through ros2-client's parameter services. Everything runs on one tokio thread, so the
//! pipeline needs no lock; parameter sets reach it through a small shared slot.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::{NodeOptions, Publisher, Subscription, ros2::LogLevel as RosLogLevel, rosout};
use thiserror::Error;

use super::diagnostics::{DiagnosticsState, Snapshot};
use super::graph::{GraphError, RELIABLE_10, RosGraph, SENSOR_DATA, input_qos};
use super::ros_output::RosOutput;
use super::ros_params;
use super::runtime::{Shutdown, block_on};
use crate::config::{NODE_NAME, Parameters, RosArgs};
use crate::io::outputs::{OutputError, Outputs};
use crate::io::wiring::{self, Topics, WiringError};
use crate::msgs::RosMessage;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::sensor_msgs::{CameraInfo, Image};
use crate::msgs::std_msgs::Header;
use crate::msgs::vision_msgs::Detection2DArray;
use crate::pipeline::{Input, Pipeline, Problem};

/// How long outputs get to drain after the last frame on shutdown.
const SHUTDOWN_LINGER: Duration = Duration::from_millis(300);

#[derive(Debug, Error)]
pub enum NodeError {
    #[error(transparent)]
    Graph(#[from] GraphError),
    #[error(transparent)]
    Wiring(#[from] WiringError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("runtime: {0}")]
    Runtime(#[from] std::io::Error),
}

/// Wall-clock time as a ROS stamp.
fn now_stamp() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        sec: d.as_secs().min(i32::MAX as u64) as i32,
        nanosec: d.subsec_nanos(),
    }
}

/// A parameter set accepted by the services, waiting for the loop to apply it.
#[derive(Debug, Default)]
struct ParamSlot {
    current: Parameters,
    pending: Option<Parameters>,
}

type SharedSlot = Arc<Mutex<ParamSlot>>;

/// Node options declaring every parameter, with the services' checks and start-up refusals.
fn parameter_options(params: &Parameters, slot: &SharedSlot) -> NodeOptions {
    let mut options = NodeOptions::new().start_parameter_services(true);
    for (name, value) in ros_params::declared(params) {
        options = options.declare_parameter(name, value);
    }
    let (validator_slot, action_slot) = (slot.clone(), slot.clone());
    options
        .parameter_validator(Box::new(move |name, value| {
            let s = validator_slot
                .lock()
                .map_err(|_| "node is shutting down".to_string())?;
            let base = s.pending.as_ref().unwrap_or(&s.current);
            ros_params::apply(base, name, value).map(|_| ())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            let mut s = action_slot
                .lock()
                .map_err(|_| "node is shutting down".to_string())?;
            let base = s.pending.clone().unwrap_or_else(|| s.current.clone());
            s.pending = Some(ros_params::apply(&base, name, value)?);
            Ok(())
        }))
}

/// The node's subscriptions (the image only when crops are on).
struct Inputs {
    info: Subscription<CameraInfo>,
    detections: Subscription<Detection2DArray>,
    image: Option<Subscription<Image>>,
    /// `/clock` with `use_sim_time` (kpe_node's own: ros2-client's built-in one has the
    /// type `builtin_interfaces/Time`, which no ROS 2 clock publisher offers).
    clock: Option<Subscription<Clock>>,
}

impl Inputs {
    fn new(graph: &mut RosGraph, topics: &Topics, params: &Parameters) -> Result<Self, GraphError> {
        let qos = input_qos(params.qos_input);
        Ok(Self {
            info: graph.subscription(&topics.camera_info, CameraInfo::TYPE_NAME, qos.clone())?,
            detections: graph.subscription(
                &topics.detections,
                Detection2DArray::TYPE_NAME,
                qos.clone(),
            )?,
            image: match params.crops_enabled {
                true => Some(graph.subscription(&topics.image, Image::TYPE_NAME, qos)?),
                false => None,
            },
            // Best effort, as ROS 2's clock QoS: it takes reliable publishers too.
            clock: match params.use_sim_time {
                true => Some(graph.subscription(&topics.clock, Clock::TYPE_NAME, SENSOR_DATA)?),
                false => None,
            },
        })
    }
}

/// Everything the loop changes.
struct NodeState {
    pipeline: Pipeline,
    outputs: Outputs,
    diag: DiagnosticsState,
    diag_pub: Publisher<DiagnosticArray>,
    slot: SharedSlot,
    start: Instant,
    last_detections: Option<Instant>,
    last_report: Instant,
    last_logged_problem: Option<Problem>,
    /// With `use_sim_time`: the latest `/clock` (`None` until one arrives).
    sim_time: Option<Option<Time>>,
}

impl NodeState {
    fn new(
        graph: &mut RosGraph,
        params: &Parameters,
        topics: &Topics,
        slot: SharedSlot,
    ) -> Result<Self, NodeError> {
        let mut outputs = Outputs::default();
        outputs.shm = wiring::shm_publisher(params, params.transport_iceoryx2)?;
        if params.transport_ros2 {
            outputs.ros2 = Some(RosOutput::new(graph, &topics.output)?);
        }
        Ok(Self {
            pipeline: wiring::pipeline(params)?,
            outputs,
            diag: DiagnosticsState::default(),
            diag_pub: graph.publisher("/diagnostics", DiagnosticArray::TYPE_NAME, RELIABLE_10)?,
            slot,
            start: Instant::now(),
            last_detections: None,
            last_report: Instant::now(),
            last_logged_problem: None,
            sim_time: params.use_sim_time.then_some(None),
        })
    }

    fn now_ns(&self) -> u64 {
        self.start.elapsed().as_nanos() as u64
    }

    fn emit(&mut self) -> Result<(), NodeError> {
        let (start, diag) = (self.start, &mut self.diag);
        self.outputs.emit(&mut self.pipeline, |frame| {
            let now = start.elapsed().as_nanos() as u64;
            diag.record_latency(Duration::from_nanos(now.saturating_sub(frame.log_time)));
        })?;
        Ok(())
    }

    fn problem(&self) -> Option<Problem> {
        self.outputs
            .problem()
            .or_else(|| self.pipeline.last_problem.clone())
    }

    /// The 1 Hz work: pending parameter sets, `/diagnostics`, and a new problem to rosout.
    fn on_tick(&mut self, graph: &RosGraph) {
        if let Ok(mut s) = self.slot.lock()
            && let Some(next) = s.pending.take()
        {
            self.pipeline.set_config(&next.pipeline_config());
            s.current = next;
        }
        self.diag
            .set_since_detections(self.last_detections.map(|t| t.elapsed()));
        let problem = self.problem();
        let (stamp, clock) = match self.sim_time {
            None => (now_stamp(), "wall".to_string()),
            Some(Some(t)) => (t, format!("/clock ({}.{:09})", t.sec, t.nanosec)),
            Some(None) => (
                Time::default(),
                "use_sim_time: no /clock message yet".to_string(),
            ),
        };
        let report = self.diag.report(
            NODE_NAME,
            Header {
                stamp,
                frame_id: String::new(),
            },
            self.last_report.elapsed(),
            &Snapshot {
                counters: self.pipeline.counters(),
                shm: self.outputs.shm.as_ref().map(|s| &s.counters),
                ros2_published: self.outputs.ros2.as_ref().map_or(0, |r| r.published),
                last_problem: problem.as_ref(),
                clock: &clock,
            },
        );
        self.last_report = Instant::now();
        let _ = self.diag_pub.publish(report);
        if problem != self.last_logged_problem {
            if let Some(p) = &problem {
                rosout!(graph.node, RosLogLevel::Warn, "{p}");
            }
            self.last_logged_problem = problem;
        }
    }
}

/// Runs the node until SIGINT or SIGTERM.
pub fn run(params: Parameters, ros: &RosArgs) -> Result<(), NodeError> {
    block_on(run_async(params, ros))
}

async fn run_async(params: Parameters, ros: &RosArgs) -> Result<(), NodeError> {
    let slot = Arc::new(Mutex::new(ParamSlot {
        current: params.clone(),
        pending: None,
    }));
    let mut graph = RosGraph::new(ros, NODE_NAME, parameter_options(&params, &slot))?;
    let topics = Topics::new(&params, ros);
    let inputs = Inputs::new(&mut graph, &topics, &params)?;
    let mut state = NodeState::new(&mut graph, &params, &topics, slot)?;
    rosout!(
        graph.node,
        RosLogLevel::Info,
        "{} started: {} -> {}{}",
        graph.node.fully_qualified_name(),
        topics.detections,
        topics.output,
        if state.outputs.shm.is_some() {
            " and iceoryx2"
        } else {
            ""
        }
    );
    serve(&graph, &inputs, &mut state).await?;
    shut_down(&graph, &mut state).await
}

/// The main loop: inputs into the pipeline, frames out, the tick, until a signal.
async fn serve(graph: &RosGraph, inputs: &Inputs, state: &mut NodeState) -> Result<(), NodeError> {
    let mut shutdown = Shutdown::new()?;
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    let mut info_stream = std::pin::pin!(inputs.info.async_stream());
    let mut det_stream = std::pin::pin!(inputs.detections.async_stream());
    let img_stream = match &inputs.image {
        Some(s) => s.async_stream().left_stream(),
        None => futures::stream::pending().right_stream(),
    };
    let mut img_stream = std::pin::pin!(img_stream);
    let clock_stream = match &inputs.clock {
        Some(s) => s.async_stream().left_stream(),
        None => futures::stream::pending().right_stream(),
    };
    let mut clock_stream = std::pin::pin!(clock_stream);
    loop {
        tokio::select! {
            Some(r) = info_stream.next() => match r {
                Ok((m, _)) => state.pipeline.push_camera_info(m),
                Err(e) => state.pipeline.note_undecodable(Input::CameraInfo, format!("{e:?}")),
            },
            Some(r) = det_stream.next() => {
                state.last_detections = Some(Instant::now());
                match r {
                    Ok((m, _)) => {
                        let now = state.now_ns();
                        state.pipeline.push_detections(m, now)
                    }
                    Err(e) => state.pipeline.note_undecodable(Input::Detections, format!("{e:?}")),
                }
                state.emit()?;
            },
            Some(r) = img_stream.next() => {
                match r {
                    Ok((m, _)) => state.pipeline.push_image(m),
                    Err(e) => state.pipeline.note_undecodable(Input::Image, format!("{e:?}")),
                }
                state.emit()?;
            },
            Some(r) = clock_stream.next() => match r {
                Ok((m, _)) => state.sim_time = Some(Some(m.clock)),
                Err(e) => state.pipeline.note_undecodable(Input::Clock, format!("{e:?}")),
            },
            _ = tick.tick() => state.on_tick(graph),
            _ = shutdown.requested() => return Ok(()),
        }
    }
}

/// In-flight frames: whatever was received is assembled, encoded and sent.
async fn shut_down(graph: &RosGraph, state: &mut NodeState) -> Result<(), NodeError> {
    state.pipeline.finish();
    state.emit()?;
    let c = state.pipeline.counters();
    rosout!(
        graph.node,
        RosLogLevel::Info,
        "shutting down after {} frames",
        c.frames_out
    );
    tokio::time::sleep(SHUTDOWN_LINGER).await;
    let published = state.outputs.ros2.as_ref().map_or(0, |r| r.published);
    eprintln!(
        "kpe_node: {} frames in, {} encoded, {} published",
        c.frames_in, c.frames_out, published
    );
    Ok(())
}
