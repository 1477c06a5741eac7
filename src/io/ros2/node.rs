//! `kpe_node run`: the ROS 2 node. Subscriptions feed the pipeline; ready frames go to the
//! shared outputs (`/kpe/encodings`, shared memory); `/diagnostics` at 1 Hz; parameters
//! through ros2-client's parameter services. Everything runs on one tokio thread, so the
//! pipeline needs no lock; parameter sets reach it through a small shared slot.
//!
//! With `--lifecycle` the node is managed (REP-2002): its inputs and outputs exist from
//! `configure` to `cleanup`, inputs are processed only while `active` (counted and dropped
//! while `inactive`), and `shutdown` from any state ends the process with exit 0.

use crate::config::Endpoint;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::{
    Gid, MessageInfo, NodeOptions, ReadResult, RmwRequestId, ros2::LogLevel as RosLogLevel,
};
use thiserror::Error;

use super::diagnostics;
use super::diagnostics::{DiagnosticsState, Managed, Snapshot};
use super::graph::{
    GraphError, RELIABLE_10, RosGraph, SENSOR_DATA, service_mapping, subscription_qos,
};
use super::lifecycle_machine::{ACTIVATING, CLEANINGUP, DEACTIVATING, Edge, Outcome, SHUTTINGDOWN};
use super::lifecycle_services::{Call, Calls, Lifecycle};
use super::middleware::{Publisher, Subscription};
use super::patched_dds::{self, bound_fragmented_samples};
use super::ros_params;
use super::runtime::{Shutdown, block_on};
use super::sequence_gaps::SequenceGaps;
use crate::config::{NODE_NAME, Parameters, RosArgs};
use crate::io::outputs::{OutputError, Outputs};
use crate::io::wiring::{self, Topics, WiringError};
use crate::msgs::RosMessage;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use crate::msgs::std_msgs::Header;
use crate::msgs::vision_msgs::Detection2DArray;
use crate::pipeline::{INPUTS, Input, Pipeline, Problem, input_row};

/// How long outputs (and a `shutdown` reply) get to drain before the process ends.
const SHUTDOWN_LINGER: Duration = Duration::from_millis(500);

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

/// A line to `/rosout`, stamped as the diagnostics are (wall time, or with `use_sim_time`
/// the latest `/clock`): ros2-client's `rosout!` always stamps wall time.
fn log(graph: &RosGraph, stamp: Time, level: RosLogLevel, msg: &str) {
    let stamp = ros2_client::builtin_interfaces::Time::new(stamp.sec, stamp.nanosec);
    graph.rosout(stamp, level, msg, line!());
}

/// The stamp before any `/clock` is read: wall time, or 0 with `use_sim_time`.
fn first_stamp(use_sim_time: bool) -> Time {
    match use_sim_time {
        false => now_stamp(),
        true => Time::default(),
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
fn parameter_options(params: &Parameters, topics: &Topics, slot: &SharedSlot) -> NodeOptions {
    // The parameter services answer in the layout of the peers' RMW, as the lifecycle ones.
    let mut options = patched_dds::parameter_services_in(
        NodeOptions::new().start_parameter_services(true),
        service_mapping(),
    );
    for (name, value) in ros_params::declared(params, &qos_endpoints(params, topics)) {
        options = options.declare_parameter(&name, value);
        options = patched_dds::with_descriptor(options, ros_params::descriptor(&name));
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

/// The endpoints whose `qos_overrides.*` the node declares: each input it subscribes to
/// and the output, as rclcpp declares them for endpoints made with override options.
fn qos_endpoints(params: &Parameters, topics: &Topics) -> Vec<(String, Endpoint)> {
    let config = params.pipeline_config();
    let mut v: Vec<(String, Endpoint)> = INPUTS
        .iter()
        .filter(|row| (row.wanted)(&config))
        .map(|row| (topics.input(row.input).to_string(), Endpoint::Subscription))
        .collect();
    if params.transport_ros2 {
        v.push((topics.output.clone(), Endpoint::Publisher));
    }
    v
}

/// The node's subscriptions (the image only when crops are on).
struct Inputs {
    info: Subscription<CameraInfo>,
    detections: Subscription<Detection2DArray>,
    image: Option<Subscription<Image>>,
    /// `<image>/compressed` with `image_transport: compressed`.
    compressed_image: Option<Subscription<CompressedImage>>,
    /// `/clock` with `use_sim_time` (kpe_node's own: ros2-client's built-in one has the
    /// type `builtin_interfaces/Time`, which no ROS 2 clock publisher offers).
    clock: Option<Subscription<Clock>>,
}

impl Inputs {
    /// The subscriptions of the pipeline's input table (`pipeline::INPUTS`) that a pipeline
    /// of `params` reads, and `/clock` with `use_sim_time`.
    fn new(graph: &mut RosGraph, topics: &Topics, params: &Parameters) -> Result<Self, GraphError> {
        let qos = |input| subscription_qos(params, topics.input(input));
        let config = params.pipeline_config();
        let ty = |input| input_row(input).map_or("", |r| r.type_name);
        let wanted = |input| input_row(input).is_some_and(|r| (r.wanted)(&config));
        let (image, compressed) = (Input::Image, Input::CompressedImage);
        Ok(Self {
            info: graph.subscription(
                topics.input(Input::CameraInfo),
                ty(Input::CameraInfo),
                qos(Input::CameraInfo),
            )?,
            detections: graph.subscription(
                topics.input(Input::Detections),
                ty(Input::Detections),
                qos(Input::Detections),
            )?,
            image: match wanted(image) {
                true => Some(graph.subscription(topics.input(image), ty(image), qos(image))?),
                false => None,
            },
            compressed_image: match wanted(compressed) {
                true => Some(graph.subscription(
                    topics.input(compressed),
                    ty(compressed),
                    qos(compressed),
                )?),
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

/// What lives as long as the process: the parameters, the topics, `/diagnostics`.
struct Shell {
    slot: SharedSlot,
    topics: Topics,
    diag_pub: Publisher<DiagnosticArray>,
    use_sim_time: bool,
    /// Whether the participant runs DDS Security, as diagnostics say it.
    security: String,
}

impl Shell {
    /// The parameters now, a pending set applied.
    fn parameters(&self) -> Parameters {
        let mut s = self.slot.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(next) = s.pending.take() {
            s.current = next;
        }
        s.current.clone()
    }

    /// A managed node's 1 Hz report while unconfigured.
    fn report_unconfigured(&self) {
        let (stamp, clock) = match self.use_sim_time {
            false => (now_stamp(), "wall"),
            true => (
                Time::default(),
                "use_sim_time: /clock is read once configured",
            ),
        };
        let header = Header {
            stamp,
            frame_id: String::new(),
        };
        let _ = self
            .diag_pub
            .publish(diagnostics::unconfigured(NODE_NAME, header, clock));
    }
}

/// Everything the loop of a configured node changes.
struct NodeState {
    pipeline: Pipeline,
    outputs: Outputs,
    diag: DiagnosticsState,
    start: Instant,
    last_detections: Option<Instant>,
    last_report: Instant,
    last_logged_problem: Option<Problem>,
    /// With `use_sim_time`: the latest `/clock` (`None` until one arrives).
    sim_time: Option<Option<Time>>,
    /// The `/clock` of the last report, for rates per simulated second.
    last_report_sim: Option<Time>,
    /// Inputs reach the pipeline only while this holds (a managed node's `active`).
    active: bool,
    /// Inputs dropped while inactive.
    discarded: u64,
    /// Pending parameter sets applied at a tick (diagnostics report it).
    parameter_sets_applied: u64,
    /// Input messages lost in transit, one counter per row of `pipeline::INPUTS`.
    gaps: [SequenceGaps<Gid>; INPUTS.len()],
}

/// What a configured node's loop ends with.
enum Exit {
    Cleanup,
    Shutdown,
}

impl NodeState {
    fn new(graph: &mut RosGraph, params: &Parameters, topics: &Topics) -> Result<Self, NodeError> {
        let outputs = wiring::node_outputs(graph, params, topics)?;
        Ok(Self {
            pipeline: wiring::pipeline(params)?,
            outputs,
            diag: DiagnosticsState::default(),
            start: Instant::now(),
            last_detections: None,
            last_report: Instant::now(),
            last_logged_problem: None,
            sim_time: params.use_sim_time.then_some(None),
            last_report_sim: None,
            active: false,
            discarded: 0,
            parameter_sets_applied: 0,
            gaps: Default::default(),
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

    /// Whether an input goes to the pipeline; an inactive node counts and drops it.
    fn accepts(&mut self) -> bool {
        if !self.active {
            self.discarded += 1;
        }
        self.active
    }

    /// Every input message first: counts what its publisher sent since its previous one
    /// that never arrived (also while inactive), then says whether the pipeline takes it.
    fn admits<M>(&mut self, input: Input, r: &ReadResult<(M, MessageInfo)>) -> bool {
        let slot = INPUTS.iter().position(|row| row.input == input);
        if let (Ok((_, info)), Some(g)) = (r, slot.and_then(|i| self.gaps.get_mut(i))) {
            g.note(info.publisher_gid(), info.sequence_number());
        }
        self.accepts()
    }

    fn lost_in_transit(&self) -> u64 {
        self.gaps.iter().map(|g| g.lost).sum()
    }

    /// A camera info may complete a frame whose detections came first (over DDS the two
    /// topics arrive in either order): it goes out now, not with the next detections.
    fn on_info(&mut self, r: ReadResult<(CameraInfo, MessageInfo)>) -> Result<(), NodeError> {
        if !self.admits(Input::CameraInfo, &r) {
            return Ok(());
        }
        match r {
            Ok((m, _)) => self.pipeline.push_camera_info(m),
            Err(e) => self
                .pipeline
                .note_undecodable(Input::CameraInfo, format!("{e:?}")),
        }
        self.emit()
    }

    fn on_detections(
        &mut self,
        r: ReadResult<(Detection2DArray, MessageInfo)>,
    ) -> Result<(), NodeError> {
        if !self.admits(Input::Detections, &r) {
            return Ok(());
        }
        self.last_detections = Some(Instant::now());
        match r {
            Ok((m, _)) => {
                let now = self.now_ns();
                self.pipeline.push_detections(m, now)
            }
            Err(e) => self
                .pipeline
                .note_undecodable(Input::Detections, format!("{e:?}")),
        }
        self.emit()
    }

    fn on_image(&mut self, r: ReadResult<(Image, MessageInfo)>) -> Result<(), NodeError> {
        if !self.admits(Input::Image, &r) {
            return Ok(());
        }
        match r {
            Ok((m, _)) => self.pipeline.push_image(m),
            Err(e) => self
                .pipeline
                .note_undecodable(Input::Image, format!("{e:?}")),
        }
        self.emit()
    }

    fn on_compressed_image(
        &mut self,
        r: ReadResult<(CompressedImage, MessageInfo)>,
    ) -> Result<(), NodeError> {
        if !self.admits(Input::CompressedImage, &r) {
            return Ok(());
        }
        match r {
            Ok((m, _)) => self.pipeline.push_compressed_image(m),
            Err(e) => self
                .pipeline
                .note_undecodable(Input::CompressedImage, format!("{e:?}")),
        }
        self.emit()
    }

    /// `/clock` is read in every configured state: diagnostics are stamped with it.
    fn on_clock(&mut self, r: ReadResult<(Clock, MessageInfo)>) {
        match r {
            Ok((m, _)) => self.sim_time = Some(Some(m.clock)),
            Err(e) => self
                .pipeline
                .note_undecodable(Input::Clock, format!("{e:?}")),
        }
    }

    /// A lifecycle request while configured: activate, deactivate, cleanup or shutdown (a
    /// stop requested through the node's one `Shutdown`, as a signal would).
    fn on_call(&mut self, lc: &Lifecycle, call: Call, shutdown: &Shutdown) -> Option<Exit> {
        let (id, edge) = lc.answer(call)?;
        let exit = match edge.goal {
            ACTIVATING => {
                self.active = true;
                None
            }
            DEACTIVATING => {
                self.active = false;
                None
            }
            CLEANINGUP => Some(Exit::Cleanup),
            _ => {
                shutdown.request();
                None
            }
        };
        lc.complete(id, edge, Outcome::Success);
        exit
    }

    fn problem(&self) -> Option<Problem> {
        self.outputs
            .problem()
            .or_else(|| self.pipeline.last_problem.clone())
    }

    /// The stamp of a report, and how the inputs status names the clock.
    fn report_clock(&self) -> (Time, String) {
        match self.sim_time {
            None => (now_stamp(), "wall".to_string()),
            Some(Some(t)) => (t, format!("/clock ({}.{:09})", t.sec, t.nanosec)),
            Some(None) => (
                Time::default(),
                "use_sim_time: no /clock message yet".to_string(),
            ),
        }
    }

    /// The time since the last report, on `/clock` when it ran between them (rates are
    /// then per simulated second, as diagnostic_updater's on a simulated node clock).
    fn report_period(&mut self) -> Duration {
        let now = self.sim_time.flatten();
        let sim = match (now, self.last_report_sim) {
            (Some(t), Some(before)) => u64::try_from(t.as_nanos() - before.as_nanos()).ok(),
            _ => None,
        };
        self.last_report_sim = now;
        match sim {
            Some(ns) if ns > 0 => Duration::from_nanos(ns),
            _ => self.last_report.elapsed(),
        }
    }

    /// The 1 Hz work: pending parameter sets, `/diagnostics`, and a new problem to rosout.
    fn on_tick(&mut self, graph: &RosGraph, shell: &Shell, lc: Option<&Lifecycle>) {
        if let Ok(mut s) = shell.slot.lock()
            && let Some(next) = s.pending.take()
        {
            self.pipeline.set_config(&next.pipeline_config());
            s.current = next;
            self.parameter_sets_applied += 1;
        }
        self.diag
            .set_since_detections(self.last_detections.map(|t| t.elapsed()));
        let problem = self.problem();
        let (stamp, clock) = self.report_clock();
        let period = self.report_period();
        let lifecycle = lc.map(|l| Managed {
            state: l.current().1,
            dropped_inactive: self.discarded,
            unreadable_requests: l.unreadable(),
        });
        let report = self.diag.report(
            NODE_NAME,
            Header {
                stamp,
                frame_id: String::new(),
            },
            period,
            &Snapshot {
                counters: self.pipeline.counters(),
                outputs: &self.outputs.reports(),
                inputs_lost: self.lost_in_transit(),
                last_problem: problem.as_ref(),
                clock: &clock,
                lifecycle,
                active: self.active,
                parameter_sets_applied: self.parameter_sets_applied,
                security: &shell.security,
            },
        );
        self.last_report = Instant::now();
        let _ = shell.diag_pub.publish(report);
        if problem != self.last_logged_problem {
            if let Some(p) = &problem {
                log(graph, stamp, RosLogLevel::Warn, &p.to_string());
            }
            self.last_logged_problem = problem;
        }
    }
}

/// Runs the node until SIGINT or SIGTERM, or, `managed`, a `shutdown` transition.
pub fn run(params: Parameters, ros: &RosArgs, managed: bool) -> Result<(), NodeError> {
    block_on(run_async(params, ros, managed))
}

async fn run_async(params: Parameters, ros: &RosArgs, managed: bool) -> Result<(), NodeError> {
    let slot = Arc::new(Mutex::new(ParamSlot {
        current: params.clone(),
        pending: None,
    }));
    bound_fragmented_samples(params.max_message_bytes);
    let topics = Topics::new(&params, ros);
    let endpoints = qos_endpoints(&params, &topics);
    for (topic, endpoint) in params.qos_overrides.endpoints() {
        if !endpoints.iter().any(|(t, e)| t == topic && *e == endpoint) {
            eprintln!(
                "kpe_node: qos_overrides for the {} of {topic} ignored: kpe_node has no such endpoint",
                endpoint.name()
            );
        }
    }
    let options = parameter_options(&params, &topics, &slot);
    let mut graph = RosGraph::new(ros, NODE_NAME, options)?;
    // The parameter store ran the set action once for each declared parameter as it made
    // them: the start-up values, already `current`, not a set to apply (diagnostics counted
    // them as one applied at the first tick).
    if let Ok(mut s) = slot.lock() {
        s.pending = None;
    }
    let shell = Shell {
        slot,
        topics,
        diag_pub: graph.publisher("/diagnostics", DiagnosticArray::TYPE_NAME, RELIABLE_10)?,
        use_sim_time: params.use_sim_time,
        security: graph.security.to_string(),
    };
    let mut shutdown = Shutdown::on_signals()?;
    if managed {
        let lc = Lifecycle::new(&mut graph, service_mapping())?;
        log_started(&graph, &shell, "managed, unconfigured");
        return run_managed(&mut graph, &shell, &mut shutdown, &lc).await;
    }
    let inputs = Inputs::new(&mut graph, &shell.topics, &params)?;
    let mut state = NodeState::new(&mut graph, &params, &shell.topics)?;
    state.active = true;
    let shm = if state.outputs.has("iceoryx2") {
        "and iceoryx2"
    } else {
        ""
    };
    log_started(&graph, &shell, shm);
    let mut calls: Calls<'_> = Box::pin(futures::stream::pending());
    let mut live = Live {
        shell: &shell,
        shutdown: &mut shutdown,
        lc: None,
        calls: &mut calls,
    };
    serve(&graph, &mut live, &inputs, &mut state).await?;
    shut_down(&graph, &mut state).await
}

fn log_started(graph: &RosGraph, shell: &Shell, note: &str) {
    let msg = format!(
        "{} started: {} -> {} {note}",
        graph.fully_qualified_name(),
        shell.topics.detections,
        shell.topics.output,
    );
    log(
        graph,
        first_stamp(shell.use_sim_time),
        RosLogLevel::Info,
        &msg,
    );
}

/// What every loop selects on besides the inputs: the signals and the lifecycle requests.
struct Live<'a, 'c> {
    shell: &'a Shell,
    shutdown: &'a mut Shutdown,
    lc: Option<&'a Lifecycle>,
    calls: &'a mut Calls<'c>,
}

/// A managed node: unconfigured until `configure`, then configured until `cleanup` (back to
/// unconfigured) or `shutdown`.
async fn run_managed(
    graph: &mut RosGraph,
    shell: &Shell,
    shutdown: &mut Shutdown,
    lc: &Lifecycle,
) -> Result<(), NodeError> {
    let mut calls = lc.calls();
    let mut live = Live {
        shell,
        shutdown,
        lc: Some(lc),
        calls: &mut calls,
    };
    loop {
        let Some((id, edge)) = idle(&mut live, lc).await else {
            // A signal or a `shutdown` transition: its reply gets time to reach the caller.
            tokio::time::sleep(SHUTDOWN_LINGER).await;
            return Ok(());
        };
        if edge.goal == SHUTTINGDOWN {
            lc.complete(id, edge, Outcome::Success);
            live.shutdown.request();
            continue;
        }
        let Some((inputs, mut state)) = configure(graph, shell, lc, id, edge) else {
            continue;
        };
        match serve(graph, &mut live, &inputs, &mut state).await? {
            // Dropping the inputs and the state closes the subscriptions and outputs.
            Exit::Cleanup => continue,
            Exit::Shutdown => return shut_down(graph, &mut state).await,
        }
    }
}

/// Unconfigured: the services and a 1 Hz diagnostic until `configure` or `shutdown`
/// (`None`: a signal).
async fn idle(live: &mut Live<'_, '_>, lc: &Lifecycle) -> Option<(RmwRequestId, &'static Edge)> {
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    loop {
        tokio::select! {
            Some(call) = live.calls.next() => if let Some(req) = lc.answer(call) {
                return Some(req);
            },
            _ = tick.tick() => live.shell.report_unconfigured(),
            _ = live.shutdown.requested() => return None,
        }
    }
}

/// `configure`: opens the inputs and outputs with the parameters as they are now.
fn configure(
    graph: &mut RosGraph,
    shell: &Shell,
    lc: &Lifecycle,
    id: RmwRequestId,
    edge: &Edge,
) -> Option<(Inputs, NodeState)> {
    let params = shell.parameters();
    let opened = Inputs::new(graph, &shell.topics, &params)
        .map_err(NodeError::from)
        .and_then(|inputs| Ok((inputs, NodeState::new(graph, &params, &shell.topics)?)));
    match opened {
        Ok(configured) => {
            lc.complete(id, edge, Outcome::Success);
            Some(configured)
        }
        Err(e) => {
            let stamp = first_stamp(shell.use_sim_time);
            log(
                graph,
                stamp,
                RosLogLevel::Error,
                &format!("configure failed: {e}"),
            );
            lc.complete(id, edge, Outcome::Failure);
            None
        }
    }
}

/// The main loop: inputs into the pipeline, frames out, the tick, lifecycle requests, until
/// a signal, `cleanup` or `shutdown`.
async fn serve(
    graph: &RosGraph,
    live: &mut Live<'_, '_>,
    inputs: &Inputs,
    state: &mut NodeState,
) -> Result<Exit, NodeError> {
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    let mut info_stream = std::pin::pin!(inputs.info.async_stream());
    let mut det_stream = std::pin::pin!(inputs.detections.async_stream());
    let img_stream = match &inputs.image {
        Some(s) => s.async_stream().left_stream(),
        None => futures::stream::pending().right_stream(),
    };
    let mut img_stream = std::pin::pin!(img_stream);
    let jpeg_stream = match &inputs.compressed_image {
        Some(s) => s.async_stream().left_stream(),
        None => futures::stream::pending().right_stream(),
    };
    let mut jpeg_stream = std::pin::pin!(jpeg_stream);
    let clock_stream = match &inputs.clock {
        Some(s) => s.async_stream().left_stream(),
        None => futures::stream::pending().right_stream(),
    };
    let mut clock_stream = std::pin::pin!(clock_stream);
    let (shell, lc) = (live.shell, live.lc);
    loop {
        tokio::select! {
            Some(r) = info_stream.next() => state.on_info(r)?,
            Some(r) = det_stream.next() => state.on_detections(r)?,
            Some(r) = img_stream.next() => state.on_image(r)?,
            Some(r) = jpeg_stream.next() => state.on_compressed_image(r)?,
            Some(r) = clock_stream.next() => state.on_clock(r),
            Some(call) = live.calls.next() => {
                let shutdown = &*live.shutdown;
                if let Some(exit) = lc.and_then(|lc| state.on_call(lc, call, shutdown)) {
                    return Ok(exit);
                }
            },
            _ = tick.tick() => state.on_tick(graph, shell, lc),
            _ = live.shutdown.requested() => return Ok(Exit::Shutdown),
        }
    }
}

/// In-flight frames: whatever was received is assembled, encoded and sent.
async fn shut_down(graph: &RosGraph, state: &mut NodeState) -> Result<(), NodeError> {
    state.pipeline.finish();
    state.emit()?;
    let c = state.pipeline.counters();
    let msg = format!("shutting down after {} frames", c.frames_out);
    log(graph, state.report_clock().0, RosLogLevel::Info, &msg);
    tokio::time::sleep(SHUTDOWN_LINGER).await;
    let ros2 = |counter| state.outputs.counter("ros2", counter);
    let (published, refused, replaced) = (ros2("published"), ros2("refused"), ros2("replaced"));
    eprintln!(
        "kpe_node: {} frames in, {} encoded, {} published, {} refused by DDS; \
         {} input messages lost in transit, {} frames replaced unacknowledged; \
         {} fragmented samples refused",
        c.frames_in,
        c.frames_out,
        published,
        refused,
        state.lost_in_transit(),
        replaced,
        patched_dds::refused_fragmented_samples(),
    );
    Ok(())
}
